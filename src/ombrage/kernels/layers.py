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
from numba import njit, types
from numba.extending import intrinsic

from .blending import Q_SCALE, glow, pixel_ray
from .raster import HALF, SUBPIXEL, TILE, edge_values, resolve_fragment, tile_span
from .shading import NO_FACTORS, clamp01, shade_fragment, surface_at


@intrinsic
def _float32_bits(typingctx, z):
    """The bits of the float32 z as an int32, in a register (not stored and read back)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))
    return types.int32(types.float32), codegen


@njit(cache=True, error_model="numpy", inline="always")
def _sort_key(z_bits, t):
    """The int64 whose order is that of (z, t): z's float32 bits made signed-sortable
    (negative floats: all bits but the sign flipped) in the high half, t in the low."""
    if z_bits < 0:
        z_bits ^= 0x7FFFFFFF
    return (np.int64(z_bits) << 32) | np.int64(t)


@njit(cache=True, error_model="numpy", inline="always")
def _sorted_insert(keys, n, p, key, n_layers):
    """key into pixel p's slots keys[p], kept sorted; past n_layers the largest falls off.

    The key passes through the slots in order, each keeping the smaller of itself and the
    key and passing the larger on: a min and a max per slot, no branch that depends on
    the keys (a search that stops where the key belongs mispredicts about twice a
    fragment: that cost half as much again as this whole loop). A key behind all K of a
    full pixel's is only counted: one test instead of K steps (the ten-sphere frame -2 %)."""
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


@njit(cache=True, error_model="numpy", inline="always")
def _over(components, c, i, j, tr, r, g, b):
    """Component c of pixel (i, j): tr times what is behind, plus the layers' (r, g, b)."""
    components[c, i, j, 0] = tr * components[c, i, j, 0] + r
    components[c, i, j, 1] = tr * components[c, i, j, 1] + g
    components[c, i, j, 2] = tr * components[c, i, j, 2] + b


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def composite_tiles(tile0, tile1, start, items, tiles_x, tris, edges, bias, inv_area2, zplane, bbox, inv_w,
                    view_depth, n_direct, parent, piece_bary, n_vertices, perspective_correct,
                    opaque_zndc, opaque_depth, alpha_q, n_layers,
                    faces, back_of, p_world, n_world, face_material, materials, ambient, mode, reflection,
                    eye, ortho, forward, face_light, vertex_light, lights,
                    maps, uv, vcolor, forms, texels, levels, info,
                    q_face, halo, any_halo, world_from_view, tan_x, tan_y, light_halo, glow_tile,
                    color, components, want_components, general, overflow):
    """Composites the binned layered triangles of tiles tile0..tile1-1 over color.

    The raster arguments are rasterize_tiles'; opaque_zndc, opaque_depth (H, W) float32
    the opaque surface's z-buffer value and view depth (+inf: none); alpha_q (T,) int64
    each triangle's opacity as round(-log2(1 - alpha) * Q_SCALE); n_layers = K.
    The shading arguments are shade_pixels' (both faces are lit, on the side they show;
    FLAT and GOURAUD read the two-sided face_light / vertex_light; back_of also tells a
    halo volume's entries, its front faces, from its exits, and each tile draws its front
    faces first). q_face (F,) int64 each
    face's alpha_q; halo (M, 4) per material r, g, b, density (0: not a halo volume),
    any_halo whether one is; world_from_view (4, 4), tan_x, tan_y: the pixel rays;
    light_halo (L, 8) rows: position (3), radius, glow colour * intensity (3), the light's
    view depth; glow_tile (tiles,) bool: the tiles a light's glow may reach (elsewhere a
    pixel without layers is left as it is).
    color (H, W, 4) float32 holds the opaque colour and receives the composite (alpha =
    1 - T (1 - opaque alpha)); components (4, H, W, 3) likewise if want_components (the
    glow counts as emission). general: None where the frame has no halo volume, light
    glow or components to make (any_halo, light_halo and want_components are then not
    read: numba compiles a copy of the kernel without their code, the ten-sphere frame
    -5 %), else True. overflow (tiles,) int64: per tile, the pixels that
    had more than K fragments.
    """
    height, width = opaque_zndc.shape
    n_mat, n_glow = halo.shape[0], light_halo.shape[0]
    if general is None:         # compiled apart: the three are constants and their code goes
        any_halo, n_glow, want_components = False, 0, False
    keys = np.empty((TILE * TILE, n_layers), dtype=np.int64)        # sorted (z, triangle) per pixel
    n = np.empty(TILE * TILE, dtype=np.int32)                       # fragments, pixel (a, b) at a * TILE + b
    q = np.empty(TILE * TILE, dtype=np.int64)                       # and the sum of their alpha_q
    lf = np.empty((TILE, n_layers), dtype=np.uint32)                # a row's kept fragments: face
    lb = np.empty((TILE, n_layers, 3), dtype=np.float32)            # barycentrics
    ld = np.empty((TILE, n_layers), dtype=np.float32)               # view depth
    lc = np.empty((TILE, n_layers, 4), dtype=np.float32)            # colour, opacity
    lx = np.empty((TILE, n_layers if want_components else 1, 12), dtype=np.float32)
    inside = np.empty(max(n_mat, 1))                                # depth where the ray entered volume m
    for k in range(tile0, tile1):
        if start[k] == start[k + 1] and not glow_tile[k]:
            continue                                                # nothing to composite here
        ti0, tj0 = (k // tiles_x) * TILE, (k % tiles_x) * TILE
        ti1, tj1 = min(ti0 + TILE, height) - 1, min(tj0 + TILE, width) - 1
        for p in range(TILE * TILE):                # loops, not n[:] = 0: under parallel=True that is a
            n[p] = 0                                    # parallel region per tile, from each of our threads
            q[p] = 0
        # front faces first, then back faces: at a pixel a closed surface's front is nearer
        # than its back, so more of the fragments past the K nearest come once the K are
        # there and are only counted (_sorted_insert's early return; the ten-sphere frame
        # -3 %); the slots are the same whatever the order
        for side in range(2):
            for m in range(start[k], start[k + 1]):
                t = items[m]
                if back_of[t if t < n_direct else parent[t - n_direct]] != side:
                    continue
                i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
                a0, a1, a2 = edges[t, 0, 0], edges[t, 1, 0], edges[t, 2, 0]
                za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
                aq = alpha_q[t]                         # read once (q's stores could alias it)
                px0 = j0 * SUBPIXEL + HALF
                for i in range(i0, i1 + 1):
                    py = i * SUBPIXEL + HALF
                    w0, w1, w2 = edge_values(edges, bias, t, px0, py)
                    zrow = zb * py + zc
                    row = (i - ti0) * TILE - tj0
                    x = np.float64(px0)                 # j * SUBPIXEL + HALF, exactly, as a float
                    for j in range(j0, j1 + 1):
                        if (w0 | w1 | w2) >= 0:
                            z = np.float32(za * x + zrow)                   # as rasterize_tiles
                            if z < opaque_zndc[i, j]:
                                q[row + j] += aq
                                _sorted_insert(keys, n, row + j, _sort_key(_float32_bits(z), t), n_layers)
                        w0 += a0 * SUBPIXEL
                        w1 += a1 * SUBPIXEL
                        w2 += a2 * SUBPIXEL
                        x += SUBPIXEL
        # row by row: resolve, then shade, every kept fragment, then composite each pixel
        for m in range(inside.shape[0]):
            inside[m] = -1.0
        over = 0
        for i in range(ti0, ti1 + 1):
            a = i - ti0
            for j in range(tj0, tj1 + 1):
                b = j - tj0
                for s in range(min(n[a * TILE + b], n_layers)):
                    f, l0, l1, l2, d = resolve_fragment(i, j, keys[a * TILE + b, s] & 0xFFFFFFFF, tris, edges, inv_area2, inv_w, view_depth,
                                                        n_direct, parent, piece_bary, n_vertices, perspective_correct)
                    lf[b, s] = f
                    lb[b, s, 0], lb[b, s, 1], lb[b, s, 2] = l0, l1, l2
                    if any_halo or n_glow:                  # only halos read the depth
                        ld[b, s] = d
            for j in range(tj0, tj1 + 1):
                b = j - tj0
                for s in range(min(n[a * TILE + b], n_layers)):
                    f = lf[b, s]
                    if any_halo and halo[face_material[f], 3] > 0.0:     # a halo volume's surface: not lit
                        continue
                    w0, w1, w2 = np.float64(lb[b, s, 0]), np.float64(lb[b, s, 1]), np.float64(lb[b, s, 2])
                    factors = NO_FACTORS
                    if texels is not None:   # numba compiles the kernel without this when None
                        factors = surface_at(f, faces[f, 0], faces[f, 1], faces[f, 2], w0, w1, w2, i, j, width,
                                             height, face_material[f], maps, uv, vcolor, forms, texels, levels, info)
                    er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb, alpha = shade_fragment(
                        f, w0, w1, w2, True, back_of, faces, p_world, n_world, face_material, materials, ambient,
                        mode, reflection, eye, ortho, forward, face_light, vertex_light, lights, factors)
                    lc[b, s, 0] = clamp01(er + ar + dr + sr)
                    lc[b, s, 1] = clamp01(eg + ag + dg + sg)
                    lc[b, s, 2] = clamp01(eb + ab + db + sb)
                    lc[b, s, 3] = alpha
                    if want_components:
                        for c, x in enumerate((er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb)):
                            lx[b, s, c] = x
            for j in range(tj0, tj1 + 1):                   # front to back
                b = j - tj0
                count = n[a * TILE + b]
                used = min(count, n_layers)
                if used == 0 and not glow_tile[k]:
                    continue                                # the opaque colour stays as it is
                if count > n_layers:
                    over += 1
                ox = oy = oz = dx = dy = dz = stretch = 0.0
                if any_halo or n_glow:                      # only halos need the pixel's ray
                    ox, oy, oz, dx, dy, dz, stretch = pixel_ray(i, j, width, height, eye, ortho, forward,
                                                                 world_from_view, tan_x, tan_y)
                end = opaque_depth[i, j]
                if any_halo:
                    for m in range(n_mat):
                        inside[m] = -1.0
                    # a halo volume whose first fragment is an exit contains the camera
                    for m in range(n_mat):
                        if halo[m, 3] > 0.0:
                            for s in range(used):
                                if face_material[lf[b, s]] == m:
                                    if back_of[lf[b, s]]:
                                        inside[m] = 0.0
                                    break
                tr = 1.0                                    # T: what still passes
                cr = cg = cb = 0.0                          # the layers' weighted colours
                gr = gg = gb = 0.0                          # the glows
                er_ = eg_ = eb_ = ar_ = ag_ = ab_ = dr_ = dg_ = db_ = sr_ = sg_ = sb_ = 0.0   # and components
                q_exact = np.int64(0)
                for s in range(used + 1):
                    d = end
                    if s < used and (any_halo or n_glow):
                        d = min(np.float64(ld[b, s]), end)
                    if any_halo:
                        d_vol = d
                        if s == used and not d < np.inf:
                            # nothing opaque behind: a volume still open here lost its exit to the
                            # layer budget; it ends at the last fragment kept, not at infinity
                            d_vol = ld[b, used - 1] if used > 0 else 0.0
                        for m in range(n_mat):              # the glowing volumes we are inside, up to d
                            if inside[m] >= 0.0 and d_vol > inside[m]:
                                h = 1.0 - math.exp(-halo[m, 3] * (d_vol - inside[m]) * stretch)
                                gr += tr * h * halo[m, 0]
                                gg += tr * h * halo[m, 1]
                                gb += tr * h * halo[m, 2]
                                tr *= 1.0 - h
                                inside[m] = d_vol
                    for h in range(n_glow):                 # light glows in this stretch
                        before = ld[b, s - 1] if s > 0 else 0.0
                        if before <= light_halo[h, 7] < d:
                            g = glow(light_halo, h, ox, oy, oz, dx, dy, dz)
                            gr += tr * g * light_halo[h, 4]
                            gg += tr * g * light_halo[h, 5]
                            gb += tr * g * light_halo[h, 6]
                    if s == used or tr == 0.0:              # nothing behind can show any more
                        break
                    f = lf[b, s]
                    if any_halo and halo[face_material[f], 3] > 0.0:     # a halo mesh's surface:
                        m = face_material[f]                              # enter or leave
                        inside[m] = -1.0 if back_of[f] else ld[b, s]       # the back: an exit
                        continue
                    if s == n_layers - 1 and count > n_layers:
                        # the last slot stands for every fragment past the K - 1 nearest: its
                        # opacity from the alpha_q sum of all of them less the K - 1 nearest's
                        alpha = 1.0 - np.exp2(-(q[a * TILE + b] - q_exact) / Q_SCALE)
                    else:
                        alpha = np.float64(lc[b, s, 3])
                        if count > n_layers:                # only a merged last slot needs the sum
                            q_exact += q_face[f]
                    w = tr * alpha                          # course 4.6, front to back
                    cr += w * lc[b, s, 0]
                    cg += w * lc[b, s, 1]
                    cb += w * lc[b, s, 2]
                    tr *= 1.0 - alpha
                    if want_components:
                        er_, eg_, eb_ = er_ + w * lx[b, s, 0], eg_ + w * lx[b, s, 1], eb_ + w * lx[b, s, 2]
                        ar_, ag_, ab_ = ar_ + w * lx[b, s, 3], ag_ + w * lx[b, s, 4], ab_ + w * lx[b, s, 5]
                        dr_, dg_, db_ = dr_ + w * lx[b, s, 6], dg_ + w * lx[b, s, 7], db_ + w * lx[b, s, 8]
                        sr_, sg_, sb_ = sr_ + w * lx[b, s, 9], sg_ + w * lx[b, s, 10], sb_ + w * lx[b, s, 11]
                color[i, j, 0] = clamp01(tr * color[i, j, 0] + cr + gr)
                color[i, j, 1] = clamp01(tr * color[i, j, 1] + cg + gg)
                color[i, j, 2] = clamp01(tr * color[i, j, 2] + cb + gb)
                color[i, j, 3] = 1.0 - tr * (1.0 - color[i, j, 3])
                if want_components:
                    _over(components, 0, i, j, tr, er_ + gr, eg_ + gg, eb_ + gb)
                    _over(components, 1, i, j, tr, ar_, ag_, ab_)
                    _over(components, 2, i, j, tr, dr_, dg_, db_)
                    _over(components, 3, i, j, tr, sr_, sg_, sb_)
        overflow[k] = over
