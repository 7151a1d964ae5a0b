"""The files an input names: one policy for every reader (docs/files.md).

Every file ombrage reads (a scene file, a mesh, an MTL file, a texture, a glTF buffer or
image) is opened here, by ``InputFiles.open``: only a regular file is read (a FIFO would
block, a link to /dev/zero would never end, a folder is not data), never more than the
limit of its kind, and a failure is one ``OmbrageError`` naming the file with a reason
that never quotes the file's contents. ``InputFiles.locate`` joins a name to the folder
of the file that names it (relative names, upwards too, and absolute names work) and,
when the ``InputFiles`` is confined to a folder (a server: the explorer), refuses any
file outside that folder once links are resolved. Every file opened is recorded in
``InputFiles.read`` with its kind, so that nothing a scene reads is ever overwritten.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import BinaryIO, NamedTuple

from ..errors import OmbrageError, cut

__all__ = ["InputFiles", "InputFile", "LIMITS"]

# The most bytes read from one file of each kind: beyond, a file is refused before it is
# read. Meshes: 10 million triangles of binary PLY are 250 MB, of OBJ about 1 GB.
LIMITS = {
    "scene file": 64 << 20,
    "mesh file": 4 << 30,
    "material file": 64 << 20,
    "image file": 1 << 30,
    "glTF buffer": 4 << 30,
}


class InputFile(NamedTuple):
    """A file an input was read from: its absolute path (links resolved) and its kind."""

    path: str
    kind: str


def _article(kind: str) -> str:
    return "an" if kind[0] in "aeiou" else "a"


_FILE_TYPES = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
               (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
               (stat.S_ISSOCK, "a socket"))


def not_regular(mode: int, kind: str) -> str | None:
    """The reason a file of ``mode`` (st_mode) cannot be read as a ``kind``, or None."""
    if stat.S_ISREG(mode):
        return None
    name = next((name for test, name in _FILE_TYPES if test(mode)), "not a regular file")
    return f"is {name}, not {_article(kind)} {kind}"


def os_reason(e: OSError) -> str:
    """Why a file could not be opened, in a few words (the errno's text, never a path)."""
    if isinstance(e, FileNotFoundError):
        return "no such file"
    if e.errno == errno.ENAMETOOLONG:
        return "has a name too long for the file system"
    if e.errno == errno.ELOOP:
        return "too many levels of symbolic links"
    return f"cannot read: {e.strerror or type(e).__name__}"


class InputFiles:
    """Opens the files of one input (a scene and what it names) under one policy.

    ``confine``: a folder (None: anywhere). When given, ``locate`` and ``open`` refuse a
    file that does not lie inside it once links are resolved. ``read``: every file opened,
    in order (``InputFile`` rows, no duplicates).
    """

    def __init__(self, confine=None) -> None:
        self.confine = None if confine is None else Path(os.path.realpath(confine))
        self.read: list[InputFile] = []

    def outside(self, path) -> bool:
        """Whether ``path`` (its real path: links resolved) lies outside the confining folder."""
        if self.confine is None:
            return False
        real = Path(os.path.realpath(path))
        return real != self.confine and self.confine not in real.parents

    def locate(self, name, base, error=OmbrageError, file: str = "", where: str = "") -> Path:
        """The path of the file ``name`` that a file in folder ``base`` names: ``base / name``
        (an absolute name stays as it is). Raises ``error`` (naming ``file`` and ``where``,
        the file that names it) when confined and the file is outside the folder."""
        path = Path(base) / name
        if self.outside(path):
            raise error(f"{cut(str(name))} is outside the folder {self.confine} that this scene "
                        "may read from", file, where)
        return path

    def check(self, path, kind: str, error=OmbrageError, file: str = "", where: str = "", noun: str = "") -> None:
        """Raises ``error`` naming ``file`` and ``where`` (the file that names ``path``, and
        the place there) if ``path`` cannot be opened as a ``kind`` (see ``open``): "no such
        mesh file: PATH", "PATH is a named pipe (FIFO), not a mesh file", ... ``noun``: the
        kind as the message says it (default ``kind``)."""
        noun = noun or kind
        if self.outside(path):
            raise error(f"{path} is outside the folder {self.confine} that this scene may read from", file, where)
        try:
            info = os.stat(path)
        except (OSError, ValueError) as e:
            reason = os_reason(e) if isinstance(e, OSError) else "invalid file name"
            raise error(f"no such {noun}: {path}" if reason == "no such file" else f"{path}: {reason}",
                        file, where) from None
        reason = not_regular(info.st_mode, noun) or self._too_large(info.st_size, kind)
        if reason:
            raise error(f"{path} {reason}", file, where)

    @staticmethod
    def _too_large(size: int, kind: str) -> str | None:
        limit = LIMITS.get(kind, LIMITS["mesh file"])
        if size > limit:
            return f"is too large ({_size(size)}; the limit for {_article(kind)} {kind} is {_size(limit)})"
        return None

    def open(self, path, kind: str, error=OmbrageError) -> BinaryIO:
        """``path`` opened for reading in binary, if it is a regular file within the limit of
        its ``kind`` (``LIMITS``); else raises ``error(reason, file=path)``. A FIFO is never
        waited on (it is opened without blocking, then refused)."""
        path = Path(path)
        if self.outside(path):
            raise error(f"is outside the folder {self.confine} that this scene may read from", str(path))
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
        except IsADirectoryError:              # Windows: folders cannot be opened
            raise error(f"is a directory, not {_article(kind)} {kind}", str(path)) from None
        except (OSError, ValueError) as e:      # ValueError: a NUL byte in the name
            raise error(os_reason(e) if isinstance(e, OSError) else "invalid file name", str(path)) from None
        try:
            info = os.fstat(fd)
            reason = not_regular(info.st_mode, kind) or self._too_large(info.st_size, kind)
            if reason is not None:
                raise error(reason, str(path))
            if hasattr(os, "set_blocking"):
                os.set_blocking(fd, True)
            handle = os.fdopen(fd, "rb")
        except BaseException:
            os.close(fd)
            raise
        entry = InputFile(os.path.realpath(path), kind)
        if entry not in self.read:
            self.read.append(entry)
        return handle

    def read_bytes(self, path, kind: str, error=OmbrageError) -> bytes:
        """The whole content of ``path`` (see ``open``); read errors become ``error`` too."""
        with self.open(path, kind, error) as fh:
            try:
                return fh.read()
            except OSError as e:
                raise error(os_reason(e), str(path)) from None


def _size(n: int) -> str:
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift:
            return f"{n / (1 << shift):.1f} {unit}"
    return f"{n} bytes"
