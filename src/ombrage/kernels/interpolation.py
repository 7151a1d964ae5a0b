"""The interpolation formulas of the course (section 6), as scalar numba functions.

The rasterizer calls these; ``ombrage.interpolation`` exposes them for arrays.
"""

from __future__ import annotations

from .jit import helper, inline


@helper
def lerp(fi, fj, t):
    """f(t) = (1 - t) f_i + t f_j (6.1)."""
    return (1.0 - t) * fi + t * fj


@inline
def perspective_weights(l0, l1, l2, inv_w0, inv_w1, inv_w2):
    """Screen-space barycentrics (l0, l1, l2) -> perspective-correct ones (6.3): interpolate
    Z = 1/z and P = q/z linearly on screen, then q = P / Z; as weights: l_i Z_i / sum."""
    q0, q1, q2 = l0 * inv_w0, l1 * inv_w1, l2 * inv_w2
    s = 1.0 / (q0 + q1 + q2)
    return q0 * s, q1 * s, q2 * s
