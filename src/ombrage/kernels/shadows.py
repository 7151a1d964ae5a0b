"""Shadow maps (docs/shadows.md): depth rendered from a light, and the visibility V of a
light at a point, read from its maps by the shading kernels.

A map is rasterized by the renderer's own set-up, binning and edge walk (kernels/raster.py)
from the light's view; each texel keeps the view depth of the nearest opaque caster (the
z-test on z_ndc in float64, the winner turned into a distance along the light's axis), and,
when transparent surfaces cast shadows, the nearest and farthest transparent layer in
front of it with the light they let through (integer sums of quantised optical depths, so
that the result does not depend on the order of the triangles).

A point's visibility is percentage-closer filtering (PCF) over (2r + 2)^2 texels with
bilinear weights (a box of 2r + 1 texels around the point): each texel compares the map
with the depth the receiver's plane has on that texel's ray (receiver-plane depth: exact
for a plane, so lit planes have no acne whatever their slope), less a bias of
``shadow_bias`` texels. A summary per 8 x 8 block (the least and greatest depth over the
block and the filter's margin) answers most points, fully lit or fully in shadow, with one
read.
"""

from __future__ import annotations

import math

import numpy as np

from ..layout import (
    DIRECTIONAL,
    L_AXIS,
    L_COS_CUTOFF,
    L_KIND,
    L_POSITION,
    SF_BIAS,
    SF_BLOCK_OFFSET,
    SF_BLOCKS,
    SF_CUBE,
    SF_EYE,
    SF_FILTER,
    SF_OFFSET,
    SF_ORTHO,
    SF_SCALE,
    SF_SIZE,
    SF_TEXEL,
    SF_VIEW,
    SHADOW_BLOCK,
)
from .blending import Q_SCALE
from .jit import allocating, helper, inline, kernel
from .raster import HALF, SUBPIXEL, TILE, covered_columns, tile_bounds, tile_span

MAX_SLOPE = 100.0       # a receiver plane's depth changes by at most this many texels per texel


# --- rendering the maps ---------------------------------------------------------------

@kernel
def light_clip(lo, hi, p_world, clip_from_world, clip, w):
    """Vertices lo..hi-1 of p_world (V, 3) into the light's clip space: clip (V, 4), w (V,)."""
    c = clip_from_world
    for i in range(lo, hi):
        x, y, z = p_world[i, 0], p_world[i, 1], p_world[i, 2]
        for r in range(4):
            clip[i, r] = c[r, 0] * x + c[r, 1] * y + c[r, 2] * z + c[r, 3]
        w[i] = clip[i, 3]


@inline
def linear_depth(z, near, far, ortho):
    """The distance along the light's axis of a z_ndc value (transforms.perspective and
    orthographic, inverted)."""
    if ortho:
        return 0.5 * (z * (far - near) + (far + near))
    return 2.0 * far * near / ((far + near) - z * (far - near))


@helper
def _depth_tile(raster, k, near, far, ortho, zbuf, out):
    """Tile k of a map: the nearest z_ndc of its triangles into zbuf (TILE, TILE) float64,
    then out (S, S) float32 = its linear depth (+inf where no triangle covers the texel)."""
    setup, bins = raster.setup, raster.bins
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    ti0, ti1, tj0, tj1 = tile_bounds(k, bins.tiles_x, out.shape[0], out.shape[1])
    for a in range(TILE):
        for b in range(TILE):
            zbuf[a, b] = np.inf
    for n in range(bins.start[k], bins.start[k + 1]):
        t = bins.items[n]
        i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
        za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
        for i in range(i0, i1 + 1):
            lo, hi = covered_columns(edges, bias, t, i, j0, j1)
            zrow = zb * (i * SUBPIXEL + HALF) + zc
            for j in range(lo, hi + 1):
                z = za * (j * SUBPIXEL + HALF) + zrow
                if z < zbuf[i - ti0, j - tj0]:
                    zbuf[i - ti0, j - tj0] = z
    for i in range(ti0, ti1 + 1):
        for j in range(tj0, tj1 + 1):
            z = zbuf[i - ti0, j - tj0]
            out[i, j] = np.float32(linear_depth(z, near, far, ortho)) if z < np.inf else np.float32(np.inf)


@allocating
def depth_tiles(tile0, tile1, raster, near, far, ortho, out):
    """Rasterizes tiles tile0..tile1-1 of a map (raster: the light view's Raster bundle of
    the opaque casters) into out (S, S) float32 linear depths."""
    zbuf = np.empty((TILE, TILE), dtype=np.float64)
    for k in range(tile0, tile1):
        _depth_tile(raster, k, near, far, ortho, zbuf, out)


@helper
def _layer_tile(raster, k, q, near, far, ortho, depth, scratch, out):
    """Tile k of the transparent casters: per texel, among their fragments in front of the
    opaque depth (S, S), the nearest and farthest depth and the sums of the quantised
    optical depths q (T, 3) int64 of the nearest (all of those at that depth) and of all.
    scratch = (near (TILE, TILE), far (TILE, TILE) float64, q_first, q_all (TILE, TILE, 3)
    int64); out = (first, last (S, S) float32, passed (S, S, 6) float32)."""
    setup, bins = raster.setup, raster.bins
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    z_first, z_last, q_first, q_all = scratch
    first, last, passed = out
    ti0, ti1, tj0, tj1 = tile_bounds(k, bins.tiles_x, depth.shape[0], depth.shape[1])
    for a in range(TILE):
        for b in range(TILE):
            z_first[a, b], z_last[a, b] = np.inf, -np.inf
            for c in range(3):
                q_first[a, b, c] = q_all[a, b, c] = 0
    for n in range(bins.start[k], bins.start[k + 1]):
        t = bins.items[n]
        i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
        za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
        for i in range(i0, i1 + 1):
            lo, hi = covered_columns(edges, bias, t, i, j0, j1)
            zrow = zb * (i * SUBPIXEL + HALF) + zc
            for j in range(lo, hi + 1):
                d = linear_depth(za * (j * SUBPIXEL + HALF) + zrow, near, far, ortho)
                if not d < depth[i, j]:
                    continue                        # behind the opaque caster: changes nothing
                a, b = i - ti0, j - tj0
                if d < z_first[a, b]:
                    z_first[a, b] = d
                    for c in range(3):
                        q_first[a, b, c] = q[t, c]
                elif d == z_first[a, b]:
                    for c in range(3):
                        q_first[a, b, c] += q[t, c]
                z_last[a, b] = max(z_last[a, b], d)
                for c in range(3):
                    q_all[a, b, c] += q[t, c]
    for i in range(ti0, ti1 + 1):
        for j in range(tj0, tj1 + 1):
            a, b = i - ti0, j - tj0
            first[i, j], last[i, j] = z_first[a, b], z_last[a, b]
            for c in range(3):
                passed[i, j, c] = np.exp2(-q_first[a, b, c] / Q_SCALE)
                passed[i, j, 3 + c] = np.exp2(-q_all[a, b, c] / Q_SCALE)


@allocating
def layer_tiles(tile0, tile1, raster, q, near, far, ortho, depth, out):
    """The transparent casters of tiles tile0..tile1-1 of a map (``_layer_tile``)."""
    scratch = (np.empty((TILE, TILE)), np.empty((TILE, TILE)), np.empty((TILE, TILE, 3), np.int64),
               np.empty((TILE, TILE, 3), np.int64))
    for k in range(tile0, tile1):
        _layer_tile(raster, k, q, near, far, ortho, depth, scratch, out)


@kernel
def summarize(lo, hi, depth, first, any_layers, r, block_min, block_max, layer_min):
    """Block rows lo..hi-1 of a map depth (S, S): per SHADOW_BLOCK x SHADOW_BLOCK block, the
    least and greatest depth over the block widened by the filter's reach (r before it, r + 1
    after), and (any_layers) the nearest transparent layer there; out (B, B) float32 each."""
    size, blocks = depth.shape[0], block_min.shape[0]
    for bi in range(lo, hi):
        i0, i1 = max(bi * SHADOW_BLOCK - r, 0), min(bi * SHADOW_BLOCK + SHADOW_BLOCK + r, size - 1)
        for bj in range(blocks):
            j0, j1 = max(bj * SHADOW_BLOCK - r, 0), min(bj * SHADOW_BLOCK + SHADOW_BLOCK + r, size - 1)
            least, most, layer = np.float32(np.inf), np.float32(-np.inf), np.float32(np.inf)
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    least = min(least, depth[i, j])
                    most = max(most, depth[i, j])
                    if any_layers:
                        layer = min(layer, first[i, j])
            block_min[bi, bj], block_max[bi, bj] = least, most
            if any_layers:
                layer_min[bi, bj] = layer


# --- reading them ---------------------------------------------------------------------

@inline
def shadow_point(p_world, n_world, a, b, c, w0, w1, w2, p, sign):
    """Where a point p of face (a, b, c) at barycentrics (w0, w1, w2) looks up its shadow:
    p moved out to the smooth surface that the vertex normals describe (Hanika, "Hacking the
    shadow terminator", 2021): p - sum_k w_k min(0, (p - v_k).n_k) n_k. On a curved mesh the
    flat facets near the terminator would otherwise shadow their neighbours; a planar face
    does not move. sign: -1 for a face lit on its back (the normals flipped)."""
    qx, qy, qz = _lift(p_world, n_world, a, w0, p, sign, p)
    qx, qy, qz = _lift(p_world, n_world, b, w1, p, sign, (qx, qy, qz))
    return _lift(p_world, n_world, c, w2, p, sign, (qx, qy, qz))


@inline
def _lift(p_world, n_world, v, w, p, sign, q):
    """q moved by w times p's distance below vertex v's tangent plane, along its normal."""
    nx, ny, nz = sign * n_world[v, 0], sign * n_world[v, 1], sign * n_world[v, 2]
    d = (p[0] - p_world[v, 0]) * nx + (p[1] - p_world[v, 1]) * ny + (p[2] - p_world[v, 2]) * nz
    if d < 0.0:
        return q[0] - w * d * nx, q[1] - w * d * ny, q[2] - w * d * nz
    return q[0], q[1], q[2]


@inline
def _cube_face(frames, row, px, py, pz):
    """The face (0..5: +X, -X, +Y, -Y, +Z, -Z) of a cube whose first face is ``row`` that
    point p is seen through: its major axis from the cube's centre."""
    dx, dy, dz = px - frames[row, SF_EYE], py - frames[row, SF_EYE + 1], pz - frames[row, SF_EYE + 2]
    ax, ay, az = abs(dx), abs(dy), abs(dz)
    if ax >= ay and ax >= az:
        return 0 if dx > 0.0 else 1
    if ay >= az:
        return 2 if dy > 0.0 else 3
    return 4 if dz > 0.0 else 5


@inline
def _slope(g, limit):
    """g clamped to [-limit, limit] (NaN: 0)."""
    if g > limit:
        return limit
    if g < -limit:
        return -limit
    return g if g == g else 0.0


@helper
def _in_light_view(frames, row, px, py, pz, nx, ny, nz):
    """Point p with normal n in map ``row``: (u, v) its texel coordinates (texel centres at
    whole numbers), its depth, the texel's world size there, and (gu, gv) how the depth of
    the plane through p normal to n changes per texel along u and v; inside False where p
    is outside the map (behind a perspective light, or beyond its edges)."""
    m, size = SF_VIEW, frames[row, SF_SIZE]
    x = frames[row, m] * px + frames[row, m + 1] * py + frames[row, m + 2] * pz + frames[row, m + 3]
    y = frames[row, m + 4] * px + frames[row, m + 5] * py + frames[row, m + 6] * pz + frames[row, m + 7]
    z = frames[row, m + 8] * px + frames[row, m + 9] * py + frames[row, m + 10] * pz + frames[row, m + 11]
    mx = frames[row, m] * nx + frames[row, m + 1] * ny + frames[row, m + 2] * nz
    my = frames[row, m + 4] * nx + frames[row, m + 5] * ny + frames[row, m + 6] * nz
    mz = frames[row, m + 8] * nx + frames[row, m + 9] * ny + frames[row, m + 10] * nz
    sx, sy, depth = frames[row, SF_SCALE], frames[row, SF_SCALE + 1], -z
    ex, ey = 2.0 / (sx * size), 2.0 / (sy * size)              # a texel's size in x and y (per unit depth)
    if frames[row, SF_ORTHO] > 0.0:
        s, t, texel = x * sx, y * sy, frames[row, SF_TEXEL]
        gu, gv = mx / mz * ex, -my / mz * ey                    # the plane: mx dx + my dy - mz d(depth) = 0
    else:
        if not depth > 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False
        inv = 1.0 / depth
        s, t, texel = x * sx * inv, y * sy * inv, frames[row, SF_TEXEL] * depth
        nw = (mx * x + my * y + mz * z) * inv                   # n . (the ray through p, per unit depth)
        gu, gv = -mx / nw * depth * ex, my / nw * depth * ey
    limit = MAX_SLOPE * texel
    inside = -1.0 <= s <= 1.0 and -1.0 <= t <= 1.0
    u, v = (s + 1.0) * 0.5 * size - 0.5, (1.0 - t) * 0.5 * size - 0.5
    return u, v, depth, texel, _slope(gu, limit), _slope(gv, limit), inside


@inline
def _through_layers(shadows, texel, threshold):
    """The rgb light the transparent layers of a texel let through to a receiver at depth
    ``threshold``: all of it in front of the first, the first's share up to the last, then
    what all of them let through."""
    passed = shadows.passed
    if threshold <= shadows.first[texel]:
        return 1.0, 1.0, 1.0
    c = 0 if threshold <= shadows.last[texel] else 3
    return np.float64(passed[texel, c]), np.float64(passed[texel, c + 1]), np.float64(passed[texel, c + 2])


@helper
def _pcf(shadows, row, u, v, threshold, gu, gv, layers):
    """PCF of map ``row`` around texel coordinates (u, v): the bilinear-weighted share of
    the (2r + 2)^2 texels whose depth is at least the receiver plane's there (threshold at
    (u, v), changing by gu, gv per texel), times the light the transparent layers let
    through if ``layers``. Returns (r, g, b)."""
    frames, depth = shadows.frames, shadows.depth
    size, offset, r = int(frames[row, SF_SIZE]), int(frames[row, SF_OFFSET]), int(frames[row, SF_FILTER])
    iu, iv = int(math.floor(u)), int(math.floor(v))
    fu, fv = u - iu, v - iv
    vr = vg = vb = 0.0
    last = 2 * r + 1
    for a in range(last + 1):
        wa = 1.0 - fv if a == 0 else (fv if a == last else 1.0)
        ti = min(max(iv - r + a, 0), size - 1)
        dv = gv * (iv - r + a - v)
        for b in range(last + 1):
            wb = wa * (1.0 - fu if b == 0 else (fu if b == last else 1.0))
            tj = min(max(iu - r + b, 0), size - 1)
            texel = offset + ti * size + tj
            tap = threshold + gu * (iu - r + b - u) + dv
            if depth[texel] >= tap:
                if layers:
                    tr, tg, tb = _through_layers(shadows, texel, tap)
                    vr += wb * tr
                    vg += wb * tg
                    vb += wb * tb
                else:
                    vr += wb
    norm = 1.0 / (last * last)
    if not layers:
        return vr * norm, vr * norm, vr * norm
    return vr * norm, vg * norm, vb * norm


@helper
def visibility(shadows, k, px, py, pz, nx, ny, nz):
    """V of emitter k at point p with unit normal n (the side lit): (r, g, b), 1 where the
    light reaches p, 0 where an opaque caster is in between, the light that transparent
    casters let through, PCF-filtered. 1 for an emitter without shadows and for a point
    outside its maps."""
    row = shadows.emitter_frame[k]
    if row < 0:
        return 1.0, 1.0, 1.0
    frames = shadows.frames
    if frames[row, SF_CUBE] > 0.0:
        row += _cube_face(frames, row, px, py, pz)
    if frames[row, SF_SIZE] == 0.0:                 # an empty cube face: nothing casts there
        return 1.0, 1.0, 1.0
    u, v, depth, texel, gu, gv, inside = _in_light_view(frames, row, px, py, pz, nx, ny, nz)
    if not inside:
        return 1.0, 1.0, 1.0
    threshold = depth - frames[row, SF_BIAS] * texel
    spread = (abs(gu) + abs(gv)) * (frames[row, SF_FILTER] + 1.0)
    size, blocks = int(frames[row, SF_SIZE]), int(frames[row, SF_BLOCKS])
    bu = min(max(int(math.floor(u)), 0), size - 1) // SHADOW_BLOCK
    bv = min(max(int(math.floor(v)), 0), size - 1) // SHADOW_BLOCK
    block = int(frames[row, SF_BLOCK_OFFSET]) + bv * blocks + bu
    layers = shadows.any_layers and shadows.layer_min[block] < threshold + spread
    if not layers:
        if shadows.block_min[block] >= threshold + spread:
            return 1.0, 1.0, 1.0                    # every texel within reach is behind the receiver
        if shadows.block_max[block] < threshold - spread:
            return 0.0, 0.0, 0.0                    # every one is in front
    return _pcf(shadows, row, u, v, threshold, gu, gv, layers)


@kernel
def visibility_points(lo, hi, shadows, emitters, q, n, out):
    """V (``visibility``) of emitters[i] at points q[i] (N, 3) with normals n[i], i in
    lo..hi-1, into out (N, 3): the tool entry point (ombrage.explain, tests)."""
    for i in range(lo, hi):
        out[i, 0], out[i, 1], out[i, 2] = visibility(shadows, emitters[i], q[i, 0], q[i, 1], q[i, 2],
                                                     n[i, 0], n[i, 1], n[i, 2])


@kernel
def shadow_points(lo, hi, p_world, n_world, faces, face, bary, sign, out):
    """``shadow_point`` of fragments lo..hi-1 (face (N,), bary (N, 3), sign (N,)) into out (N, 3)."""
    for i in range(lo, hi):
        f = face[i]
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        w0, w1, w2 = np.float64(bary[i, 0]), np.float64(bary[i, 1]), np.float64(bary[i, 2])
        p = (w0 * p_world[a, 0] + w1 * p_world[b, 0] + w2 * p_world[c, 0],
             w0 * p_world[a, 1] + w1 * p_world[b, 1] + w2 * p_world[c, 1],
             w0 * p_world[a, 2] + w1 * p_world[b, 2] + w2 * p_world[c, 2])
        out[i, 0], out[i, 1], out[i, 2] = shadow_point(p_world, n_world, a, b, c, w0, w1, w2, p, sign[i])


@kernel
def shadow_aov(row0, row1, frags, surface, lighting, shadows, owner, out):
    """The ``shadow`` AOV, rows row0..row1-1 of out (H, W, 3) float32: at each covered pixel's
    point (as Phong shading finds it), the product over the lights that cast shadows of
    their V (an area light's: the mean over its samples), counting only the emitters that
    light the point in the local model (N.L > 0, inside their cone); 1 where none does, 0
    where the pixel is empty. owner (L,) int64: the light of each emitter."""
    face, bary, faces, p_world, n_world = frags.face, frags.bary, surface.faces, surface.p_world, surface.n_world
    lights, back_of, two_sided = lighting.lights, surface.back_of, lighting.two_sided
    for i in range(row0, row1):
        for j in range(face.shape[1]):
            f = face[i, j]
            if f < 0:
                out[i, j, 0] = out[i, j, 1] = out[i, j, 2] = 0.0
                continue
            a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
            w0, w1, w2 = np.float64(bary[i, j, 0]), np.float64(bary[i, j, 1]), np.float64(bary[i, j, 2])
            sign = -1.0 if two_sided and back_of[f] else 1.0
            p = (w0 * p_world[a, 0] + w1 * p_world[b, 0] + w2 * p_world[c, 0],
                 w0 * p_world[a, 1] + w1 * p_world[b, 1] + w2 * p_world[c, 1],
                 w0 * p_world[a, 2] + w1 * p_world[b, 2] + w2 * p_world[c, 2])
            nx = sign * (w0 * n_world[a, 0] + w1 * n_world[b, 0] + w2 * n_world[c, 0])
            ny = sign * (w0 * n_world[a, 1] + w1 * n_world[b, 1] + w2 * n_world[c, 1])
            nz = sign * (w0 * n_world[a, 2] + w1 * n_world[b, 2] + w2 * n_world[c, 2])
            length = math.sqrt(nx * nx + ny * ny + nz * nz)
            if length > 0.0:
                nx, ny, nz = nx / length, ny / length, nz / length
            q = shadow_point(p_world, n_world, a, b, c, w0, w1, w2, p, sign)
            vr = vg = vb = 1.0
            sr = sg = sb = 0.0
            count = 0
            for k in range(lights.shape[0]):
                if shadows.emitter_frame[k] >= 0 and _lights_point(lights, k, p, nx, ny, nz):
                    xr, xg, xb = visibility(shadows, k, q[0], q[1], q[2], nx, ny, nz)
                    sr, sg, sb, count = sr + xr, sg + xg, sb + xb, count + 1
                if count and (k + 1 == lights.shape[0] or owner[k + 1] != owner[k]):
                    vr, vg, vb = vr * sr / count, vg * sg / count, vb * sb / count
                    sr = sg = sb = 0.0
                    count = 0
            out[i, j, 0], out[i, j, 1], out[i, j, 2] = vr, vg, vb


@inline
def _lights_point(lights, k, p, nx, ny, nz):
    """Whether emitter k gives light at point p with normal n in the local model (the test
    of kernels/shading.py's _incidence and light_sums: not on the point, inside its cone,
    N.L > 0; F_a(d) is never 0)."""
    ax, ay, az = lights[k, L_AXIS], lights[k, L_AXIS + 1], lights[k, L_AXIS + 2]
    if lights[k, L_KIND] == DIRECTIONAL:
        return -(nx * ax + ny * ay + nz * az) > 0.0
    lx, ly, lz = lights[k, L_POSITION] - p[0], lights[k, L_POSITION + 1] - p[1], lights[k, L_POSITION + 2] - p[2]
    d = math.sqrt(lx * lx + ly * ly + lz * lz)
    if d == 0.0 or nx * lx + ny * ly + nz * lz <= 0.0:
        return False
    return -(lx * ax + ly * ay + lz * az) / d >= lights[k, L_COS_CUTOFF]
