"""Homogeneous clipping (Sutherland-Hodgman in clip space, before the divide).

A vertex is 8 numbers: clip x, y, z, w, the view depth, and its barycentrics in the
parent face. Everything is linear in clip space, so cutting an edge at parameter s
interpolates all 8 with the same s and the pieces keep exact parent barycentrics.
A plane (a, b, c, d) keeps the points where a*x + b*y + c*z + d*w >= 0.
"""

from __future__ import annotations

import numpy as np

from .jit import allocating, kernel

INSIDE, OUTSIDE, CROSSING = 0, 1, 2
MAX_PIECES = 7          # a triangle cut by 6 planes is a polygon of at most 9 vertices


@kernel
def outcodes(lo, hi, clip, planes, out):
    """out (V,) uint8: for vertices lo..hi-1, bit p set where the vertex is outside plane p
    (planes (P <= 8, 4) float64; a NaN coordinate counts as outside)."""
    for v in range(lo, hi):
        bits = 0
        for p in range(planes.shape[0]):
            d = (planes[p, 0] * clip[v, 0] + planes[p, 1] * clip[v, 1]
                 + planes[p, 2] * clip[v, 2] + planes[p, 3] * clip[v, 3])
            if not d >= 0.0:
                bits |= 1 << p
        out[v] = bits


@kernel
def classify(lo, hi, codes, tris, code):
    """code (T,) uint8: INSIDE every plane, OUTSIDE one plane entirely (all three vertices
    outside it), or CROSSING, from the vertices' outcodes (V,) uint8."""
    for t in range(lo, hi):
        a, b, c = codes[tris[t, 0]], codes[tris[t, 1]], codes[tris[t, 2]]
        code[t] = OUTSIDE if a & b & c else (CROSSING if a | b | c else INSIDE)


@allocating
def clip_triangles(verts, planes):
    """Clips each triangle of verts (N, 3, 8) against every plane (P, 4).

    Returns (pieces (M, 3, 8) float64, source (M,) int32): the fan triangles of each
    clipped polygon and the index in ``verts`` of the triangle each came from.
    """
    n = verts.shape[0]
    pieces = np.empty((n * MAX_PIECES, 3, 8))
    source = np.empty(n * MAX_PIECES, dtype=np.int32)
    poly = np.empty((12, 8))
    nxt = np.empty((12, 8))
    m = 0
    for t in range(n):
        count = 3
        for k in range(3):
            poly[k] = verts[t, k]
        for p in range(planes.shape[0]):
            if count == 0:
                break
            out = 0
            for k in range(count):
                a, b = poly[k], poly[(k + 1) % count]
                da = planes[p, 0] * a[0] + planes[p, 1] * a[1] + planes[p, 2] * a[2] + planes[p, 3] * a[3]
                db = planes[p, 0] * b[0] + planes[p, 1] * b[1] + planes[p, 2] * b[2] + planes[p, 3] * b[3]
                if da >= 0.0:
                    nxt[out] = a
                    out += 1
                if (da >= 0.0) != (db >= 0.0):
                    s = da / (da - db)
                    nxt[out] = a + s * (b - a)
                    out += 1
            count = out
            poly[:count] = nxt[:count]
        for k in range(1, count - 1):
            pieces[m, 0], pieces[m, 1], pieces[m, 2] = poly[0], poly[k], poly[k + 1]
            source[m] = t
            m += 1
    return pieces[:m], source[:m]
