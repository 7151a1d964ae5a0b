"""Triangle setup, tile binning and z-buffer rasterization in fixed point.

Screen vertices are snapped to 1/256 pixel (8 sub-pixel bits, as GPUs do) so the edge
functions are exact int64 arithmetic: two triangles sharing an edge compute exactly
opposite edge values, and the top-left rule then gives every pixel centre to exactly one.
Screen space has y down: pixel (i, j) has its centre at (j + 0.5, i + 0.5).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .interpolation import perspective_weights
from .jit import allocating, helper, inline, kernel

SUBPIXEL = 256          # fixed-point steps per pixel
HALF = SUBPIXEL // 2    # a pixel centre's offset
TILE = 64               # tile side in pixels: fewer triangles straddle tiles than at 32, and a
                        # tile's layer slots still fit in L2 (docs/performance.md)
LANES = 8               # columns a triangle's row is drawn in at a time (raster._draw_run)
TILE_BUFFER = TILE * TILE + LANES   # a tile's z-buffer: its pixels, then room for the last lanes


def _prefetch_codegen(write: int):
    """LLVM's prefetch of arr[index, ...] (a C-contiguous array), for reading (write=0) or
    for writing (1: the line is fetched in the exclusive state a store needs), kept in
    all cache levels; no effect on any value."""
    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, signature.args[0], ary,
                                       [args[1]] + [context.get_constant(types.intp, 0)] * (signature.args[0].ndim - 1),
                                       wraparound=False, boundscheck=False)
        i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, write), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()
    return codegen


@intrinsic
def _prefetch(typingctx, arr, index):
    """A hint that arr[index, ...] will be read soon (see ``_prefetch_codegen``)."""
    return types.void(arr, types.intp), _prefetch_codegen(0)


@intrinsic
def prefetch_write(typingctx, arr, index):
    """A hint that arr[index, ...] will be written soon (see ``_prefetch_codegen``)."""
    return types.void(arr, types.intp), _prefetch_codegen(1)


@inline
def is_top_left(a, b):
    """The edge a*x + b*y + c owns the pixel centres lying exactly on it (y down):
    a left edge (a > 0) or a top edge (horizontal, interior below: a == 0, b > 0)."""
    return a > 0 or (a == 0 and b > 0)


@kernel
def snap_vertices(lo, hi, clip, width, height, screen):
    """Raster vertices lo..hi-1 on screen (ScreenVertices): their position in fixed point
    (perspective divide + viewport, y down) and z_ndc, once per vertex rather than once per
    corner of each triangle (a vertex is a corner of about six). Vertices behind the camera
    (w <= 0) belong to no triangle that is drawn: they get 0."""
    xy, z = screen.xy, screen.z
    for v in range(lo, hi):
        if not clip[v, 3] > 0.0:
            xy[v, 0] = xy[v, 1] = 0
            z[v] = 0.0
            continue
        inv_w = 1.0 / clip[v, 3]
        xy[v, 0] = np.int64(np.floor((clip[v, 0] * inv_w + 1.0) * 0.5 * width * SUBPIXEL + 0.5))
        xy[v, 1] = np.int64(np.floor((1.0 - clip[v, 1] * inv_w) * 0.5 * height * SUBPIXEL + 0.5))
        z[v] = clip[v, 2] / clip[v, 3]


@inline
def _edge(ax, ay, bx, by, sign):
    """The edge from a to b: (a, b, c) of a*X + b*Y + c, oriented so the inside is > 0."""
    return (ay - by) * sign, (bx - ax) * sign, (ax * by - bx * ay) * sign


@inline
def _put_edge(setup, u, k, e):
    """Edge k of triangle u (unsigned) is e = (a, b, c), with its fill-rule bias."""
    setup.edges[u, k, 0], setup.edges[u, k, 1], setup.edges[u, k, 2] = e
    setup.bias[u, k] = 0 if is_top_left(e[0], e[1]) else -1


@inline
def _plane(e0, e1, e2, c, z0, z1, z2, inv_area):
    """Coefficient c (0: X, 1: Y, 2: the constant) of the depth plane through the corners'
    z (z0 opposite edge e0, ...): as sum(edge_k[c] * z_k) / twice the area."""
    return (0.0 + e0[c] * z0 + e1[c] * z1 + e2[c] * z2) * inv_area


@kernel
def setup_triangles(t0, t1, screen, tris, skip, width, height, cull_back, setup):
    """The edge equations, depth plane and bounding box of triangles t0..t1-1.

    screen: ScreenVertices (``snap_vertices``); tris: (T, 3) int32 vertex indices; skip:
    (T,) bool. Writes the arrays of
    ``setup`` (a TriangleSetup; see bundles.Raster for what each holds). A skipped, culled
    or degenerate triangle gets an empty bounding box and inv_area2 = 0. Computed in
    registers and stored once, at unsigned indices (docs/performance.md).
    """
    zplane, bbox = setup.zplane, setup.bbox
    xy, zv = screen.xy, screen.z
    for t in range(t0, t1):
        u = np.uint64(t)
        bbox[u, 0], bbox[u, 1], bbox[u, 2], bbox[u, 3] = 0, -1, 0, -1
        setup.inv_area2[u] = 0.0
        if skip[u]:
            continue
        v0, v1, v2 = np.uint64(tris[u, 0]), np.uint64(tris[u, 1]), np.uint64(tris[u, 2])
        x0, y0, x1, y1, x2, y2 = xy[v0, 0], xy[v0, 1], xy[v1, 0], xy[v1, 1], xy[v2, 0], xy[v2, 1]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        # y points down on screen: counter-clockwise in NDC (a front face) has area < 0 here
        if area == 0 or (cull_back and area > 0):
            continue
        sign = 1 if area > 0 else -1
        e0, e1, e2 = _edge(x1, y1, x2, y2, sign), _edge(x2, y2, x0, y0, sign), _edge(x0, y0, x1, y1, sign)
        _put_edge(setup, u, 0, e0)
        _put_edge(setup, u, 1, e1)
        _put_edge(setup, u, 2, e2)
        inv_area = 1.0 / (area * sign)
        setup.inv_area2[u] = inv_area
        z0, z1, z2 = zv[v0], zv[v1], zv[v2]
        zplane[u, 0] = _plane(e0, e1, e2, 0, z0, z1, z2, inv_area)
        zplane[u, 1] = _plane(e0, e1, e2, 1, z0, z1, z2, inv_area)
        zplane[u, 2] = _plane(e0, e1, e2, 2, z0, z1, z2, inv_area)
        # the pixels whose centre 256*j + 128 lies within [min, max]
        bbox[u, 0] = max(0, -((HALF - min(y0, y1, y2)) // SUBPIXEL))
        bbox[u, 1] = min(height - 1, (max(y0, y1, y2) - HALF) // SUBPIXEL)
        bbox[u, 2] = max(0, -((HALF - min(x0, x1, x2)) // SUBPIXEL))
        bbox[u, 3] = min(width - 1, (max(x0, x1, x2) - HALF) // SUBPIXEL)


@inline
def _chunk(c, n_chunks, n):
    """Chunk c of range(n) cut into n_chunks: its first and one-past-last index."""
    return c * n // n_chunks, (c + 1) * n // n_chunks


@inline
def _box_tiles(bbox, t):
    """The tiles triangle t's bounding box touches: rows ty0..ty1, columns tx0..tx1 of
    tiles (none if the box is empty)."""
    if bbox[t, 1] < bbox[t, 0] or bbox[t, 3] < bbox[t, 2]:
        return 0, -1, 0, -1
    return bbox[t, 0] // TILE, bbox[t, 1] // TILE, bbox[t, 2] // TILE, bbox[t, 3] // TILE


@kernel
def count_bins(c0, c1, bbox, tiles_x, counts):
    """Binning, first pass, for chunks c0..c1-1 of the triangles (``_chunk``; counts (C,
    tiles) int64, C chunks): counts[c, k] = how many of chunk c's triangles have a
    bounding box that touches tile k."""
    for c in range(c0, c1):
        for k in range(counts.shape[1]):
            counts[c, k] = 0
        t0, t1 = _chunk(c, counts.shape[0], bbox.shape[0])
        for t in range(t0, t1):
            ty0, ty1, tx0, tx1 = _box_tiles(bbox, t)
            for ty in range(ty0, ty1 + 1):
                for tx in range(tx0, tx1 + 1):
                    counts[c, ty * tiles_x + tx] += 1


@kernel
def fill_bins(c0, c1, bbox, tiles_x, fill, items):
    """Binning, second pass: chunk c's triangles written into items from fill[c, k] on, in
    increasing order (fill (C, tiles) int64: where chunk c's first triangle in tile k
    goes, after those of chunks 0..c-1: each tile's list then ascends)."""
    for c in range(c0, c1):
        t0, t1 = _chunk(c, fill.shape[0], bbox.shape[0])
        for t in range(t0, t1):
            ty0, ty1, tx0, tx1 = _box_tiles(bbox, t)
            for ty in range(ty0, ty1 + 1):
                for tx in range(tx0, tx1 + 1):
                    k = ty * tiles_x + tx
                    items[fill[c, k]] = t
                    fill[c, k] += 1


@inline
def tile_span(bbox, t, ti0, ti1, tj0, tj1):
    """Triangle t's bounding box within the tile of rows ti0..ti1, columns tj0..tj1:
    (i0, i1, j0, j1), inclusive (empty if i0 > i1 or j0 > j1)."""
    return max(bbox[t, 0], ti0), min(bbox[t, 1], ti1), max(bbox[t, 2], tj0), min(bbox[t, 3], tj1)


@inline
def _edge_run(w, step, lo, hi, j0):
    """Narrows the run lo..hi of columns (from j0, where the edge function is w, growing by
    step a column) to those where w + step * (j - j0) >= 0."""
    if step > 0:
        if w < 0:
            lo = max(lo, j0 + (step - 1 - w) // step)
    elif step < 0:
        hi = min(hi, j0 + w // -step) if w >= 0 else lo - 1
    elif w < 0:
        hi = lo - 1
    return lo, hi


@inline
def row_edges(edges, bias, t, i, j0):
    """Triangle t's three edge functions, with the fill rule's bias, at the centre of pixel
    (i, j0): the pixel is covered where all three are >= 0 (exact integers); each grows by
    edges[t, k, 0] * SUBPIXEL a column."""
    py, px = i * SUBPIXEL + HALF, j0 * SUBPIXEL + HALF
    return (edges[t, 0, 0] * px + edges[t, 0, 1] * py + edges[t, 0, 2] + bias[t, 0],
            edges[t, 1, 0] * px + edges[t, 1, 1] * py + edges[t, 1, 2] + bias[t, 1],
            edges[t, 2, 0] * px + edges[t, 2, 1] * py + edges[t, 2, 2] + bias[t, 2])


@inline
def covered_columns(edges, bias, t, i, j0, j1):
    """The edge walk: the columns lo..hi of row i, within j0..j1, whose pixel centres
    triangle t covers (lo > hi: none). A triangle is convex, so they are one run; each edge
    function is exact and linear along the row, so each edge bounds the run by one integer
    division (the pixels then need no coverage test)."""
    py = i * SUBPIXEL + HALF
    px = j0 * SUBPIXEL + HALF
    lo, hi = j0, j1
    for k in range(3):
        w = edges[t, k, 0] * px + edges[t, k, 1] * py + edges[t, k, 2] + bias[t, k]
        lo, hi = _edge_run(w, edges[t, k, 0] * SUBPIXEL, lo, hi, j0)
    return lo, hi


@inline
def tile_bounds(k, tiles_x, height, width):
    """Tile k's pixel rows ti0..ti1 and columns tj0..tj1, inclusive."""
    ti0, tj0 = (k // tiles_x) * TILE, (k % tiles_x) * TILE
    return ti0, min(ti0 + TILE, height) - 1, tj0, min(tj0 + TILE, width) - 1


@inline
def prefetch_setup(setup, bins, n, last):
    """Asks the cache for the set-up of the triangle at bins.items[min(n, last)], a few
    triangles ahead of the one being drawn: a tile's triangles are scattered over the
    set-up arrays (in mesh order, 150 bytes each, 10 MB for the bunny), and their loads,
    each a miss, cost a quarter of the tile's drawing (docs/performance.md)."""
    t = np.intp(bins.items[min(n, last)])
    _prefetch(setup.bbox, t)
    _prefetch(setup.edges, t)
    _prefetch(setup.zplane, t)
    _prefetch(setup.bias, t)


@helper
def draw_tile(raster, k, ti0, ti1, tj0, tj1, zbuf, tbuf):
    """Z-buffers tile k's triangles into zbuf (TILE_BUFFER,) float32 and tbuf (TILE_BUFFER,)
    int32 (the nearest triangle; pixel (i, j) at ``tile_offset``). A fragment wins only when
    strictly nearer: on a tie the lower triangle index stays, whatever the thread count or
    the order of the tiles."""
    setup, bins = raster.setup, raster.bins
    edges, bias, zplane, bbox = setup.edges, setup.bias, setup.zplane, setup.bbox
    for n in range(bins.start[k], bins.start[k + 1]):
        t = bins.items[n]
        prefetch_setup(setup, bins, n + 2, bins.start[k + 1] - 1)
        i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
        za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
        a0, a1, a2 = edges[t, 0, 0] * SUBPIXEL, edges[t, 1, 0] * SUBPIXEL, edges[t, 2, 0] * SUBPIXEL
        b0, b1, b2 = edges[t, 0, 1] * SUBPIXEL, edges[t, 1, 1] * SUBPIXEL, edges[t, 2, 1] * SUBPIXEL
        e0, e1, e2 = row_edges(edges, bias, t, i0, j0)         # at the first row, then a row down each time
        t32 = np.int32(t)
        for i in range(i0, i1 + 1):
            zrow = zb * (i * SUBPIXEL + HALF) + zc
            _draw_run(zbuf, tbuf, (i - ti0) * TILE - tj0, j0, j1, (e0, e1, e2), (a0, a1, a2), (za, zrow), t32)
            e0, e1, e2 = e0 + b0, e1 + b1, e2 + b2


@inline
def _draw_run(zbuf, tbuf, row, j0, j1, w, a, z_line, t32):
    """Columns j0..j1 of one row of a triangle (w: its edge functions at j0, growing by a a
    column; z_line: the depth plane along the row; row: the row's offset in the tile's
    buffers, less tj0), LANES columns at a time, as one vector: most rows of a small
    triangle are shorter than the compiler's vectors, so a loop over the run itself ran
    its scalar remainder only, with a branch a pixel (docs/performance.md). Lanes past j1
    store back what they load (the buffers end in LANES spare entries for the last row's)."""
    w0, w1, w2 = w
    a0, a1, a2 = a
    za, zrow = z_line
    # LANES, read from the buffer's length: with a constant count LLVM unrolls the loop
    # into scalar code instead of vectorising it
    lanes = zbuf.shape[0] - TILE * TILE
    for jb in range(j0, j1 + 1, lanes):
        last = j1 - jb                                      # lanes 0..last are in the run
        for lane in range(lanes):
            j = jb + lane
            # a covered pixel's edge functions are all >= 0, and a strictly nearer z wins;
            # written without a select on a loaded value (docs/performance.md)
            z = np.float32(za * (j * SUBPIXEL + HALF) + zrow)
            q = np.uint64(row + j)
            covered = ((w0 | w1 | w2) >= 0) & (lane <= last)
            old = zbuf[q]
            win = -np.int32(covered & (z < old))          # all ones where it wins, else 0
            zbuf[q] = min(z if covered else np.float32(np.inf), old)
            t_old = tbuf[q]
            tbuf[q] = t_old ^ ((t_old ^ t32) & win)
            w0 += a0
            w1 += a1
            w2 += a2


@inline
def tile_offset(i, j, ti0, tj0):
    """Pixel (i, j)'s place in its tile's flat buffers, unsigned: numba then indexes without
    testing for a negative index (a signed index costs a test and a branch per access)."""
    return np.uint64((i - ti0) * TILE + (j - tj0))


@inline
def frame_offset(i, j, width):
    """Pixel (i, j)'s place in a frame's flat (H * W) arrays, unsigned (see tile_offset)."""
    return np.uint64(i) * np.uint64(width) + np.uint64(j)


@helper
def clear_tile(zbuf, tbuf):
    """Empties a tile's z-buffer and triangle ids (TILE_BUFFER,)."""
    for q in range(TILE_BUFFER):
        zbuf[q] = np.inf
        tbuf[q] = -1


@helper
def raster_tile(k, raster, perspective_correct, out, zbuf, tbuf):
    """Rasterizes tile k into out (FragmentBuffers): its triangles into the tile's own
    z-buffer zbuf and triangle ids tbuf (TILE_BUFFER,), then every
    pixel resolved once (``resolve_fragment``), and the z-buffer written to out.zndc (+inf
    where empty)."""
    face, bary, depth, zndc = out.face, out.bary, out.depth, out.zndc
    ti0, ti1, tj0, tj1 = tile_bounds(k, raster.bins.tiles_x, zndc.shape[0], zndc.shape[1])
    clear_tile(zbuf, tbuf)
    draw_tile(raster, k, ti0, ti1, tj0, tj1, zbuf, tbuf)
    for i in range(ti0, ti1 + 1):
        for j in range(tj0, tj1 + 1):
            q = tile_offset(i, j, ti0, tj0)
            zndc[i, j] = zbuf[q]
            t = tbuf[q]
            if t < 0:
                face[i, j] = -1
                bary[i, j, 0] = bary[i, j, 1] = bary[i, j, 2] = 0.0
                depth[i, j] = np.inf
            else:
                face[i, j], bary[i, j, 0], bary[i, j, 1], bary[i, j, 2], depth[i, j] = resolve_fragment(
                    i, j, t, raster, perspective_correct)


@allocating
def rasterize_tiles(tile0, tile1, raster, perspective_correct, out):
    """Z-buffer rasterization of tiles tile0..tile1-1 into ``out`` (FragmentBuffers), one
    tile at a time (no pixel shared between tiles, so no races)."""
    zbuf = np.empty(TILE_BUFFER, dtype=np.float32)
    tbuf = np.empty(TILE_BUFFER, dtype=np.int32)
    for k in range(tile0, tile1):
        raster_tile(k, raster, perspective_correct, out, zbuf, tbuf)


@inline
def pixel_ndc(i, j, width, height):
    """NDC (x, y) of the centre of pixel (row i, column j), by products with 2 / width and
    2 / height, which the compiler takes out of the pixel loops."""
    return (j + 0.5) * (2.0 / width) - 1.0, 1.0 - (i + 0.5) * (2.0 / height)


@inline
def resolve_fragment(i, j, t, raster, perspective_correct):
    """Pixel (i, j)'s fragment of triangle t (t >= 0): (face, b0, b1, b2, depth), the face
    the triangle comes from, the barycentrics in that face (perspective-correct unless
    asked otherwise) and the view depth, in float64. A clipped piece's barycentrics are
    mapped back to its face through its corners' barycentrics in the face.
    """
    tri, setup = raster.triangles, raster.setup
    px, py = j * SUBPIXEL + HALF, i * SUBPIXEL + HALF
    v0, v1, v2 = tri.tris[t, 0], tri.tris[t, 1], tri.tris[t, 2]
    edges, inv_area = setup.edges, setup.inv_area2[t]
    l0 = (edges[t, 0, 0] * px + edges[t, 0, 1] * py + edges[t, 0, 2]) * inv_area
    l1 = (edges[t, 1, 0] * px + edges[t, 1, 1] * py + edges[t, 1, 2]) * inv_area
    l2 = 1.0 - l0 - l1
    if perspective_correct:
        l0, l1, l2 = perspective_weights(l0, l1, l2, tri.inv_w[v0], tri.inv_w[v1], tri.inv_w[v2])
    depth = l0 * tri.view_depth[v0] + l1 * tri.view_depth[v1] + l2 * tri.view_depth[v2]
    if t < tri.n_direct:
        return t, l0, l1, l2, depth
    pb = tri.piece_bary
    u0, u1, u2 = v0 - tri.n_vertices, v1 - tri.n_vertices, v2 - tri.n_vertices
    return (tri.parent[t - tri.n_direct],
            l0 * pb[u0, 0] + l1 * pb[u1, 0] + l2 * pb[u2, 0],
            l0 * pb[u0, 1] + l1 * pb[u1, 1] + l2 * pb[u2, 1],
            l0 * pb[u0, 2] + l1 * pb[u1, 2] + l2 * pb[u2, 2], depth)
