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

from .texture import TRILINEAR, sample

LAMBERT, PHONG, BLINN_PHONG = 0, 1, 2
FLAT, GOURAUD, PHONG_SHADING = 0, 1, 2
MAT_SHININESS = 12


@njit(cache=True, error_model="numpy")
def _pow(x, n):
    """x**n for x in [0, 1], n >= 0, with 0**0 = 1 as C's pow."""
    if n == 0.0:
        return 1.0
    if x <= 0.0:
        return 0.0
    return math.exp(n * math.log(x))


@njit(cache=True, error_model="numpy", inline="always")
def light_sums(px, py, pz, nx, ny, nz, vx, vy, vz, shininess, reflection,
               kind, position, axis, radiance, attenuation, cos_cutoff, exponent):
    """Sums over the lights at one point: (dr, dg, db, sr, sg, sb) with
    d = sum F S I max(0, N.L) and s = sum F S I spec. All vectors unit, pointing away."""
    dr = dg = db = sr = sg = sb = 0.0
    for k in range(kind.shape[0]):
        if kind[k] == 1:                                    # directional
            lx, ly, lz = -axis[k, 0], -axis[k, 1], -axis[k, 2]
            f = 1.0
        else:
            lx, ly, lz = position[k, 0] - px, position[k, 1] - py, position[k, 2] - pz
            d = math.sqrt(lx * lx + ly * ly + lz * lz)
            if d == 0.0:                                    # light on the surface
                continue
            lx, ly, lz = lx / d, ly / d, lz / d
            f = 1.0 / max(attenuation[k, 0] + (attenuation[k, 1] + attenuation[k, 2] * d) * d, 1e-30)
            if axis[k, 0] != 0.0 or axis[k, 1] != 0.0 or axis[k, 2] != 0.0:
                cos_a = -(lx * axis[k, 0] + ly * axis[k, 1] + lz * axis[k, 2])
                if cos_a < cos_cutoff[k]:
                    continue
                f *= _pow(max(cos_a, 0.0), exponent[k])
        ndotl = nx * lx + ny * ly + nz * lz
        if ndotl <= 0.0:
            continue
        dr += f * radiance[k, 0] * ndotl
        dg += f * radiance[k, 1] * ndotl
        db += f * radiance[k, 2] * ndotl
        if reflection == PHONG:
            rx, ry, rz = 2.0 * ndotl * nx - lx, 2.0 * ndotl * ny - ly, 2.0 * ndotl * nz - lz
            c = rx * vx + ry * vy + rz * vz
        elif reflection == BLINN_PHONG:
            hx, hy, hz = lx + vx, ly + vy, lz + vz
            hn = math.sqrt(hx * hx + hy * hy + hz * hz)
            c = (nx * hx + ny * hy + nz * hz) / hn if hn > 0.0 else 0.0
        else:
            continue
        s = f * _pow(max(c, 0.0), shininess)
        sr += s * radiance[k, 0]
        sg += s * radiance[k, 1]
        sb += s * radiance[k, 2]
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
    return x / n, y / n, z / n


@njit(cache=True, error_model="numpy", inline="always")
def view_vector(px, py, pz, eye, ortho, forward):
    """V: unit vector from the point to the eye (or against the view direction if ortho)."""
    if ortho:
        return -forward[0], -forward[1], -forward[2]
    return _unit(eye[0] - px, eye[1] - py, eye[2] - pz)


@njit(cache=True, error_model="numpy", parallel=True)
def shade_points(p, n, material_id, materials, reflection, eye, ortho, forward,
                 kind, position, axis, radiance, attenuation, cos_cutoff, exponent, out):
    """Diffuse and specular light at N points: out (N, 6) = p_d * d (3), p_s * s (3).

    p, n: (N, 3) float64 positions and unit normals (world); material_id (N,) int32.
    Used per vertex (Gouraud) and per facet centre (flat).
    """
    for i in prange(p.shape[0]):
        m = material_id[i]
        vx, vy, vz = view_vector(p[i, 0], p[i, 1], p[i, 2], eye, ortho, forward)
        dr, dg, db, sr, sg, sb = light_sums(
            p[i, 0], p[i, 1], p[i, 2], n[i, 0], n[i, 1], n[i, 2], vx, vy, vz,
            materials[m, MAT_SHININESS], reflection,
            kind, position, axis, radiance, attenuation, cos_cutoff, exponent)
        out[i, 0], out[i, 1], out[i, 2] = materials[m, 3] * dr, materials[m, 4] * dg, materials[m, 5] * db
        out[i, 3], out[i, 4], out[i, 5] = materials[m, 6] * sr, materials[m, 7] * sg, materials[m, 8] * sb


@njit(cache=True, error_model="numpy", inline="always")
def _interp3(arr, a, b, c, w0, w1, w2, o=0):
    """Barycentric interpolation of columns o..o+2 of arr at the face's vertices a, b, c."""
    return (w0 * arr[a, o] + w1 * arr[b, o] + w2 * arr[c, o],
            w0 * arr[a, o + 1] + w1 * arr[b, o + 1] + w2 * arr[c, o + 1],
            w0 * arr[a, o + 2] + w1 * arr[b, o + 2] + w2 * arr[c, o + 2])


@njit(cache=True, error_model="numpy", inline="always")
def uv_footprint(clip, uv, a, b, c, x_ndc, y_ndc, width, height, tex_w, tex_h):
    """How many level-0 texels one pixel covers at NDC (x, y) (OpenGL's rho), exactly,
    from the face's clip-space vertices (homogeneous barycentrics: valid even for w <= 0).

    b ~ inverse([X; Y; W] of the vertices) @ (x, y, 1); u = sum b_i u_i; differentiate.
    """
    m00, m01, m02 = clip[a, 0], clip[b, 0], clip[c, 0]
    m10, m11, m12 = clip[a, 1], clip[b, 1], clip[c, 1]
    m20, m21, m22 = clip[a, 3], clip[b, 3], clip[c, 3]
    # rows of the adjugate = rows of the inverse up to the determinant (which cancels)
    i00, i01, i02 = m11 * m22 - m12 * m21, m02 * m21 - m01 * m22, m01 * m12 - m02 * m11
    i10, i11, i12 = m12 * m20 - m10 * m22, m00 * m22 - m02 * m20, m02 * m10 - m00 * m12
    i20, i21, i22 = m10 * m21 - m11 * m20, m01 * m20 - m00 * m21, m00 * m11 - m01 * m10
    q0, q1, q2 = i00 * x_ndc + i01 * y_ndc + i02, i10 * x_ndc + i11 * y_ndc + i12, i20 * x_ndc + i21 * y_ndc + i22
    s = q0 + q1 + q2
    if s == 0.0:
        return 0.0
    u = (q0 * uv[a, 0] + q1 * uv[b, 0] + q2 * uv[c, 0]) / s
    v = (q0 * uv[a, 1] + q1 * uv[b, 1] + q2 * uv[c, 1]) / s
    # d/dx_ndc then d/dy_ndc of u and v; one pixel is 2/width (x) and 2/height (y) in NDC
    sx, sy = i00 + i10 + i20, i01 + i11 + i21
    dux = ((i00 * uv[a, 0] + i10 * uv[b, 0] + i20 * uv[c, 0]) - u * sx) / s * (2.0 / width)
    dvx = ((i00 * uv[a, 1] + i10 * uv[b, 1] + i20 * uv[c, 1]) - v * sx) / s * (2.0 / width)
    duy = ((i01 * uv[a, 0] + i11 * uv[b, 0] + i21 * uv[c, 0]) - u * sy) / s * (2.0 / height)
    dvy = ((i01 * uv[a, 1] + i11 * uv[b, 1] + i21 * uv[c, 1]) - v * sy) / s * (2.0 / height)
    rx = math.sqrt((dux * tex_w) ** 2 + (dvx * tex_h) ** 2)
    ry = math.sqrt((duy * tex_w) ** 2 + (dvy * tex_h) ** 2)
    return max(rx, ry)


@njit(cache=True, error_model="numpy", inline="always")
def surface_at(f, a, b, c, w0, w1, w2, i, j, width, height, m, maps, uv, vcolor, clip,
               texels, levels, info, out, texel, scratch):
    """The texture and vertex-colour factors at one pixel of face f, into out (10,):
    k_ad (3) multiplies p_a and p_d, k_s (3) p_s, k_e (3) the emission, then opacity.
    texel, scratch: (4,) float64 work space."""
    for n in range(9):
        out[n] = 1.0
    out[9] = 1.0
    if maps[m, 4]:                                               # vertex colours
        out[0], out[1], out[2] = _interp3(vcolor, a, b, c, w0, w1, w2)
    if maps[m, 0] < 0 and maps[m, 1] < 0 and maps[m, 2] < 0 and maps[m, 3] < 0:
        return
    u = w0 * uv[a, 0] + w1 * uv[b, 0] + w2 * uv[c, 0]
    v = w0 * uv[a, 1] + w1 * uv[b, 1] + w2 * uv[c, 1]
    x_ndc, y_ndc = (j + 0.5) * 2.0 / width - 1.0, 1.0 - (i + 0.5) * 2.0 / height
    for slot in range(4):
        tex = maps[m, slot]
        if tex < 0:
            continue
        rho = 0.0
        if info[tex, 2] == TRILINEAR:
            lev = info[tex, 0]
            rho = uv_footprint(clip, uv, a, b, c, x_ndc, y_ndc, width, height, levels[lev, 2], levels[lev, 1])
        sample(texels, levels, info, tex, u, v, rho, texel, scratch)
        if slot == 3:                                            # opacity map: its first channel
            out[9] *= texel[0]
            continue
        o = 3 * slot
        out[o], out[o + 1], out[o + 2] = out[o] * texel[0], out[o + 1] * texel[1], out[o + 2] * texel[2]
        if slot == 0:                                            # the texture's alpha is opacity
            out[9] *= texel[3]


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def shade_pixels(row0, row1, face, bary, faces, p_world, n_world, face_material, materials, ambient,
                 mode, reflection, two_sided, eye, ortho, forward, face_light, vertex_light,
                 kind, position, axis, radiance, attenuation, cos_cutoff, exponent,
                 maps, uv, vcolor, clip, texels, levels, info,
                 background, color, components, want_components):
    """Deferred shading: each covered pixel once, whatever the overdraw.

    face (H, W) int32, bary (H, W, 3) float32: the Fragments. faces (F, 3) int32;
    p_world, n_world (V, 3) float64; face_material (F,) int32; materials (M, 16);
    ambient (3,) = sum of I_a. mode FLAT reads face_light (F, 12) (p_d*d, p_s*s for the
    front, then the back), GOURAUD reads vertex_light (V, 12), PHONG evaluates the lights.
    maps (M, 5) int64: texture ids (diffuse, specular, emission, opacity; -1 none) and
    a vertex-colour flag; uv (V, 2), vcolor (V, 3), clip (V, 4) float64; the TexturePack
    (texels None: no material of the frame has a map or vertex colours).
    Writes color (H, W, 4) float32 (clamped, alpha = coverage * opacity) and, if
    want_components, components (4, H, W, 3) float32: emission, ambient, diffuse,
    specular (unclamped, so they add up to the colour before clamping).
    """
    height, width = face.shape
    for i in range(row0, row1):
        k = np.empty(10)
        texel = np.empty(4)
        scratch = np.empty(4)
        for j in range(width):
            f = face[i, j]
            if f < 0:
                color[i, j, 0], color[i, j, 1], color[i, j, 2] = background[0], background[1], background[2]
                color[i, j, 3] = 0.0
                if want_components:
                    for c in range(4):
                        components[c, i, j, 0] = components[c, i, j, 1] = components[c, i, j, 2] = 0.0
                continue
            a, b, c3 = faces[f, 0], faces[f, 1], faces[f, 2]
            w0, w1, w2 = np.float64(bary[i, j, 0]), np.float64(bary[i, j, 1]), np.float64(bary[i, j, 2])
            m = face_material[f]
            back = 0
            if two_sided or mode == PHONG_SHADING:
                px, py, pz = _interp3(p_world, a, b, c3, w0, w1, w2)
                vx, vy, vz = view_vector(px, py, pz, eye, ortho, forward)
                if two_sided:
                    e1x, e1y, e1z = p_world[b, 0] - p_world[a, 0], p_world[b, 1] - p_world[a, 1], p_world[b, 2] - p_world[a, 2]
                    e2x, e2y, e2z = p_world[c3, 0] - p_world[a, 0], p_world[c3, 1] - p_world[a, 1], p_world[c3, 2] - p_world[a, 2]
                    gx, gy, gz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
                    if gx * vx + gy * vy + gz * vz < 0.0:
                        back = 1
            if mode == PHONG_SHADING:
                nx, ny, nz = _interp3(n_world, a, b, c3, w0, w1, w2)
                nx, ny, nz = _unit(nx, ny, nz)
                if back:
                    nx, ny, nz = -nx, -ny, -nz
                dr, dg, db, sr, sg, sb = light_sums(
                    px, py, pz, nx, ny, nz, vx, vy, vz, materials[m, MAT_SHININESS], reflection,
                    kind, position, axis, radiance, attenuation, cos_cutoff, exponent)
                dr, dg, db = materials[m, 3] * dr, materials[m, 4] * dg, materials[m, 5] * db
                sr, sg, sb = materials[m, 6] * sr, materials[m, 7] * sg, materials[m, 8] * sb
            elif mode == GOURAUD:
                dr, dg, db = _interp3(vertex_light, a, b, c3, w0, w1, w2, 6 * back)
                sr, sg, sb = _interp3(vertex_light, a, b, c3, w0, w1, w2, 6 * back + 3)
            else:
                o = 6 * back
                dr, dg, db = face_light[f, o], face_light[f, o + 1], face_light[f, o + 2]
                sr, sg, sb = face_light[f, o + 3], face_light[f, o + 4], face_light[f, o + 5]
            if texels is None:                   # no texture nor vertex colour in the frame: numba
                for n in range(10):              # compiles this kernel without the texture code
                    k[n] = 1.0
            else:
                if maps[m, 0] < 0 and maps[m, 1] < 0 and maps[m, 2] < 0 and maps[m, 3] < 0 and not maps[m, 4]:
                    for n in range(10):
                        k[n] = 1.0
                else:
                    surface_at(f, a, b, c3, w0, w1, w2, i, j, width, height, m, maps, uv, vcolor, clip,
                               texels, levels, info, k, texel, scratch)
            dr, dg, db, sr, sg, sb = dr * k[0], dg * k[1], db * k[2], sr * k[3], sg * k[4], sb * k[5]
            ar, ag, ab = materials[m, 0] * ambient[0] * k[0], materials[m, 1] * ambient[1] * k[1], materials[m, 2] * ambient[2] * k[2]
            er, eg, eb = materials[m, 9] * k[6], materials[m, 10] * k[7], materials[m, 11] * k[8]
            color[i, j, 0] = clamp01(er + ar + dr + sr)
            color[i, j, 1] = clamp01(eg + ag + dg + sg)
            color[i, j, 2] = clamp01(eb + ab + db + sb)
            alpha = clamp01(materials[m, 13] * k[9])
            if materials[m, 14] == 1.0:                              # alpha mode "opaque"
                alpha = 1.0
            elif materials[m, 14] == 2.0:                            # "mask"
                alpha = 1.0 if alpha >= materials[m, 15] else 0.0
            color[i, j, 3] = alpha
            if want_components:
                components[0, i, j, 0], components[0, i, j, 1], components[0, i, j, 2] = er, eg, eb
                components[1, i, j, 0], components[1, i, j, 1], components[1, i, j, 2] = ar, ag, ab
                components[2, i, j, 0], components[2, i, j, 1], components[2, i, j, 2] = dr, dg, db
                components[3, i, j, 0], components[3, i, j, 1], components[3, i, j, 2] = sr, sg, sb


@njit(cache=True, error_model="numpy", parallel=True)
def face_frames(p_world, faces, centre, normal):
    """Per face: centre (F, 3) its centroid, normal (F, 3) its unit geometric normal (0 if degenerate)."""
    for f in prange(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        for r in range(3):
            centre[f, r] = (p_world[a, r] + p_world[b, r] + p_world[c, r]) / 3.0
        e1x, e1y, e1z = p_world[b, 0] - p_world[a, 0], p_world[b, 1] - p_world[a, 1], p_world[b, 2] - p_world[a, 2]
        e2x, e2y, e2z = p_world[c, 0] - p_world[a, 0], p_world[c, 1] - p_world[a, 1], p_world[c, 2] - p_world[a, 2]
        normal[f, 0], normal[f, 1], normal[f, 2] = _unit(e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z,
                                                         e1x * e2y - e1y * e2x)
