"""The lighting equation of the course, as numba evaluates it per point (a vertex, a facet's
centre or a pixel): the fast path of the canonical, readable form in ``ombrage.reflection``
(``lighting_terms``), which the tests check it against.

    I = emission + p_a * I_a
      + sum_i F_a(d_i) * S_i * (p_d * I_i * max(0, N.L_i) + p_s * I_i * spec_i)

``light_sums`` gives the two light sums (per channel) that p_d and p_s multiply, each light's
term times its visibility V_i where lights cast shadows (kernels/shadows.py; without
shadows the kernels are compiled without that code);
``shade_fragment`` the four terms at one fragment under flat, Gouraud or Phong shading;
``shade_pixels`` the opaque image (deferred: each covered pixel once, whatever the overdraw).
Tables are read by their named columns (``ombrage.layout``).
"""

from __future__ import annotations

import math

import numpy as np

from ..layout import (
    ALPHA_MASK,
    ALPHA_OPAQUE,
    BLINN_PHONG,
    DIRECTIONAL,
    GOURAUD,
    L_ATTENUATION,
    L_AXIS,
    L_COS_CUTOFF,
    L_EXPONENT,
    L_KIND,
    L_POSITION,
    L_RADIANCE,
    LIT_BACK,
    LIT_DIFFUSE,
    LIT_SPECULAR,
    M_ALPHA_CUTOFF,
    M_ALPHA_MODE,
    M_AMBIENT,
    M_DIFFUSE,
    M_EMISSION,
    M_OPACITY,
    M_SHININESS,
    M_SPECULAR,
    PHONG,
    PHONG_SHADING,
)
from .jit import helper, inline, kernel
from .shadows import shadow_point, visibility
from .texture import NO_FACTORS, texture_factors


@helper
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


@helper
def _pow(x, n):
    """x**n for x in [0, 1], n >= 0, with 0**0 = 1 as C's pow; a whole n up to 1024 (the
    usual exponents) by repeated squaring."""
    if n <= 1024.0 and n == math.floor(n):
        return _pow_whole(x, int(n))
    if x <= 0.0:
        return 0.0
    return math.exp(n * math.log(x))


@helper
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


@inline
def _specular(ndotl, n, l, v, shininess, whole, reflection):
    """The specular factor spec of one light (0 for Lambert): max(0, R.V)^n or max(0, N.H)^n."""
    nx, ny, nz = n
    lx, ly, lz = l
    vx, vy, vz = v
    if reflection == PHONG:
        rx, ry, rz = 2.0 * ndotl * nx - lx, 2.0 * ndotl * ny - ly, 2.0 * ndotl * nz - lz
        c = max(rx * vx + ry * vy + rz * vz, 0.0)
        return _pow_whole(c, int(shininess)) if whole else _pow(c, shininess)
    if reflection == BLINN_PHONG:
        hx, hy, hz = lx + vx, ly + vy, lz + vz
        nh, hh = nx * hx + ny * hy + nz * hz, hx * hx + hy * hy + hz * hz
        c2 = nh * nh / hh if nh > 0.0 and hh > 0.0 else 0.0        # (N.H / |H|)**2
        return _specular_power(c2, shininess, whole)
    return 0.0


@inline
def _incidence(lights, k, p):
    """Light k seen from point p: (l, f, lit) with l the unit vector to the light, f = F_a(d) S
    its falloff and cone factor, lit False where it gives nothing (on the surface, outside
    its cone)."""
    ax, ay, az = lights[k, L_AXIS], lights[k, L_AXIS + 1], lights[k, L_AXIS + 2]
    if lights[k, L_KIND] == DIRECTIONAL:
        return (-ax, -ay, -az), 1.0, True
    lx, ly, lz = lights[k, L_POSITION] - p[0], lights[k, L_POSITION + 1] - p[1], lights[k, L_POSITION + 2] - p[2]
    d = math.sqrt(lx * lx + ly * ly + lz * lz)
    if d == 0.0:                                    # light on the surface
        return (0.0, 0.0, 0.0), 0.0, False
    inv_d = 1.0 / d
    lx, ly, lz = lx * inv_d, ly * inv_d, lz * inv_d
    att = lights[k, L_ATTENUATION] + (lights[k, L_ATTENUATION + 1] + lights[k, L_ATTENUATION + 2] * d) * d
    f = 1.0 if att == 1.0 else 1.0 / max(att, 1e-30)           # no division without attenuation
    if ax != 0.0 or ay != 0.0 or az != 0.0:
        cos_a = -(lx * ax + ly * ay + lz * az)
        if cos_a < lights[k, L_COS_CUTOFF]:         # outside the cone
            return (lx, ly, lz), 0.0, False
        f *= _pow(max(cos_a, 0.0), lights[k, L_EXPONENT])
    return (lx, ly, lz), f, True


@inline
def light_sums(p, n, v, shininess, reflection, lights, shadows, q):
    """Sums over the lights at one point: (dr, dg, db, sr, sg, sb) with
    d = sum V F S I max(0, N.L) and s = sum V F S I spec. p, n, v: (x, y, z) tuples, the point,
    its unit normal and the unit vector to the eye; lights: (L, LIGHT_COLUMNS); shadows: the
    Shadows bundle (None: V = 1, no shadow code compiled) and q the point where p looks its
    shadows up (p, or p lifted off a curved mesh's facet: shadows.shadow_point)."""
    dr = dg = db = sr = sg = sb = 0.0
    whole = shininess <= 1024.0 and shininess == math.floor(shininess)      # once, not per light
    for k in range(lights.shape[0]):
        l, f, lit = _incidence(lights, k, p)
        if not lit:
            continue
        ndotl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2]
        if ndotl <= 0.0:
            continue
        rr, rg, rb = lights[k, L_RADIANCE], lights[k, L_RADIANCE + 1], lights[k, L_RADIANCE + 2]
        if shadows is not None:                 # numba compiles the kernels without this when None
            vr, vg, vb = visibility(shadows, k, q[0], q[1], q[2], n[0], n[1], n[2])
            if vr == 0.0 and vg == 0.0 and vb == 0.0:
                continue
            rr, rg, rb = rr * vr, rg * vg, rb * vb
        dr += f * rr * ndotl
        dg += f * rg * ndotl
        db += f * rb * ndotl
        if reflection == PHONG or reflection == BLINN_PHONG:
            s = f * _specular(ndotl, n, l, v, shininess, whole, reflection)
            sr += s * rr
            sg += s * rg
            sb += s * rb
    return dr, dg, db, sr, sg, sb


@helper
def clamp01(x):
    """x clamped to [0, 1], NaN to 0 (so no NaN pixel can come out)."""
    if not x > 0.0:
        return 0.0
    return 1.0 if x > 1.0 else x


@helper
def _unit(x, y, z):
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0:
        return 0.0, 0.0, 0.0
    inv = 1.0 / n                       # one division, not three
    return x * inv, y * inv, z * inv


@inline
def view_vector(p, lighting):
    """V: the unit vector from point p to the eye (against the view direction if orthographic)."""
    eye, forward = lighting.eye, lighting.forward      # before the branch (see bundles.py)
    if lighting.ortho:
        return -forward[0], -forward[1], -forward[2]
    return _unit(eye[0] - p[0], eye[1] - p[1], eye[2] - p[2])


@kernel
def shade_points(lo, hi, p, n, material_id, materials, lighting, shadows, out):
    """Diffuse and specular light at points lo..hi-1: out (N, 6) = p_d * d (3), p_s * s (3).

    p, n: (N, 3) float64 positions and unit normals (world); material_id (N,) int32;
    materials (M, MATERIAL_COLUMNS); shadows: the Shadows bundle or None. Used per vertex
    (Gouraud) and per facet centre (flat): V is the visibility of the light there.
    """
    lights, reflection = lighting.lights, lighting.reflection
    for i in range(lo, hi):
        m = material_id[i]
        point = (p[i, 0], p[i, 1], p[i, 2])
        dr, dg, db, sr, sg, sb = light_sums(point, (n[i, 0], n[i, 1], n[i, 2]), view_vector(point, lighting),
                                            materials[m, M_SHININESS], reflection, lights, shadows, point)
        out[i, 0], out[i, 1], out[i, 2] = (materials[m, M_DIFFUSE] * dr, materials[m, M_DIFFUSE + 1] * dg,
                                           materials[m, M_DIFFUSE + 2] * db)
        out[i, 3], out[i, 4], out[i, 5] = (materials[m, M_SPECULAR] * sr, materials[m, M_SPECULAR + 1] * sg,
                                           materials[m, M_SPECULAR + 2] * sb)


@inline
def _interp3(arr, a, b, c, w0, w1, w2, o=0):
    """Barycentric interpolation of columns o..o+2 of arr at the face's vertices a, b, c."""
    return (w0 * arr[a, o] + w1 * arr[b, o] + w2 * arr[c, o],
            w0 * arr[a, o + 1] + w1 * arr[b, o + 1] + w2 * arr[c, o + 1],
            w0 * arr[a, o + 2] + w1 * arr[b, o + 2] + w2 * arr[c, o + 2])


@inline
def _phong_light(a, b, c, w0, w1, w2, back, m, surface, lighting, shadows):
    """Phong shading (course 5.3): position and normal interpolated, the normal renormalised
    (and flipped on a back face lit on its side), the lights evaluated at the pixel."""
    p_world, n_world, materials, lights = surface.p_world, surface.n_world, surface.materials, lighting.lights
    p = _interp3(p_world, a, b, c, w0, w1, w2)
    v = view_vector(p, lighting)
    nx, ny, nz = _unit(*_interp3(n_world, a, b, c, w0, w1, w2))
    if back:
        nx, ny, nz = -nx, -ny, -nz
    q = p
    if shadows is not None:
        q = shadow_point(p_world, n_world, a, b, c, w0, w1, w2, p, -1.0 if back else 1.0)
    dr, dg, db, sr, sg, sb = light_sums(p, (nx, ny, nz), v, materials[m, M_SHININESS], lighting.reflection, lights,
                                        shadows, q)
    return (materials[m, M_DIFFUSE] * dr, materials[m, M_DIFFUSE + 1] * dg, materials[m, M_DIFFUSE + 2] * db,
            materials[m, M_SPECULAR] * sr, materials[m, M_SPECULAR + 1] * sg, materials[m, M_SPECULAR + 2] * sb)


@helper
def _opacity(materials, m, factor):
    """The fragment's opacity: the material's times the maps' factor, after its alpha mode."""
    alpha = clamp01(materials[m, M_OPACITY] * factor)
    if materials[m, M_ALPHA_MODE] == ALPHA_OPAQUE:
        return 1.0
    if materials[m, M_ALPHA_MODE] == ALPHA_MASK:
        return 1.0 if alpha >= materials[m, M_ALPHA_CUTOFF] else 0.0
    return alpha


@inline
def shade_fragment(f, w0, w1, w2, back, surface, lighting, factors, shadows):
    """The lighting equation at one fragment: face f, barycentrics (w0, w1, w2) in it, back 1
    if it is lit on its back side, ``factors`` the 10 texture and vertex-colour factors of
    ``texture_factors`` there (all 1 without either). Returns the 13-tuple emission (3),
    ambient (3), diffuse (3), specular (3) (unclamped: they add up to the colour) and the
    opacity. Flat shading reads the light of the facet (surface.face_light), Gouraud the
    interpolated light of the vertices (surface.vertex_light), Phong computes it here."""
    faces, face_material, materials = surface.faces, surface.face_material, surface.materials
    vertex_light, fl, ambient = surface.vertex_light, surface.face_light, lighting.ambient
    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
    m = face_material[f]
    side = LIT_BACK * back
    if lighting.shading == PHONG_SHADING:
        dr, dg, db, sr, sg, sb = _phong_light(a, b, c, w0, w1, w2, back, m, surface, lighting, shadows)
    elif lighting.shading == GOURAUD:
        dr, dg, db = _interp3(vertex_light, a, b, c, w0, w1, w2, side + LIT_DIFFUSE)
        sr, sg, sb = _interp3(vertex_light, a, b, c, w0, w1, w2, side + LIT_SPECULAR)
    else:
        dr, dg, db = fl[f, side + LIT_DIFFUSE], fl[f, side + LIT_DIFFUSE + 1], fl[f, side + LIT_DIFFUSE + 2]
        sr, sg, sb = fl[f, side + LIT_SPECULAR], fl[f, side + LIT_SPECULAR + 1], fl[f, side + LIT_SPECULAR + 2]
    k0, k1, k2, k3, k4, k5, k6, k7, k8, k9 = factors
    dr, dg, db, sr, sg, sb = dr * k0, dg * k1, db * k2, sr * k3, sg * k4, sb * k5
    ar = materials[m, M_AMBIENT] * ambient[0] * k0
    ag = materials[m, M_AMBIENT + 1] * ambient[1] * k1
    ab = materials[m, M_AMBIENT + 2] * ambient[2] * k2
    er, eg, eb = materials[m, M_EMISSION] * k6, materials[m, M_EMISSION + 1] * k7, materials[m, M_EMISSION + 2] * k8
    return er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb, _opacity(materials, m, k9)


@inline
def shade_pixel(f, w0, w1, w2, back, surface, lighting, factors, shadows):
    """``shade_fragment``, then the colour: a flat 16-tuple, the clamped colour (r, g, b),
    the opacity, then the 12 unclamped terms that add up to the colour (emission, ambient,
    diffuse, specular, 3 each, from index ``TERMS``). Shared by the opaque pass and the layers.
    (The callers get ``factors`` from texture_factors under their own ``textures is not
    None`` test: numba prunes it before it inlines anything, bundles.py.)"""
    er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb, alpha = shade_fragment(f, w0, w1, w2, back, surface, lighting,
                                                                          factors, shadows)
    return (clamp01(er + ar + dr + sr), clamp01(eg + ag + dg + sg), clamp01(eb + ab + db + sb), alpha,
            er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb)


TERMS = 4       # shade_pixel's terms start at this index


@kernel
def shade_pixels(row0, row1, frags, surface, lighting, textures, shadows, target):
    """Deferred shading of rows row0..row1-1: each covered pixel once, whatever the overdraw.

    frags: FragmentBuffers (face and bary are read); surface, lighting, textures: the
    bundles (textures None: no material of the frame has a map or vertex colours); shadows:
    the Shadows bundle (None: no light casts shadows, no shadow code compiled). Writes
    target.color (clamped; alpha = coverage * opacity; the background where empty) and, if
    target.want_components, target.components (unclamped: they add up to the colour
    before clamping).
    """
    face, bary, color, components = frags.face, frags.bary, target.color, target.components
    background, want = target.background, target.want_components
    two_sided, back_of = lighting.two_sided, surface.back_of
    height, width = face.shape
    for i in range(row0, row1):
        for j in range(width):
            f = face[i, j]
            if f < 0:
                color[i, j, 0], color[i, j, 1], color[i, j, 2] = background[0], background[1], background[2]
                color[i, j, 3] = 0.0
                if want:
                    for c in range(4):
                        components[c, i, j, 0] = components[c, i, j, 1] = components[c, i, j, 2] = 0.0
                continue
            w0, w1, w2 = np.float64(bary[i, j, 0]), np.float64(bary[i, j, 1]), np.float64(bary[i, j, 2])
            factors = NO_FACTORS
            if textures is not None:           # numba compiles the kernel without this when None
                factors = texture_factors(f, w0, w1, w2, i, j, width, height, surface, textures)
            shaded = shade_pixel(f, w0, w1, w2, back_of[f] if two_sided else 0, surface, lighting, factors, shadows)
            color[i, j, 0], color[i, j, 1], color[i, j, 2], color[i, j, 3] = shaded[0], shaded[1], shaded[2], shaded[3]
            if want:
                for c in range(4):
                    for ch in range(3):
                        components[c, i, j, ch] = shaded[TERMS + 3 * c + ch]


@inline
def _face_cross(p_world, a, b, c):
    """G = (B - A) x (C - A): the counter-clockwise normal of the face a, b, c, twice its
    area long (0 if degenerate)."""
    e1x, e1y, e1z = p_world[b, 0] - p_world[a, 0], p_world[b, 1] - p_world[a, 1], p_world[b, 2] - p_world[a, 2]
    e2x, e2y, e2z = p_world[c, 0] - p_world[a, 0], p_world[c, 1] - p_world[a, 1], p_world[c, 2] - p_world[a, 2]
    return e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x


@kernel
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


@kernel
def face_frames(lo, hi, p_world, faces, centre, normal):
    """Per face lo..hi-1: centre (F, 3) its centroid, normal (F, 3) its unit geometric normal
    (0 if degenerate)."""
    for f in range(lo, hi):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        for r in range(3):
            centre[f, r] = (p_world[a, r] + p_world[b, r] + p_world[c, r]) / 3.0
        normal[f, 0], normal[f, 1], normal[f, 2] = _unit(*_face_cross(p_world, a, b, c))
