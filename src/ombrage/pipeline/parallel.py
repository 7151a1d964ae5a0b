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

__all__ = ["parallel_for"]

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


def parallel_for(kernel, n: int, *args, grain: int = 1) -> None:
    """Calls ``kernel(lo, hi, *args)`` over chunks [lo, hi) covering range(n), of at least
    ``grain`` items each (a light kernel runs on the calling thread when n < 2 grain:
    handing it to the threads would cost more)."""
    threads = numba.get_num_threads()
    chunks = min(n // max(grain, 1), threads * CHUNKS_PER_THREAD)
    if threads <= 1 or chunks < 2:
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
