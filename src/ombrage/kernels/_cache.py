"""numba's on-disk cache, made to notice every kernel source.

numba keys a cached kernel on its own file only: a kernel that inlines a function of
another file (the shading kernels inline texture sampling) keeps running the old code
after that other file changes, until its own file changes too (numba issue #1833). Here
every kernel is keyed on the contents of all the files of this folder, so any edit
recompiles them all: a developer never measures or tests stale code. Each version of the
sources has a subfolder of its own in the cache (``ombrage-<digest>``): numba reads a
cache's index before it checks its stamp, and an index of other sources can fail to load. An installed
release does not change, so its cache is unaffected.

This uses numba's cache-locator classes (``numba.core.caching``), the mechanism numba
itself offers for choosing where and how kernels are cached; if a numba release renames
them, kernels are cached as numba does by default.

Where: numba's own places first ($NUMBA_CACHE_DIR, then ``__pycache__`` beside the
kernels, then the user's cache folder in $HOME). A read-only install used by a user
without a writable home has none of them, and numba would refuse every kernel ("cannot
cache function ... no locator available"); then the kernels are cached in a private
folder of the system's temporary folder (``ombrage-numba-cache-UID``, mode 0700, owned by
the user: a folder someone else made there is never used), with one warning.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
import warnings
from pathlib import Path

FOLDER = Path(__file__).resolve().parent
INSTALLED = False                   # install() has put the kernel locators in place
FALLBACK = None                     # the temporary cache folder, once one kernel needed it


def fallback_folder() -> Path | None:
    """The private cache folder under the temporary folder (made if needed), or None if
    none can be made safely: it must be a real folder, ours, that nobody else can write."""
    try:
        uid = os.getuid() if hasattr(os, "getuid") else 0
        folder = Path(tempfile.gettempdir()) / f"ombrage-numba-cache-{uid}"
        try:
            folder.mkdir(mode=0o700)
        except FileExistsError:
            pass
        info = os.lstat(folder)
        if (not stat.S_ISDIR(info.st_mode) or (hasattr(os, "getuid") and info.st_uid != uid)
                or info.st_mode & 0o022):
            return None
        return folder
    except (OSError, FileNotFoundError):
        return None


def _fallback_warning(folder: Path) -> None:
    global FALLBACK
    if FALLBACK is None:
        FALLBACK = folder
        warnings.warn(f"numba cannot cache ombrage's kernels beside them nor in your home folder (neither is "
                      f"writable): they are cached in {folder} (set NUMBA_CACHE_DIR to choose)", UserWarning,
                      stacklevel=2)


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
    version = f"ombrage-{stamp[1][:16]}"

    def kernel_locator(base):
        class KernelLocator(base):
            def get_source_stamp(self):
                return stamp

            def get_cache_path(self):
                # a folder per version of the sources: numba unpickles an index before it
                # compares stamps, and an index written by other sources (an upgrade in
                # place, another checkout) can name classes these lack: a crash, not a miss
                return os.path.join(super().get_cache_path(), version)

            @classmethod
            def from_function(cls, py_func, py_file):
                if Path(py_file).resolve().parent != FOLDER:
                    return None
                return super().from_function(py_func, py_file)

        KernelLocator.__name__ = KernelLocator.__qualname__ = f"Kernel{base.__name__}"
        return KernelLocator

    class TemporaryCacheLocator(caching.UserProvidedCacheLocator):
        """The last resort: the private folder of ``fallback_folder()``."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(self._folder, self.get_suitable_cache_subpath(py_file))

        @classmethod
        def from_function(cls, py_func, py_file):
            folder = fallback_folder()
            if folder is None or not os.path.exists(py_file):
                return None
            cls._folder = str(folder)
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            _fallback_warning(folder)
            return self

    ours = [kernel_locator(base) for base in (*bases, TemporaryCacheLocator)]
    impl._locator_classes = ours + list(impl._locator_classes)
    INSTALLED = True
    return True

