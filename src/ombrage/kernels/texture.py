"""Texture sampling: nearest, bilinear, trilinear (mipmaps), with repeat/clamp/mirror wrap.

Texels are RGBA float32, level rows from the top of the image; v = 0 is the bottom row
and texel centres are at (u * W - 0.5, v * H - 0.5), as in OpenGL.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NEAREST, BILINEAR, TRILINEAR = 0, 1, 2
REPEAT, CLAMP, MIRROR = 0, 1, 2


@njit(cache=True, error_model="numpy")
def wrap_index(i, n, mode):
    """Texel index i folded into [0, n) by the wrap mode."""
    if mode == CLAMP:
        return min(max(i, 0), n - 1)
    if mode == MIRROR:
        m = i % (2 * n)
        return m if m < n else 2 * n - 1 - m
    return i % n


@njit(cache=True, error_model="numpy", inline="always")
def _level_sample(texels, levels, level, u, v, bilinear, wrap, out):
    """Adds nothing: writes the RGBA sample of one level into out (4,)."""
    offset, h, w = levels[level, 0], levels[level, 1], levels[level, 2]
    x, y = u * w, (1.0 - v) * h                         # y grows downwards through the rows
    if not bilinear:
        i = wrap_index(np.int64(math.floor(y)), h, wrap)
        j = wrap_index(np.int64(math.floor(x)), w, wrap)
        base = offset + (i * w + j) * 4
        for c in range(4):
            out[c] = texels[base + c]
        return
    x, y = x - 0.5, y - 0.5
    j0, i0 = math.floor(x), math.floor(y)
    fx, fy = x - j0, y - i0
    ja, jb = wrap_index(np.int64(j0), w, wrap), wrap_index(np.int64(j0) + 1, w, wrap)
    ia, ib = wrap_index(np.int64(i0), h, wrap), wrap_index(np.int64(i0) + 1, h, wrap)
    for c in range(4):
        t00 = texels[offset + (ia * w + ja) * 4 + c]
        t01 = texels[offset + (ia * w + jb) * 4 + c]
        t10 = texels[offset + (ib * w + ja) * 4 + c]
        t11 = texels[offset + (ib * w + jb) * 4 + c]
        out[c] = (1 - fy) * ((1 - fx) * t00 + fx * t01) + fy * ((1 - fx) * t10 + fx * t11)


@njit(cache=True, error_model="numpy", inline="always")
def sample(texels, levels, info, tex, u, v, rho, out, scratch):
    """RGBA of texture ``tex`` at (u, v) into out (4,). rho: the footprint of a pixel in
    level-0 texels (from the screen derivatives of u, v); used by trilinear only.
    scratch: (4,) float64 work space."""
    first, count, filt, wrap = info[tex, 0], info[tex, 1], info[tex, 2], info[tex, 3]
    if filt != TRILINEAR or count == 1:
        _level_sample(texels, levels, first, u, v, filt != NEAREST, wrap, out)
        return
    lod = math.log2(rho) if rho > 0.0 else 0.0
    lod = min(max(lod, 0.0), count - 1.0)
    lo = int(math.floor(lod))
    hi = min(lo + 1, count - 1)
    f = lod - lo
    _level_sample(texels, levels, first + lo, u, v, True, wrap, out)
    if f > 0.0 and hi != lo:
        _level_sample(texels, levels, first + hi, u, v, True, wrap, scratch)
        for c in range(4):
            out[c] = (1.0 - f) * out[c] + f * scratch[c]


@njit(cache=True, error_model="numpy", parallel=False)
def sample_many(texels, levels, info, tex, uv, rho, out):
    """Samples N points: uv (N, 2), rho (N,) -> out (N, 4). For tests and tools."""
    scratch = np.empty(4)
    for n in range(uv.shape[0]):
        sample(texels, levels, info, tex, uv[n, 0], uv[n, 1], rho[n], out[n], scratch)
