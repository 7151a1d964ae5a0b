"""Clipping stage: cuts triangles against the near and far planes and a guard band.

Faces entirely inside go to the rasterizer untouched; faces crossing a plane are
replaced by pieces that remember their face (and their corners' barycentrics in it),
so shading never sees a clipped triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.bundles import RasterTriangles
from ..kernels.clipping import CROSSING, INSIDE, classify, clip_triangles, outcodes
from .parallel import parallel_for

__all__ = ["RasterInput", "clip", "clip_faces", "clip_planes"]

IDENTITY = np.eye(3)


@dataclass
class RasterInput:
    """Triangles ready for setup. clip (V', 4), inv_w and view_depth (V',) float64 per raster
    vertex (the scene's V vertices, then 3 per piece); tris (T, 3) int32, the F faces then
    the pieces; skip (T,) bool (faces replaced by pieces or entirely outside);
    parent (T - F,) int32; piece_bary (V' - V, 3) float64."""

    clip: np.ndarray
    inv_w: np.ndarray
    view_depth: np.ndarray
    tris: np.ndarray
    skip: np.ndarray
    parent: np.ndarray
    piece_bary: np.ndarray
    n_faces: int
    n_vertices: int
    layered: np.ndarray | None = None    # (T,) bool: drawn as layers (transparent or halo), set by clip()

    def triangles(self) -> RasterTriangles:
        """The arrays the rasterizer reads, as the kernels take them."""
        return RasterTriangles(tris=self.tris, inv_w=self.inv_w, view_depth=self.view_depth, n_direct=self.n_faces,
                               parent=self.parent, piece_bary=self.piece_bary, n_vertices=self.n_vertices)

    def face_of_triangles(self) -> np.ndarray:
        """(T,) int32: the scene face each triangle is, or is a piece of."""
        return np.concatenate([np.arange(self.n_faces, dtype=np.int32), self.parent])


def clip(geo, view) -> RasterInput:
    """The clipping stage of a frame: the Geometry's faces against the View's planes, each
    triangle flagged ``layered`` if its material is drawn as layers (transparent or halo)."""
    ri = clip_faces(geo.clip, geo.view_depth, geo.faces, clip_planes(view.width, view.height))
    if not geo.layered.any():                   # the usual case, without gathering per face (0.3 ms)
        ri.layered = np.zeros(len(ri.tris), bool)
    else:
        ri.layered = geo.layered[geo.face_material][ri.face_of_triangles()]
    return ri


def clip_planes(width: int, height: int) -> np.ndarray:
    """(6, 4) float64 planes: near, far, then a guard band keeping screen coordinates within
    about 2**18 pixels so fixed-point edge functions cannot overflow int64."""
    g = 2.0 ** 19 / max(width, height)
    return np.array([[0, 0, 1, 1], [0, 0, -1, 1],
                     [-1, 0, 0, g], [1, 0, 0, g], [0, -1, 0, g], [0, 1, 0, g]], dtype=np.float64)


def clip_faces(clip: np.ndarray, view_depth: np.ndarray, faces: np.ndarray, planes: np.ndarray) -> RasterInput:
    """Classifies every face, clips those that cross a plane (usually none)."""
    n_v, n_f = len(clip), len(faces)
    codes = np.empty(n_v, dtype=np.uint8)
    parallel_for(outcodes, n_v, clip, planes, codes, grain=20_000)
    code = np.empty(n_f, dtype=np.uint8)
    parallel_for(classify, n_f, codes, faces, code, grain=20_000)
    skip = code != INSIDE
    crossing = np.flatnonzero(code == CROSSING).astype(np.int32)
    if len(crossing) == 0:
        with np.errstate(divide="ignore"):
            inv_w = 1.0 / clip[:, 3]
        return RasterInput(clip, inv_w, view_depth, faces, skip, np.empty(0, np.int32),
                           np.empty((0, 3)), n_f, n_v)
    corners = faces[crossing]
    verts = np.concatenate([clip[corners], view_depth[corners][..., None],
                            np.broadcast_to(IDENTITY, (len(crossing), 3, 3))], axis=2)
    pieces, source = clip_triangles(np.ascontiguousarray(verts), planes)
    n_p = len(pieces)
    all_clip = np.concatenate([clip, pieces[:, :, :4].reshape(-1, 4)])
    with np.errstate(divide="ignore"):
        inv_w = 1.0 / all_clip[:, 3]
    tris = np.concatenate([faces, (n_v + np.arange(3 * n_p, dtype=np.int32)).reshape(-1, 3)])
    return RasterInput(all_clip, inv_w, np.concatenate([view_depth, pieces[:, :, 4].reshape(-1)]),
                       tris, np.concatenate([skip, np.zeros(n_p, dtype=bool)]),
                       crossing[source], np.ascontiguousarray(pieces[:, :, 5:].reshape(-1, 3)), n_f, n_v)
