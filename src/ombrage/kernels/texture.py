"""Texture mapping: what the maps and vertex colours of a material give at one pixel, and
texture sampling (nearest, bilinear, trilinear with mipmaps; repeat, clamp or mirror wrap).

Texels are RGBA, level rows from the top of the image, float32 values or codes read
through a table of their values (kernels/bundles.py TexelPack); v = 0 is the bottom row
and texel centres are at (u * W - 0.5, v * H - 0.5), as in OpenGL. Trilinear filtering
picks the mipmap level from the pixel's footprint in the texture, computed exactly per
face from the screen-space derivatives of (u, v) (``uv_forms``, ``uv_derivatives``).
"""

from __future__ import annotations

import math

import numpy as np

from ..layout import (
    CLAMP,
    LV_ALPHA_TABLE,
    LV_COLOUR_TABLE,
    LV_HEIGHT,
    LV_OFFSET,
    LV_STORAGE,
    LV_WIDTH,
    MAP_DIFFUSE,
    MAP_EMISSION,
    MAP_OPACITY,
    MAP_SLOTS,
    MAP_SPECULAR,
    MAP_VERTEX_COLORS,
    MIRROR,
    NEAREST,
    STORED_BYTE,
    STORED_FLOAT,
    T_FILTER,
    T_FIRST_LEVEL,
    T_HAS_ALPHA,
    T_LEVEL_COUNT,
    T_WRAP,
    TRILINEAR,
)
from .jit import allocating, helper, inline, kernel
from .raster import pixel_ndc

_0, _1, _2, _3, _4 = np.uint64(0), np.uint64(1), np.uint64(2), np.uint64(3), np.uint64(4)


@helper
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


@inline
def level_sample(pack, level, u, v, bilinear, wrap, alpha):
    """The RGBA sample (a 4-tuple) of one mipmap level at (u, v); alpha False: the texture's
    alpha is 1 everywhere, so it is neither read nor filtered (a quarter of the work).
    Float32 levels (mipmaps, float images) are read here; coded ones (8- and 16-bit images'
    level 0) through ``_coded_texel`` and ``_coded_blend``, functions of their own (inlined
    here, they made the first compilation of the shading kernels 2.5 times as long)."""
    levels = pack.levels
    offset, h, w = levels[level, LV_OFFSET], levels[level, LV_HEIGHT], levels[level, LV_WIDTH]
    kind = levels[level, LV_STORAGE]
    x, y = u * w, (1.0 - v) * h                         # y grows downwards through the rows
    # texel offsets as unsigned integers: numba then indexes without its negative-index test
    if not bilinear:
        i = wrap_index(np.int64(math.floor(y)), h, wrap)
        j = wrap_index(np.int64(math.floor(x)), w, wrap)
        base = np.uint64(offset + (i * w + j) * 4)
        if kind == STORED_FLOAT:
            t = pack.floats
            return (np.float64(t[base]), np.float64(t[base + _1]), np.float64(t[base + _2]),
                    np.float64(t[base + _3]) if alpha else 1.0)
        colour, opacity = np.uint64(levels[level, LV_COLOUR_TABLE]), np.uint64(levels[level, LV_ALPHA_TABLE])
        if kind == STORED_BYTE:
            return _coded_texel(pack.bytes8, pack.tables, colour, opacity, base, alpha)
        return _coded_texel(pack.words16, pack.tables, colour, opacity, base, alpha)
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
    if kind != STORED_FLOAT:
        colour, opacity = np.uint64(levels[level, LV_COLOUR_TABLE]), np.uint64(levels[level, LV_ALPHA_TABLE])
        p, weights = (p00, p01, p10, p11), (w00, w01, w10, w11)
        if kind == STORED_BYTE:
            return _coded_blend(pack.bytes8, pack.tables, colour, opacity, p, weights, alpha)
        return _coded_blend(pack.words16, pack.tables, colour, opacity, p, weights, alpha)
    t = pack.floats
    return (w00 * t[p00] + w01 * t[p01] + w10 * t[p10] + w11 * t[p11],
            w00 * t[p00 + _1] + w01 * t[p01 + _1] + w10 * t[p10 + _1] + w11 * t[p11 + _1],
            w00 * t[p00 + _2] + w01 * t[p01 + _2] + w10 * t[p10 + _2] + w11 * t[p11 + _2],
            w00 * t[p00 + _3] + w01 * t[p01 + _3] + w10 * t[p10 + _3] + w11 * t[p11 + _3] if alpha else 1.0)


@helper
def _coded_texel(codes, tables, colour, opacity, p, alpha):
    """The RGBA (4-tuple) of the coded texel whose red is at p: its codes' values in
    ``tables`` from ``colour`` (red, green, blue) and ``opacity`` (alpha)."""
    return (np.float64(tables[colour + codes[p]]), np.float64(tables[colour + codes[p + _1]]),
            np.float64(tables[colour + codes[p + _2]]),
            np.float64(tables[opacity + codes[p + _3]]) if alpha else 1.0)


@helper
def _coded_blend(codes, tables, colour, opacity, p, w, alpha):
    """The four coded texels at p (a 4-tuple of red offsets) weighted by w (4 floats), each
    channel summed in that order (as the float32 levels are), as RGBA (alpha 1 unless ``alpha``)."""
    return (_weigh(codes, tables, colour, p, _0, w), _weigh(codes, tables, colour, p, _1, w),
            _weigh(codes, tables, colour, p, _2, w), _weigh(codes, tables, opacity, p, _3, w) if alpha else 1.0)


@inline
def _weigh(codes, tables, table, p, c, w):
    """Channel c of the four coded texels at p, weighted by w and summed in order."""
    return (w[0] * tables[table + codes[p[0] + c]] + w[1] * tables[table + codes[p[1] + c]]
            + w[2] * tables[table + codes[p[2] + c]] + w[3] * tables[table + codes[p[3] + c]])


@inline
def sample(pack, tex, u, v, rho2):
    """RGBA (a 4-tuple) of texture ``tex`` of ``pack`` (a TexelPack) at (u, v). rho2: the
    square of the footprint of a pixel in level-0 texels (OpenGL's rho); used by trilinear only.

    Trilinear: lambda = log2 rho = 0.5 log2 rho2, clamped to [0, levels - 1]; the levels
    floor(lambda) and the next, blended by the fraction of lambda. floor(lambda) is found
    by comparing rho2 with powers of 4, not from the logarithm: the texel address then
    does not wait for a log2 (a long dependency chain per pixel).
    """
    info = pack.info
    first, count = info[tex, T_FIRST_LEVEL], info[tex, T_LEVEL_COUNT]
    filt, wrap = info[tex, T_FILTER], info[tex, T_WRAP]
    alpha = info[tex, T_HAS_ALPHA] != 0
    if filt != TRILINEAR or count == 1:
        return level_sample(pack, first, u, v, filt != NEAREST, wrap, alpha)
    lo = 0
    while rho2 >= 4.0 and lo < count - 1:               # rho2 / 4^lo in [1, 4) below the top level
        rho2 *= 0.25
        lo += 1
    r, g, b, a = level_sample(pack, first + lo, u, v, True, wrap, alpha)
    if rho2 > 1.0 and lo < count - 1:
        f = 0.5 * math.log2(rho2)                       # the fraction of lambda, in (0, 1)
        r1, g1, b1, a1 = level_sample(pack, first + lo + 1, u, v, True, wrap, alpha)
        r, g, b, a = r + f * (r1 - r), g + f * (g1 - g), b + f * (b1 - b), a + f * (a1 - a)
    return r, g, b, a


@helper
def sample_called(pack, tex, u, v, rho2):
    """``sample`` compiled once as a function of its own, for the callers' rare paths: each
    inlined copy of ``sample`` adds seconds to the first compilation of every kernel."""
    return sample(pack, tex, u, v, rho2)


@helper
def sample_many(pack, tex, uv, rho, out):
    """Samples N points of texture ``tex`` of ``pack``: uv (N, 2), rho (N,) the footprints in
    level-0 texels -> out (N, 4). For tests and tools."""
    for n in range(uv.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = sample(pack, tex, uv[n, 0], uv[n, 1], rho[n] * rho[n])


@inline
def _pairs(n, k):
    """The two rows (or columns) of a level of n that make row k of the next: 2k and 2k + 1,
    or 0 and 0 when n is 1."""
    return (2 * k, 2 * k + 1) if n > 1 else (0, 0)


@inline
def _quad(h, w, r, c):
    """The flat offsets (top left, top right, bottom left, bottom right) in a level of h x w
    RGBA texels of the four that make texel (r, c) of the next level."""
    i0, i1 = _pairs(h, r)
    j0, j1 = _pairs(w, c)
    return (np.uint64((i0 * w + j0) * 4), np.uint64((i0 * w + j1) * 4),
            np.uint64((i1 * w + j0) * 4), np.uint64((i1 * w + j1) * 4))


@kernel
def half_values(lo, hi, src, out):
    """Rows lo..hi-1 of the next mipmap level out (h', w', 4) float32 of src (h, w, 4) float32:
    the 2x2 box filter of rows and columns paired from the first (an odd last one left out,
    a single one paired with itself), in float32, in the order (((0 + top left) + top right)
    + bottom left) + bottom right, then / 4 (the 0 makes a sum of four -0.0 a +0.0)."""
    h, w, w2 = src.shape[0], src.shape[1], out.shape[1]
    flat, dst = src.reshape(-1), out.reshape(-1)
    zero, four = np.float32(0.0), np.float32(4.0)
    for r in range(lo, hi):
        o = np.uint64(r * w2 * 4)
        for c in range(w2):
            a, b, d, e = _quad(h, w, r, c)
            for k in range(4):
                q = np.uint64(k)
                dst[o + q] = (zero + flat[a + q] + flat[b + q] + flat[d + q] + flat[e + q]) / four
            o += _4


@kernel
def half_codes(lo, hi, codes, table, out):
    """``half_values`` of level 0 given as codes (h, w, 4) uint8 or uint16, whose values are
    table[0, code] (colour) and table[1, code] (alpha): the same floats, without ever
    holding level 0 as floats."""
    h, w, w2 = codes.shape[0], codes.shape[1], out.shape[1]
    flat, dst, colour, alpha = codes.reshape(-1), out.reshape(-1), table[0], table[1]
    zero, four = np.float32(0.0), np.float32(4.0)
    for r in range(lo, hi):
        o = np.uint64(r * w2 * 4)
        for c in range(w2):
            a, b, d, e = _quad(h, w, r, c)
            for k in range(3):
                q = np.uint64(k)
                dst[o + q] = (zero + colour[flat[a + q]] + colour[flat[b + q]] + colour[flat[d + q]]
                              + colour[flat[e + q]]) / four
            dst[o + _3] = (zero + alpha[flat[a + _3]] + alpha[flat[b + _3]] + alpha[flat[d + _3]]
                           + alpha[flat[e + _3]]) / four
            o += _4


@inline
def _face_uv_forms(clip, uv, a, b, c, out):
    """The linear forms of NDC (x, y) whose ratios are u and v on the face with vertices
    a, b, c, into out (9,): (s_x, s_y, s_0, U_x, U_y, U_0, V_x, V_y, V_0) with
    s = s_x x + s_y y + s_0, u = U / s, v = V / s.

    The homogeneous barycentrics are q ~ inverse([X; Y; W] of the vertices) @ (x, y, 1)
    (valid even for w <= 0, so for clipped faces too); the adjugate stands for the
    inverse, its determinant cancels in the ratios. s = sum q_i, U = sum q_i u_i."""
    m00, m01, m02 = clip[a, 0], clip[b, 0], clip[c, 0]
    m10, m11, m12 = clip[a, 1], clip[b, 1], clip[c, 1]
    m20, m21, m22 = clip[a, 3], clip[b, 3], clip[c, 3]
    i00, i01, i02 = m11 * m22 - m12 * m21, m02 * m21 - m01 * m22, m01 * m12 - m02 * m11
    i10, i11, i12 = m12 * m20 - m10 * m22, m00 * m22 - m02 * m20, m02 * m10 - m00 * m12
    i20, i21, i22 = m10 * m21 - m11 * m20, m01 * m20 - m00 * m21, m00 * m11 - m01 * m10
    out[0], out[1], out[2] = i00 + i10 + i20, i01 + i11 + i21, i02 + i12 + i22
    for r in range(2):
        out[3 + 3 * r] = i00 * uv[a, r] + i10 * uv[b, r] + i20 * uv[c, r]
        out[4 + 3 * r] = i01 * uv[a, r] + i11 * uv[b, r] + i21 * uv[c, r]
        out[5 + 3 * r] = i02 * uv[a, r] + i12 * uv[b, r] + i22 * uv[c, r]


@kernel
def uv_forms(lo, hi, faces, clip, uv, out):
    """_face_uv_forms of faces lo..hi-1 into out (F, 9): computed once per face and frame,
    so that a pixel's mip level costs a few products (used by trilinear filtering)."""
    for f in range(lo, hi):
        _face_uv_forms(clip, uv, faces[f, 0], faces[f, 1], faces[f, 2], out[f])


@inline
def uv_derivatives(forms, f, x_ndc, y_ndc, width, height):
    """(du/dx, dv/dx, du/dy, dv/dy) per pixel at NDC (x, y) on face f, exactly (the
    derivatives of U / s and V / s; one pixel is 2/width in x and 2/height in y in NDC)."""
    s = forms[f, 0] * x_ndc + forms[f, 1] * y_ndc + forms[f, 2]
    if s == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    inv_s = 1.0 / s                                     # one division, not four
    u = (forms[f, 3] * x_ndc + forms[f, 4] * y_ndc + forms[f, 5]) * inv_s
    v = (forms[f, 6] * x_ndc + forms[f, 7] * y_ndc + forms[f, 8]) * inv_s
    kx, ky = (2.0 / width) * inv_s, (2.0 / height) * inv_s
    return ((forms[f, 3] - u * forms[f, 0]) * kx, (forms[f, 6] - v * forms[f, 0]) * kx,
            (forms[f, 4] - u * forms[f, 1]) * ky, (forms[f, 7] - v * forms[f, 1]) * ky)


@helper
def footprint2(dux, dvx, duy, dvy, tex_w, tex_h):
    """rho^2, rho = the longer of the pixel's two sides in level-0 texels (OpenGL's
    scale factor; 0 where it is not finite)."""
    rx2 = (dux * tex_w) ** 2 + (dvx * tex_h) ** 2
    ry2 = (duy * tex_w) ** 2 + (dvy * tex_h) ** 2
    r2 = max(rx2, ry2)
    return r2 if r2 < math.inf else 0.0                 # NaN fails the test too


@allocating
def uv_footprint(clip, uv, a, b, c, x_ndc, y_ndc, width, height, tex_w, tex_h):
    """How many level-0 texels one pixel covers at NDC (x, y) on the face a, b, c
    (OpenGL's rho), by the renderer's own functions. For tests and tools."""
    forms = np.empty((1, 9))
    _face_uv_forms(clip, uv, a, b, c, forms[0])
    dux, dvx, duy, dvy = uv_derivatives(forms, 0, x_ndc, y_ndc, width, height)
    return math.sqrt(footprint2(dux, dvx, duy, dvy, tex_w, tex_h))


NO_FACTORS = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)   # texture_factors without maps


@inline
def _interp3(arr, a, b, c, w0, w1, w2):
    """Barycentric interpolation of arr's rows a, b, c (3 columns each)."""
    return (w0 * arr[a, 0] + w1 * arr[b, 0] + w2 * arr[c, 0],
            w0 * arr[a, 1] + w1 * arr[b, 1] + w2 * arr[c, 1],
            w0 * arr[a, 2] + w1 * arr[b, 2] + w2 * arr[c, 2])


@helper
def _rho2(info, levels, tex, dux, dvx, duy, dvy):
    """The footprint (squared) of the pixel in texture tex's level-0 texels (0 unless trilinear)."""
    if info[tex, T_FILTER] != TRILINEAR:
        return 0.0
    lev = info[tex, T_FIRST_LEVEL]
    return footprint2(dux, dvx, duy, dvy, levels[lev, LV_WIDTH], levels[lev, LV_HEIGHT])


@inline
def _diffuse_map_only(f, u, v, i, j, width, height, tex, textures):
    """The usual case, a diffuse map alone, straight through (the general loop of
    texture_factors costs more; see docs/performance.md)."""
    pack, forms = textures.pack, textures.forms
    info, levels = pack.info, pack.levels
    rho2 = 0.0
    if info[tex, T_FILTER] == TRILINEAR:
        x_ndc, y_ndc = pixel_ndc(i, j, width, height)
        dux, dvx, duy, dvy = uv_derivatives(forms, f, x_ndc, y_ndc, width, height)
        rho2 = _rho2(info, levels, tex, dux, dvx, duy, dvy)
    r, g, b, a = sample(pack, tex, u, v, rho2)
    return r, g, b, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, a


@inline
def texture_factors(f, w0, w1, w2, i, j, width, height, surface, textures):
    """What the maps and vertex colours of face f's material give at pixel (i, j) of a
    width x height frame, barycentrics (w0, w1, w2) in the face: a 10-tuple, k_ad (3) that
    multiplies p_a and p_d, k_s (3) p_s, k_e (3) the emission, then the opacity factor."""
    faces, maps, m = surface.faces, textures.maps, surface.face_material[f]
    pack, forms = textures.pack, textures.forms
    levels, info = pack.levels, pack.info
    uv, vcolor = textures.uv, textures.vcolor
    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
    diffuse, specular = maps[m, MAP_DIFFUSE], maps[m, MAP_SPECULAR]
    emission, opacity_map = maps[m, MAP_EMISSION], maps[m, MAP_OPACITY]
    u, v = _interp2(uv, a, b, c, w0, w1, w2)
    no_other = specular < 0 and emission < 0 and opacity_map < 0 and not maps[m, MAP_VERTEX_COLORS]
    if diffuse >= 0 and no_other:
        return _diffuse_map_only(f, u, v, i, j, width, height, diffuse, textures)
    kr = kg = kb = 1.0
    if maps[m, MAP_VERTEX_COLORS]:
        kr, kg, kb = _interp3(vcolor, a, b, c, w0, w1, w2)
    if diffuse < 0 and specular < 0 and emission < 0 and opacity_map < 0:
        return kr, kg, kb, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0
    dux = dvx = duy = dvy = 0.0
    if _any_trilinear(maps, m, info):
        x_ndc, y_ndc = pixel_ndc(i, j, width, height)
        dux, dvx, duy, dvy = uv_derivatives(forms, f, x_ndc, y_ndc, width, height)
    ar = ag = ab = sr = sg = sb = er = eg = eb = opacity = 1.0
    for slot in range(MAP_SLOTS):
        tex = maps[m, slot]
        if tex < 0:
            continue
        rho2 = _rho2(info, levels, tex, dux, dvx, duy, dvy)
        r, g, b_, a_ = sample_called(pack, tex, u, v, rho2)
        if slot == MAP_DIFFUSE:
            ar, ag, ab, opacity = r, g, b_, opacity * a_           # the texture's alpha is opacity
        elif slot == MAP_SPECULAR:
            sr, sg, sb = r, g, b_
        elif slot == MAP_EMISSION:
            er, eg, eb = r, g, b_
        else:
            opacity *= r                                         # an opacity map: its first channel
    return kr * ar, kg * ag, kb * ab, sr, sg, sb, er, eg, eb, opacity


@inline
def _interp2(arr, a, b, c, w0, w1, w2):
    """Barycentric interpolation of arr's rows a, b, c (2 columns: u, v)."""
    return (w0 * arr[a, 0] + w1 * arr[b, 0] + w2 * arr[c, 0],
            w0 * arr[a, 1] + w1 * arr[b, 1] + w2 * arr[c, 1])


@helper
def _any_trilinear(maps, m, info):
    """Whether one of material m's maps is filtered trilinearly (it then needs the pixel's
    uv derivatives)."""
    for slot in range(MAP_SLOTS):
        tex = maps[m, slot]
        if tex >= 0 and info[tex, T_FILTER] == TRILINEAR:
            return True
    return False
