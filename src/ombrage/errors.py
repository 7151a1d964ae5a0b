"""The one exception family of ombrage: every bad input becomes one of these.

Each error knows the file it is about, where in that file, and what is wrong, so the
command line can print exactly one line ``error: FILE: WHERE: WHAT``.
"""

from __future__ import annotations

import reprlib

__all__ = ["OmbrageError", "SceneError", "MeshError", "ImageError", "cut"]

MAX_VALUE_CHARS = 80        # a value quoted in a message is cut to this many characters
_REPR = reprlib.Repr()               # repr that never builds a long string (a 10**6-item list)
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 4
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = MAX_VALUE_CHARS


def cut(value, limit: int = MAX_VALUE_CHARS) -> str:
    """``value`` (a str as it is, anything else as its repr) cut to ``limit`` characters,
    the last one an ellipsis: a value quoted in a message stays short whatever its size."""
    text = value if isinstance(value, str) else _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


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
