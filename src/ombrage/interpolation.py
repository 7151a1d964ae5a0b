"""Interpolation as the course teaches it (section 6), for students to call directly.

- ``lerp``: 1D linear interpolation f(t) = (1 - t) f_i + t f_j and its two basis functions;
- ``barycentric``: the weights (w_i, w_j, w_k) of a point in a triangle, as ratios of areas;
- ``interpolate``: f(p) = w_i f_i + w_j f_j + w_k f_k;
- ``perspective_correct``: screen-space weights -> the weights that interpolate correctly
  under a perspective projection (interpolate 1/z and q/z, then divide).

The rasterizer uses the same formulas (``kernels/interpolation.py``).
"""

from __future__ import annotations

import numpy as np

from .kernels import interpolation as _k

__all__ = ["lerp", "basis", "barycentric", "interpolate", "perspective_correct"]


def lerp(fi, fj, t):
    """f(t) = (1 - t) f_i + t f_j, for numbers or arrays (t in [0, 1] between x_i and x_j)."""
    return _k.lerp.py_func(np.asarray(fi, dtype=np.float64), np.asarray(fj, dtype=np.float64),
                           np.asarray(t, dtype=np.float64))


def basis(t):
    """The two basis functions of linear interpolation at t: ((1 - t), t) (figure 15)."""
    t = np.asarray(t, dtype=np.float64)
    return 1.0 - t, t


def _area(a, b, c):
    """Signed area of the 2D triangles a, b, c (..., 2)."""
    return 0.5 * ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (c[..., 0] - a[..., 0]) * (b[..., 1] - a[..., 1]))


def barycentric(p, pi, pj, pk):
    """Barycentric weights (..., 3) of 2D points p (..., 2) in the triangle (pi, pj, pk):
    w_i = area(p, p_j, p_k) / area(p_i, p_j, p_k), and so on (figure 16). They sum to 1
    and are all >= 0 exactly inside the triangle."""
    p, pi, pj, pk = (np.asarray(x, dtype=np.float64) for x in (p, pi, pj, pk))
    total = _area(pi, pj, pk)
    if np.any(total == 0):
        raise ValueError("the triangle is degenerate (zero area)")
    return np.stack([_area(p, pj, pk) / total, _area(pi, p, pk) / total, _area(pi, pj, p) / total], axis=-1)


def interpolate(weights, fi, fj, fk):
    """f(p) = w_i f_i + w_j f_j + w_k f_k; weights (..., 3), values scalars or (C,) vectors."""
    w = np.asarray(weights, dtype=np.float64)
    values = np.stack([np.asarray(f, dtype=np.float64) for f in (fi, fj, fk)])      # (3, ...)
    return np.tensordot(w, values, axes=([-1], [0]))


def perspective_correct(weights, z):
    """Screen-space barycentric weights (..., 3) and the view depths z (3,) of the triangle's
    vertices -> perspective-correct weights (..., 3): w_i (1/z_i) / sum_j w_j (1/z_j) (6.3)."""
    w = np.asarray(weights, dtype=np.float64)
    inv = 1.0 / np.asarray(z, dtype=np.float64)
    out = _k.perspective_weights.py_func(w[..., 0], w[..., 1], w[..., 2], inv[0], inv[1], inv[2])
    return np.stack(out, axis=-1)
