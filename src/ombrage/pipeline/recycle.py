"""The colour buffers of frames that are gone, taken back for the next frame of their size.

A 1920x1080 frame's colour is 33 MB. Made with ``np.zeros`` in a loop of frames, glibc
serves it from the memory the last frame freed, and ``calloc`` clears all of it with a
serial ``memset``: 3-4 ms per frame, about a sixth of a 2-thread frame
(docs/performance.md). A buffer taken back instead knows which of its tiles the last frame
wrote (those with a triangle); the tile kernel clears those, in parallel and while the tile
is in the cache, and leaves the others, still zero, alone.

That is exact only if nothing else wrote to the buffer, so only a frame whose colour is
read-only to its user (one with an 8-bit image written beside it, Frame.image8) lends its
buffer: the user's array views a ``_Lease`` that exposes the memory read-only, and numpy
refuses to make such an array, or any view of it, writable. When the last view is gone,
the lease is, and its buffer comes back here with the tiles it wrote.

A freed colour also did glibc a service: freeing a large block it had mapped raises its
threshold for mapping blocks to that size, and its threshold for giving the top of the
heap back to the kernel to twice that. Without it, the frame's other arrays (its depth,
its 8-bit image, the vertex stage's) went back to the kernel at the end of each frame and
were page-faulted in again in the next (perf: 5 % of a bunny frame in clearing pages).
So the first fresh buffer frees a block of the same size once (``_raise_thresholds``).
"""

from __future__ import annotations

import weakref
from collections import deque

import numpy as np

__all__ = ["Recycled", "lend", "take"]

KEPT = 2                    # buffers kept: a loop of frames needs one, two such loops two
LARGEST_THRESHOLD = (32 << 20) - (8 << 10)      # under glibc's cap on its mapping threshold (32 MiB)


class Recycled:
    """A colour buffer for a frame: ``array`` (H, W, 4) float32, writable, and ``stale``
    (tiles,) bool, the tiles that hold an earlier frame's pixels (zero elsewhere)."""

    __slots__ = ("array", "stale")

    def __init__(self, array: np.ndarray, stale: np.ndarray):
        self.array, self.stale = array, stale


class _Lease:
    """What a frame's read-only colour views: the buffer's memory, exposed read-only."""

    __slots__ = ("__array_interface__", "__weakref__")


_free: deque = deque(maxlen=KEPT)       # Recycled; append and pop are atomic (threads, finalizers)


def take(shape: tuple, tiles: int) -> Recycled:
    """A zeroed-where-not-stale colour buffer of ``shape`` for a frame of ``tiles`` tiles:
    one handed back with that shape (the latest first; the others are put back, so that
    frames of two sizes in turn, a view and its thumbnails, each find theirs), else a
    fresh one (all zero)."""
    for _ in range(KEPT):
        try:
            kept = _free.pop()
        except IndexError:
            break
        if kept.array.shape == shape and len(kept.stale) == tiles:
            return kept
        _free.appendleft(kept)
    return _fresh(shape, tiles)


def _fresh(shape: tuple, tiles: int) -> Recycled:
    """A new colour buffer, all zero (no stale tile)."""
    fresh = Recycled(np.zeros(shape, np.float32), np.zeros(tiles, bool))
    _raise_thresholds(fresh.array.nbytes)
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


def lend(buffer: Recycled, written: np.ndarray) -> np.ndarray:
    """The frame's colour: a read-only view of ``buffer.array``, which comes back to
    ``take`` with ``written`` (tiles,) bool as its stale tiles once no view of it is left."""
    lease = _Lease()
    interface = dict(buffer.array.__array_interface__)
    interface["data"] = (interface["data"][0], True)
    lease.__array_interface__ = interface
    view = np.asarray(lease)
    weakref.finalize(lease, _free.append, Recycled(buffer.array, written)).atexit = False
    return view
