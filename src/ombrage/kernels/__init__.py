"""Every numba kernel of ombrage, and nothing else: plain arrays in, preallocated arrays out.

Each kernel has a slow pure-Python twin in ``tests/reference.py`` and a parity test.
"""

import warnings as _warnings

from ._cache import install as _install_cache

_install_cache()            # before any kernel: every kernel's cache keyed on all kernel sources

from numba.core.errors import NumbaPerformanceWarning as _NumbaPerformanceWarning

# Our big kernels keep parallel=True without a prange on purpose (pipeline/parallel.py):
# numba's note about it, printed once when they compile, would only confuse users.
_warnings.filterwarnings("ignore", message="The keyword argument 'parallel=True' was specified",
                         category=_NumbaPerformanceWarning)
