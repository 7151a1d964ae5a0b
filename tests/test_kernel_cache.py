"""The numba cache of every kernel is keyed on all kernel sources (kernels/_cache.py)."""

import importlib
import os
import pickle
import pkgutil
import shutil

import ombrage.kernels
from ombrage.kernels import _cache


def _kernels():
    for info in pkgutil.iter_modules(ombrage.kernels.__path__):
        module = importlib.import_module(f"ombrage.kernels.{info.name}")
        for obj in vars(module).values():
            if getattr(obj, "__module__", None) == module.__name__ and getattr(obj, "_cache", None) is not None:
                yield obj


def test_every_cached_kernel_uses_the_folder_stamp():
    assert _cache.INSTALLED
    kernels = [k for k in _kernels() if type(k._cache).__name__ != "NullCache"]
    assert len(kernels) > 20
    for kernel in kernels:
        locator = kernel._cache._impl.locator
        assert type(locator).__name__.startswith("Kernel"), kernel
        assert locator.get_source_stamp() == ("ombrage.kernels", _cache.sources_digest())


def test_the_stamp_changes_with_any_kernel_file(tmp_path):
    copy = tmp_path / "kernels"
    shutil.copytree(_cache.FOLDER, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _cache.sources_digest(copy)
    assert before == _cache.sources_digest()
    texture = copy / "texture.py"                   # inlined into the shading kernels
    texture.write_text(texture.read_text() + "\n# an edit\n")
    assert _cache.sources_digest(copy) != before



def test_each_version_of_the_sources_has_a_cache_folder_of_its_own():
    # numba unpickles a cache index before it compares its stamp: an index written by other
    # sources (an upgrade in place, another checkout) that names a class these lack crashed
    # the first render instead of recompiling. Each version now caches in its own folder,
    # and an index of other sources beside it is never read.
    kernel = next(k for k in _kernels() if type(k._cache).__name__ != "NullCache")
    folder = kernel._cache._impl.locator.get_cache_path()
    assert os.path.basename(folder) == f"ombrage-{_cache.sources_digest()[:16]}"
    index = kernel._cache._cache_file._index_path
    assert os.path.dirname(index) == folder
    stale = os.path.join(os.path.dirname(folder), os.path.basename(index))
    missing_class = pickle.dumps(("stamp", {"signature": pickle.PickleBuffer})).replace(b"PickleBuffer", b"NoSuchClass0")
    try:
        with open(stale, "wb") as f:
            pickle.dump(kernel._cache._cache_file._version, f)
            f.write(missing_class)
        kernel._cache._cache_file._load_index()             # raised AttributeError when it was read
    finally:
        os.remove(stale)
