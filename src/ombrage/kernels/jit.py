"""How ombrage compiles its kernels with numba: three decorators, used by every kernel file.

``@kernel``   a kernel the pipeline calls, ``kernel(lo, hi, ...)`` over a range of rows,
              tiles or items. Compiled without the GIL, so that pipeline/parallel.py runs
              it on several Python threads over disjoint ranges (no races, and the result
              does not depend on the thread count).
``@helper``   a function the kernels call; LLVM inlines the small ones into their callers.
``@inline``   a helper inlined into its callers by numba itself, before typing: for the few
              that must be specialised at each call site, or that LLVM does not inline and
              are called per pixel. Use it sparingly: numba copies the helper's whole IR at
              every call site, so deep nests of them make compilation slow.
``@allocating`` a function that allocates arrays (np.empty and the like).

All compile with ``cache=True`` (kernels/_cache.py: compiled once per machine) and
numpy's error model (a division by zero gives inf or NaN, never an exception: the kernels
guard what they divide by).

Kernels and helpers run without numba's reference counting of arrays (the private numba
option ``_nrt=False``; numba's own targets use it). A kernel only reads and writes arrays
its caller owns for the whole call, so counting references buys nothing, and it costs:
numba counts a reference each time an array is taken out of a bundle (kernels/bundles.py)
into a name that lives across a branch, two atomic operations that both threads contend
for, per pixel (docs/performance.md). Such functions cannot allocate:
the few that must (a tile's scratch buffers, the binning lists) are ``@allocating`` and
hand what they allocate to a kernel. Without the option (a numba that lacks it), the
kernels are compiled with reference counting: the same images, slower.
"""

from __future__ import annotations

from numba import njit
from numba.core.options import DefaultOptions

__all__ = ["kernel", "helper", "inline", "allocating"]

_NO_REFCOUNT = {"_nrt": False} if hasattr(DefaultOptions, "_nrt") else {}
_COMMON = dict(cache=True, error_model="numpy")


def kernel(fn):
    """A kernel run by pipeline/parallel.py: nogil, no reference counting."""
    return njit(**_COMMON, nogil=True, **_NO_REFCOUNT)(fn)


def helper(fn):
    """A function the kernels call, compiled apart (LLVM may inline it): no reference counting."""
    return njit(**_COMMON, **_NO_REFCOUNT)(fn)


def inline(fn):
    """A helper inlined at numba's IR level into each caller."""
    return njit(**_COMMON, inline="always", **_NO_REFCOUNT)(fn)


def allocating(fn):
    """A function that allocates arrays (so with numba's reference counting), nogil."""
    return njit(**_COMMON, nogil=True)(fn)
