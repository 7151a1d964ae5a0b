"""Triangle setup, tile binning and z-buffer rasterization in fixed point.

Screen vertices are snapped to 1/256 pixel (8 sub-pixel bits, as GPUs do) so the edge
functions are exact int64 arithmetic: two triangles sharing an edge compute exactly
opposite edge values, and the top-left rule then gives every pixel centre to exactly one.
Screen space has y down: pixel (i, j) has its centre at (j + 0.5, i + 0.5).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .interpolation import perspective_weights

SUBPIXEL = 256          # fixed-point steps per pixel
HALF = SUBPIXEL // 2    # a pixel centre's offset
TILE = 64               # tile side in pixels: against 32, the ten-sphere frames -5 % (opaque and
                        # transparent: fewer triangles straddle tiles), bunny and ogre -1 to -3 %;
                        # 128 slows the transparent frame (a tile's layer slots outgrow L2)


@njit(cache=True, error_model="numpy", inline="always")
def is_top_left(a, b):
    """The edge a*x + b*y + c owns the pixel centres lying exactly on it (y down):
    a left edge (a > 0) or a top edge (horizontal, interior below: a == 0, b > 0)."""
    return a > 0 or (a == 0 and b > 0)


@njit(cache=True, error_model="numpy", inline="always")
def _snap(clip, v, width, height):
    """Vertex v's screen position in fixed point (perspective divide + viewport, y down)."""
    inv_w = 1.0 / clip[v, 3]
    x = np.int64(np.floor((clip[v, 0] * inv_w + 1.0) * 0.5 * width * SUBPIXEL + 0.5))
    y = np.int64(np.floor((1.0 - clip[v, 1] * inv_w) * 0.5 * height * SUBPIXEL + 0.5))
    return x, y


@njit(cache=True, error_model="numpy", inline="always")
def _edge(edges, bias, t, k, ax, ay, bx, by, sign):
    """Edge k of triangle t, from a to b: a*X + b*Y + c, oriented so the inside is > 0."""
    ea, eb, ec = (ay - by) * sign, (bx - ax) * sign, (ax * by - bx * ay) * sign
    edges[t, k, 0], edges[t, k, 1], edges[t, k, 2] = ea, eb, ec
    bias[t, k] = 0 if is_top_left(ea, eb) else -1


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def setup_triangles(t0, t1, clip, tris, skip, width, height, cull_back, edges, bias, inv_area2, zplane, bbox):
    """Perspective divide, viewport, fixed-point snap and edge equations, per triangle.

    clip: (V, 4) float64 clip coordinates of the vertices (w > 0 for every vertex of a
    triangle not skipped); tris: (T, 3) int32 vertex indices; skip: (T,) bool.
    Writes edges (T, 3, 3) int64 rows (a, b, c): edge k (opposite vertex k) is
    a*X + b*Y + c, > 0 inside, X, Y in fixed point; bias (T, 3) int64 (0 on a top-left
    edge, else -1); inv_area2 (T,) float64 1 / (twice the area) (0: skipped, culled or
    degenerate), which every fragment's barycentrics multiply;
    zplane (T, 3) float64: z_ndc = z0*X + z1*Y + z2; bbox (T, 4) int32 the pixel rows
    i0..i1 and columns j0..j1 to visit (empty when i1 < i0).
    """
    for t in range(t0, t1):
        bbox[t, 0], bbox[t, 1], bbox[t, 2], bbox[t, 3] = 0, -1, 0, -1
        inv_area2[t] = 0.0
        if skip[t]:
            continue
        x0, y0 = _snap(clip, tris[t, 0], width, height)
        x1, y1 = _snap(clip, tris[t, 1], width, height)
        x2, y2 = _snap(clip, tris[t, 2], width, height)
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        # y points down on screen: counter-clockwise in NDC (a front face) has area < 0 here
        if area == 0 or (cull_back and area > 0):
            continue
        sign = 1 if area > 0 else -1
        _edge(edges, bias, t, 0, x1, y1, x2, y2, sign)
        _edge(edges, bias, t, 1, x2, y2, x0, y0, sign)
        _edge(edges, bias, t, 2, x0, y0, x1, y1, sign)
        inv_area = 1.0 / (area * sign)
        inv_area2[t] = inv_area
        za, zb, zc = 0.0, 0.0, 0.0
        for k in range(3):
            v = tris[t, k]
            z = clip[v, 2] / clip[v, 3]
            za += edges[t, k, 0] * z
            zb += edges[t, k, 1] * z
            zc += edges[t, k, 2] * z
        zplane[t, 0], zplane[t, 1], zplane[t, 2] = za * inv_area, zb * inv_area, zc * inv_area
        # the pixels whose centre 256*j + 128 lies within [min, max]
        bbox[t, 0] = max(0, -((HALF - min(y0, y1, y2)) // SUBPIXEL))
        bbox[t, 1] = min(height - 1, (max(y0, y1, y2) - HALF) // SUBPIXEL)
        bbox[t, 2] = max(0, -((HALF - min(x0, x1, x2)) // SUBPIXEL))
        bbox[t, 3] = min(width - 1, (max(x0, x1, x2) - HALF) // SUBPIXEL)


@njit(cache=True, error_model="numpy")
def bin_triangles(bbox, tiles_x, tiles_y):
    """Lists, per TILE x TILE tile, the triangles whose bounding box touches it.

    Returns (start (tiles+1,) int64, items (N,) int32): tile k's triangles, in increasing
    triangle order, are items[start[k]:start[k + 1]].
    """
    count = np.zeros(tiles_x * tiles_y + 1, dtype=np.int64)
    for t in range(bbox.shape[0]):
        if bbox[t, 1] < bbox[t, 0] or bbox[t, 3] < bbox[t, 2]:
            continue
        for ty in range(bbox[t, 0] // TILE, bbox[t, 1] // TILE + 1):
            for tx in range(bbox[t, 2] // TILE, bbox[t, 3] // TILE + 1):
                count[ty * tiles_x + tx + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int32)
    for t in range(bbox.shape[0]):
        if bbox[t, 1] < bbox[t, 0] or bbox[t, 3] < bbox[t, 2]:
            continue
        for ty in range(bbox[t, 0] // TILE, bbox[t, 1] // TILE + 1):
            for tx in range(bbox[t, 2] // TILE, bbox[t, 3] // TILE + 1):
                k = ty * tiles_x + tx
                items[fill[k]] = t
                fill[k] += 1
    return start, items


@njit(cache=True, error_model="numpy", inline="always")
def tile_span(bbox, t, ti0, ti1, tj0, tj1):
    """Triangle t's bounding box within the tile of rows ti0..ti1, columns tj0..tj1:
    (i0, i1, j0, j1), inclusive (empty if i0 > i1 or j0 > j1)."""
    return max(bbox[t, 0], ti0), min(bbox[t, 1], ti1), max(bbox[t, 2], tj0), min(bbox[t, 3], tj1)


@njit(cache=True, error_model="numpy", inline="always")
def edge_values(edges, bias, t, px, py):
    """Triangle t's three edge functions at the subpixel point (px, py), with the fill
    rule's bias: the point is covered where all three are >= 0 (exact integers)."""
    return (edges[t, 0, 0] * px + edges[t, 0, 1] * py + edges[t, 0, 2] + bias[t, 0],
            edges[t, 1, 0] * px + edges[t, 1, 1] * py + edges[t, 1, 2] + bias[t, 1],
            edges[t, 2, 0] * px + edges[t, 2, 1] * py + edges[t, 2, 2] + bias[t, 2])


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def rasterize_tiles(tile0, tile1, start, items, tiles_x, tris, edges, bias, inv_area2, zplane, bbox, inv_w, view_depth,
                    n_direct, parent, piece_bary, n_vertices, perspective_correct, face, bary, depth, zndc):
    """Z-buffer rasterization into Fragments, one tile per task (no shared pixels, no races).

    Each tile keeps its own z-buffer (z_ndc) and triangle ids while its triangles are
    drawn, then resolves every pixel once (see ``resolve_pixel``) into face (H, W) int32,
    bary (H, W, 3) float32 and depth (H, W) float32, and writes its z-buffer to zndc (H, W)
    float32 (+inf where empty). A fragment wins when strictly
    nearer, so on a tie the lower triangle index stays, whatever the thread count.
    """
    height, width = zndc.shape
    for k in range(tile0, tile1):
        ti0, tj0 = (k // tiles_x) * TILE, (k % tiles_x) * TILE
        ti1, tj1 = min(ti0 + TILE, height) - 1, min(tj0 + TILE, width) - 1
        zbuf = np.full((TILE, TILE), np.inf, dtype=np.float32)
        tbuf = np.full((TILE, TILE), -1, dtype=np.int32)
        for n in range(start[k], start[k + 1]):
            t = items[n]
            i0, i1, j0, j1 = tile_span(bbox, t, ti0, ti1, tj0, tj1)
            a0, a1, a2 = edges[t, 0, 0], edges[t, 1, 0], edges[t, 2, 0]
            za, zb, zc = zplane[t, 0], zplane[t, 1], zplane[t, 2]
            px0 = j0 * SUBPIXEL + HALF
            for i in range(i0, i1 + 1):
                py = i * SUBPIXEL + HALF
                w0, w1, w2 = edge_values(edges, bias, t, px0, py)
                zrow = zb * py + zc
                for j in range(j0, j1 + 1):
                    if (w0 | w1 | w2) >= 0:
                        z = np.float32(za * (j * SUBPIXEL + HALF) + zrow)
                        if z < zbuf[i - ti0, j - tj0]:
                            zbuf[i - ti0, j - tj0] = z
                            tbuf[i - ti0, j - tj0] = t
                    w0 += a0 * SUBPIXEL
                    w1 += a1 * SUBPIXEL
                    w2 += a2 * SUBPIXEL
        for i in range(ti0, ti1 + 1):
            for j in range(tj0, tj1 + 1):
                zndc[i, j] = zbuf[i - ti0, j - tj0]
                resolve_pixel(i, j, tbuf[i - ti0, j - tj0], tris, edges, inv_area2, inv_w, view_depth, n_direct,
                              parent, piece_bary, n_vertices, perspective_correct, face, bary, depth)


@njit(cache=True, error_model="numpy", inline="always")
def pixel_ndc(i, j, width, height):
    """NDC (x, y) of the centre of pixel (row i, column j): by products with 2 / width and
    2 / height, which the compiler takes out of the pixel loop (a division per pixel there,
    on the way to the mip level and the texel address, cost the trilinear spot frame 1 ms)."""
    return (j + 0.5) * (2.0 / width) - 1.0, 1.0 - (i + 0.5) * (2.0 / height)


@njit(cache=True, error_model="numpy", inline="always")
def resolve_fragment(i, j, t, tris, edges, inv_area2, inv_w, view_depth, n_direct, parent, piece_bary,
                     n_vertices, perspective_correct):
    """Pixel (i, j)'s fragment of triangle t (t >= 0): (face, b0, b1, b2, depth), the face
    the triangle comes from, the barycentrics in that face (perspective-correct unless
    asked otherwise) and the view depth, in float64.

    inv_w, view_depth (V',) float64 per raster vertex (1 / w_clip and -z_view). Triangles
    below ``n_direct`` are the scene's faces themselves; triangle t >= n_direct is a clipped
    piece of face parent[t - n_direct], and raster vertex v >= n_vertices has barycentrics
    piece_bary[v - n_vertices] (3,) in its face.
    """
    px, py = j * SUBPIXEL + HALF, i * SUBPIXEL + HALF
    v0, v1, v2 = tris[t, 0], tris[t, 1], tris[t, 2]
    inv_area = inv_area2[t]
    l0 = (edges[t, 0, 0] * px + edges[t, 0, 1] * py + edges[t, 0, 2]) * inv_area
    l1 = (edges[t, 1, 0] * px + edges[t, 1, 1] * py + edges[t, 1, 2]) * inv_area
    l2 = 1.0 - l0 - l1
    if perspective_correct:
        l0, l1, l2 = perspective_weights(l0, l1, l2, inv_w[v0], inv_w[v1], inv_w[v2])
    depth = l0 * view_depth[v0] + l1 * view_depth[v1] + l2 * view_depth[v2]
    if t < n_direct:
        return t, l0, l1, l2, depth
    u0, u1, u2 = v0 - n_vertices, v1 - n_vertices, v2 - n_vertices
    return (parent[t - n_direct],
            l0 * piece_bary[u0, 0] + l1 * piece_bary[u1, 0] + l2 * piece_bary[u2, 0],
            l0 * piece_bary[u0, 1] + l1 * piece_bary[u1, 1] + l2 * piece_bary[u2, 1],
            l0 * piece_bary[u0, 2] + l1 * piece_bary[u1, 2] + l2 * piece_bary[u2, 2], depth)


@njit(cache=True, error_model="numpy", inline="always")
def resolve_pixel(i, j, t, tris, edges, inv_area2, inv_w, view_depth, n_direct, parent, piece_bary,
                  n_vertices, perspective_correct, face, bary, depth):
    """Writes pixel (i, j)'s Fragment, ``resolve_fragment`` of triangle t (face -1, bary 0,
    depth +inf if t < 0), into face (H, W), bary (H, W, 3) float32, depth (H, W) float32."""
    if t < 0:
        face[i, j] = -1
        bary[i, j, 0] = bary[i, j, 1] = bary[i, j, 2] = 0.0
        depth[i, j] = np.inf
        return
    face[i, j], bary[i, j, 0], bary[i, j, 1], bary[i, j, 2], depth[i, j] = resolve_fragment(
        i, j, t, tris, edges, inv_area2, inv_w, view_depth, n_direct, parent, piece_bary, n_vertices,
        perspective_correct)
