"""Blending stage: transparent surfaces, halo volumes and light glows composited over the
opaque image, front to back in exact depth order, whatever the drawing order
(kernels/layers.py does the work, tile by tile)."""

from __future__ import annotations

import warnings

import numpy as np

from ..kernels.layers import composite_tiles
from ..lights import LightArrays
from .clipping import RasterInput
from .parallel import parallel_for
from .raster import Fragments, prepare
from .shading import REFLECTIONS, SHADINGS, light_tables, materials_of, surface_arrays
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


def composite(ri: RasterInput, layered: np.ndarray, opaque: Fragments, geo: Geometry, lights: LightArrays,
              shading: str, reflection: str, camera, width: int, height: int, perspective_correct: bool,
              max_layers: int, halos: np.ndarray, color: np.ndarray, components: np.ndarray | None) -> None:
    """Composites, in place over color (H, W, 4) (and components (4, H, W, 3) if given),
    the triangles flagged ``layered`` (T,) (transparent or halo), both faces, lit on the
    side they show, and the light halos (L, 8) rows of ``light_halos``.

    Up to ``max_layers`` fragments per pixel are kept; past them, the farthest are merged
    into the last, with a warning that counts the pixels."""
    n_layers = max_layers if layered.any() else 1
    alpha_q = geo.alpha_q[geo.face_material][ri.face_of_triangles()] if len(geo.faces) else np.zeros(0, np.int64)
    args = prepare(ri, width, height, False, layered)
    mode, refl = SHADINGS[shading], REFLECTIONS[reflection]
    eye = np.asarray(camera.position, np.float64)
    forward = np.asarray(camera.forward(), np.float64)
    ortho = camera.is_orthographic
    face_light, vertex_light = light_tables(geo, lights, mode, refl, eye, forward, ortho, True)
    world_from_view = np.linalg.inv(camera.view_from_world())
    tan_y = camera.height / 2 if ortho else np.tan(np.radians(camera.fov_y) / 2)
    tan_x = tan_y * width / height
    empty = len(geo.faces) == 0                     # the kernel wants arrays it can index
    halo = np.zeros((1, 4)) if empty else geo.halo
    want = components is not None
    overflow = np.zeros(len(args[0]) - 1, np.int64)
    parallel_for(composite_tiles, len(args[0]) - 1, *args, perspective_correct,
                 opaque.zndc, opaque.depth, alpha_q, n_layers,
                 np.zeros((1, 3), np.int32) if empty else geo.faces, geo.p_world, geo.n_world,
                 np.zeros(1, np.int32) if empty else geo.face_material, materials_of(geo), lights.ambient,
                 mode, refl, eye, ortho, forward, face_light, vertex_light, lights.table, *surface_arrays(geo),
                 np.zeros(1, np.int64) if empty else geo.alpha_q[geo.face_material], halo, bool((halo[:, 3] > 0).any()),
                 world_from_view, tan_x, tan_y, halos, color,
                 components if want else np.zeros((4, 1, 1, 3), np.float32), want, overflow)
    if overflow.sum():
        warnings.warn(f"{int(overflow.sum())} pixels had more than max_layers = {n_layers} transparent layers: "
                      "the farthest were merged into the last (raise [render] max_layers)", UserWarning)
