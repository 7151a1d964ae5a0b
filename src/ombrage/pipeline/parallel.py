"""Running a kernel over disjoint ranges on several threads.

The big kernels loop over a range [lo, hi) with no ``prange`` (numba's parallel loops
triple their compile time) and are compiled with ``nogil=True``: Python threads run them
side by side on disjoint rows or tiles, so there is no race and the result does not
depend on the thread count. (They keep ``parallel=True``, which without a prange makes
numba warn, but runs them about 8 times faster: it turns their small array
allocations into plain loops.) The thread count is numba's (``numba.set_num_threads``).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba

__all__ = ["parallel_for"]

CHUNKS_PER_THREAD = 8          # small enough chunks that uneven rows still balance


def parallel_for(kernel, n: int, *args, grain: int = 1) -> None:
    """Calls ``kernel(lo, hi, *args)`` over chunks [lo, hi) covering range(n), of at least
    ``grain`` items each (a light kernel runs on the calling thread when n < 2 grain:
    starting the threads would cost more, about a millisecond)."""
    threads = numba.get_num_threads()
    chunks = min(n // max(grain, 1), threads * CHUNKS_PER_THREAD)
    if threads <= 1 or chunks < 2:
        kernel(0, n, *args)
        return
    bounds = [n * c // chunks for c in range(chunks + 1)]
    with ThreadPoolExecutor(threads) as pool:
        for future in [pool.submit(kernel, bounds[c], bounds[c + 1], *args) for c in range(chunks)]:
            future.result()
