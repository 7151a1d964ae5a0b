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
``shadow_bias`` texels. A summary per 16 x 16 block (a plane through its texels and how far
they are off it) answers most points, fully lit or fully in shadow, without reading the
texels: on a floor, every texel of a block lies on the receiver's own plane.
"""

from __future__ import annotations

import math

import numpy as np

from ..layout import (
    B_ABOVE,
    B_BELOW,
    B_LAYER,
    B_PLANE,
    DIRECTIONAL,
    L_AXIS,
    L_COS_CUTOFF,
    L_COS_INNER,
    L_KIND,
    L_POSITION,
    L_RANGE,
    SF_BLOCK_OFFSET,
    SF_BLOCKS,
    SF_CUBE,
    SF_EYE,
    SF_FILTER,
    SF_NEARER,
    SF_OFFSET,
    SF_ORTHO,
    SF_SIZE,
    SF_STEP,
    SF_TEXEL,
    SF_U,
    SF_V,
    SF_VIEW,
    SHADOW_BLOCK,
)
from .blending import Q_SCALE
from .jit import allocating, helper, inline, kernel
from .raster import HALF, SUBPIXEL, TILE, covered_columns, prefetch_setup, tile_bounds, tile_span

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


SMALL = 8              # a triangle at most this many texels wide is walked texel by texel


@inline
def _draw_small(edges, bias, t, i0, i1, j0, j1, key, out):
    """A small triangle: each texel of its box tested by its three edge functions, stepped
    along the row (no division: covered_columns' three per row cost more than the texels
    of a triangle of a few texels, and most of a mesh's triangles are that small)."""
    ka, kb, kc = key
    e0a, e0b, e0c = edges[t, 0, 0], edges[t, 0, 1], edges[t, 0, 2] + bias[t, 0]
    e1a, e1b, e1c = edges[t, 1, 0], edges[t, 1, 1], edges[t, 1, 2] + bias[t, 1]
    e2a, e2b, e2c = edges[t, 2, 0], edges[t, 2, 1], edges[t, 2, 2] + bias[t, 2]
    px = j0 * SUBPIXEL + HALF
    for i in range(i0, i1 + 1):
        py = i * SUBPIXEL + HALF
        w0, w1, w2 = e0a * px + e0b * py + e0c, e1a * px + e1b * py + e1c, e2a * px + e2b * py + e2c
        krow = kb * py + kc
        for j in range(j0, j1 + 1):             # selects, not branches: half the texels are in
            inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
            key_j = np.float32(ka * (j * SUBPIXEL + HALF) + krow)
            out[i, j] = min(out[i, j], key_j if inside else np.float32(np.inf))
            w0, w1, w2 = w0 + e0a * SUBPIXEL, w1 + e1a * SUBPIXEL, w2 + e2a * SUBPIXEL


@helper
def _depth_tile(raster, k, k0, k1, out, blocks, first_block, n_blocks):
    """Tile k of a map: out (S, S) float32 = the least key (pipeline.shadows.key_of_z, +inf
    where no triangle covers the texel) of its triangles. The key, k0 + k1 z_ndc, is
    linear across a triangle as z_ndc is: its plane is rasterized directly, in float64, each
    texel keeping the least (rounding to float32 keeps the order). Then the summary of each
    of the tile's blocks into blocks[first_block + bi * n_blocks + bj]."""
    setup, bins = raster.setup, raster.bins
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    ti0, ti1, tj0, tj1 = tile_bounds(k, bins.tiles_x, out.shape[0], out.shape[1])
    for i in range(ti0, ti1 + 1):
        for j in range(tj0, tj1 + 1):
            out[i, j] = np.inf
    for n in range(bins.start[k], bins.start[k + 1]):
        t = bins.items[n]
        prefetch_setup(setup, bins, n + 2, bins.start[k + 1] - 1)
        i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
        ka, kb, kc = k1 * zplane[t, 0], k1 * zplane[t, 1], k0 + k1 * zplane[t, 2]
        if j1 - j0 < SMALL:
            _draw_small(edges, bias, t, i0, i1, j0, j1, (ka, kb, kc), out)
            continue
        for i in range(i0, i1 + 1):
            lo, hi = covered_columns(edges, bias, t, i, j0, j1)
            krow = kb * (i * SUBPIXEL + HALF) + kc
            for j in range(lo, hi + 1):             # no branch: the compiler may vectorize it
                out[i, j] = min(out[i, j], np.float32(ka * (j * SUBPIXEL + HALF) + krow))
    for bi in range(ti0 // SHADOW_BLOCK, ti1 // SHADOW_BLOCK + 1):
        for bj in range(tj0 // SHADOW_BLOCK, tj1 // SHADOW_BLOCK + 1):
            _summarize(out, bi * SHADOW_BLOCK, min(bi * SHADOW_BLOCK + SHADOW_BLOCK, out.shape[0]) - 1,
                       bj * SHADOW_BLOCK, min(bj * SHADOW_BLOCK + SHADOW_BLOCK, out.shape[1]) - 1, blocks,
                       first_block + bi * n_blocks + bj)


@inline
def _summarize(out, i0, i1, j0, j1, blocks, row):
    """The summary of the block of texels i0..i1, j0..j1 (layout.B_*): the plane through
    three of its corner texels (a level one at 0 if one is empty) and the least and
    greatest distance of its covered texels to it (+inf above if a texel is empty: always
    lit); an empty block has the plane +inf."""
    a, pu, pv = np.float64(out[i0, j0]), 0.0, 0.0
    right, down = np.float64(out[i0, j1]), np.float64(out[i1, j0])
    if a < np.inf and right < np.inf and down < np.inf and i1 > i0 and j1 > j0:
        pu, pv = (right - a) / (j1 - j0), (down - a) / (i1 - i0)
    else:
        a = 0.0
    below, above = np.inf, -np.inf
    for i in range(i0, i1 + 1):
        lo, hi = _row_extremes(out, i, j0, j1, a + pv * (i - i0), pu)
        below, above = min(below, lo), max(above, hi)
    if below == np.inf:                             # every texel empty
        a, below, above = np.inf, 0.0, 0.0
    blocks[row, B_PLANE], blocks[row, B_PLANE + 1], blocks[row, B_PLANE + 2] = a, pu, pv
    blocks[row, B_BELOW], blocks[row, B_ABOVE], blocks[row, B_LAYER] = below, above, np.inf


@inline
def _row_extremes(out, i, j0, j1, level, pu):
    """The least and greatest of out[i, j] - (level + pu (j - j0)) over j0..j1 (+inf where a
    texel is empty: the greatest is then +inf). Four running extremes, not one: min and max
    are exact in any order, and one chain of them waits on each (4 cycles) a texel."""
    b0 = b1 = b2 = b3 = np.inf
    c0 = c1 = c2 = c3 = -np.inf
    j = j0
    while j + 3 <= j1:
        e0 = np.float64(out[i, j]) - (level + pu * (j - j0))
        e1 = np.float64(out[i, j + 1]) - (level + pu * (j + 1 - j0))
        e2 = np.float64(out[i, j + 2]) - (level + pu * (j + 2 - j0))
        e3 = np.float64(out[i, j + 3]) - (level + pu * (j + 3 - j0))
        b0, b1, b2, b3 = min(b0, e0), min(b1, e1), min(b2, e2), min(b3, e3)
        c0, c1, c2, c3 = max(c0, e0), max(c1, e1), max(c2, e2), max(c3, e3)
        j += 4
    while j <= j1:
        e0 = np.float64(out[i, j]) - (level + pu * (j - j0))
        b0, c0 = min(b0, e0), max(c0, e0)
        j += 1
    return min(min(b0, b1), min(b2, b3)), max(max(c0, c1), max(c2, c3))


@kernel
def depth_tiles(tile0, tile1, raster, k0, k1, out, blocks, first_block):
    """Rasterizes tiles tile0..tile1-1 of a map (raster: the light view's Raster bundle of
    the opaque casters) into out (S, S) float32 keys (pipeline.shadows.key_of_z), and
    summarizes its blocks into blocks (from row first_block, row by row)."""
    n_blocks = -(-out.shape[1] // SHADOW_BLOCK)
    for k in range(tile0, tile1):
        _depth_tile(raster, k, k0, k1, out, blocks, first_block, n_blocks)


@helper
def _layer_tile(raster, k, q, k0, k1, depth, scratch, out):
    """Tile k of the transparent casters: per texel, among their fragments in front of the
    opaque depth (S, S), the nearest and farthest depth and the sums of the quantised
    optical depths q (T, 3) int64 of the nearest (all of those at that depth) and of all
    (depths as keys, pipeline.shadows.key_of_z).
    scratch = (near (TILE, TILE), far (TILE, TILE) float64, q_first, q_all (TILE, TILE, 3)
    int64); out = (first, last (S, S) float32, passed (S, S, 6) float32, blocks, first
    block): each block's nearest layer into its B_LAYER."""
    setup, bins = raster.setup, raster.bins
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    z_first, z_last, q_first, q_all = scratch
    first, last, passed, blocks, first_block = out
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
                d = np.float32(k0 + k1 * (za * (j * SUBPIXEL + HALF) + zrow))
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
    n_blocks = -(-depth.shape[1] // SHADOW_BLOCK)
    for i in range(ti0, ti1 + 1):
        for j in range(tj0, tj1 + 1):
            a, b = i - ti0, j - tj0
            first[i, j], last[i, j] = z_first[a, b], z_last[a, b]
            for c in range(3):
                passed[i, j, c] = np.exp2(-q_first[a, b, c] / Q_SCALE)
                passed[i, j, 3 + c] = np.exp2(-q_all[a, b, c] / Q_SCALE)
            row = first_block + (i // SHADOW_BLOCK) * n_blocks + j // SHADOW_BLOCK
            blocks[row, B_LAYER] = min(blocks[row, B_LAYER], np.float64(first[i, j]))


@allocating
def layer_tiles(tile0, tile1, raster, q, k0, k1, depth, out):
    """The transparent casters of tiles tile0..tile1-1 of a map (``_layer_tile``)."""
    scratch = (np.empty((TILE, TILE)), np.empty((TILE, TILE)), np.empty((TILE, TILE, 3), np.int64),
               np.empty((TILE, TILE, 3), np.int64))
    for k in range(tile0, tile1):
        _layer_tile(raster, k, q, k0, k1, depth, scratch, out)


@kernel
def view_extents(lo, hi, p_world, views, ortho, use, out):
    """out[k] (6,) = the least and greatest x, y (perspective: x / depth, y / depth) and
    depth of the vertices where use (V,) is true, in views lo..hi-1 of views (K, 4, 4)
    (view_from_world; depth = -z_view); out (K, 6) must start at (inf, -inf, inf, -inf,
    inf, -inf). One view a thread: each view's extent is the same whatever the count."""
    for k in range(lo, hi):
        m = views[k]
        for i in range(p_world.shape[0]):
            if not use[i]:
                continue
            x, y, z = p_world[i, 0], p_world[i, 1], p_world[i, 2]
            vx = m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3]
            vy = m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3]
            d = -(m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3])
            if not ortho:
                if not d > 0.0:
                    out[k, 4] = min(out[k, 4], d)
                    continue
                vx, vy = vx / d, vy / d
            out[k, 0], out[k, 1] = min(out[k, 0], vx), max(out[k, 1], vx)
            out[k, 2], out[k, 3] = min(out[k, 2], vy), max(out[k, 3], vy)
            out[k, 4], out[k, 5] = min(out[k, 4], d), max(out[k, 5], d)


@kernel
def curved_faces(lo, hi, faces, p_world, n_world, out):
    """out[f] = 1 for faces lo..hi-1 where ``shadow_point`` may move a point: 0 where the
    three vertex normals are the same and the face lies in the plane normal to them (a
    floor: there the points would move by a rounding error only)."""
    for f in range(lo, hi):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        nx, ny, nz = n_world[a, 0], n_world[a, 1], n_world[a, 2]
        same = (n_world[b, 0] == nx and n_world[b, 1] == ny and n_world[b, 2] == nz
                and n_world[c, 0] == nx and n_world[c, 1] == ny and n_world[c, 2] == nz)
        flat = same
        for v in (b, c):
            ex, ey, ez = p_world[v, 0] - p_world[a, 0], p_world[v, 1] - p_world[a, 1], p_world[v, 2] - p_world[a, 2]
            reach = abs(ex) + abs(ey) + abs(ez)
            flat = flat and abs(ex * nx + ey * ny + ez * nz) <= 1e-12 * reach
        out[f] = 0 if flat else 1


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


@inline
def _in_light_view(frames, row, px, py, pz, nx, ny, nz):
    """Point p with normal n in map ``row``: (u, v) its texel coordinates (texel centres at
    whole numbers), the key (pipeline.shadows.key_of_z) a receiver there must not be
    beyond (that of p moved ``shadow_bias`` texels towards the light), and the key's
    gradient per texel along u and v on the plane through p normal to n (exact: keys are
    linear across a plane); inside False where p is outside the map (behind a perspective
    light, beyond its edges). Two divisions (each a dozen cycles: the per-frame constants
    are in the frames table)."""
    m, size = SF_VIEW, frames[row, SF_SIZE]
    x = frames[row, m] * px + frames[row, m + 1] * py + frames[row, m + 2] * pz + frames[row, m + 3]
    y = frames[row, m + 4] * px + frames[row, m + 5] * py + frames[row, m + 6] * pz + frames[row, m + 7]
    z = frames[row, m + 8] * px + frames[row, m + 9] * py + frames[row, m + 10] * pz + frames[row, m + 11]
    mx = frames[row, m] * nx + frames[row, m + 1] * ny + frames[row, m + 2] * nz
    my = frames[row, m + 4] * nx + frames[row, m + 5] * ny + frames[row, m + 6] * nz
    mz = frames[row, m + 8] * nx + frames[row, m + 9] * ny + frames[row, m + 10] * nz
    ex, ey, texel = frames[row, SF_STEP], frames[row, SF_STEP + 1], frames[row, SF_TEXEL]
    if frames[row, SF_ORTHO] > 0.0:                             # key = depth
        u, v = x * frames[row, SF_U] + frames[row, SF_U + 1], y * frames[row, SF_V] + frames[row, SF_V + 1]
        inv_mz = 1.0 / mz
        gu, gv = mx * ex * inv_mz, -my * ey * inv_mz            # the plane: mx dx + my dy - mz d(depth) = 0
        limit, key = MAX_SLOPE * texel, -z - frames[row, SF_NEARER]
    else:                                                       # key = -1 / depth
        if not z < 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0, False
        inv = -1.0 / z
        u = x * inv * frames[row, SF_U] + frames[row, SF_U + 1]
        v = y * inv * frames[row, SF_V] + frames[row, SF_V + 1]
        inv_np = 1.0 / (mx * x + my * y + mz * z)               # the plane: n . X = n . p
        gu, gv = -mx * ex * inv_np, my * ey * inv_np            # -1/depth = -(n . ray) / (n . p), per unit depth
        limit, key = MAX_SLOPE * texel * inv, -frames[row, SF_NEARER] * inv
    inside = -0.5 <= u <= size - 0.5 and -0.5 <= v <= size - 0.5
    return u, v, key, _slope(gu, limit), _slope(gv, limit), inside


@inline
def project_batch(frames, row, q, n, count, out):
    """``_in_light_view`` for the first count columns of a batch, q (3, B) points and n (3, B)
    their normals, in map ``row`` (not a cube's): out (6, B) = u, v, key, gu, gv, and 1.0 where
    the point is inside the map (else 0.0). The same arithmetic, in straight loops of
    selects that the compiler vectorises (one point at a time cost twice as much)."""
    m, size = SF_VIEW, frames[row, SF_SIZE]
    r0, r1, r2, r3 = frames[row, m], frames[row, m + 1], frames[row, m + 2], frames[row, m + 3]
    r4, r5, r6, r7 = frames[row, m + 4], frames[row, m + 5], frames[row, m + 6], frames[row, m + 7]
    r8, r9, r10, r11 = frames[row, m + 8], frames[row, m + 9], frames[row, m + 10], frames[row, m + 11]
    ex, ey = frames[row, SF_STEP], frames[row, SF_STEP + 1]
    texel, nearer = frames[row, SF_TEXEL], frames[row, SF_NEARER]
    su, u0, sv, v0 = frames[row, SF_U], frames[row, SF_U + 1], frames[row, SF_V], frames[row, SF_V + 1]
    ortho = frames[row, SF_ORTHO] > 0.0
    for c in range(count):
        px, py, pz, nx, ny, nz = q[0, c], q[1, c], q[2, c], n[0, c], n[1, c], n[2, c]
        x = r0 * px + r1 * py + r2 * pz + r3
        y = r4 * px + r5 * py + r6 * pz + r7
        z = r8 * px + r9 * py + r10 * pz + r11
        mx = r0 * nx + r1 * ny + r2 * nz
        my = r4 * nx + r5 * ny + r6 * nz
        mz = r8 * nx + r9 * ny + r10 * nz
        if ortho:
            u, v = x * su + u0, y * sv + v0
            inv_mz = 1.0 / mz
            gu, gv = mx * ex * inv_mz, -my * ey * inv_mz
            limit, key, ahead = MAX_SLOPE * texel, -z - nearer, True
        else:
            inv = -1.0 / z
            u, v = x * inv * su + u0, y * inv * sv + v0
            inv_np = 1.0 / (mx * x + my * y + mz * z)
            gu, gv = -mx * ex * inv_np, my * ey * inv_np
            limit, key, ahead = MAX_SLOPE * texel * inv, -nearer * inv, z < 0.0
        inside = ahead & (-0.5 <= u) & (u <= size - 0.5) & (-0.5 <= v) & (v <= size - 0.5)
        out[0, c], out[1, c], out[2, c] = u, v, key
        out[3, c], out[4, c] = _slope_select(gu, limit), _slope_select(gv, limit)
        out[5, c] = 1.0 if inside else 0.0


@inline
def _slope_select(g, limit):
    """``_slope`` with selects (the same value)."""
    return limit if g > limit else (-limit if g < -limit else (g if g == g else 0.0))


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


@inline
def _block_says(blocks, k, bi, bj, span, receiver):
    """(lit, dark) for the texels span = (ia, ib, ja, jb), ia..ib, ja..jb, of block k (row bi,
    column bj): all behind the receiver's plane (receiver = (u, v, threshold, gu, gv): its key
    there, threshold + gu (j - u) + gv (i - v), at least), all in front. The block's plane
    against the receiver's is linear: its extremes are at the corners."""
    ia, ib, ja, jb = span
    u, v, threshold, gu, gv = receiver
    a, pu, pv = blocks[k, B_PLANE], blocks[k, B_PLANE + 1], blocks[k, B_PLANE + 2]
    gap = (a + pu * (ja - bj * SHADOW_BLOCK) + pv * (ia - bi * SHADOW_BLOCK)      # an empty block: a = +inf,
           - (threshold + gu * (ja - u) + gv * (ia - v)))                         # lit, never dark
    du, dv = (pu - gu) * (jb - ja), (pv - gv) * (ib - ia)
    if gap + min(du, 0.0) + min(dv, 0.0) + blocks[k, B_BELOW] >= 0.0:
        return True, False
    return False, gap + max(du, 0.0) + max(dv, 0.0) + blocks[k, B_ABOVE] < 0.0


@inline
def _blocks_say(shadows, row, iu, iv, u, v, threshold, gu, gv, r):
    """What the summaries of the blocks under the filter's texels (iu - r .. iu + r + 1,
    the same in v: one block, two or four) say without reading the texels: (lit, dark,
    layers): every texel behind the receiver's plane, every texel in front, whether a
    transparent layer may be in between. Near the map's edges: (False, False, any layers),
    the texels decide."""
    frames, blocks = shadows.frames, shadows.blocks
    size, n_blocks, first = frames[row, SF_SIZE], int(frames[row, SF_BLOCKS]), int(frames[row, SF_BLOCK_OFFSET])
    j0, j1, i0, i1 = iu - r, iu + r + 1, iv - r, iv + r + 1
    if j0 < 0 or i0 < 0 or j1 >= size or i1 >= size:
        return False, False, shadows.any_layers
    bi, bj = i0 // SHADOW_BLOCK, j0 // SHADOW_BLOCK
    ie, je = min(i1, bi * SHADOW_BLOCK + SHADOW_BLOCK - 1), min(j1, bj * SHADOW_BLOCK + SHADOW_BLOCK - 1)
    k = first + bi * n_blocks + bj
    receiver = (u, v, threshold, gu, gv)
    lit, dark = _block_says(blocks, k, bi, bj, (i0, ie, j0, je), receiver)
    wide, tall = je < j1, ie < i1                   # the texels reach into the next block(s)
    if wide:
        a, b = _block_says(blocks, k + 1, bi, bj + 1, (i0, ie, je + 1, j1), receiver)
        lit, dark = lit and a, dark and b
    if tall:
        a, b = _block_says(blocks, k + n_blocks, bi + 1, bj, (ie + 1, i1, j0, je), receiver)
        lit, dark = lit and a, dark and b
        if wide:
            a, b = _block_says(blocks, k + n_blocks + 1, bi + 1, bj + 1, (ie + 1, i1, je + 1, j1), receiver)
            lit, dark = lit and a, dark and b
    layers = False
    if shadows.any_layers:
        reach = threshold + (abs(gu) + abs(gv)) * (r + 1)
        layers = blocks[k, B_LAYER] < reach or (wide and blocks[k + 1, B_LAYER] < reach) or (
            tall and (blocks[k + n_blocks, B_LAYER] < reach or (wide and blocks[k + n_blocks + 1, B_LAYER] < reach)))
    return lit, dark, layers


@inline
def _pcf(shadows, row, iu, iv, u, v, threshold, gu, gv, r, layers):
    """PCF of map ``row`` around texel coordinates (u, v): the bilinear-weighted share of
    the (2r + 2)^2 texels from (iu - r, iv - r) whose depth is at least the receiver plane's
    there (threshold at (u, v), changing by gu, gv per texel), times the light the
    transparent layers let through if ``layers``. Returns (r, g, b)."""
    frames, depth = shadows.frames, shadows.depth
    size, offset = int(frames[row, SF_SIZE]), int(frames[row, SF_OFFSET])
    fu, fv = u - iu, v - iv
    n = 2 * r + 2
    j0, i0 = iu - r, iv - r
    edge = j0 < 0 or i0 < 0 or j0 + n > size or i0 + n > size
    start = threshold + gu * (j0 - u) + gv * (i0 - v)
    vr = vg = vb = 0.0
    for a in range(n):
        wa = 1.0 - fv if a == 0 else (fv if a == n - 1 else 1.0)
        base = offset + (min(max(i0 + a, 0), size - 1) if edge else i0 + a) * size
        tap = start + gv * a
        if layers:
            for b in range(n):
                wb = wa * (1.0 - fu if b == 0 else (fu if b == n - 1 else 1.0))
                texel = base + (min(max(j0 + b, 0), size - 1) if edge else j0 + b)
                if depth[texel] >= tap + gu * b:
                    tr, tg, tb = _through_layers(shadows, texel, tap + gu * b)
                    vr, vg, vb = vr + wb * tr, vg + wb * tg, vb + wb * tb
            continue
        ends = 0.0
        if depth[base + (max(j0, 0) if edge else j0)] >= tap:
            ends = 1.0 - fu
        if depth[base + (min(j0 + n - 1, size - 1) if edge else j0 + n - 1)] >= tap + gu * (n - 1):
            ends += fu
        middle = 0.0
        for b in range(1, n - 1):
            texel = base + (min(max(j0 + b, 0), size - 1) if edge else j0 + b)
            middle += 1.0 if depth[texel] >= tap + gu * b else 0.0
        vr += wa * (ends + middle)
    norm = 1.0 / ((n - 1) * (n - 1))
    if not layers:
        return vr * norm, vr * norm, vr * norm
    return vr * norm, vg * norm, vb * norm


@inline
def visibility(shadows, k, px, py, pz, nx, ny, nz):
    """V of emitter k at point p with unit normal n (the side lit): (r, g, b), 1 where the
    light reaches p, 0 where an opaque caster is in between, the light that transparent
    casters let through, PCF-filtered. 1 for an emitter without shadows and for a point
    outside its maps. (Inlined: a call passing the bundle cost 18 ns a point.)"""
    row = shadows.emitter_frame[k]
    if row < 0:
        return 1.0, 1.0, 1.0
    frames = shadows.frames
    if frames[row, SF_CUBE] > 0.0:
        row += _cube_face(frames, row, px, py, pz)
    if frames[row, SF_SIZE] == 0.0:                 # an empty cube face: nothing casts there
        return 1.0, 1.0, 1.0
    u, v, threshold, gu, gv, inside = _in_light_view(frames, row, px, py, pz, nx, ny, nz)
    if not inside:
        return 1.0, 1.0, 1.0
    return visibility_in(shadows, row, u, v, threshold, gu, gv)


@inline
def visibility_in(shadows, row, u, v, threshold, gu, gv):
    """V in map ``row`` at a point inside it, from its place in the map (``_in_light_view``):
    the blocks' summaries if they decide, else PCF."""
    frames = shadows.frames
    r = int(frames[row, SF_FILTER])
    iu, iv = int(math.floor(u)), int(math.floor(v))
    lit, dark, layers = _blocks_say(shadows, row, iu, iv, u, v, threshold, gu, gv, r)
    if dark:
        return 0.0, 0.0, 0.0
    if lit and not layers:
        return 1.0, 1.0, 1.0
    return _pcf(shadows, row, iu, iv, u, v, threshold, gu, gv, r, layers)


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
def shadow_aov(row0, row1, face, bary, surface, lighting, shadows, owner, out):
    """The ``shadow`` AOV, rows row0..row1-1 of out (H, W, 3) float32: at each covered pixel's
    point (as Phong shading finds it), the product over the lights that cast shadows of
    their V (an area light's: the mean over its samples), counting only the emitters that
    light the point in the local model (N.L > 0, inside their cone); 1 where none does, 0
    where the pixel is empty. face (H, W) int32, bary (H, W, 3) float32: the frame's
    fragments; owner (L,) int64: the light of each emitter."""
    faces, p_world, n_world = surface.faces, surface.p_world, surface.n_world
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
    """Whether emitter k gives light at point p with normal n in the local model (the tests
    of kernels/shading.py's _directions and _light: not on the point, within its range,
    inside its cone, and past its edge where an inner cutoff fades it to nothing there,
    N.L > 0; F_a(d) is never 0)."""
    ax, ay, az = lights[k, L_AXIS], lights[k, L_AXIS + 1], lights[k, L_AXIS + 2]
    if lights[k, L_KIND] == DIRECTIONAL:
        return -(nx * ax + ny * ay + nz * az) > 0.0
    lx, ly, lz = lights[k, L_POSITION] - p[0], lights[k, L_POSITION + 1] - p[1], lights[k, L_POSITION + 2] - p[2]
    d = math.sqrt(lx * lx + ly * ly + lz * lz)
    if d == 0.0 or nx * lx + ny * ly + nz * lz <= 0.0 or not d < lights[k, L_RANGE]:
        return False
    cos_a, cos_cutoff = -(lx * ax + ly * ay + lz * az) / d, lights[k, L_COS_CUTOFF]
    if lights[k, L_COS_INNER] > cos_cutoff:         # the smooth edge: t = 0, no light, at the cutoff
        return cos_a > cos_cutoff
    return cos_a >= cos_cutoff
