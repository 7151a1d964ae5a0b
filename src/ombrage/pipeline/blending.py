"""Blending stage: transparent surfaces, halo volumes and light glows composited over the
opaque image, front to back in exact depth order, whatever the drawing order
(kernels/layers.py does the work, tile by tile)."""

from __future__ import annotations

import warnings

import numpy as np

from ..kernels.bundles import Halos, Layers, Target
from ..kernels.layers import composite_tiles
from ..kernels.raster import TILE
from ..layout import GLOW_COLUMNS, H_DENSITY, HALO_COLUMNS
from .clipping import RasterInput
from .parallel import parallel_for
from .raster import prepare
from .shading import Shading
from .vertex import Geometry, View

__all__ = ["light_glows", "composite"]


def light_glows(lights, view: View) -> np.ndarray:
    """(L, GLOW_COLUMNS) float64 rows (layout.G_*): position, radius, colour * intensity and
    view depth of each light with a halo."""
    rows = []
    for light in lights:
        halo = getattr(light, "halo", None)
        if halo is not None:
            p = np.asarray(light.position, dtype=np.float64)
            depth = -(view.view_from_world[2, :3] @ p + view.view_from_world[2, 3])
            rows.append([*p, halo.radius, *(light.radiance() * halo.intensity), depth])
    return np.array(rows, dtype=np.float64).reshape(-1, GLOW_COLUMNS)


def glow_tiles(glows: np.ndarray, view: View, tiles_x: int, n_tiles: int) -> np.ndarray:
    """(tiles,) bool: the TILE x TILE tiles that the glow of a light halo may reach.

    A glow is 0 wherever the pixel's ray passes farther than its radius from the light, so
    outside the projection of that sphere; the projection of the cube around the sphere
    contains it (every tile, if a corner of the cube is not in front of the camera)."""
    reach = np.zeros(n_tiles, bool)
    width, height = view.width, view.height
    grid = reach.reshape(n_tiles // tiles_x, tiles_x)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float64)
    for row in glows:
        corners = row[:3] + row[3] * signs                                  # (8, 3) world
        clip = np.c_[corners, np.ones(8)] @ view.clip_from_world.T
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


def composite(ri: RasterInput, geo: Geometry, look: Shading, settings, view: View, glows: np.ndarray,
              target: Target) -> None:
    """Composites, in place over target (the opaque image, with its z-buffer), the triangles flagged
    ``ri.layered`` (transparent or halo), both faces, lit on the side they show, and the
    light glows (rows of ``light_glows``). look: the frame's Shading record (prepared with
    layers=True); settings: the RenderSettings (max_layers, perspective_correct).

    Up to ``max_layers`` fragments per pixel are kept; past them, the farthest are merged
    into the last, with a warning that counts the pixels."""
    layered = ri.layered if ri.layered is not None else np.zeros(len(ri.tris), bool)
    raster = prepare(ri, view.width, view.height, False, layered, kept="layers")    # used here only
    n_tiles = len(raster.bins.start) - 1
    empty = len(geo.faces) == 0                     # the kernel wants arrays it can index
    q_face = np.zeros(1, np.int64) if empty else geo.alpha_q[geo.face_material]
    layers = Layers(opaque_zndc=target.zndc, opaque_depth=target.depth,
                    alpha_q=np.zeros(0, np.int64) if empty else q_face[ri.face_of_triangles()], q_face=q_face,
                    n_layers=settings.max_layers if layered.any() else 1,
                    perspective_correct=bool(settings.perspective_correct),
                    glow_tile=glow_tiles(glows, view, raster.bins.tiles_x, n_tiles))
    halo = np.zeros((1, HALO_COLUMNS)) if empty else geo.halo
    any_halo = bool((halo[:, H_DENSITY] > 0).any())
    halos = None                                    # bundles.py: a kernel without halo code
    if any_halo or len(glows) or target.want_components:
        halos = Halos(halo=np.ascontiguousarray(halo), any_halo=any_halo, glows=glows,
                      world_from_view=view.world_from_view, tan_x=view.tan_x, tan_y=view.tan_y)
    overflow = np.zeros(n_tiles, np.int64)
    parallel_for(composite_tiles, n_tiles, raster, layers, look.surface, look.lighting, look.textures, look.shadows,
                 halos, target, overflow)
    if overflow.sum():
        warnings.warn(f"{int(overflow.sum())} pixels had more than max_layers = {layers.n_layers} transparent "
                      "layers: the farthest were merged into the last (raise [render] max_layers)", UserWarning)
