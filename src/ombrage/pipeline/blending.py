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
    k_used = len(layer_colors)
    n_layers = layers.face.shape[0]
    alpha = np.zeros(layers.face.shape, np.float32)
    for k, c in enumerate(layer_colors):
        alpha[k] = c[..., 3]
    weights = np.empty(layers.face.shape, np.float32)
    transmit = np.empty((height, width), np.float64)
    glow = np.empty((height, width, 3), np.float64)
    view_from_world = camera.view_from_world()
    world_from_view = np.linalg.inv(view_from_world)
    if camera.is_orthographic:
        tan_y = camera.height / 2
    else:
        tan_y = np.tan(np.radians(camera.fov_y) / 2)
    tan_x = tan_y * width / height
    q_face = geo.alpha_q[geo.face_material] if len(geo.faces) else np.zeros(1, np.int64)
    face = np.where(layers.face >= 0, layers.face, 0).astype(np.int32) if len(geo.faces) else layers.face
    parallel_for(blend_weights, height, face, layers.depth, alpha, layers.count, layers.q_total, q_face, opaque_depth,
                  geo.face_material if len(geo.faces) else np.zeros(1, np.int32),
                  geo.halo if len(geo.halo) else np.zeros((1, 4)), geo.faces if len(geo.faces) else np.zeros((1, 3), np.int32),
                  geo.p_world if len(geo.p_world) else np.zeros((1, 3)),
                  np.asarray(camera.position, np.float64), camera.is_orthographic, camera.forward(),
                  world_from_view, tan_x, tan_y, halos, weights, transmit, glow)
    overflow = int((layers.count > n_layers).sum())
    if overflow:
        warnings.warn(f"{overflow} pixels had more than max_layers = {n_layers} transparent layers: "
                      "the farthest were merged into the last (raise [render] max_layers)", UserWarning)
    rgb = transmit[..., None] * opaque_color[..., :3] + glow
    for k in range(k_used):
        rgb += weights[k][..., None] * layer_colors[k][..., :3]
    out = np.empty_like(opaque_color)
    out[..., :3] = np.clip(rgb, 0.0, 1.0)
    out[..., 3] = 1.0 - transmit * (1.0 - opaque_color[..., 3])
    composed = []
    for layer_values, opaque_values in extra:
        v = transmit[..., None] * opaque_values
        for k in range(k_used):
            v = v + weights[k][..., None] * layer_values[k]
        composed.append(v.astype(np.float32))
    return out, composed, glow.astype(np.float32)
