"""Blending stage: transparent surfaces, halo volumes and light glows composited over the
opaque image, front to back in exact depth order, whatever the drawing order
(kernels/layers.py does the work, tile by tile)."""

from __future__ import annotations

import warnings

import numpy as np

from ..kernels.layers import composite_tiles
from ..kernels.raster import TILE
from ..lights import LightArrays
from .clipping import RasterInput
from .parallel import parallel_for
from .raster import Fragments, prepare
from .shading import REFLECTIONS, SHADINGS, face_sides, light_tables, materials_of, unsigned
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


def glow_tiles(halos: np.ndarray, camera, width: int, height: int, tiles_x: int, n_tiles: int) -> np.ndarray:
    """(tiles,) bool: the TILE x TILE tiles that the glow of a light halo may reach.

    A glow is 0 wherever the pixel's ray passes farther than its radius from the light, so
    outside the projection of that sphere; the projection of the cube around the sphere
    contains it (every tile, if a corner of the cube is not in front of the camera)."""
    reach = np.zeros(n_tiles, bool)
    if not len(halos):
        return reach
    grid = reach.reshape(n_tiles // tiles_x, tiles_x)
    clip_from_world = camera.clip_from_view(width / height) @ camera.view_from_world()
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float64)
    for row in halos:
        corners = row[:3] + row[3] * signs                                  # (8, 3) world
        clip = np.c_[corners, np.ones(8)] @ clip_from_world.T
        if np.any(clip[:, 3] <= 1e-9):
            return np.ones(n_tiles, bool)
        x = (clip[:, 0] / clip[:, 3] + 1.0) * 0.5 * width                  # pixels, y down
        y = (1.0 - clip[:, 1] / clip[:, 3]) * 0.5 * height
        if x.max() < 0 or y.max() < 0 or x.min() > width or y.min() > height:
            continue                                                         # off screen
        j0, j1 = int(max(np.floor(x.min()) - 1, 0)) // TILE, int(min(np.ceil(x.max()) + 1, width - 1)) // TILE
        i0, i1 = int(max(np.floor(y.min()) - 1, 0)) // TILE, int(min(np.ceil(y.max()) + 1, height - 1)) // TILE
        grid[i0:i1 + 1, j0:j1 + 1] = True
    return reach


def composite(ri: RasterInput, layered: np.ndarray, opaque: Fragments, geo: Geometry, lights: LightArrays,
              shading: str, reflection: str, camera, width: int, height: int, perspective_correct: bool,
              max_layers: int, halos: np.ndarray, color: np.ndarray, components: np.ndarray | None,
              surface: tuple, back_of: np.ndarray | None = None) -> None:
    """Composites, in place over color (H, W, 4) (and components (4, H, W, 3) if given),
    the triangles flagged ``layered`` (T,) (transparent or halo), both faces, lit on the
    side they show, and the light halos (L, 8) rows of ``light_halos``; surface: the
    frame's ``shading.surface_arrays``; back_of: its ``shading.face_sides`` (computed here
    if None).

    Up to ``max_layers`` fragments per pixel are kept; past them, the farthest are merged
    into the last, with a warning that counts the pixels."""
    n_layers = max_layers if layered.any() else 1
    empty = len(geo.faces) == 0                     # the kernel wants arrays it can index
    q_face = np.zeros(1, np.int64) if empty else geo.alpha_q[geo.face_material]
    alpha_q = np.zeros(0, np.int64) if empty else q_face[ri.face_of_triangles()]
    args = prepare(ri, width, height, False, layered, kept="layers")            # used here only
    mode, refl = SHADINGS[shading], REFLECTIONS[reflection]
    eye = np.asarray(camera.position, np.float64)
    forward = np.asarray(camera.forward(), np.float64)
    ortho = camera.is_orthographic
    face_light, vertex_light = light_tables(geo, lights, mode, refl, eye, forward, ortho, True)
    if back_of is None:
        back_of = face_sides(geo, eye, forward, ortho)
    world_from_view = np.linalg.inv(camera.view_from_world())
    tan_y = camera.height / 2 if ortho else np.tan(np.radians(camera.fov_y) / 2)
    tan_x = tan_y * width / height
    halo = np.zeros((1, 4)) if empty else geo.halo
    any_halo = bool((halo[:, 3] > 0).any())
    want = components is not None
    overflow = np.zeros(len(args[0]) - 1, np.int64)
    parallel_for(composite_tiles, len(args[0]) - 1, *args, perspective_correct,
                 opaque.zndc, opaque.depth, alpha_q, n_layers,
                 unsigned(np.zeros((1, 3), np.int32) if empty else geo.faces), back_of, geo.p_world, geo.n_world,
                 np.zeros(1, np.int32) if empty else geo.face_material, materials_of(geo), lights.ambient,
                 mode, refl, eye, ortho, forward, face_light, vertex_light, lights.table, *surface,
                 q_face, halo, any_halo,
                 world_from_view, tan_x, tan_y, halos, glow_tiles(halos, camera, width, height, args[2], len(overflow)),
                 color,
                 components if want else np.zeros((4, 1, 1, 3), np.float32), want,
                 True if any_halo or len(halos) or want else None, overflow)
    if overflow.sum():
        warnings.warn(f"{int(overflow.sum())} pixels had more than max_layers = {n_layers} transparent layers: "
                      "the farthest were merged into the last (raise [render] max_layers)", UserWarning)
