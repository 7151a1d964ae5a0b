"""Reflection models of the course (section 4), as plain array maths.

Inputs are unit vectors pointing away from the surface, shape (N, 3): ``n`` the normal,
``l`` towards the light, ``v`` towards the eye. Outputs are (N,) factors that multiply
p_d * I and p_s * I. No classes: lights and materials never meet here (ombrage.lighting,
the lighting equation, combines them).
"""

from __future__ import annotations

import numpy as np

__all__ = ["lambert", "phong", "blinn_phong", "specular", "REFLECTIONS"]

REFLECTIONS = ("lambert", "phong", "blinn-phong")


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def lambert(n: np.ndarray, l: np.ndarray) -> np.ndarray:
    """cos(theta) = max(0, N.L) (course 4.3)."""
    return np.maximum(_dot(n, l), 0.0)


def phong(n: np.ndarray, l: np.ndarray, v: np.ndarray, shininess: float) -> np.ndarray:
    """max(0, R.V)^n with R = 2(N.L)N - L; 0 where N.L <= 0 (course 4.4)."""
    ndotl = _dot(n, l)
    r = 2.0 * ndotl[:, None] * n - l
    return np.where(ndotl > 0, np.maximum(_dot(r, v), 0.0) ** shininess, 0.0)


def blinn_phong(n: np.ndarray, l: np.ndarray, v: np.ndarray, shininess: float) -> np.ndarray:
    """max(0, N.H)^n with H = normalize(L + V); 0 where N.L <= 0 (course 4.4, Blinn 1977)."""
    h = l + v
    h = h / np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-300)
    return np.where(_dot(n, l) > 0, np.maximum(_dot(n, h), 0.0) ** shininess, 0.0)


def specular(model: str, n, l, v, shininess: float) -> np.ndarray:
    """The specular factor spec of ``model`` ("lambert" gives 0)."""
    if model == "lambert":
        return np.zeros(len(n))
    return (phong if model == "phong" else blinn_phong)(n, l, v, shininess)
