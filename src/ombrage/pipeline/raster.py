"""Rasterization stage: triangles in, Fragments out (the contract with shading).

Opaque surfaces give one Fragment per pixel (the nearest); transparent and halo
surfaces are rasterized tile by tile by the blending stage (pipeline/blending.py).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from ..kernels.raster import TILE, bin_triangles, rasterize_tiles, setup_triangles
from .clipping import RasterInput
from .parallel import parallel_for

__all__ = ["Fragments", "prepare", "rasterize"]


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
    blank: bool = False         # no pixel covered (face and bary are then read-only views)

    @classmethod
    def empty(cls, width: int, height: int) -> "Fragments":
        return cls(np.empty((height, width), np.int32), np.empty((height, width, 3), np.float32),
                   np.empty((height, width), np.float32), np.empty((height, width), np.float32))

    @classmethod
    def none(cls, width: int, height: int) -> "Fragments":
        """No fragment anywhere, without rasterizing: constant read-only views for face and
        bary (no memory to fill); depth and zndc, both +inf, one array (the kernels read
        zndc; depth goes into the Frame)."""
        depth = np.full((height, width), np.inf, np.float32)
        return cls(np.broadcast_to(np.int32(-1), (height, width)), np.broadcast_to(np.float32(0), (height, width, 3)),
                   depth, depth, blank=True)


KEPT_BYTES = 32 << 20               # a per-frame triangle array up to this size is kept per thread


def _buffer(name: str | None, shape: tuple, dtype) -> np.ndarray:
    """An array for this frame's use only: a view of the calling thread's array of that name
    (grown when too small), so that a frame does not page-fault fresh memory for it (glibc
    hands large blocks back to the kernel between frames: the ten-sphere transparent frame
    faulted 6000 times a frame, 2500 of them here, and none once these were kept); fresh
    if name is None or the array is over KEPT_BYTES."""
    dtype = np.dtype(dtype)
    size = int(np.prod(shape))
    if name is None or size * dtype.itemsize > KEPT_BYTES:
        return np.empty(shape, dtype)
    store = getattr(_scratch, "buffers", None)
    if store is None:
        store = _scratch.buffers = {}
    buf = store.get(name)
    if buf is None or buf.size < size or buf.dtype != dtype:
        buf = store[name] = np.empty(size, dtype)
    return buf[:size].reshape(shape)


def prepare(ri: RasterInput, width, height, cull_backfaces, select, kept: str | None = None):
    """Triangle setup and tile binning: the arguments rasterize_tiles (and
    layers.composite_tiles) take first. select (T,) bool or None: the triangles to draw.
    kept: a name under which the calling thread's arrays of the last call are reused (the
    caller then uses the result before its next call with that name); None: fresh."""
    n_t = len(ri.tris)
    edges = _buffer(kept and f"{kept}.edges", (n_t, 3, 3), np.int64)
    bias = _buffer(kept and f"{kept}.bias", (n_t, 3), np.int64)
    inv_area2 = _buffer(kept and f"{kept}.inv_area2", (n_t,), np.float64)
    zplane = _buffer(kept and f"{kept}.zplane", (n_t, 3), np.float64)
    bbox = _buffer(kept and f"{kept}.bbox", (n_t, 4), np.int32)
    skip = ri.skip if select is None else ri.skip | ~select
    parallel_for(setup_triangles, n_t, ri.clip, ri.tris, skip, width, height, cull_backfaces,
                 edges, bias, inv_area2, zplane, bbox)
    tiles_x, tiles_y = -(-width // TILE), -(-height // TILE)
    start, items = bin_triangles(bbox, tiles_x, tiles_y)
    return (start, items, tiles_x, ri.tris, edges, bias, inv_area2, zplane, bbox, ri.inv_w, ri.view_depth,
            ri.n_faces, ri.parent, ri.piece_bary, ri.n_vertices)


_scratch = threading.local()        # per thread: face, bary and zndc arrays of the last frame sizes
KEPT_SIZES = 2                      # how many frame sizes keep their arrays (e.g. samples = 1 and 4)


def _scratch_buffers(width: int, height: int):
    """face, bary, zndc for a (height, width) frame, the same arrays as the calling thread's
    previous frame of that size if it is one of its last KEPT_SIZES sizes: fresh ones would
    be page-faulted in every frame (about 7000 faults, 15 % of a 1920x1080 frame, as glibc
    hands large blocks back to the kernel). Two sizes, so that frames alternating between
    two sizes (a supersampled frame and a plain one, a thumbnail and a full view) keep theirs."""
    kept = getattr(_scratch, "frames", None)
    if kept is None:
        kept = _scratch.frames = []
    for k, entry in enumerate(kept):
        if entry[0] == (height, width):
            kept.insert(0, kept.pop(k))             # the most recent first
            return entry[1:]
    entry = ((height, width), np.empty((height, width), np.int32), np.empty((height, width, 3), np.float32),
             np.empty((height, width), np.float32))
    kept.insert(0, entry)
    del kept[KEPT_SIZES:]
    return entry[1:]


def rasterize(ri: RasterInput, width: int, height: int, cull_backfaces: bool,
              perspective_correct: bool, select: np.ndarray | None = None, scratch: bool = False) -> Fragments:
    """Z-buffered, tile-parallel rasterization with the top-left fill rule.
    select (T,) bool: the triangles to draw (default: all). scratch: face, bary and zndc
    are the calling thread's kept arrays, overwritten by its next scratch call (for the
    renderer, whose Fragments never leave the frame; depth is always fresh)."""
    if select is not None and not select.any():         # all transparent: no opaque pass
        return Fragments.none(width, height)
    if scratch:
        face, bary, zndc = _scratch_buffers(width, height)
        out = Fragments(face, bary, np.empty((height, width), np.float32), zndc)
    else:
        out = Fragments.empty(width, height)
    args = prepare(ri, width, height, cull_backfaces, select, kept="opaque")     # used here only
    parallel_for(rasterize_tiles, len(args[0]) - 1, *args, perspective_correct,
                 out.face, out.bary, out.depth, out.zndc)
    return out
