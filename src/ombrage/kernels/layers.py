"""Rasterization of transparent (and halo) surfaces into per-pixel depth-sorted layers.

Every fragment in front of the nearest opaque surface is kept, sorted by (z, triangle),
in up to K slots per pixel; beyond K, only the K nearest are kept but every fragment's
opacity is still counted (as an integer sum of quantised -log2(1 - alpha)), so the
layers merged into the last slot attenuate exactly as they would, whatever the order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .raster import HALF, SUBPIXEL, TILE, resolve_pixel


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def rasterize_layers(tile0, tile1, start, items, tiles_x, tris, edges, bias, area2, zplane, bbox, inv_w, view_depth,
                     n_direct, parent, piece_bary, n_vertices, perspective_correct, opaque_zndc, alpha_q,
                     face, bary, depth, count, q_total):
    """Depth-sorted layers of the binned triangles, in front of opaque_zndc (H, W) float32.

    alpha_q (T,) int64: each triangle's opacity as round(-log2(1 - alpha) * 2**24).
    Writes face (K, H, W) int32, bary (K, H, W, 3) float32, depth (K, H, W) float32 (the
    K nearest fragments, nearest first; face -1 past the last, where bary and depth are
    left unwritten), count (H, W) int32 the
    number of fragments (may exceed K), q_total (H, W) int64 the sum of their alpha_q.
    """
    n_layers = face.shape[0]
    height, width = opaque_zndc.shape
    for k in range(tile0, tile1):
        ti0, tj0 = (k // tiles_x) * TILE, (k % tiles_x) * TILE
        ti1, tj1 = min(ti0 + TILE, height) - 1, min(tj0 + TILE, width) - 1
        zs = np.empty((TILE, TILE, n_layers), dtype=np.float32)
        ts = np.full((TILE, TILE, n_layers), -1, dtype=np.int32)
        n = np.zeros((TILE, TILE), dtype=np.int32)
        q = np.zeros((TILE, TILE), dtype=np.int64)
        for m in range(start[k], start[k + 1]):
            t = items[m]
            i0, i1 = max(bbox[t, 0], ti0), min(bbox[t, 1], ti1)
            j0, j1 = max(bbox[t, 2], tj0), min(bbox[t, 3], tj1)
            for i in range(i0, i1 + 1):
                py = i * SUBPIXEL + HALF
                for j in range(j0, j1 + 1):
                    px = j * SUBPIXEL + HALF
                    inside = True
                    for e in range(3):
                        if edges[t, e, 0] * px + edges[t, e, 1] * py + edges[t, e, 2] + bias[t, e] < 0:
                            inside = False
                    if not inside:
                        continue
                    z = np.float32(zplane[t, 0] * px + zplane[t, 1] * py + zplane[t, 2])
                    if not z < opaque_zndc[i, j]:
                        continue
                    a, b = i - ti0, j - tj0
                    q[a, b] += alpha_q[t]
                    used = min(n[a, b], n_layers)
                    n[a, b] += 1
                    # insertion into the sorted slots, key (z, t); the farthest may fall off
                    pos = used
                    while pos > 0 and (zs[a, b, pos - 1] > z or (zs[a, b, pos - 1] == z and ts[a, b, pos - 1] > t)):
                        pos -= 1
                    if pos >= n_layers:
                        continue
                    last = min(used, n_layers - 1)
                    for s in range(last, pos, -1):
                        zs[a, b, s] = zs[a, b, s - 1]
                        ts[a, b, s] = ts[a, b, s - 1]
                    zs[a, b, pos] = z
                    ts[a, b, pos] = t
        for i in range(ti0, ti1 + 1):
            for j in range(tj0, tj1 + 1):
                count[i, j] = n[i - ti0, j - tj0]
                q_total[i, j] = q[i - ti0, j - tj0]
                for s in range(n_layers):
                    t = ts[i - ti0, j - tj0, s]
                    if t < 0:                  # past the last layer: only the face id is read
                        face[s, i, j] = -1
                        continue
                    resolve_pixel(s, i, j, t, tris, edges, area2, inv_w, view_depth, n_direct,
                                  parent, piece_bary, n_vertices, perspective_correct, face, bary, depth)
