"""Exact answers for test scenes: camera rays, ray-sphere and ray-plane hits, and the
lighting equation evaluated in numpy at the exact surface points."""

from __future__ import annotations

import numpy as np

import ombrage
from ombrage import lighting as equation
from ombrage.transforms import normalize


def camera_rays(camera: ombrage.Camera, width: int, height: int):
    """(H, W, 3) origins and unit directions of the rays through the pixel centres."""
    view_from_world = camera.view_from_world()
    world_from_view = np.linalg.inv(view_from_world)
    j, i = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    x_ndc, y_ndc = j / width * 2 - 1, 1 - i / height * 2
    aspect = width / height
    if camera.is_orthographic:
        half_h = camera.height / 2
        p_view = np.stack([x_ndc * half_h * aspect, y_ndc * half_h, np.zeros_like(x_ndc)], axis=-1)
        d_view = np.broadcast_to([0.0, 0.0, -1.0], p_view.shape)
    else:
        t = np.tan(np.radians(camera.fov_y) / 2)
        d_view = normalize(np.stack([x_ndc * t * aspect, y_ndc * t, -np.ones_like(x_ndc)], axis=-1))
        p_view = np.zeros_like(d_view)
    origins = p_view @ world_from_view[:3, :3].T + world_from_view[:3, 3]
    dirs = d_view @ world_from_view[:3, :3].T
    return origins, dirs


def hit_sphere(origins, dirs, centre, radius):
    """-> (hit mask (H, W), points (H, W, 3), unit normals (H, W, 3))."""
    oc = origins - centre
    b = np.einsum("...k,...k", oc, dirs)
    c = np.einsum("...k,...k", oc, oc) - radius * radius
    disc = b * b - c
    hit = disc > 0
    t = -b - np.sqrt(np.where(hit, disc, 0.0))
    p = origins + t[..., None] * dirs
    return hit & (t > 0), p, normalize(p - centre)


def hit_plane(origins, dirs, point, normal):
    """-> (t (H, W), points (H, W, 3)): the ray parameter (inf if parallel or behind)."""
    denom = np.einsum("...k,k", dirs, normal)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("...k,k", point - origins, normal) / denom
    t = np.where(np.isfinite(t) & (t > 0), t, np.inf)
    return t, origins + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs


def lighting(p, n, eye, material: ombrage.Material, lights, reflection, ortho_forward=None):
    """(N, 3) linear colour of the course's equation at points p with normals n, clamped:
    ombrage.lighting (the readable form the kernels are tested against) at exact points."""
    p, n = p.reshape(-1, 3), n.reshape(-1, 3)
    v = (np.broadcast_to(-np.asarray(ortho_forward), p.shape) if ortho_forward is not None
         else normalize(np.asarray(eye) - p))
    return np.clip(equation.lighting(p, n, v, material, lights, reflection).total, 0.0, 1.0)


def interior(mask: np.ndarray, margin: int = 1) -> np.ndarray:
    """Pixels of mask whose (2*margin+1)^2 neighbourhood is all in mask."""
    out = mask.copy()
    h, w = mask.shape
    for di in range(-margin, margin + 1):
        for dj in range(-margin, margin + 1):
            shifted = np.zeros_like(mask)
            shifted[max(di, 0):h + min(di, 0), max(dj, 0):w + min(dj, 0)] = \
                mask[max(-di, 0):h + min(-di, 0), max(-dj, 0):w + min(-dj, 0)]
            out &= shifted
    return out
