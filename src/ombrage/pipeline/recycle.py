"""The output buffers of frames that are gone, taken back for the next frame of their size.

A 1920x1080 frame's colour is 33 MB. Made with ``np.zeros`` in a loop of frames, glibc
serves it from the memory the last frame freed, and ``calloc`` clears all of it with a
serial ``memset``: 3-4 ms per frame, about a sixth of a 2-thread frame
(docs/performance.md). Its depth (8 MB) and its 8-bit image (6 MB) were then written in
every pixel, most of them empty: +inf and zero bytes, another 2.8 ms of a 2-thread frame.
A set of buffers taken back instead knows which of its tiles the last frame drew (those
with a triangle): the tile kernel writes those, in parallel and while the tile is in the
cache, and leaves the others alone, their colour and image still zero and their depth
still +inf.

That is exact only if nothing else wrote to the buffers, so only a frame whose arrays are
read-only to its user (one with an 8-bit image written beside its colour, Frame.image8)
lends them: the user's arrays view a ``_Lease`` that exposes the memory read-only, and
numpy refuses to make such an array, or any view of it, writable. When the last view of
any of the three is gone, the lease is, and the buffers come back here with the tiles
drawn.

A freed colour also did glibc a service: freeing a large block it had mapped raises its
threshold for mapping blocks to that size, and its threshold for giving the top of the
heap back to the kernel to twice that. Without it, the frame's other arrays (the vertex
stage's, the set-up's) went back to the kernel at the end of each frame and were
page-faulted in again in the next (perf: 5 % of a bunny frame in clearing pages). So the
first fresh set of buffers frees a block of the colour's size once (``_raise_thresholds``).
"""

from __future__ import annotations

import weakref
from collections import deque

import numpy as np

__all__ = ["Recycled", "lend", "lent", "take"]

KEPT = 2                    # buffers kept: a loop of frames needs one, two such loops two
LARGEST_THRESHOLD = (32 << 20) - (8 << 10)      # under glibc's cap on its mapping threshold (32 MiB)


BYTES_PER_PIXEL = 16 + 4 + 3     # a block: the colour (4 float32), the depth (float32), the image (3 uint8)


def _views(block: np.ndarray, shape: tuple) -> tuple:
    """(color (H, W, 4) float32, depth (H, W) float32, image (H, W, 3) uint8): the frame's
    arrays in a block of H * W * BYTES_PER_PIXEL bytes."""
    height, width = shape
    n_color, n_depth = height * width * 16, height * width * 4
    return (block[:n_color].view(np.float32).reshape(height, width, 4),
            block[n_color:n_color + n_depth].view(np.float32).reshape(height, width),
            block[n_color + n_depth:].reshape(height, width, 3))


class Recycled:
    """A frame's output buffers, writable, views of one block of memory (``_views``);
    ``stale`` (tiles,) bool, the tiles that hold an earlier frame's pixels; ``settled``:
    whether the depth holds +inf and the image zero bytes outside them (the colour is zero
    there in any case)."""

    __slots__ = ("block", "color", "depth", "image", "stale", "settled")

    def __init__(self, block: np.ndarray, shape: tuple, stale: np.ndarray, settled: bool):
        self.block, self.stale, self.settled = block, stale, settled
        self.color, self.depth, self.image = _views(block, shape)

    @property
    def shape(self) -> tuple:
        return self.depth.shape


class _Lease:
    """What a frame's read-only arrays view: the block's memory, exposed read-only."""

    __slots__ = ("__array_interface__", "__weakref__")


_free: deque = deque(maxlen=KEPT)       # Recycled; append and pop are atomic (threads, finalizers)


def take(shape: tuple, tiles: int) -> Recycled:
    """Buffers for a frame of ``shape`` (H, W) and ``tiles`` tiles, zero where not stale:
    a set handed back with that shape (the latest first; the others are put back, so that
    frames of two sizes in turn, a view and its thumbnails, each find theirs), else a
    fresh one (all zero)."""
    for _ in range(KEPT):
        try:
            kept = _free.pop()
        except IndexError:
            break
        if kept.shape == shape and len(kept.stale) == tiles:
            return kept
        _free.appendleft(kept)
    return _fresh(shape, tiles)


def _fresh(shape: tuple, tiles: int) -> Recycled:
    """New buffers, all zero (no stale tile; the depth not yet +inf: not settled)."""
    height, width = shape
    fresh = Recycled(np.zeros(height * width * BYTES_PER_PIXEL, np.uint8), shape, np.zeros(tiles, bool), False)
    _raise_thresholds(fresh.color.nbytes)
    return fresh


_raised = [0]                           # the largest block freed by _raise_thresholds


def _raise_thresholds(size: int) -> None:
    """Frees a fresh block of ``size`` bytes (at most LARGEST_THRESHOLD; never touched, so
    never paged in), as a freed frame's colour did: glibc then keeps blocks up to that
    size in its heap and the heap's top between frames (see above; elsewhere, nothing)."""
    size = min(size, LARGEST_THRESHOLD)
    if size > _raised[0]:
        _raised[0] = size
        block = np.empty(size, np.uint8)
        del block


def lend(buffers: Recycled, written: np.ndarray) -> tuple:
    """The frame's (color, depth, image) as read-only views, which come back to ``take``
    (settled, with ``written`` (tiles,) bool as their stale tiles) once no view of any of
    them is left."""
    lease = _Lease()
    interface = dict(buffers.block.__array_interface__)
    interface["data"] = (interface["data"][0], True)
    lease.__array_interface__ = interface
    weakref.finalize(lease, _free.append, Recycled(buffers.block, buffers.shape, written, True)).atexit = False
    return _views(np.asarray(lease), buffers.shape)


def lent(array: np.ndarray) -> bool:
    """Whether ``array`` views a lent block (its chain of bases ends at a ``_Lease``)."""
    while isinstance(array, np.ndarray):
        array = array.base
    return isinstance(array, _Lease)
