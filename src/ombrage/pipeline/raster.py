"""Rasterization stage: triangles in, Fragments out (the contract with shading).

Opaque surfaces give one Fragment per pixel (the nearest); transparent and halo
surfaces are rasterized tile by tile by the blending stage (pipeline/blending.py).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from ..kernels.bundles import Bins, FragmentBuffers, Raster, ScreenVertices, TriangleSetup
from ..kernels.raster import TILE, count_bins, fill_bins, rasterize_tiles, setup_triangles, snap_vertices
from .clipping import RasterInput
from .parallel import chunk_count, dealt, parallel_for

__all__ = ["Fragments", "bin_triangles", "prepare", "rasterize", "tile_grid"]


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

    def buffers(self) -> FragmentBuffers:
        """The arrays as the kernels take them."""
        return FragmentBuffers(face=self.face, bary=self.bary, depth=self.depth, zndc=self.zndc)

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


_kept = threading.local()           # per thread: name -> the array a frame's buffer of that name views
KEPT_BYTES = 32 << 20               # a per-frame triangle array up to this size is kept (prepare)


def _buffer(name: str | None, shape: tuple, dtype, limit: int | None = KEPT_BYTES) -> np.ndarray:
    """An array for this frame's use only: a view of the calling thread's array of that name,
    grown when too small, so that a frame does not page-fault fresh memory for it (glibc hands
    large blocks back to the kernel between frames; docs/performance.md). Frames of several
    sizes (samples 1 and 4, a thumbnail and a full view) share the largest one's memory. Fresh if name is None or
    the array is over ``limit`` bytes (None: no limit)."""
    dtype = np.dtype(dtype)
    size = int(np.prod(shape))
    if name is None or (limit is not None and size * dtype.itemsize > limit):
        return np.empty(shape, dtype)
    store = getattr(_kept, "arrays", None)
    if store is None:
        store = _kept.arrays = {}
    buf = store.get(name)
    if buf is None or buf.size < size or buf.dtype != dtype:
        buf = store[name] = np.empty(size, dtype)
    return buf[:size].reshape(shape)


BIN_GRAIN = 8_000               # triangles a binning chunk has at least


def bin_triangles(bbox: np.ndarray, tiles_x: int, tiles_y: int) -> tuple:
    """Lists, per TILE x TILE tile, the triangles whose bounding box bbox (T, 4) touches it:
    (start (tiles+1,) int64, items (N,) int32), tile k's triangles, in increasing order,
    being items[start[k]:start[k + 1]]. Two passes over chunks of the triangles, side by
    side on the threads (count per chunk and tile, then write), so that the lists are the
    same whatever the thread count."""
    n_chunks = chunk_count(len(bbox), BIN_GRAIN)
    counts = np.empty((n_chunks, tiles_x * tiles_y), np.int64)
    parallel_for(count_bins, n_chunks, bbox, tiles_x, counts)
    start = np.zeros(tiles_x * tiles_y + 1, np.int64)
    np.cumsum(counts.sum(axis=0), out=start[1:])
    fill = start[:-1] + np.cumsum(counts, axis=0) - counts     # after the earlier chunks' triangles
    items = np.empty(start[-1], np.int32)
    parallel_for(fill_bins, n_chunks, bbox, tiles_x, fill, items)
    return start, items


def tile_grid(width: int, height: int) -> tuple:
    """(tiles_x, tiles_y): the TILE x TILE tiles a frame is cut into, in a row and a column."""
    return -(-width // TILE), -(-height // TILE)


def prepare(ri: RasterInput, width: int, height: int, cull_backfaces: bool, select, kept: str | None = None) -> Raster:
    """Triangle set-up and tile binning: the Raster bundle the tile kernels read.
    select (T,) bool or None: the triangles to draw. kept: a name under which the calling
    thread's arrays of the last call are reused (the caller then uses the result before
    its next call with that name); None: fresh."""
    n_t = len(ri.tris)
    setup = TriangleSetup(edges=_buffer(kept and f"{kept}.edges", (n_t, 3, 3), np.int64),
                          bias=_buffer(kept and f"{kept}.bias", (n_t, 3), np.int64),
                          inv_area2=_buffer(kept and f"{kept}.inv_area2", (n_t,), np.float64),
                          zplane=_buffer(kept and f"{kept}.zplane", (n_t, 3), np.float64),
                          bbox=_buffer(kept and f"{kept}.bbox", (n_t, 4), np.int32))
    skip = ri.skip if select is None else ri.skip | ~select
    n_v = len(ri.clip)
    screen = ScreenVertices(xy=_buffer(kept and f"{kept}.xy", (n_v, 2), np.int64),
                            z=_buffer(kept and f"{kept}.z", (n_v,), np.float64))
    parallel_for(snap_vertices, n_v, ri.clip, width, height, screen, grain=20_000)
    parallel_for(setup_triangles, n_t, screen, ri.tris, skip, width, height, cull_backfaces, setup)
    tiles_x, tiles_y = tile_grid(width, height)
    start, items = bin_triangles(setup.bbox, tiles_x, tiles_y)
    order = dealt(np.argsort(-np.diff(start), kind="stable"))
    return Raster(triangles=ri.triangles(), setup=setup,
                  bins=Bins(start=start, items=items, tiles_x=tiles_x, order=order))


def rasterize(ri: RasterInput, width: int, height: int, cull_backfaces: bool,
              perspective_correct: bool, select: np.ndarray | None = None, scratch: bool = False) -> Fragments:
    """Z-buffered, tile-parallel rasterization with the top-left fill rule.
    select (T,) bool: the triangles to draw (default: all). scratch: face, bary and zndc
    are the calling thread's kept arrays, overwritten by its next scratch call (for the
    renderer, whose Fragments never leave the frame; depth is always fresh)."""
    if select is not None and not select.any():         # all transparent: no opaque pass
        return Fragments.none(width, height)
    if scratch:
        face = _buffer("frame.face", (height, width), np.int32, limit=None)
        bary = _buffer("frame.bary", (height, width, 3), np.float32, limit=None)
        zndc = _buffer("frame.zndc", (height, width), np.float32, limit=None)
        out = Fragments(face, bary, np.empty((height, width), np.float32), zndc)
    else:
        out = Fragments.empty(width, height)
    raster = prepare(ri, width, height, cull_backfaces, select, kept="opaque")     # used here only
    parallel_for(rasterize_tiles, len(raster.bins.start) - 1, raster, perspective_correct, out.buffers())
    return out
