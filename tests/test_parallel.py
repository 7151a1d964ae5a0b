"""pipeline.parallel.parallel_for: every index once, small work on the calling thread,
errors raised, a forked child with threads of its own."""

import multiprocessing
import threading

import numba
import numpy as np
import pytest

from ombrage.pipeline.parallel import parallel_for


def cover(lo, hi, seen, calls):
    calls.append((lo, hi, threading.get_ident()))
    seen[lo:hi] += 1


@pytest.mark.parametrize("n", [0, 1, 2, 17, 1000])
def test_every_index_is_covered_exactly_once(n):
    previous = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:
        for _ in range(3):                              # the kept threads, called again
            seen, calls = np.zeros(n, int), []
            parallel_for(cover, n, seen, calls)
            assert (seen == 1).all()
            assert sorted(c[:2] for c in calls)[0][0] == 0 and max([c[1] for c in calls], default=0) == n
    finally:
        numba.set_num_threads(previous)


def test_small_work_runs_once_on_the_calling_thread():
    seen, calls = np.zeros(500, int), []
    parallel_for(cover, 500, seen, calls, grain=300)
    assert calls == [(0, 500, threading.get_ident())] and (seen == 1).all()


def test_an_error_in_a_chunk_is_raised_after_every_chunk_is_done():
    done = []

    def kernel(lo, hi):
        done.append(lo)
        if lo == 0:
            raise ValueError("chunk 0")

    with pytest.raises(ValueError, match="chunk 0"):
        parallel_for(kernel, 64)
    if numba.get_num_threads() > 1:
        assert len(done) == 16                          # nothing still running after the raise


def _in_child(queue):
    seen, calls = np.zeros(100, int), []
    parallel_for(cover, 100, seen, calls)
    queue.put(int(seen.sum()))


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="no fork here")
def test_a_forked_child_runs_with_threads_of_its_own():
    parallel_for(cover, 100, np.zeros(100, int), [])        # the parent's threads exist
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_in_child, args=(queue,))
    child.start()
    child.join(60)
    if child.exitcode is None:                                 # hung: it waits for threads it has not
        child.kill()
    assert child.exitcode == 0 and queue.get(timeout=5) == 100


@pytest.mark.parametrize("n", [1, 5, 80, 510])
def test_dealt_tiles_give_every_chunk_its_share_of_the_work(n):
    # tiles sorted by work, most first (as pipeline/raster.prepare sorts them): cut in order,
    # the first chunk would hold the heaviest tiles; dealt, every chunk of parallel_for holds
    # about as much work as any other
    from ombrage.pipeline.parallel import chunk_count, dealt
    previous = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    try:
        work = np.sort(np.random.default_rng(n).pareto(1.0, n))[::-1]
        order = np.arange(n)
        out = dealt(order)
        assert sorted(out) == list(order)
        chunks = chunk_count(n)
        bounds = [n * c // chunks for c in range(chunks + 1)]
        loads = [work[out[bounds[c]:bounds[c + 1]]].sum() for c in range(chunks)]
        if chunks > 1:
            assert max(loads) <= work[0] + sum(work) / chunks        # one heavy tile at most above the mean
    finally:
        numba.set_num_threads(previous)
