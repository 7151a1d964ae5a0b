"""Running a kernel over disjoint ranges on several threads.

The kernels loop over a range [lo, hi) with no ``prange`` (numba's parallel loops
triple their compile time) and are compiled without the GIL (kernels/jit.py): Python
threads run them side by side on disjoint rows or tiles, so there is no race and the
result does not depend on the thread count. The thread count is numba's
(``numba.set_num_threads``).

The calling thread and threads - 1 helpers take the chunks in turn from a shared
counter; the helpers are started once per process and thread count and kept, because
starting threads, or handing each chunk over as a task, costs more than many a kernel
(docs/performance.md); a forked child starts its own.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor, wait

import numba
import numpy as np

__all__ = ["chunk_count", "dealt", "parallel_for"]

CHUNKS_PER_THREAD = 8          # small enough chunks that uneven rows still balance

_lock = threading.Lock()
_pools: dict = {}              # (pid, threads) -> ThreadPoolExecutor


def _pool(threads: int) -> ThreadPoolExecutor:
    key = (os.getpid(), threads)
    with _lock:
        pool = _pools.get(key)
        if pool is None:
            for stale in [k for k in _pools if k[0] != key[0]]:
                del _pools[stale]          # a parent's pool: its threads do not exist in this process
            pool = _pools[key] = ThreadPoolExecutor(threads, thread_name_prefix="ombrage")
        return pool


def chunk_count(n: int, grain: int = 1) -> int:
    """How many chunks ``parallel_for`` cuts range(n) into (1: it runs on the calling thread)."""
    threads = numba.get_num_threads()
    chunks = min(n // max(grain, 1), threads * CHUNKS_PER_THREAD)
    return 1 if threads <= 1 or chunks < 2 else chunks


def dealt(order: np.ndarray) -> np.ndarray:
    """``order`` (most work first) dealt into parallel_for's chunks like cards: chunk c gets
    order[c], order[c + chunks], ... So every chunk has its share of the heavy items and
    of the light ones; cut in order, the first chunk held half the triangles of a frame,
    and the thread that took it finished last (docs/performance.md)."""
    chunks = chunk_count(len(order))
    # the hands are as long as parallel_for's chunks, give or take one item: laid end to
    # end, each chunk holds about one hand
    return order if chunks == 1 else np.concatenate([order[c::chunks] for c in range(chunks)])


def parallel_for(kernel, n: int, *args, grain: int = 1) -> None:
    """Calls ``kernel(lo, hi, *args)`` over chunks [lo, hi) covering range(n), of at least
    ``grain`` items each (a light kernel runs on the calling thread when n < 2 grain:
    handing it to the threads would cost more)."""
    threads, chunks = numba.get_num_threads(), chunk_count(n, grain)
    if chunks == 1:
        kernel(0, n, *args)
        return
    bounds = [n * c // chunks for c in range(chunks + 1)]
    todo = iter(range(chunks))          # next() on it is atomic (it holds the GIL)

    def work():
        for c in iter(lambda: next(todo, None), None):
            kernel(bounds[c], bounds[c + 1], *args)

    helpers = [_pool(threads - 1).submit(work) for _ in range(threads - 1)]
    try:
        work()                          # the calling thread takes chunks too
    finally:
        wait(helpers)                   # never return while a helper still writes
    for future in helpers:
        future.result()
