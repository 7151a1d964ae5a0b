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
_1, _2, _3, _4 = np.uint64(1), np.uint64(2), np.uint64(3), np.uint64(4)


@njit(cache=True, error_model="numpy")
def wrap_index(i, n, mode):
    """Texel index i folded into [0, n) by the wrap mode."""
    if 0 <= i < n:                      # the common case, without an integer division
        return i
    if mode == CLAMP:
        return min(max(i, 0), n - 1)
    if mode == MIRROR:
        m = i % (2 * n)
        return m if m < n else 2 * n - 1 - m
    return i % n


@njit(cache=True, error_model="numpy", inline="always")
def level_sample(texels, levels, level, u, v, bilinear, wrap, alpha):
    """The RGBA sample (a 4-tuple) of one mipmap level at (u, v); alpha False: the texture's
    alpha is 1 everywhere, so it is neither read nor filtered (a quarter of the work)."""
    offset, h, w = levels[level, 0], levels[level, 1], levels[level, 2]
    x, y = u * w, (1.0 - v) * h                         # y grows downwards through the rows
    # texel offsets as unsigned integers: numba then indexes without its negative-index test
    if not bilinear:
        i = wrap_index(np.int64(math.floor(y)), h, wrap)
        j = wrap_index(np.int64(math.floor(x)), w, wrap)
        base = np.uint64(offset + (i * w + j) * 4)
        return (np.float64(texels[base]), np.float64(texels[base + _1]),
                np.float64(texels[base + _2]), np.float64(texels[base + _3]) if alpha else 1.0)
    x, y = x - 0.5, y - 0.5
    j0, i0 = math.floor(x), math.floor(y)
    fx, fy = x - j0, y - i0
    ja, ia = np.int64(j0), np.int64(i0)
    if 0 <= ja < w - 1 and 0 <= ia < h - 1:             # all four inside: no wrapping
        p00 = np.uint64(offset + (ia * w + ja) * 4)
        p01, p10 = p00 + _4, p00 + np.uint64(4 * w)
        p11 = p10 + _4
    else:
        ja, jb = wrap_index(ja, w, wrap), wrap_index(ja + 1, w, wrap)
        ia, ib = wrap_index(ia, h, wrap), wrap_index(ia + 1, h, wrap)
        p00, p01 = np.uint64(offset + (ia * w + ja) * 4), np.uint64(offset + (ia * w + jb) * 4)
        p10, p11 = np.uint64(offset + (ib * w + ja) * 4), np.uint64(offset + (ib * w + jb) * 4)
    w00, w01, w10, w11 = (1 - fy) * (1 - fx), (1 - fy) * fx, fy * (1 - fx), fy * fx
    return (w00 * texels[p00] + w01 * texels[p01] + w10 * texels[p10] + w11 * texels[p11],
            w00 * texels[p00 + _1] + w01 * texels[p01 + _1] + w10 * texels[p10 + _1] + w11 * texels[p11 + _1],
            w00 * texels[p00 + _2] + w01 * texels[p01 + _2] + w10 * texels[p10 + _2] + w11 * texels[p11 + _2],
            w00 * texels[p00 + _3] + w01 * texels[p01 + _3] + w10 * texels[p10 + _3] + w11 * texels[p11 + _3]
            if alpha else 1.0)


@njit(cache=True, error_model="numpy", inline="always")
def sample(texels, levels, info, tex, u, v, rho2):
    """RGBA (a 4-tuple) of texture ``tex`` at (u, v). rho2: the square of the footprint of
    a pixel in level-0 texels (OpenGL's rho); used by trilinear only.

    Trilinear: lambda = log2 rho = 0.5 log2 rho2, clamped to [0, levels - 1]; the levels
    floor(lambda) and the next, blended by the fraction of lambda. floor(lambda) is found
    by comparing rho2 with powers of 4, not from the logarithm: the texel address then
    does not wait for a log2 (a long dependency chain per pixel that cost 70 % more time).
    """
    first, count, filt, wrap, alpha = info[tex, 0], info[tex, 1], info[tex, 2], info[tex, 3], info[tex, 4] != 0
    if filt != TRILINEAR or count == 1:
        return level_sample(texels, levels, first, u, v, filt != NEAREST, wrap, alpha)
    lo = 0
    while rho2 >= 4.0 and lo < count - 1:               # rho2 / 4^lo in [1, 4) below the top level
        rho2 *= 0.25
        lo += 1
    r, g, b, a = level_sample(texels, levels, first + lo, u, v, True, wrap, alpha)
    if rho2 > 1.0 and lo < count - 1:
        f = 0.5 * math.log2(rho2)                       # the fraction of lambda, in (0, 1)
        r1, g1, b1, a1 = level_sample(texels, levels, first + lo + 1, u, v, True, wrap, alpha)
        r, g, b, a = r + f * (r1 - r), g + f * (g1 - g), b + f * (b1 - b), a + f * (a1 - a)
    return r, g, b, a


@njit(cache=True, error_model="numpy")
def sample_called(texels, levels, info, tex, u, v, rho2):
    """``sample`` compiled once as a function of its own, for the callers' rare paths: each
    inlined copy of ``sample`` adds seconds to the first compilation of every kernel."""
    return sample(texels, levels, info, tex, u, v, rho2)


@njit(cache=True, error_model="numpy", parallel=False)
def sample_many(texels, levels, info, tex, uv, rho, out):
    """Samples N points: uv (N, 2), rho (N,) the footprints in level-0 texels -> out (N, 4).
    For tests and tools."""
    for n in range(uv.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = sample(texels, levels, info, tex, uv[n, 0], uv[n, 1],
                                                            rho[n] * rho[n])
