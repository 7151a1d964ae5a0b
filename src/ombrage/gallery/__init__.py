"""The course as a gallery: every figure that can be rendered, from scene files."""

from __future__ import annotations

from pathlib import Path

__all__ = ["build_gallery"]


def build_gallery(folder: Path, only=(), width=None, list_only=False) -> None:
    """Renders the figures into ``folder`` with an index.html (being written)."""
    from ..errors import SceneError

    raise SceneError("the figure gallery is not built yet", str(folder))
