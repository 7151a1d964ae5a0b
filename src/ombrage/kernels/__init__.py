"""Every numba kernel of ombrage, and nothing else: bundles of plain arrays in (bundles.py),
preallocated arrays out; how they are compiled is jit.py.

Each kernel has a slow pure-Python twin in ``tests/reference.py`` and a parity test.
"""

from ._cache import install as _install_cache

_install_cache()            # before any kernel: every kernel's cache keyed on all kernel sources
