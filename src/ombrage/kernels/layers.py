"""Transparent and halo surfaces, per tile: rasterized, depth-sorted, shaded, composited.

Per TILE x TILE tile (64 x 64 pixels), every fragment in front of the nearest opaque
surface is kept, sorted by (z, triangle), in up to K slots per pixel; beyond K, only the
K nearest are kept but every fragment's opacity is still counted (as an integer sum of
quantised -log2(1 - alpha)), so the layers merged into the last slot attenuate exactly
as they would, whatever the order. Then each pixel's layers are resolved, shaded (those
that can still be seen) and composited front to back over the opaque colour (course 4.6):

    I_final = t * I(P) + (1 - t) * I(behind P)

layer k gets weight T_k * t_k with T_0 = 1, T_{k+1} = T_k (1 - t_k), and what is behind
the last layer (the opaque surface or the background) gets T. Halo volumes (closed
meshes) add color * (1 - exp(-density * thickness)) over each stretch of the ray they
enclose; light halos add a glow at the light's depth. No frame-sized array per layer is
ever made: memory is K slots per pixel of one tile per thread.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..layout import G_COLOR, G_DEPTH, H_COLOR, H_DENSITY
from .blending import Q_SCALE, glow, pixel_ray
from .jit import allocating, helper, inline
from .raster import HALF, SUBPIXEL, TILE, covered_columns, prefetch_setup, resolve_fragment, tile_bounds, tile_span
from .shading import TERMS, clamp01, new_batch, shade_batch
from .texture import texture_factors

SLOTS = 64      # at most max_layers slots a pixel: a batch column is pixel * SLOTS + slot (a division
                # by the frame's n_layers cost a 64-bit idiv a fragment: docs/performance.md)


@intrinsic
def _float32_bits(typingctx, z):
    """The bits of the float32 z as an int32, in a register (not stored and read back)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))
    return types.int32(types.float32), codegen


@inline
def _sort_key(z_bits, t):
    """The int64 whose order is that of (z, t): z's float32 bits made signed-sortable
    (negative floats: all bits but the sign flipped) in the high half, t in the low."""
    if z_bits < 0:
        z_bits ^= 0x7FFFFFFF
    return (np.int64(z_bits) << 32) | np.int64(t)


@inline
def _sorted_insert(keys, n, p, key, n_layers):
    """key into pixel p's slots keys[p], kept sorted; past n_layers the largest falls off.

    The key passes through the slots in order, each keeping the smaller of itself and the
    key and passing the larger on: a min and a max per slot, no branch that depends on
    the keys (a search that stops where the key belongs mispredicts about twice a
    fragment: that cost half as much again as this whole loop). A key behind all K of a
    full pixel's is only counted: one test instead of K steps."""
    used = min(n[p], n_layers)
    n[p] += 1
    if used == n_layers and key > keys[p, used - 1]:
        return                                      # behind the K nearest: only counted
    for s in range(used):
        held = keys[p, s]
        keys[p, s] = min(held, key)
        key = max(held, key)
    if used < n_layers:
        keys[p, used] = key


@inline
def _effects(halos, target, surface):
    """(any_halo, halo, n_glow, glows, want): whether a material is a halo volume, the
    materials' halo table, the number of light glows and their table, whether the lighting
    components are wanted. Constants when halos is None (bundles.py), so that every helper
    compiled for that case drops the code they guard (the tables are then stand-ins of the
    right type, never read: the kernels do not allocate, jit.py)."""
    if halos is None:
        return False, surface.materials, 0, surface.materials, False
    return halos.any_halo, halos.halo, halos.glows.shape[0], halos.glows, target.want_components


@helper
def _collect(raster, layers, back_of, k, tile, slots):
    """Rasterizes tile k's layered triangles into the pixels' sorted slots = (keys, n, q):
    keys (TILE * TILE, K) the K nearest (z, triangle) keys in front of the opaque surface, n
    the count of such fragments and q the sum of their alpha_q, pixel (a, b) of the tile at
    a * TILE + b.

    Front faces first, then back faces: at a pixel a closed surface's front is nearer than
    its back, so more of the fragments past the K nearest come once the K are there and
    are only counted (``_sorted_insert``); the slots are the same whatever the order."""
    keys, n, q = slots
    setup, n_direct, parent = raster.setup, raster.triangles.n_direct, raster.triangles.parent
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    start, items = raster.bins.start, raster.bins.items
    opaque_zndc, alpha_q, n_layers = layers.opaque_zndc, layers.alpha_q, layers.n_layers
    ti0, ti1, tj0, tj1 = tile
    for p in range(TILE * TILE):                    # loops, not n[:] = 0 (see pipeline/parallel.py)
        n[p] = 0
        q[p] = 0
    for side in range(2):
        for item in range(start[k], start[k + 1]):
            t = items[item]
            prefetch_setup(setup, raster.bins, item + 2, start[k + 1] - 1)
            if back_of[t if t < n_direct else parent[t - n_direct]] != side:
                continue
            i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
            za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
            aq = alpha_q[t]                         # read once (q's stores could alias it)
            for i in range(i0, i1 + 1):
                lo, hi = covered_columns(edges, bias, t, i, j0, j1)
                zrow = zb * (i * SUBPIXEL + HALF) + zc
                row = (i - ti0) * TILE - tj0
                for j in range(lo, hi + 1):
                    z = np.float32(za * (j * SUBPIXEL + HALF) + zrow)          # as rasterize_tiles
                    if z < opaque_zndc[i, j]:
                        q[row + j] += aq
                        _sorted_insert(keys, n, row + j, _sort_key(_float32_bits(z), t), n_layers)


@helper
def _resolve_row(raster, layers, i, tile, slots, kept, need_depth):
    """The kept fragments of row i of the tile: face, barycentrics and (if need_depth) view
    depth into kept = (lf (TILE, K) uint32, lb (TILE, K, 3) float32, ld (TILE, K) float32)."""
    keys, n, q = slots
    lf, lb, ld = kept
    ti0, ti1, tj0, tj1 = tile
    a = i - ti0
    for j in range(tj0, tj1 + 1):
        b = j - tj0
        for s in range(min(n[a * TILE + b], layers.n_layers)):
            f, l0, l1, l2, d = resolve_fragment(i, j, keys[a * TILE + b, s] & 0xFFFFFFFF, raster,
                                                layers.perspective_correct)
            lf[b, s] = f
            lb[b, s, 0], lb[b, s, 1], lb[b, s, 2] = l0, l1, l2
            if need_depth:                      # only halos read the depth
                ld[b, s] = d


@inline
def _camera_inside(halo, face_material, back_of, lf, b, used, inside):
    """inside[m] = 0 for each halo volume m whose first fragment at this pixel is an exit
    (a back face: the camera is inside it), else -1."""
    for m in range(halo.shape[0]):
        inside[m] = -1.0
    for m in range(halo.shape[0]):
        if halo[m, H_DENSITY] > 0.0:
            for s in range(used):
                if face_material[lf[b, s]] == m:
                    if back_of[lf[b, s]]:
                        inside[m] = 0.0
                    break


@inline
def _through_volumes(halo, inside, d, stretch, tr, g):
    """The ray's stretch up to view depth d through the halo volumes it is inside: each adds
    colour * (1 - exp(-density * thickness)) to the glow g = (r, g, b), seen through tr, the
    light that still passes. Returns (g, tr)."""
    gr, gg, gb = g
    for m in range(halo.shape[0]):
        if inside[m] >= 0.0 and d > inside[m]:
            h = 1.0 - math.exp(-halo[m, H_DENSITY] * (d - inside[m]) * stretch)
            gr += tr * h * halo[m, H_COLOR]
            gg += tr * h * halo[m, H_COLOR + 1]
            gb += tr * h * halo[m, H_COLOR + 2]
            tr *= 1.0 - h
            inside[m] = d
    return (gr, gg, gb), tr


@inline
def _light_glows(glows, before, d, ray, tr, g):
    """The glows of the lights whose depth lies in [before, d) on this pixel's ray, seen
    through tr, added to g = (r, g, b)."""
    gr, gg, gb = g
    ox, oy, oz, dx, dy, dz = ray
    for h in range(glows.shape[0]):
        if before <= glows[h, G_DEPTH] < d:
            x = glow(glows, h, ox, oy, oz, dx, dy, dz)
            gr += tr * x * glows[h, G_COLOR]
            gg += tr * x * glows[h, G_COLOR + 1]
            gb += tr * x * glows[h, G_COLOR + 2]
    return gr, gg, gb


@inline
def _over(components, c, i, j, tr, r, g, b):
    """Component c of pixel (i, j): tr times what is behind, plus the layers' (r, g, b)."""
    components[c, i, j, 0] = tr * components[c, i, j, 0] + r
    components[c, i, j, 1] = tr * components[c, i, j, 1] + g
    components[c, i, j, 2] = tr * components[c, i, j, 2] + b


@inline
def _layer_alpha(s, count, q_all, q_exact, f, lc, b, n_layers, q_face):
    """Layer s's opacity, and the running sum of the exact layers' alpha_q: past K fragments,
    the last slot stands for every fragment beyond the K - 1 nearest, its opacity that of
    the alpha_q sum of all of them less the K - 1 nearest's (exact, whatever the order)."""
    if s == n_layers - 1 and count > n_layers:
        return 1.0 - np.exp2(-(q_all - q_exact) / Q_SCALE), q_exact
    if count > n_layers:                            # only a merged last slot needs the sum
        q_exact += q_face[f]
    return np.float64(lc[b, s, 3]), q_exact


@inline
def _front_to_back(b, count, q_all, kept, shaded, layers, surface, halos, target, inside, ray, acc):
    """Composites pixel b of the row's layers front to back (course 4.6): layer s gets the
    weight T_s t_s, T_0 = 1, T_{s+1} = T_s (1 - t_s), and the halo volumes and light glows
    along the way add their light. ``ray`` = (origin, direction, stretch, end): the pixel's
    ray (zeros if no halo), stretch its length per unit of view depth, end the opaque
    surface's depth. acc (12,) receives the weighted lighting terms if wanted.
    Returns (T, (r, g, b) of the layers, (r, g, b) of the glows)."""
    lf, lb, ld = kept
    lc, lx = shaded
    any_halo, halo, n_glow, glows, want = _effects(halos, target, surface)
    face_material, back_of, q_face = surface.face_material, surface.back_of, layers.q_face
    ox, oy, oz, dx, dy, dz, stretch, end = ray
    used = min(count, layers.n_layers)
    if any_halo:
        _camera_inside(halo, face_material, back_of, lf, b, used, inside)
    tr, cr, cg, cb, g = 1.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)
    q_exact = np.int64(0)
    for s in range(used + 1):
        d = end
        if s < used and (any_halo or n_glow):
            d = min(np.float64(ld[b, s]), end)
        if any_halo:
            d_vol = d
            if s == used and not d < np.inf:
                # nothing opaque behind: a volume still open here lost its exit to the layer
                # budget; it ends at the last fragment kept, not at infinity
                d_vol = ld[b, used - 1] if used > 0 else 0.0
            g, tr = _through_volumes(halo, inside, d_vol, stretch, tr, g)
        if n_glow:
            g = _light_glows(glows, ld[b, s - 1] if s > 0 else 0.0, d, (ox, oy, oz, dx, dy, dz), tr, g)
        if s == used or tr == 0.0:                  # nothing behind can show any more
            break
        f = lf[b, s]
        if any_halo and halo[face_material[f], H_DENSITY] > 0.0:     # a halo mesh's surface:
            inside[face_material[f]] = -1.0 if back_of[f] else ld[b, s]   # its back: an exit
            continue
        alpha, q_exact = _layer_alpha(s, count, q_all, q_exact, f, lc, b, layers.n_layers, q_face)
        w = tr * alpha
        cr += w * lc[b, s, 0]
        cg += w * lc[b, s, 1]
        cb += w * lc[b, s, 2]
        tr *= 1.0 - alpha
        if want:
            for c in range(12):
                acc[c] += w * lx[b, s, c]
    return tr, (cr, cg, cb), g


@inline
def _write_pixel(target, i, j, tr, c, g, want, acc):
    """The composite over what pixel (i, j) held (the opaque colour), and its components."""
    color, components = target.color, target.components
    color[i, j, 0] = clamp01(tr * color[i, j, 0] + c[0] + g[0])
    color[i, j, 1] = clamp01(tr * color[i, j, 1] + c[1] + g[1])
    color[i, j, 2] = clamp01(tr * color[i, j, 2] + c[2] + g[2])
    color[i, j, 3] = 1.0 - tr * (1.0 - color[i, j, 3])
    if want:                                        # the glows count as emission
        _over(components, 0, i, j, tr, acc[0] + g[0], acc[1] + g[1], acc[2] + g[2])
        for comp in range(1, 4):
            _over(components, comp, i, j, tr, acc[3 * comp], acc[3 * comp + 1], acc[3 * comp + 2])


@inline
def _shade_kept(batch, count, surface, lighting, shadows, out, want):
    """The batch's fragments shaded together (kernels/shading.py), each into its slot of
    out = (lc, lx)."""
    lc, lx = out
    shade_batch(batch, count, surface, lighting, shadows, want)
    for c in range(count):
        b, s = batch.column[c] // SLOTS, batch.column[c] % SLOTS        # shifts: SLOTS is a constant
        lc[b, s, 0], lc[b, s, 1], lc[b, s, 2], lc[b, s, 3] = batch.out[0, c], batch.out[1, c], batch.out[2, c], \
            batch.out[3, c]
        if want:
            for r in range(12):
                lx[b, s, r] = batch.out[TERMS + r, c]


@helper
def _shade_row(i, tile, row, layers, surface, lighting, textures, shadows, halos, target, batch):
    """Shades every kept fragment of row i (both faces lit, each on the side it shows), a
    batch at a time (kernels/shading.py): row = (slots, kept, out), the tile's slots, the
    row's kept fragments, and out = (lc (TILE, K, 4) colour and opacity, lx (TILE, K | 1,
    12) terms if wanted); the surfaces of halo volumes are not lit. (textures and halos
    stay arguments of their own: numba drops the code under ``is not None`` only for an
    argument that is None.)"""
    slots, kept, out = row
    keys, n, q = slots
    lf, lb, ld = kept
    any_halo, halo, n_glow, glows, want = _effects(halos, target, surface)
    face_material, back_of, n_layers = surface.face_material, surface.back_of, layers.n_layers
    ti0, ti1, tj0, tj1 = tile
    height, width = target.color.shape[0], target.color.shape[1]
    count, size = 0, batch.face.shape[0]
    for j in range(tj0, tj1 + 1):
        b = j - tj0
        for s in range(min(n[(i - ti0) * TILE + b], n_layers)):
            f = lf[b, s]
            if any_halo and halo[face_material[f], H_DENSITY] > 0.0:
                continue
            w0, w1, w2 = np.float64(lb[b, s, 0]), np.float64(lb[b, s, 1]), np.float64(lb[b, s, 2])
            batch.face[count], batch.material[count], batch.back[count] = f, face_material[f], back_of[f]
            batch.w[0, count], batch.w[1, count], batch.w[2, count] = w0, w1, w2
            batch.column[count] = b * SLOTS + s
            if textures is not None:           # numba compiles the helper without this when None
                k = texture_factors(f, w0, w1, w2, i, j, width, height, surface, textures)
                for r in range(10):
                    batch.factors[r, count] = k[r]
            count += 1
            if count == size:
                _shade_kept(batch, count, surface, lighting, shadows, out, want)
                count = 0
    _shade_kept(batch, count, surface, lighting, shadows, out, want)


@helper
def _composite_row(i, k, tile, slots, row, layers, surface, lighting, halos, target):
    """Composites row i of tile k over the target; returns how many of its pixels had more
    than K fragments. row = (kept, shaded, inside, acc), the row's scratch."""
    keys, n, q = slots
    kept, shaded, inside, acc = row
    any_halo, halo, n_glow, glows, want = _effects(halos, target, surface)
    glow_tile, opaque_depth = layers.glow_tile, layers.opaque_depth
    eye, ortho, forward = lighting.eye, lighting.ortho, lighting.forward
    ti0, ti1, tj0, tj1 = tile
    height, width = target.color.shape[0], target.color.shape[1]
    over = 0
    for j in range(tj0, tj1 + 1):
        p = (i - ti0) * TILE + j - tj0
        if n[p] == 0 and not glow_tile[k]:
            continue                                        # the opaque colour stays as it is
        if n[p] > layers.n_layers:
            over += 1
        ox = oy = oz = dx = dy = dz = stretch = 0.0
        if halos is not None and (any_halo or n_glow):      # only halos need the pixel's ray
            ox, oy, oz, dx, dy, dz, stretch = pixel_ray(i, j, width, height, eye, ortho, forward,
                                                        halos.world_from_view, halos.tan_x, halos.tan_y)
        ray = (ox, oy, oz, dx, dy, dz, stretch, np.float64(opaque_depth[i, j]))
        for c in range(12):
            acc[c] = 0.0
        tr, c, g = _front_to_back(j - tj0, n[p], q[p], kept, shaded, layers, surface, halos, target, inside, ray, acc)
        _write_pixel(target, i, j, tr, c, g, want, acc)
    return over


@allocating
def composite_tiles(tile0, tile1, raster, layers, surface, lighting, textures, shadows, halos, target, overflow):
    """Composites the binned layered (transparent or halo) triangles of tiles tile0..tile1-1
    over target.color, which holds the opaque colour (and over target.components likewise).

    raster: their Raster bundle; layers: the Layers bundle; surface, lighting (two-sided
    tables), textures, shadows: the shading bundles; halos: the Halos bundle, or None for a frame
    with no halo volume, no light glow and no components to make (bundles.py: the kernel
    is then compiled without that code). Writes overflow (tiles,) int64: per tile, the
    pixels that had more than K fragments (their farthest merged into the last slot).
    """
    height, width = target.color.shape[0], target.color.shape[1]
    any_halo, halo, n_glow, glows, want = _effects(halos, target, surface)
    n_layers = layers.n_layers
    keys = np.empty((TILE * TILE, n_layers), dtype=np.int64)        # sorted (z, triangle) per pixel
    n = np.empty(TILE * TILE, dtype=np.int32)                       # fragments, pixel (a, b) at a * TILE + b
    q = np.empty(TILE * TILE, dtype=np.int64)                       # and the sum of their alpha_q
    kept = (np.empty((TILE, n_layers), dtype=np.uint32),            # a row's kept fragments: face,
            np.empty((TILE, n_layers, 3), dtype=np.float32),        # barycentrics,
            np.empty((TILE, n_layers), dtype=np.float32))           # view depth
    shaded = (np.empty((TILE, n_layers, 4), dtype=np.float32),      # colour, opacity
              np.empty((TILE, n_layers if want else 1, 12), dtype=np.float32))
    inside = np.empty(max(halo.shape[0], 1))                        # depth where the ray entered volume m
    acc = np.empty(12)
    slots = (keys, n, q)
    batch = new_batch(3 * TILE)             # kept fragments shaded together: a row's K layers would outgrow L1
    for n in range(tile0, tile1):
        k = raster.bins.order[n]
        if raster.bins.start[k] == raster.bins.start[k + 1] and not layers.glow_tile[k]:
            continue                                                # nothing to composite here
        tile = tile_bounds(k, raster.bins.tiles_x, height, width)
        ti0, ti1, tj0, tj1 = tile
        _collect(raster, layers, surface.back_of, k, tile, slots)
        for m in range(inside.shape[0]):
            inside[m] = -1.0
        over = 0
        for i in range(ti0, ti1 + 1):
            _resolve_row(raster, layers, i, tile, slots, kept, any_halo or n_glow > 0)
            _shade_row(i, tile, (slots, kept, shaded), layers, surface, lighting, textures, shadows, halos, target,
                       batch)
            over += _composite_row(i, k, tile, slots, (kept, shaded, inside, acc), layers, surface, lighting, halos,
                                   target)
        overflow[k] = over
