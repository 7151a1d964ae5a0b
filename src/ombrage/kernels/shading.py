"""The lighting equation of the course, as numba evaluates it: the fast path of the
readable form in ``ombrage.lighting``, which the tests check it against.

    I = emission + p_a * I_a
      + sum_i F_a(d_i) * S_i * (p_d * I_i * max(0, N.L_i) + p_s * I_i * spec_i)

Fragments (or points) are shaded a *batch* at a time (a ``Batch``: one column per fragment,
structure of arrays): the positions, normals and view vectors of the batch, then each
light over the whole batch, then the terms. Loops over the columns of a batch are plain
arithmetic with selects instead of branches, which the compiler vectorises (several
fragments per instruction); shading a fragment alone cost several times as much
(docs/performance.md). The arithmetic of each fragment is the same, in the same order,
as the readable form's.

Where lights cast shadows (docs/shadows.md), each such light's two sums at a point are
multiplied by its visibility V_i there (kernels/shadows.py), and the shadow code is compiled
only into the kernels of a frame that has such lights (the Shadows bundle is None otherwise).

``shade_batch`` gives a batch's colour and terms under flat, Gouraud or Phong shading;
``light_points`` the light at points (vertices for Gouraud, facet centres for flat).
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
    L_COS_INNER,
    L_EXPONENT,
    L_KIND,
    L_POSITION,
    L_RADIANCE,
    L_RANGE,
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
    NO_RANGE,
    PHONG,
    PHONG_SHADING,
    SF_CUBE,
    SF_SIZE,
)
from .bundles import Batch
from .jit import allocating, helper, inline, kernel
from .shadows import project_batch, shadow_point, visibility, visibility_in

BITS = 11       # enough squarings for any whole exponent up to 1024 (and half of one up to 2047)
TERMS = 4       # a batch's out rows: r, g, b, opacity, then the 12 terms from this row


@allocating
def new_batch(size):
    """A Batch of ``size`` columns (scratch: what it holds is written before it is read)."""
    return Batch(face=np.empty(size, np.int64), material=np.empty(size, np.int64), back=np.empty(size, np.uint8),
                 w=np.empty((3, size)), p=np.empty((3, size)), n=np.empty((3, size)), v=np.empty((3, size)),
                 factors=np.ones((10, size)), light=np.empty((6, size)), scratch=np.empty((8, size)),
                 out=np.empty((16, size)), column=np.empty(size, np.int64), depth=np.empty(size, np.float32),
                 shadow=np.empty((9, size)), one_light=np.empty((6, size)))


@inline
def _pow_bits(x, k):
    """x**k for a whole k in [0, 2**BITS) by repeated squaring (0**0 = 1), in a fixed number
    of steps with selects, so that a loop over a batch of them vectorises. The same products
    as a loop that stops at the last bit (the later squarings leave the result alone)."""
    result = 1.0
    for _ in range(BITS):
        result = result * x if k & 1 else result
        x *= x
        k >>= 1
    return result


@inline
def _powers(x, out, count, k):
    """out[c] = x[c]**k for the first count columns and one whole k >= 0 (0**0 = 1): the
    squarings of _pow_bits, bit by bit over all the columns at once (loops that vectorise;
    x is left squared)."""
    for c in range(count):
        out[c] = 1.0
    while k > 0:
        if k & 1:
            for c in range(count):
                out[c] *= x[c]
        for c in range(count):
            x[c] *= x[c]
        k >>= 1


@helper
def _pow(x, n):
    """x**n for x in [0, 1], n >= 0, with 0**0 = 1 as C's pow; a whole n up to 1024 (the
    usual exponents) by repeated squaring."""
    if n <= 1024.0 and n == math.floor(n):
        return _pow_bits(x, int(n))
    if x <= 0.0:
        return 0.0
    return math.exp(n * math.log(x))


@inline
def _is_whole(n):
    """Whether the exponent n is whole and at most 1024 (then powers of it are squarings)."""
    return n <= 1024.0 and n == math.floor(n)


@inline
def _specular_power(c, n, reflection):
    """spec from c: for Phong, c = max(0, R.V) and spec = c**n; for Blinn-Phong, c = cos**2 of
    the angle of N and H (no square root needed for it) and spec = c**(n // 2), times cos if
    n is odd; exp(n/2 log c) for an exponent that is not whole."""
    if reflection == PHONG:
        return _pow(c, n)
    if _is_whole(n):
        k = int(n)
        r = _pow_bits(c, k >> 1)
        return r * math.sqrt(c) if k & 1 else r
    if c <= 0.0:
        return 1.0 if n == 0.0 else 0.0
    return math.exp(0.5 * n * math.log(c))


@inline
def _unit(x, y, z):
    """(x, y, z) / its length, or 0 if it is 0 (a select, not a branch)."""
    n = math.sqrt(x * x + y * y + z * z)
    inv = 1.0 / n                       # one division, not three
    return (x * inv, y * inv, z * inv) if n != 0.0 else (0.0, 0.0, 0.0)


@helper
def _view_vectors(batch, count, lighting):
    """batch.v = the unit vectors from the batch's points to the eye (or against the view
    direction, orthographic)."""
    p, v, eye, forward = batch.p, batch.v, lighting.eye, lighting.forward
    for c in range(count):
        if lighting.ortho:
            v[0, c], v[1, c], v[2, c] = -forward[0], -forward[1], -forward[2]
        else:
            v[0, c], v[1, c], v[2, c] = _unit(eye[0] - p[0, c], eye[1] - p[1, c], eye[2] - p[2, c])


@inline
def _at_least(x, floor):
    """max(x, floor), as numba's max gives it (x if x is NaN, and -0.0 for max(-0.0, 0.0)),
    written as a select: the compiler vectorises a loop with a select, not one with max."""
    return floor if x < floor else x


@inline
def _at_most(x, ceiling):
    """min(x, ceiling), as numba's min gives it, as a select (see ``_at_least``)."""
    return ceiling if x > ceiling else x


@helper
def _directions(batch, count, lights, k):
    """Light k seen from each point of the batch: scratch rows L (3, unit, towards the
    light), its falloff F_a(d) S, and whether it gives light at all (1.0 or 0.0: not from
    on the surface, d = 0, nor from outside its cone, nor beyond its range). Straight loops
    per kind of light; a spot's smooth edge (L_COS_INNER) and a light's range (L_RANGE)
    are loops of their own, run only for a light that has them, so that the arithmetic of
    every other light is the course's alone. The rows are taken one by one (a slice of
    rows kept the compiler from vectorising the loops)."""
    p, f, ok = batch.p, batch.scratch[3], batch.scratch[4]
    lx_, ly_, lz_ = batch.scratch[0], batch.scratch[1], batch.scratch[2]
    ax, ay, az = lights[k, L_AXIS], lights[k, L_AXIS + 1], lights[k, L_AXIS + 2]
    if lights[k, L_KIND] == DIRECTIONAL:
        for c in range(count):
            lx_[c], ly_[c], lz_[c], f[c], ok[c] = -ax, -ay, -az, 1.0, 1.0
        return
    x, y, z = lights[k, L_POSITION], lights[k, L_POSITION + 1], lights[k, L_POSITION + 2]
    c0, c1, c2 = lights[k, L_ATTENUATION], lights[k, L_ATTENUATION + 1], lights[k, L_ATTENUATION + 2]
    for c in range(count):
        lx, ly, lz = x - p[0, c], y - p[1, c], z - p[2, c]
        d = math.sqrt(lx * lx + ly * ly + lz * lz)
        inv_d = 1.0 / d
        lx_[c], ly_[c], lz_[c] = lx * inv_d, ly * inv_d, lz * inv_d
        f[c] = 1.0 / _at_least(c0 + (c1 + c2 * d) * d, 1e-30)     # 1 exactly without attenuation
        ok[c] = 1.0 if d != 0.0 else 0.0                # a light on the surface gives nothing
    if ax != 0.0 or ay != 0.0 or az != 0.0:             # a spot, or an anisotropic point light
        exponent, cos_cutoff = lights[k, L_EXPONENT], lights[k, L_COS_CUTOFF]
        base, power = batch.scratch[5], batch.scratch[6]
        for c in range(count):
            cos_a = -(lx_[c] * ax + ly_[c] * ay + lz_[c] * az)
            ok[c] = ok[c] if cos_a >= cos_cutoff else 0.0
            base[c] = _at_least(cos_a, 0.0)
        if _is_whole(exponent):
            _powers(base, power, count, int(exponent))
        else:
            for c in range(count):
                power[c] = _pow_fraction(base[c], exponent)
        for c in range(count):
            f[c] *= power[c]
        cos_inner = lights[k, L_COS_INNER]
        if cos_inner > cos_cutoff:                      # inner_cutoff: f *= t^2, t clamped to [0, 1]
            for c in range(count):
                cos_a = -(lx_[c] * ax + ly_[c] * ay + lz_[c] * az)
                t = _at_most(_at_least((cos_a - cos_cutoff) / (cos_inner - cos_cutoff), 0.0), 1.0)
                f[c] *= t * t
    reach = lights[k, L_RANGE]
    if reach != NO_RANGE:                               # glTF's range: (1 - (d/range)^4)^2, nothing at d >= range
        for c in range(count):
            lx, ly, lz = x - p[0, c], y - p[1, c], z - p[2, c]
            d = math.sqrt(lx * lx + ly * ly + lz * lz)
            q = d / reach
            q *= q
            w = _at_least(1.0 - q * q, 0.0)
            f[c] *= w * w
            ok[c] = ok[c] if d < reach else 0.0


@inline
def _pow_fraction(x, n):
    """x**n for an exponent that is not whole (as _pow)."""
    return math.exp(n * math.log(x)) if x > 0.0 else 0.0


@helper
def _light(batch, count, lights, k, reflection, materials, exponent, sums):
    """Adds light k's F S I max(0, N.L) and F S I spec at each point of the batch to sums
    (6, B): diffuse (3), specular (3). A point gets nothing from a light on it (d = 0),
    outside its cone, or behind it (N.L <= 0). exponent: the batch's shininess if all its
    materials share one that is whole (its powers are then squarings over the whole
    batch), else -1."""
    _directions(batch, count, lights, k)
    material, f, ok, c_spec = batch.material, batch.scratch[3], batch.scratch[4], batch.scratch[5]
    rr, rg, rb = lights[k, L_RADIANCE], lights[k, L_RADIANCE + 1], lights[k, L_RADIANCE + 2]
    # a loop per reflection model (with the test inside, the compiler left the loop scalar),
    # then one for the sums (in the same loop as the stores to the scratch rows, too)
    if reflection == PHONG:
        for c in range(count):
            _cosines(batch, c, True)
    else:
        for c in range(count):
            _cosines(batch, c, False)
    ndotl = batch.scratch[6]
    for c in range(count):
        lit = ok[c] != 0.0
        sums[0, c] += f[c] * rr * ndotl[c] if lit else 0.0
        sums[1, c] += f[c] * rg * ndotl[c] if lit else 0.0
        sums[2, c] += f[c] * rb * ndotl[c] if lit else 0.0
    if reflection != PHONG and reflection != BLINN_PHONG:
        return                                          # Lambert: no specular term
    spec = batch.scratch[6]
    _specular_powers(batch, count, materials, material, reflection, exponent, c_spec, spec)
    for c in range(count):
        s = f[c] * spec[c]
        lit = ok[c] != 0.0
        sums[3, c] += s * rr if lit else 0.0
        sums[4, c] += s * rg if lit else 0.0
        sums[5, c] += s * rb if lit else 0.0


@inline
def _cosines(batch, c, phong):
    """Point c of ``_light``: N.L (scratch row 6, until the specular powers take the row),
    whether the light reaches it (row 4, ok: it did, and N.L > 0), and the cosine its
    specular power is taken of (row 5: max(0, R.V) for Phong, (N.H / |H|)**2 for Blinn-Phong)."""
    n, v, ok, c_spec, out = batch.n, batch.v, batch.scratch[4], batch.scratch[5], batch.scratch[6]
    lx, ly, lz = batch.scratch[0][c], batch.scratch[1][c], batch.scratch[2][c]
    nx, ny, nz, vx, vy, vz = n[0, c], n[1, c], n[2, c], v[0, c], v[1, c], v[2, c]
    ndotl = nx * lx + ny * ly + nz * lz
    out[c] = ndotl
    ok[c] = 1.0 if (ok[c] != 0.0) & (ndotl > 0.0) else 0.0
    if phong:
        rx, ry, rz = 2.0 * ndotl * nx - lx, 2.0 * ndotl * ny - ly, 2.0 * ndotl * nz - lz
        c_spec[c] = _at_least(rx * vx + ry * vy + rz * vz, 0.0)
    else:
        hx, hy, hz = lx + vx, ly + vy, lz + vz
        nh, hh = nx * hx + ny * hy + nz * hz, hx * hx + hy * hy + hz * hz
        c_spec[c] = nh * nh / hh if (nh > 0.0) & (hh > 0.0) else 0.0      # (N.H / |H|)**2


@inline
def _specular_powers(batch, count, materials, material, reflection, exponent, c_spec, spec):
    """spec[c] = the specular factor of c_spec[c] (``_specular_power``); with one whole
    exponent for the batch, by squarings over all the columns at once."""
    if exponent < 0:
        for c in range(count):
            spec[c] = _specular_power(c_spec[c], materials[material[c], M_SHININESS], reflection)
        return
    if reflection == PHONG:
        _powers(c_spec, spec, count, exponent)
        return
    cos2 = batch.scratch[7]                             # Blinn-Phong: (cos**2)**(n // 2), times cos if n is odd
    for c in range(count):
        cos2[c] = c_spec[c]
    _powers(c_spec, spec, count, exponent >> 1)
    if exponent & 1:
        for c in range(count):
            spec[c] = spec[c] * math.sqrt(cos2[c])


@inline
def _shared_exponent(batch, count, materials, shared):
    """The shininess of every material of the batch, if they share one and it is whole, else -1
    (shared: the batch's one material, ``_shared_material``, or -1)."""
    if count == 0:
        return -1
    n = materials[batch.material[0], M_SHININESS]
    if shared < 0:
        for c in range(1, count):
            if materials[batch.material[c], M_SHININESS] != n:
                return -1
    return int(n) if _is_whole(n) else -1


@helper
def _light_sums(batch, count, lighting, materials, shadows):
    """batch.light = p_d * sum V F S I max(0, N.L) (3) and p_s * sum V F S I spec (3), over
    the lights, at the batch's points (p, n, v). shadows: the Shadows bundle, V looked up at
    the points batch.shadow[0:3]; None: V = 1 (no shadow code compiled)."""
    sums = batch.light
    for r in range(6):
        for c in range(count):
            sums[r, c] = 0.0
    shared = _shared_material(batch, count)
    exponent = _shared_exponent(batch, count, materials, shared)
    for k in range(lighting.lights.shape[0]):
        if shadows is not None:                 # numba compiles the helper without this when None
            if shadows.emitter_frame[k] >= 0:
                _shadowed_light(batch, count, lighting, k, materials, exponent, shadows)
                continue
        _light(batch, count, lighting.lights, k, lighting.reflection, materials, exponent, sums)
    if shared >= 0:                             # one material: its p_d and p_s loaded once, a vector loop
        reflectances = _reflectances(materials, shared)
        for c in range(count):
            _reflect(sums, c, reflectances)
        return
    for c in range(count):
        _reflect(sums, c, _reflectances(materials, batch.material[c]))


@inline
def _reflect(sums, c, reflectances):
    """Column c of the sums times the material's p_d (diffuse rows) and p_s (specular rows)."""
    pd, ps = reflectances
    for r in range(3):
        sums[r, c] = pd[r] * sums[r, c]
        sums[3 + r, c] = ps[r] * sums[3 + r, c]


@inline
def _reflectances(materials, m):
    """Material m's p_d (3) and p_s (3)."""
    return ((materials[m, M_DIFFUSE], materials[m, M_DIFFUSE + 1], materials[m, M_DIFFUSE + 2]),
            (materials[m, M_SPECULAR], materials[m, M_SPECULAR + 1], materials[m, M_SPECULAR + 2]))


@inline
def _shadowed_light(batch, count, lighting, k, materials, exponent, shadows):
    """Light k, which casts shadows, added to batch.light times its visibility V (r, g, b)
    at each point it lights (batch.one_light holds its sums first: an array of its own, so
    that _light is compiled as for batch.light)."""
    one = batch.one_light
    for r in range(6):
        for c in range(count):
            one[r, c] = 0.0
    _light(batch, count, lighting.lights, k, lighting.reflection, materials, exponent, one)
    q, n, lit, sums = batch.shadow, batch.n, batch.scratch[4], batch.light     # lit: _light's N.L > 0, in its cone
    row, at = shadows.emitter_frame[k], batch.shadow[3:9]
    one_map = shadows.frames[row, SF_CUBE] == 0.0 and shadows.frames[row, SF_SIZE] > 0.0
    if one_map:                                 # where each point falls in the map, all at once
        project_batch(shadows.frames, row, q, n, count, at)
    for c in range(count):
        if lit[c] == 0.0:
            continue
        if not one_map:                         # a cube: each point picks its face
            vr, vg, vb = visibility(shadows, k, q[0, c], q[1, c], q[2, c], n[0, c], n[1, c], n[2, c])
        elif at[5, c] == 0.0:
            vr = vg = vb = 1.0
        else:
            vr, vg, vb = visibility_in(shadows, row, at[0, c], at[1, c], at[2, c], at[3, c], at[4, c])
        sums[0, c] += vr * one[0, c]
        sums[1, c] += vg * one[1, c]
        sums[2, c] += vb * one[2, c]
        sums[3, c] += vr * one[3, c]
        sums[4, c] += vg * one[4, c]
        sums[5, c] += vb * one[5, c]


@inline
def _interp3(arr, a, b, c, w0, w1, w2, o):
    """Barycentric interpolation of columns o..o+2 of arr at the face's vertices a, b, c."""
    return (w0 * arr[a, o] + w1 * arr[b, o] + w2 * arr[c, o],
            w0 * arr[a, o + 1] + w1 * arr[b, o + 1] + w2 * arr[c, o + 1],
            w0 * arr[a, o + 2] + w1 * arr[b, o + 2] + w2 * arr[c, o + 2])


@helper
def _phong_points(batch, count, surface, lighting, shadows):
    """Phong shading (course 5.3): each fragment's position and normal interpolated, the
    normal renormalised (and flipped on a back face lit on its side), its view vector; with
    shadows, where it looks them up (batch.shadow[0:3], shadows.shadow_point)."""
    faces, p_world, n_world = surface.faces, surface.p_world, surface.n_world
    w, p, n = batch.w, batch.p, batch.n
    for c in range(count):                      # gathers from the face's vertices: scalar code
        f = batch.face[c]
        a, b, d = faces[f, 0], faces[f, 1], faces[f, 2]
        p[0, c], p[1, c], p[2, c] = _interp3(p_world, a, b, d, w[0, c], w[1, c], w[2, c], 0)
        n[0, c], n[1, c], n[2, c] = _interp3(n_world, a, b, d, w[0, c], w[1, c], w[2, c], 0)
    for c in range(count):                      # a loop of its own, vectorised: its square root
        nx, ny, nz = _unit(n[0, c], n[1, c], n[2, c])   # and division no longer wait on the gathers
        flip = batch.back[c] != 0
        n[0, c], n[1, c], n[2, c] = (-nx, -ny, -nz) if flip else (nx, ny, nz)
    if shadows is not None:                     # numba compiles the helper without this when None
        for c in range(count):                  # a loop of its own: the one above stays vectorised
            f = batch.face[c]
            if shadows.curved[f] == 0:          # a floor: the point stays where it is
                batch.shadow[0, c], batch.shadow[1, c], batch.shadow[2, c] = p[0, c], p[1, c], p[2, c]
                continue
            a, b, d = faces[f, 0], faces[f, 1], faces[f, 2]
            q = shadow_point(p_world, n_world, a, b, d, w[0, c], w[1, c], w[2, c], (p[0, c], p[1, c], p[2, c]),
                             -1.0 if batch.back[c] != 0 else 1.0)
            batch.shadow[0, c], batch.shadow[1, c], batch.shadow[2, c] = q
    _view_vectors(batch, count, lighting)


@helper
def _table_light(batch, count, surface, lighting):
    """batch.light from the lit tables: Gouraud interpolates the light of the face's vertices
    (course 5.2), flat shading reads its facet's (5.1); the back columns for a back face.
    A loop each (with the test inside, the compiler kept the loop scalar)."""
    if lighting.shading == GOURAUD:
        for c in range(count):
            _table_light_at(batch, c, surface, True)
    else:
        for c in range(count):
            _table_light_at(batch, c, surface, False)


@inline
def _table_light_at(batch, c, surface, gouraud):
    """Column c of ``_table_light``."""
    faces, w, light = surface.faces, batch.w, batch.light
    f, side = batch.face[c], LIT_BACK * batch.back[c]
    if gouraud:
        a, b, d = faces[f, 0], faces[f, 1], faces[f, 2]
        vl = surface.vertex_light
        light[0, c], light[1, c], light[2, c] = _interp3(vl, a, b, d, w[0, c], w[1, c], w[2, c], side + LIT_DIFFUSE)
        light[3, c], light[4, c], light[5, c] = _interp3(vl, a, b, d, w[0, c], w[1, c], w[2, c], side + LIT_SPECULAR)
    else:
        fl = surface.face_light
        for r in range(3):
            light[r, c] = fl[f, side + LIT_DIFFUSE + r]
            light[3 + r, c] = fl[f, side + LIT_SPECULAR + r]


@inline
def clamp01(x):
    """x clamped to [0, 1], NaN to 0 (so no NaN pixel can come out)."""
    return (1.0 if x > 1.0 else x) if x > 0.0 else 0.0


@inline
def _opacity(alpha_of, factor):
    """The fragment's opacity from its material's (opacity, alpha mode, alpha cutoff) and the
    maps' factor."""
    opacity, mode, cutoff = alpha_of
    alpha = clamp01(opacity * factor)
    masked = 1.0 if alpha >= cutoff else 0.0
    return 1.0 if mode == ALPHA_OPAQUE else (masked if mode == ALPHA_MASK else alpha)


@inline
def _material_terms(materials, m, ambient):
    """What the terms take from material m: p_a I_a (3), the emission (3), and its (opacity,
    alpha mode, alpha cutoff)."""
    return ((materials[m, M_AMBIENT] * ambient[0], materials[m, M_AMBIENT + 1] * ambient[1],
             materials[m, M_AMBIENT + 2] * ambient[2]),
            (materials[m, M_EMISSION], materials[m, M_EMISSION + 1], materials[m, M_EMISSION + 2]),
            (materials[m, M_OPACITY], materials[m, M_ALPHA_MODE], materials[m, M_ALPHA_CUTOFF]))


@inline
def _fragment_terms(batch, c, material, terms):
    """Column c of batch.out (see ``_terms``), with its material's ``_material_terms``."""
    light, k, out = batch.light, batch.factors, batch.out
    ambient, emission, alpha_of = material
    dr, dg, db = light[0, c] * k[0, c], light[1, c] * k[1, c], light[2, c] * k[2, c]
    sr, sg, sb = light[3, c] * k[3, c], light[4, c] * k[4, c], light[5, c] * k[5, c]
    ar, ag, ab = ambient[0] * k[0, c], ambient[1] * k[1, c], ambient[2] * k[2, c]
    er, eg, eb = emission[0] * k[6, c], emission[1] * k[7, c], emission[2] * k[8, c]
    out[0, c], out[1, c], out[2, c] = clamp01(er + ar + dr + sr), clamp01(eg + ag + dg + sg), \
        clamp01(eb + ab + db + sb)
    out[3, c] = _opacity(alpha_of, k[9, c])
    if terms:
        for r, x in enumerate((er, eg, eb, ar, ag, ab, dr, dg, db, sr, sg, sb)):
            out[TERMS + r, c] = x


@inline
def _shared_material(batch, count):
    """The material of every fragment of the batch, if they share one, else -1."""
    m = batch.material[0] if count > 0 else -1
    same = True
    for c in range(count):
        same &= batch.material[c] == m
    return m if same else -1


@helper
def _terms(batch, count, materials, ambient, terms):
    """batch.out: each fragment's clamped colour (3), opacity, then its 12 terms, emission,
    ambient, diffuse, specular (unclamped: they add up to the colour), from its light and
    its texture and vertex-colour factors k (k_ad (3) multiply p_a and p_d, k_s (3) p_s,
    k_e (3) the emission, then the opacity). terms: whether the 12 terms are wanted (an AOV:
    their stores, 12 a fragment, cost more than the arithmetic when not). A batch of one
    material without the terms has its material's values loaded once, and its loop is
    vectorised; the others take a fragment at a time (a copy of the loop each would cost
    compile time: docs/performance.md)."""
    shared = _shared_material(batch, count)
    if shared >= 0 and not terms:       # (the test of terms in this loop would keep it scalar)
        material = _material_terms(materials, shared, ambient)
        for c in range(count):
            _fragment_terms(batch, c, material, False)
    else:
        for c in range(count):
            _fragment_terms(batch, c, _material_terms(materials, batch.material[c], ambient), terms)


@helper
def shade_batch(batch, count, surface, lighting, shadows, terms):
    """The first ``count`` fragments of the batch (face, w, back, material and factors
    filled) shaded: batch.out, their colour and, if ``terms``, their terms (see ``_terms``).
    shadows: the Shadows bundle, or None (no light casts shadows: no shadow code compiled)."""
    if lighting.shading == PHONG_SHADING:
        _phong_points(batch, count, surface, lighting, shadows)
        _light_sums(batch, count, lighting, surface.materials, shadows)
    else:
        _table_light(batch, count, surface, lighting)
    _terms(batch, count, surface.materials, lighting.ambient, terms)


@allocating
def light_points(lo, hi, rows, p, n, material_id, materials, lighting, shadows, out, column):
    """Diffuse and specular light at points rows[lo..hi-1]: out[i, column:column + 6] = p_d * d
    (3), p_s * s (3) for each such row i (out (N, LIT_COLUMNS): the lit table itself, no copy;
    the other rows are not written).

    rows: int64 indices into p, n: (N, 3) float64 positions and unit normals (world);
    material_id (N,) int32; materials (M, MATERIAL_COLUMNS); shadows: the Shadows bundle or
    None (V is then looked up at the points themselves). Used per vertex (Gouraud) and per
    facet centre (flat), a batch of points at a time."""
    size = 256
    batch = new_batch(size)
    for first in range(lo, hi, size):
        count = min(size, hi - first)
        for c in range(count):
            i = rows[first + c]
            batch.material[c] = material_id[i]
            for r in range(3):
                batch.p[r, c], batch.n[r, c] = p[i, r], n[i, r]
            if shadows is not None:             # numba compiles the kernel without this when None
                for r in range(3):
                    batch.shadow[r, c] = p[i, r]     # V looked up at the point itself
        _view_vectors(batch, count, lighting)
        _light_sums(batch, count, lighting, materials, shadows)
        for c in range(count):
            i = rows[first + c]
            for r in range(6):
                out[i, column + r] = batch.light[r, c]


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
        gx, gy, gz = _face_cross(p_world, a, b, c)
        normal[f, 0], normal[f, 1], normal[f, 2] = _unit(gx, gy, gz)


@kernel
def mark_corners(lo, hi, faces, drawn, used):
    """used[v] = True for each corner v of the faces f in lo..hi-1 with drawn[f] (the
    vertices Gouraud shading lights); the other entries are left as they are. Serial: two
    threads could write the same vertex."""
    for f in range(lo, hi):
        if drawn[f]:
            used[faces[f, 0]] = used[faces[f, 1]] = used[faces[f, 2]] = True
