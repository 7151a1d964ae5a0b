"""A job's images in a folder: each written atomically as it finishes, and resumable.

The folder's manifest (``.ombrage-manifest.jsonl``, one JSON line per image written:
file name, the task's digest, the SHA-256 of the file's bytes) says what made each file.
An image is written as: its bytes to a temporary file in the folder (flushed to disk), its
line appended to the manifest (flushed), then renamed onto its name. So after any
interruption each file is either absent, or whole and listed; a later run keeps a file
whose bytes and task digest match a line, renders it again if only its digest differs
(the scene changed), and never overwrites a file that no line lists (it is not ours: the
run stops with an error before rendering anything). A lock on the manifest keeps two
runs from writing into one folder at once.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import tempfile
import threading
from pathlib import Path

from ..errors import ImageError, SceneError
from ..io.images import _file_mode

__all__ = ["FolderWriter", "MANIFEST"]

MANIFEST = ".ombrage-manifest.jsonl"


class FolderWriter:
    """Writes images into ``folder`` (made if missing; its parent must exist). Use as a
    context manager; ``pending(tasks)`` gives the tasks whose image is missing or stale,
    ``write(task, data)`` writes one image. ``protect``: paths never to overwrite (the
    job's inputs)."""

    def __init__(self, folder, protect=()) -> None:
        self.folder = Path(folder)
        self.protect = [Path(p) for p in protect]
        self.entries: dict[str, dict[str, str]] = {}      # file -> {image sha256: task digest}
        self._log = None
        self.kept = 0               # files already there and right (pending)
        self.written = 0            # files written since

    def __enter__(self) -> "FolderWriter":
        folder = self.folder
        if folder.exists() and not folder.is_dir():
            raise SceneError("exists and is not a folder", str(folder))
        if not folder.exists():
            if not folder.parent.is_dir():
                raise SceneError(f"the output folder's parent {str(folder.parent)!r} does not exist", str(folder))
            try:
                folder.mkdir()
            except OSError as e:
                raise ImageError(f"cannot make the folder: {e.strerror or e}", str(folder)) from None
        path = folder / MANIFEST
        try:
            self._log = open(path, "a+", encoding="utf-8")
        except OSError as e:
            raise ImageError(f"cannot write: {e.strerror or e}", str(path)) from None
        if not _lock(self._log):
            self._log.close()
            raise SceneError("another ombrage command is writing into this folder (its manifest is locked)",
                             str(folder))
        self._log.seek(0)
        for line in self._log.read().splitlines():
            try:
                row = json.loads(line)
                self.entries.setdefault(str(row["file"]), {})[str(row["image"])] = str(row["task"])
            except (ValueError, KeyError, TypeError):
                continue                                  # a line cut short by a crash: its file is not trusted
        return self

    def __exit__(self, *exc) -> None:
        if self._log is not None:
            self._log.close()               # and the lock with it
            self._log = None

    def pending(self, tasks) -> list:
        """The tasks to render: those whose file is missing, or ours but made from another
        scene. SceneError if a file is there that the manifest does not list (not ours), or
        if a task would overwrite a protected file. Rewrites the manifest with one line for
        each file of the folder that is there as it was written (this job's or not)."""
        todo, foreign, keep = [], [], {}
        for task in tasks:
            target = self.folder / task.name
            for used in self.protect:
                if _same_file(target, used):
                    raise SceneError(f"refusing to overwrite {used}, an input of the job", str(target))
            if not target.exists():
                todo.append(task)
                continue
            image = _sha256(target)
            made_by = self.entries.get(task.name, {}).get(image)
            if made_by is None:
                foreign.append(target)
                continue
            keep[task.name] = (image, made_by)
            if made_by == task.digest:
                self.kept += 1
            else:
                todo.append(task)
        names = {task.name for task in tasks}
        for name, made in self.entries.items():             # the other files of the folder's manifest
            target = self.folder / name
            if name not in names and "/" not in name and target.is_file():
                image = _sha256(target)
                if image in made:
                    keep[name] = (image, made[image])
        if foreign:
            more = f" (and {len(foreign) - 1} more)" if len(foreign) > 1 else ""
            raise SceneError(f"exists and was not written by ombrage into this folder{more} (its manifest "
                             f"{MANIFEST} does not list it): remove it or choose another folder", str(foreign[0]))
        self._rewrite(keep)
        return todo

    def write(self, task, data: bytes, then=None) -> Path:
        """Writes ``data`` as the task's file: temporary file, manifest line, rename, then
        ``then(task)``; a stop signal (Ctrl-C) that comes meanwhile is raised after them."""
        target = self.folder / task.name
        fd, tmp = _temporary(target)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, _file_mode(target))
            with _signals_deferred():             # the line, the file and the count together, or none
                self._append({"file": task.name, "task": task.digest, "image": hashlib.sha256(data).hexdigest()})
                os.replace(tmp, target)
                self.written += 1
                if then is not None:
                    then(task)
        except BaseException as e:
            Path(tmp).unlink(missing_ok=True)
            if isinstance(e, OSError):
                raise ImageError(f"cannot write: {e.strerror or e}", str(target)) from None
            raise
        _fsync_folder(self.folder)
        return target

    def _append(self, row: dict) -> None:
        self._log.write(json.dumps(row, separators=(",", ":")) + "\n")
        self._log.flush()
        os.fsync(self._log.fileno())

    def _rewrite(self, keep: dict) -> None:
        """The manifest with one line per file that is there and ours (written in place:
        the lock is on this open file)."""
        self._log.seek(0)
        self._log.truncate()
        for name, (image, task) in keep.items():
            self._log.write(json.dumps({"file": name, "task": task, "image": image}, separators=(",", ":")) + "\n")
        self._log.flush()
        os.fsync(self._log.fileno())
        self.entries = {name: {image: task} for name, (image, task) in keep.items()}


def _lock(fh) -> bool:
    try:
        import fcntl
    except ImportError:                        # not POSIX: no lock
        return True
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False


def _temporary(target: Path):
    try:
        return tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    except OSError as e:
        raise ImageError(f"cannot write: {e.strerror or e}", str(target)) from None


def _sha256(path: Path) -> str:
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def _fsync_folder(folder: Path) -> None:
    if os.name != "posix":
        return
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# The signals that stop a program (the command line handles them as Ctrl-C: cli.STOP_SIGNALS)
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGALRM",
                                                        "SIGUSR1", "SIGUSR2", "SIGXCPU") if hasattr(signal, name))


@contextlib.contextmanager
def _signals_deferred():
    """Holds back the stop signals that have a Python handler (Ctrl-C's, the command
    line's) until the block is done, then hands each that came to its handler, in order."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []
    handlers = {}
    for sig in STOP_SIGNALS:
        handler = signal.getsignal(sig)
        if callable(handler):
            handlers[sig] = signal.signal(sig, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(pending):
            handlers[sig](sig, None)
