"""Rasterization stage: triangles in, Fragments out (the contract with shading).

Opaque surfaces give one Fragment per pixel (the nearest); transparent and halo
surfaces give Layers: every fragment in front of the opaque one, depth-sorted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.layers import rasterize_layers
from ..kernels.raster import TILE, bin_triangles, rasterize_tiles, setup_triangles
from .clipping import RasterInput
from .parallel import parallel_for

__all__ = ["Fragments", "Layers", "rasterize", "rasterize_transparent"]


@dataclass
class Fragments:
    """What each pixel sees: face (H, W) int32 (-1 = empty), bary (H, W, 3) float32
    barycentrics in that face (perspective-correct unless asked otherwise; 0 where empty),
    depth (H, W) float32 view-space distance along -Z (+inf where empty), and zndc (H, W)
    float32 its z-buffer value."""

    face: np.ndarray
    bary: np.ndarray
    depth: np.ndarray
    zndc: np.ndarray | None = None

    @classmethod
    def empty(cls, width: int, height: int) -> "Fragments":
        return cls(np.empty((height, width), np.int32), np.empty((height, width, 3), np.float32),
                   np.empty((height, width), np.float32), np.empty((height, width), np.float32))


@dataclass
class Layers:
    """Up to K depth-sorted fragments per pixel: face (K, H, W) int32 (-1 past the last),
    bary (K, H, W, 3) float32, depth (K, H, W) float32 (undefined where face is -1);
    count (H, W) int32 how many
    fragments the pixel had (beyond K the farthest were merged); q_total (H, W) int64 the
    sum of their quantised opacities (kernels/blending.py)."""

    face: np.ndarray
    bary: np.ndarray
    depth: np.ndarray
    count: np.ndarray
    q_total: np.ndarray

    def layer(self, k: int) -> Fragments:
        return Fragments(self.face[k], self.bary[k], self.depth[k])


def _prepare(ri: RasterInput, width, height, cull_backfaces, select):
    n_t = len(ri.tris)
    edges = np.empty((n_t, 3, 3), np.int64)
    bias = np.empty((n_t, 3), np.int64)
    area2 = np.empty(n_t, np.int64)
    zplane = np.empty((n_t, 3), np.float64)
    bbox = np.empty((n_t, 4), np.int32)
    skip = ri.skip if select is None else ri.skip | ~select
    parallel_for(setup_triangles, n_t, ri.clip, ri.tris, skip, width, height, cull_backfaces,
                 edges, bias, area2, zplane, bbox)
    tiles_x, tiles_y = -(-width // TILE), -(-height // TILE)
    start, items = bin_triangles(bbox, tiles_x, tiles_y)
    return (start, items, tiles_x, ri.tris, edges, bias, area2, zplane, bbox, ri.inv_w, ri.view_depth,
            ri.n_faces, ri.parent, ri.piece_bary, ri.n_vertices)


def rasterize(ri: RasterInput, width: int, height: int, cull_backfaces: bool,
              perspective_correct: bool, select: np.ndarray | None = None) -> Fragments:
    """Z-buffered, tile-parallel rasterization with the top-left fill rule.
    select (T,) bool: the triangles to draw (default: all)."""
    out = Fragments.empty(width, height)
    args = _prepare(ri, width, height, cull_backfaces, select)
    parallel_for(rasterize_tiles, len(args[0]) - 1, *args, perspective_correct,
                 out.face[None], out.bary[None], out.depth[None], out.zndc)
    return out


def rasterize_transparent(ri: RasterInput, width: int, height: int, perspective_correct: bool,
                          select: np.ndarray, opaque_zndc: np.ndarray, alpha_q: np.ndarray,
                          max_layers: int) -> Layers:
    """The selected triangles' fragments in front of ``opaque_zndc``, both faces, sorted."""
    k = max_layers
    out = Layers(np.empty((k, height, width), np.int32), np.empty((k, height, width, 3), np.float32),
                 np.empty((k, height, width), np.float32), np.empty((height, width), np.int32),
                 np.empty((height, width), np.int64))
    args = _prepare(ri, width, height, False, select)
    parallel_for(rasterize_layers, len(args[0]) - 1, *args, perspective_correct, opaque_zndc, alpha_q,
                 out.face, out.bary, out.depth, out.count, out.q_total)
    return out
