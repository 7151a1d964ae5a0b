"""4x4 homogeneous transforms, OpenGL conventions (column vectors, camera looks down -Z).

Matrices are named ``<to>_from_<from>`` and compose right to left:
``clip_from_world = clip_from_view @ view_from_world``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "translate", "scale", "rotate_xyz", "look_at", "perspective", "orthographic",
    "transform_points", "transform_vectors", "transform_normals", "normalize",
]


def normalize(v: np.ndarray, axis: int = -1) -> np.ndarray:
    """Unit vectors along ``axis``; zero vectors stay zero (never NaN)."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def translate(t) -> np.ndarray:
    """(4, 4) float64 translation by ``t`` (3,)."""
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scale(s) -> np.ndarray:
    """(4, 4) float64 scale by a number or (3,) per-axis factors."""
    return np.diag([*np.broadcast_to(np.asarray(s, dtype=np.float64), (3,)), 1.0])


def _rotation(axis: int, degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def rotate_xyz(degrees) -> np.ndarray:
    """(4, 4) rotation about X, then Y, then Z (so ``Rz @ Ry @ Rx``), angles in degrees."""
    rx, ry, rz = degrees
    return _rotation(2, rz) @ _rotation(1, ry) @ _rotation(0, rx)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors, the same products and differences without its dispatch
    (15 us a call: look_at is called for each candidate view of a shadow map, every frame)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def look_at(eye, target, up) -> np.ndarray:
    """``view_from_world`` (4, 4): the eye at the origin, looking down -Z, ``up`` towards +Y."""
    eye = np.asarray(eye, dtype=np.float64)
    f = normalize(np.asarray(target, dtype=np.float64) - eye)
    s = normalize(_cross(f, np.asarray(up, dtype=np.float64)))
    u = _cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """``clip_from_view`` (4, 4) as glFrustum/gluPerspective: z_ndc in [-1, 1], w_clip = -z_view."""
    f = 1.0 / np.tan(np.radians(fov_y_degrees) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(height: float, aspect: float, near: float, far: float) -> np.ndarray:
    """``clip_from_view`` (4, 4) as glOrtho for a view ``height`` world units tall, centred."""
    m = np.eye(4)
    m[0, 0] = 2.0 / (height * aspect)
    m[1, 1] = 2.0 / height
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(N, 3) points through an affine (4, 4) ``m``; returns (N, 3) float64."""
    return p @ m[:3, :3].T + m[:3, 3]


def transform_vectors(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) directions through the linear part of ``m`` (no translation)."""
    return v @ m[:3, :3].T


def transform_normals(m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(N, 3) normals through the inverse transpose of ``m``, renormalized."""
    return normalize(n @ np.linalg.inv(m[:3, :3]))
