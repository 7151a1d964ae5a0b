"""numba's on-disk cache, made to notice every kernel source.

numba keys a cached kernel on its own file only: a kernel that inlines a function of
another file (the shading kernels inline texture sampling) keeps running the old code
after that other file changes, until its own file changes too (numba issue #1833). Here
every kernel is keyed on the contents of all the files of this folder, so any edit
recompiles them all: a developer never measures or tests stale code. An installed
release does not change, so its cache is unaffected.

This uses numba's cache-locator classes (``numba.core.caching``), the mechanism numba
itself offers for choosing where and how kernels are cached; if a numba release renames
them, kernels are cached as numba does by default.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

FOLDER = Path(__file__).resolve().parent
INSTALLED = False                   # install() has put the kernel locators in place


def sources_digest(folder: Path = FOLDER) -> str:
    """SHA-256 of the names and contents of the ``.py`` files of ``folder``."""
    digest = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def install() -> bool:
    """Puts the kernel locators first in numba's list (once); whether they are in use."""
    global INSTALLED
    if INSTALLED:
        return True
    try:
        from numba.core import caching
        bases = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator)
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl    # the name before numba 0.60
        impl._locator_classes                       # noqa: B018
    except (ImportError, AttributeError):
        return False
    stamp = ("ombrage.kernels", sources_digest())

    def kernel_locator(base):
        class KernelLocator(base):
            def get_source_stamp(self):
                return stamp

            @classmethod
            def from_function(cls, py_func, py_file):
                if Path(py_file).resolve().parent != FOLDER:
                    return None
                return super().from_function(py_func, py_file)

        KernelLocator.__name__ = KernelLocator.__qualname__ = f"Kernel{base.__name__}"
        return KernelLocator

    ours = [kernel_locator(base) for base in bases]
    impl._locator_classes = ours + list(impl._locator_classes)
    INSTALLED = True
    return True

