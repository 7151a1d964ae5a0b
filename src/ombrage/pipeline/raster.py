"""Rasterization stage: triangles in, Fragments out (the contract with shading)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.raster import TILE, bin_triangles, rasterize_tiles, setup_triangles
from .clipping import RasterInput

__all__ = ["Fragments", "rasterize"]


@dataclass
class Fragments:
    """What each pixel sees: face (H, W) int32 (-1 = empty), bary (H, W, 3) float32
    barycentrics in that face (perspective-correct unless asked otherwise), depth (H, W)
    float32 view-space distance along -Z (+inf where empty)."""

    face: np.ndarray
    bary: np.ndarray
    depth: np.ndarray

    @classmethod
    def empty(cls, width: int, height: int) -> "Fragments":
        return cls(np.empty((height, width), np.int32), np.empty((height, width, 3), np.float32),
                   np.empty((height, width), np.float32))


def rasterize(ri: RasterInput, width: int, height: int, cull_backfaces: bool,
              perspective_correct: bool, out: Fragments | None = None) -> Fragments:
    """Z-buffered, tile-parallel rasterization with the top-left fill rule."""
    n_t = len(ri.tris)
    edges = np.empty((n_t, 3, 3), np.int64)
    bias = np.empty((n_t, 3), np.int64)
    area2 = np.empty(n_t, np.int64)
    zplane = np.empty((n_t, 3), np.float64)
    bbox = np.empty((n_t, 4), np.int32)
    setup_triangles(ri.clip, ri.tris, ri.skip, width, height, cull_backfaces,
                    edges, bias, area2, zplane, bbox)
    tiles_x, tiles_y = -(-width // TILE), -(-height // TILE)
    start, items = bin_triangles(bbox, tiles_x, tiles_y)
    out = out or Fragments.empty(width, height)
    rasterize_tiles(start, items, tiles_x, ri.tris, edges, bias, area2, zplane, bbox, ri.inv_w, ri.view_depth,
                    ri.n_faces, ri.parent, ri.piece_bary, ri.n_vertices, perspective_correct,
                    out.face, out.bary, out.depth)
    return out
