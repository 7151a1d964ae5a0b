"""The one exception family of ombrage: every bad input becomes one of these.

Each error knows the file it is about, where in that file, and what is wrong, so the
command line can print exactly one line ``error: FILE: WHERE: WHAT``.
"""

from __future__ import annotations

__all__ = ["OmbrageError", "SceneError", "MeshError", "ImageError"]


class OmbrageError(Exception):
    """Bad input. ``file`` and ``where`` may be empty strings when they do not apply."""

    def __init__(self, what: str, file: str = "", where: str = "") -> None:
        self.what = what
        self.file = str(file)
        self.where = where
        super().__init__(self.line())

    def line(self) -> str:
        """The message as ``FILE: WHERE: WHAT`` (parts that are empty are left out)."""
        return ": ".join(part for part in (self.file, self.where, self.what) if part)


class SceneError(OmbrageError):
    """A scene (file or Python object) that cannot be rendered as given."""


class MeshError(OmbrageError):
    """A mesh file that cannot be read, or geometry that is not valid."""


class ImageError(OmbrageError):
    """An image file that cannot be read or written."""
