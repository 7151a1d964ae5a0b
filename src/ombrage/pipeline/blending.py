"""Blending stage: depth-sorted transparent layers, halo volumes and light glows
composited over the opaque image, front to back, whatever the drawing order."""

from __future__ import annotations

import warnings

import numpy as np

from ..kernels.blending import blend_weights
from .parallel import parallel_for
from .raster import Layers
from .vertex import Geometry

__all__ = ["light_halos", "composite"]


def light_halos(lights, view_from_world: np.ndarray) -> np.ndarray:
    """(L, 8) float64 rows: position, radius, colour * intensity, view depth of the light."""
    rows = []
    for light in lights:
        halo = getattr(light, "halo", None)
        if halo is not None:
            p = np.asarray(light.position, dtype=np.float64)
            depth = -(view_from_world[2, :3] @ p + view_from_world[2, 3])
            rows.append([*p, halo.radius, *(light.radiance() * halo.intensity), depth])
    return np.array(rows, dtype=np.float64).reshape(-1, 8)


def composite(layers: Layers, layer_colors: list, geo: Geometry, opaque_color: np.ndarray, opaque_depth: np.ndarray,
              camera, width: int, height: int, halos: np.ndarray, extra: list = ()):
    """Returns the composited colour (H, W, 4), for each pair (layer values list, opaque
    values) in ``extra`` the same composite of those values (the lighting AOVs), and the
    glow (H, W, 3) of the halos (part of the colour: the AOVs count it as emission).

    layer_colors: one (H, W, 4) shaded colour per used layer (alpha = the surface's opacity).
    """
    n_layers = layers.face.shape[0]
    alpha = np.zeros(layers.face.shape, np.float32)
    for k, c in enumerate(layer_colors):
        alpha[k] = c[..., 3]
    weights = np.empty(layers.face.shape, np.float32)
    transmit = np.empty((height, width), np.float32)
    glow = np.empty((height, width, 3), np.float32)
    world_from_view = np.linalg.inv(camera.view_from_world())
    tan_y = camera.height / 2 if camera.is_orthographic else np.tan(np.radians(camera.fov_y) / 2)
    tan_x = tan_y * width / height
    empty = len(geo.faces) == 0                     # the kernel wants arrays it can index
    parallel_for(blend_weights, height, layers.face, layers.depth, alpha, layers.count, layers.q_total,
                 np.zeros(1, np.int64) if empty else geo.alpha_q[geo.face_material], opaque_depth,
                 np.zeros(1, np.int32) if empty else geo.face_material,
                 np.zeros((1, 4)) if empty else geo.halo, np.zeros((1, 3), np.int32) if empty else geo.faces,
                 np.zeros((1, 3)) if empty else geo.p_world,
                 np.asarray(camera.position, np.float64), camera.is_orthographic, camera.forward(),
                 world_from_view, tan_x, tan_y, halos, weights, transmit, glow)
    overflow = int((layers.count > n_layers).sum())
    if overflow:
        warnings.warn(f"{overflow} pixels had more than max_layers = {n_layers} transparent layers: "
                      "the farthest were merged into the last (raise [render] max_layers)", UserWarning)
    out = np.empty_like(opaque_color)
    out[..., 3] = 1.0 - transmit * (1.0 - opaque_color[..., 3])
    rgb = _weighted_sum(transmit, opaque_color[..., :3], weights, [c[..., :3] for c in layer_colors])
    rgb += glow
    np.clip(rgb, 0.0, 1.0, out=out[..., :3])
    composed = [_weighted_sum(transmit, opaque_values, weights, layer_values)
                for layer_values, opaque_values in extra]
    return out, composed, glow


def _weighted_sum(transmit, behind, weights, layer_values) -> np.ndarray:
    """(H, W, C) float32: transmit * behind + sum_k weights[k] * layer_values[k], in place."""
    total = behind * transmit[..., None]
    scratch = np.empty_like(total)
    for k, values in enumerate(layer_values):
        np.multiply(values, weights[k][..., None], out=scratch)
        total += scratch
    return total
