"""The lighting equation evaluated by numba, per point (vertex, facet centre or pixel).

    I = emission + p_a * I_a
      + sum_i F_a(d_i) * S_i * (p_d * I_i * max(0, N.L_i) + p_s * I_i * spec_i)

``light_sums`` returns the two light sums (per channel) that p_d and p_s multiply.
Material rows are ambient(3) diffuse(3) specular(3) emission(3) shininess opacity
alpha-mode alpha-cutoff (Material.packed).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .raster import pixel_ndc
from .texture import TRILINEAR, sample, sample_called

LAMBERT, PHONG, BLINN_PHONG = 0, 1, 2
FLAT, GOURAUD, PHONG_SHADING = 0, 1, 2
MAT_SHININESS = 12
NO_FACTORS = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)   # surface_at without maps


@njit(cache=True, error_model="numpy", inline="always")
def _pow_whole(x, k):
    """x**k for a whole k >= 0 by repeated squaring (0**0 = 1): a few products instead of
    an exp and a log."""
    result = 1.0
    while k > 0:
        if k & 1:
            result *= x
        x *= x
        k >>= 1
    return result


@njit(cache=True, error_model="numpy")
def _pow(x, n):
    """x**n for x in [0, 1], n >= 0, with 0**0 = 1 as C's pow; a whole n up to 1024 (the
    usual exponents) by repeated squaring."""
    if n <= 1024.0 and n == math.floor(n):
        return _pow_whole(x, int(n))
    if x <= 0.0:
        return 0.0
    return math.exp(n * math.log(x))


@njit(cache=True, error_model="numpy", inline="always")
def _specular_power(c2, n, whole):
    """cos**n from c2 = cos**2 (cos in [0, 1]): for a whole n (whole: n is one, up to
    1024), (c2)**(n // 2), times cos if n is odd; else exp(n/2 log c2). From the square,
    Blinn-Phong's cos = N.H / |H| needs no square root."""
    if whole:
        k = int(n)
        r = _pow_whole(c2, k >> 1)
        return r * math.sqrt(c2) if k & 1 else r
    if c2 <= 0.0:
        return 1.0 if n == 0.0 else 0.0
    return math.exp(0.5 * n * math.log(c2))


@njit(cache=True, error_model="numpy", inline="always")
def light_sums(px, py, pz, nx, ny, nz, vx, vy, vz, shininess, reflection, lights):
    """Sums over the lights at one point: (dr, dg, db, sr, sg, sb) with
    d = sum F S I max(0, N.L) and s = sum F S I spec. All vectors unit, pointing away.
    lights: LightArrays.table (L, 15)."""
    dr = dg = db = sr = sg = sb = 0.0
    whole = shininess <= 1024.0 and shininess == math.floor(shininess)      # once, not per light
    for k in range(lights.shape[0]):
        ax, ay, az = lights[k, 4], lights[k, 5], lights[k, 6]            # the axis
        if lights[k, 0] == 1.0:                             # directional
            lx, ly, lz = -ax, -ay, -az
            f = 1.0
        else:
            lx, ly, lz = lights[k, 1] - px, lights[k, 2] - py, lights[k, 3] - pz
            d = math.sqrt(lx * lx + ly * ly + lz * lz)
            if d == 0.0:                                    # light on the surface
                continue
            inv_d = 1.0 / d
            lx, ly, lz = lx * inv_d, ly * inv_d, lz * inv_d
            att = lights[k, 10] + (lights[k, 11] + lights[k, 12] * d) * d
            f = 1.0 if att == 1.0 else 1.0 / max(att, 1e-30)           # no division without attenuation
            if ax != 0.0 or ay != 0.0 or az != 0.0:
                cos_a = -(lx * ax + ly * ay + lz * az)
                if cos_a < lights[k, 13]:                   # outside the cone
                    continue
                f *= _pow(max(cos_a, 0.0), lights[k, 14])
        ndotl = nx * lx + ny * ly + nz * lz
        if ndotl <= 0.0:
            continue
        rr, rg, rb = lights[k, 7], lights[k, 8], lights[k, 9]            # the radiance
        dr += f * rr * ndotl
        dg += f * rg * ndotl
        db += f * rb * ndotl
        if reflection == PHONG:
            rx, ry, rz = 2.0 * ndotl * nx - lx, 2.0 * ndotl * ny - ly, 2.0 * ndotl * nz - lz
            c = max(rx * vx + ry * vy + rz * vz, 0.0)
            s = f * (_pow_whole(c, int(shininess)) if whole else _pow(c, shininess))
        elif reflection == BLINN_PHONG:
            hx, hy, hz = lx + vx, ly + vy, lz + vz
            nh, hh = nx * hx + ny * hy + nz * hz, hx * hx + hy * hy + hz * hz
            c2 = nh * nh / hh if nh > 0.0 and hh > 0.0 else 0.0        # (N.H / |H|)**2
            s = f * _specular_power(c2, shininess, whole)
        else:
            continue
        sr += s * rr
        sg += s * rg
        sb += s * rb
    return dr, dg, db, sr, sg, sb


@njit(cache=True, error_model="numpy")
def clamp01(x):
    """x clamped to [0, 1], NaN to 0 (so no NaN pixel can come out)."""
    if not x > 0.0:
        return 0.0
    return 1.0 if x > 1.0 else x


@njit(cache=True, error_model="numpy")
def _unit(x, y, z):
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        return 0.0, 0.0, 0.0
    inv = 1.0 / n                       # one division, not three
    return x * inv, y * inv, z * inv


@njit(cache=True, error_model="numpy", inline="always")
def view_vector(px, py, pz, eye, ortho, forward):
    """V: unit vector from the point to the eye (or against the view direction if ortho)."""
    if ortho:
        return -forward[0], -forward[1], -forward[2]
    return _unit(eye[0] - px, eye[1] - py, eye[2] - pz)


@njit(cache=True, error_model="numpy", parallel=True)
def shade_points(p, n, material_id, materials, reflection, eye, ortho, forward, lights, out):
    """Diffuse and specular light at N points: out (N, 6) = p_d * d (3), p_s * s (3).

    p, n: (N, 3) float64 positions and unit normals (world); material_id (N,) int32.
    Used per vertex (Gouraud) and per facet centre (flat).
    """
    for i in prange(p.shape[0]):
        m = material_id[i]
        vx, vy, vz = view_vector(p[i, 0], p[i, 1], p[i, 2], eye, ortho, forward)
        dr, dg, db, sr, sg, sb = light_sums(
            p[i, 0], p[i, 1], p[i, 2], n[i, 0], n[i, 1], n[i, 2], vx, vy, vz,
            materials[m, MAT_SHININESS], reflection, lights)
        out[i, 0], out[i, 1], out[i, 2] = materials[m, 3] * dr, materials[m, 4] * dg, materials[m, 5] * db
        out[i, 3], out[i, 4], out[i, 5] = materials[m, 6] * sr, materials[m, 7] * sg, materials[m, 8] * sb


@njit(cache=True, error_model="numpy", inline="always")
def _interp3(arr, a, b, c, w0, w1, w2, o=0):
    """Barycentric interpolation of columns o..o+2 of arr at the face's vertices a, b, c."""
    return (w0 * arr[a, o] + w1 * arr[b, o] + w2 * arr[c, o],
            w0 * arr[a, o + 1] + w1 * arr[b, o + 1] + w2 * arr[c, o + 1],
            w0 * arr[a, o + 2] + w1 * arr[b, o + 2] + w2 * arr[c, o + 2])


@njit(cache=True, error_model="numpy", inline="always")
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


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def uv_forms(lo, hi, faces, clip, uv, out):
    """_face_uv_forms of faces lo..hi-1 into out (F, 9): computed once per face and frame,
    so that a pixel's mip level costs a few products (used by trilinear filtering)."""
    for f in range(lo, hi):
        _face_uv_forms(clip, uv, faces[f, 0], faces[f, 1], faces[f, 2], out[f])


@njit(cache=True, error_model="numpy", inline="always")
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


@njit(cache=True, error_model="numpy", inline="always")
def footprint2(dux, dvx, duy, dvy, tex_w, tex_h):
    """rho^2, rho = the longer of the pixel's two sides in level-0 texels (OpenGL's
    scale factor; 0 where it is not finite)."""
    rx2 = (dux * tex_w) ** 2 + (dvx * tex_h) ** 2
    ry2 = (duy * tex_w) ** 2 + (dvy * tex_h) ** 2
    r2 = max(rx2, ry2)
    return r2 if r2 < math.inf else 0.0                 # NaN fails the test too


@njit(cache=True, error_model="numpy")
def uv_footprint(clip, uv, a, b, c, x_ndc, y_ndc, width, height, tex_w, tex_h):
    """How many level-0 texels one pixel covers at NDC (x, y) on the face a, b, c
    (OpenGL's rho), by the renderer's own functions. For tests and tools."""
    forms = np.empty((1, 9))
    _face_uv_forms(clip, uv, a, b, c, forms[0])
    dux, dvx, duy, dvy = uv_derivatives(forms, 0, x_ndc, y_ndc, width, height)
    return math.sqrt(footprint2(dux, dvx, duy, dvy, tex_w, tex_h))


@njit(cache=True, error_model="numpy", inline="always")
def surface_at(f, a, b, c, w0, w1, w2, i, j, width, height, m, maps, uv, vcolor, forms,
               texels, levels, info):
    """The texture and vertex-colour factors at one pixel of face f, a 10-tuple:
    k_ad (3) multiplies p_a and p_d, k_s (3) p_s, k_e (3) the emission, then opacity."""
    t0, t1, t2, t3 = maps[m, 0], maps[m, 1], maps[m, 2], maps[m, 3]
    u = w0 * uv[a, 0] + w1 * uv[b, 0] + w2 * uv[c, 0]
    v = w0 * uv[a, 1] + w1 * uv[b, 1] + w2 * uv[c, 1]
    if t0 >= 0 and t1 < 0 and t2 < 0 and t3 < 0 and not maps[m, 4]:
        # the usual case, a diffuse map alone, straight through: the general loop below
        # cost it 12 ns a pixel, a fifth of a trilinear sample
        rho2 = 0.0
        if info[t0, 2] == TRILINEAR:
            x_ndc, y_ndc = pixel_ndc(i, j, width, height)
            dux, dvx, duy, dvy = uv_derivatives(forms, f, x_ndc, y_ndc, width, height)
            lev = info[t0, 0]
            rho2 = footprint2(dux, dvx, duy, dvy, levels[lev, 2], levels[lev, 1])
        r, g, b_, a_ = sample(texels, levels, info, t0, u, v, rho2)
        return r, g, b_, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, a_
    kr = kg = kb = 1.0
    if maps[m, 4]:                                               # vertex colours
        kr, kg, kb = _interp3(vcolor, a, b, c, w0, w1, w2)
    if t0 < 0 and t1 < 0 and t2 < 0 and t3 < 0:
        return kr, kg, kb, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0
    dux = dvx = duy = dvy = 0.0
    if ((t0 >= 0 and info[t0, 2] == TRILINEAR) or (t1 >= 0 and info[t1, 2] == TRILINEAR)
            or (t2 >= 0 and info[t2, 2] == TRILINEAR) or (t3 >= 0 and info[t3, 2] == TRILINEAR)):
        x_ndc, y_ndc = pixel_ndc(i, j, width, height)
        dux, dvx, duy, dvy = uv_derivatives(forms, f, x_ndc, y_ndc, width, height)
    ar = ag = ab = sr = sg = sb = er = eg = eb = opacity = 1.0
    for slot in range(4):
        tex = maps[m, slot]
        if tex < 0:
            continue
        rho2 = 0.0
        if info[tex, 2] == TRILINEAR:
            lev = info[tex, 0]
            rho2 = footprint2(dux, dvx, duy, dvy, levels[lev, 2], levels[lev, 1])
        r, g, b_, a_ = sample_called(texels, levels, info, tex, u, v, rho2)   # not inlined: a smaller kernel
        if slot == 0:
            ar, ag, ab, opacity = r, g, b_, opacity * a_           # the texture's alpha is opacity
        elif slot == 1:
            sr, sg, sb = r, g, b_
        elif slot == 2:
            er, eg, eb = r, g, b_
        else:
            opacity *= r                                         # an opacity map: its first channel
    return kr * ar, kg * ag, kb * ab, sr, sg, sb, er, eg, eb, opacity


@njit(cache=True, error_model="numpy", inline="always")
def shade_fragment(f, w0, w1, w2, two_sided, back_of, faces, p_world, n_world, face_material, materials, ambient,
                   mode, reflection, eye, ortho, forward, face_light, vertex_light, lights, factors):
    """The lighting equation at one fragment: face f, barycentrics (w0, w1, w2) in it, with
    ``factors`` the 10 texture and vertex-colour factors of ``surface_at`` there (all 1
    without either). Returns the 13-tuple emission (3), ambient (3), diffuse (3),
    specular (3) (unclamped: they add up to the colour) and the opacity (clamped, after
    the material's alpha mode). two_sided: the back faces lit on their side, back_of (F,)
    uint8 (``face_sides``) says which faces show it. See ``shade_pixels`` for the arrays. (The kernels call
    surface_at themselves, under their own ``texels is None`` test, which numba then
    removes with all the texture code when a frame has no texture.)"""
    a, b, c3 = faces[f, 0], faces[f, 1], faces[f, 2]
    m = face_material[f]
    back = back_of[f] if two_sided else 0              # the side the camera sees: one per face
    if mode == PHONG_SHADING:
        px, py, pz = _interp3(p_world, a, b, c3, w0, w1, w2)
        vx, vy, vz = view_vector(px, py, pz, eye, ortho, forward)
        nx, ny, nz = _interp3(n_world, a, b, c3, w0, w1, w2)
        nx, ny, nz = _unit(nx, ny, nz)
        if back:
            nx, ny, nz = -nx, -ny, -nz
        dr, dg, db, sr, sg, sb = light_sums(
            px, py, pz, nx, ny, nz, vx, vy, vz, materials[m, MAT_SHININESS], reflection, lights)
        dr, dg, db = materials[m, 3] * dr, materials[m, 4] * dg, materials[m, 5] * db
        sr, sg, sb = materials[m, 6] * sr, materials[m, 7] * sg, materials[m, 8] * sb
    elif mode == GOURAUD:
        dr, dg, db = _interp3(vertex_light, a, b, c3, w0, w1, w2, 6 * back)
        sr, sg, sb = _interp3(vertex_light, a, b, c3, w0, w1, w2, 6 * back + 3)
    else:
        o = 6 * back
        dr, dg, db = face_light[f, o], face_light[f, o + 1], face_light[f, o + 2]
        sr, sg, sb = face_light[f, o + 3], face_light[f, o + 4], face_light[f, o + 5]
    k0, k1, k2, k3, k4, k5, k6, k7, k8, k9 = factors
    dr, dg, db, sr, sg, sb = dr * k0, dg * k1, db * k2, sr * k3, sg * k4, sb * k5
    ar, ag, ab = materials[m, 0] * ambient[0] * k0, materials[m, 1] * ambient[1] * k1, materials[m, 2] * ambient[2] * k2
    er, eg, eb = materials[m, 9] * k6, materials[m, 10] * k7, materials[m, 11] * k8
    alpha = clamp01(materials[m, 13] * k9)
    if materials[m, 14] == 1.0:                              # alpha mode "opaque"
        alpha = 1.0
    elif materials[m, 14] == 2.0:                            # "mask"
        alpha = 1.0 if alpha >= materials[m, 15] else 0.0
    return er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb, alpha


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def shade_pixels(row0, row1, face, bary, faces, p_world, n_world, face_material, materials, ambient,
                 mode, reflection, two_sided, back_of, eye, ortho, forward, face_light, vertex_light, lights,
                 maps, uv, vcolor, forms, texels, levels, info,
                 background, color, components, want_components):
    """Deferred shading: each covered pixel once, whatever the overdraw.

    face (H, W) int32, bary (H, W, 3) float32: the Fragments. faces (F, 3) uint32;
    p_world, n_world (V, 3) float64; face_material (F,) int32; materials (M, 16);
    ambient (3,) = sum of I_a. mode FLAT reads face_light (F, 12) (p_d*d, p_s*s for the
    front, then the back), GOURAUD reads vertex_light (V, 12), PHONG evaluates the lights
    (LightArrays.table). maps (M, 5) int64: texture ids (diffuse, specular, emission, opacity; -1 none) and
    a vertex-colour flag; uv (V, 2), vcolor (V, 3) float64; forms (F, 9) the faces'
    uv_forms (read only for trilinear maps); the TexturePack
    (texels None: no material of the frame has a map or vertex colours).
    Writes color (H, W, 4) float32 (clamped, alpha = coverage * opacity) and, if
    want_components, components (4, H, W, 3) float32: emission, ambient, diffuse,
    specular (unclamped, so they add up to the colour before clamping).
    """
    height, width = face.shape
    for i in range(row0, row1):
        for j in range(width):
            f = face[i, j]
            if f < 0:
                color[i, j, 0], color[i, j, 1], color[i, j, 2] = background[0], background[1], background[2]
                color[i, j, 3] = 0.0
                if want_components:
                    for c in range(4):
                        components[c, i, j, 0] = components[c, i, j, 1] = components[c, i, j, 2] = 0.0
                continue
            w0, w1, w2 = np.float64(bary[i, j, 0]), np.float64(bary[i, j, 1]), np.float64(bary[i, j, 2])
            factors = NO_FACTORS
            if texels is not None:           # numba compiles the kernel without this when None
                factors = surface_at(f, faces[f, 0], faces[f, 1], faces[f, 2], w0, w1, w2, i, j, width, height,
                                     face_material[f], maps, uv, vcolor, forms, texels, levels, info)
            er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb, alpha = shade_fragment(
                f, w0, w1, w2, two_sided, back_of, faces, p_world, n_world, face_material, materials, ambient,
                mode, reflection, eye, ortho, forward, face_light, vertex_light, lights, factors)
            color[i, j, 0] = clamp01(er + ar + dr + sr)
            color[i, j, 1] = clamp01(eg + ag + dg + sg)
            color[i, j, 2] = clamp01(eb + ab + db + sb)
            color[i, j, 3] = alpha
            if want_components:
                components[0, i, j, 0], components[0, i, j, 1], components[0, i, j, 2] = er, eg, eb
                components[1, i, j, 0], components[1, i, j, 1], components[1, i, j, 2] = ar, ag, ab
                components[2, i, j, 0], components[2, i, j, 1], components[2, i, j, 2] = dr, dg, db
                components[3, i, j, 0], components[3, i, j, 1], components[3, i, j, 2] = sr, sg, sb


@njit(cache=True, error_model="numpy", inline="always")
def _face_cross(p_world, a, b, c):
    """G = (B - A) x (C - A): the counter-clockwise normal of the face a, b, c, twice its
    area long (0 if degenerate)."""
    e1x, e1y, e1z = p_world[b, 0] - p_world[a, 0], p_world[b, 1] - p_world[a, 1], p_world[b, 2] - p_world[a, 2]
    e2x, e2y, e2z = p_world[c, 0] - p_world[a, 0], p_world[c, 1] - p_world[a, 1], p_world[c, 2] - p_world[a, 2]
    return e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def face_sides(lo, hi, faces, p_world, eye, ortho, forward, out):
    """out[f] = 1 if face f shows its back to the camera (its counter-clockwise normal G
    points away from the eye: G.(eye - P) < 0, the same at every point P of its plane; for
    an orthographic camera G.forward > 0), else 0; faces lo..hi-1. A degenerate face
    (G = 0) shows its front."""
    for f in range(lo, hi):
        a = faces[f, 0]
        gx, gy, gz = _face_cross(p_world, a, faces[f, 1], faces[f, 2])
        if ortho:
            vx, vy, vz = -forward[0], -forward[1], -forward[2]
        else:
            vx, vy, vz = eye[0] - p_world[a, 0], eye[1] - p_world[a, 1], eye[2] - p_world[a, 2]
        out[f] = 1 if gx * vx + gy * vy + gz * vz < 0.0 else 0


@njit(cache=True, error_model="numpy", parallel=True)
def face_frames(p_world, faces, centre, normal):
    """Per face: centre (F, 3) its centroid, normal (F, 3) its unit geometric normal (0 if degenerate)."""
    for f in prange(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        for r in range(3):
            centre[f, r] = (p_world[a, r] + p_world[b, r] + p_world[c, r]) / 3.0
        normal[f, 0], normal[f, 1], normal[f, 2] = _unit(*_face_cross(p_world, a, b, c))
