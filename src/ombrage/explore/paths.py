"""Which files the explorer may read: those under the scene's folder, nothing else.

A value typed in the page (a texture, a mesh) is a path relative to the scene's folder;
``confine`` refuses one that leads out of it (``..``, an absolute path, a link that points
outside). It is what ``keys.set_value`` calls before reading a file (``check_path``);
a loader-level mechanism can take its place here without changing the callers.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import SceneError

__all__ = ["confine", "confiner"]


def confine(folder: Path, path: Path, where: str = "") -> Path:
    """``path`` resolved (links followed), if it lies under ``folder``; else SceneError."""
    root = Path(folder).resolve()
    resolved = (root / path).resolve()
    if resolved != root and root not in resolved.parents:
        raise SceneError(f"{str(path)!r} is outside the scene's folder ({root}): the explorer reads no file there",
                         where=where)
    return resolved


def confiner(folder: Path):
    """The ``check_path`` callback of keys.set_value for files under ``folder``."""
    def check(path: Path, where: str) -> None:
        confine(folder, path, where)
    return check
