"""Rendering one task to the bytes of its file, here or on a worker.

``image_bytes`` is what both do: the frame's scene (the still scene with the task's
changes), rendered, encoded as ``ombrage render`` writes it (an 8-bit PNG in memory; other
formats written by ``Frame.save`` to a scratch file and read back).
A worker first rebuilds the still scene from its ``Bundle`` (``WorkerScenes``): the files
laid out in a private temporary folder as they are on the client, the scene file loaded
from there (confined to it: a worker reads nothing else), the folder removed; the loaded
scenes are kept (a few, the latest used), so an animation's mesh is parsed once per worker.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import threading
import warnings
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ..errors import OmbrageError, SceneError
from .tasks import Bundle, Output, Task, apply_changes, label_error

__all__ = ["image_bytes", "WorkerScenes", "SCENES_KEPT"]

SCENES_KEPT = 8          # still scenes a worker keeps loaded (an animation needs one)


def image_bytes(scene, task: Task, output: Output, threads: int | None = None, scratch: str | None = None) -> bytes:
    """The bytes of the task's file: ``scene`` with the task's changes, rendered and
    written as ``ombrage render`` writes it. OmbrageError named with the task's label."""
    from ..renderer import render

    try:
        frame = render(apply_changes(scene, task.changes, task.label), threads=threads)
    except OmbrageError as error:
        if task.label and error.where.startswith(f"{task.label}:"):
            raise
        raise label_error(error, task.label, scene.source) from None
    _zero_non_finite(frame, task)
    if output.suffix == ".png" and output.bits == 8:
        return _png8(frame, output.alpha)
    folder = tempfile.mkdtemp(prefix="ombrage-frame-", dir=scratch)
    try:
        path = Path(folder) / f"frame{output.suffix}"
        frame.save(path, bits=output.bits, alpha=output.alpha)
        return path.read_bytes()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _png8(frame, alpha: bool) -> bytes:
    """The bytes ``Frame.save`` writes to an 8-bit PNG (io/images.write_image: the same
    ``to_bytes``, the same Pillow call), made in memory: no scratch file to write and sync
    (tests/test_animation.py and test_jobs.py compare them with ``ombrage render``'s)."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(frame.image(alpha=alpha)).save(buffer, format="PNG")
    return buffer.getvalue()


def _zero_non_finite(frame, task: Task) -> None:
    """As ``ombrage render``: a non-finite pixel is a bug, reported, and written as 0."""
    bad = ~np.isfinite(frame.color)
    if bad.any():
        warnings.warn(f"{task.name}: {int(bad.any(axis=-1).sum())} colour pixels were not finite (a bug in "
                      "ombrage): written as 0", UserWarning)
        frame.color = frame.color.copy()      # the renderer's colour is read-only (Frame.image8)
        frame.color[bad] = 0.0


class WorkerScenes:
    """A worker's still scenes, rebuilt from bundles and kept (``SCENES_KEPT``); one render
    at a time (each uses all the cores it is given)."""

    def __init__(self) -> None:
        self.folder = tempfile.mkdtemp(prefix="ombrage-worker-")
        self.scenes: OrderedDict = OrderedDict()
        self.lock = threading.Lock()

    def close(self) -> None:
        self.scenes.clear()
        shutil.rmtree(self.folder, ignore_errors=True)

    def render(self, bundle: Bundle, blobs: dict, task: Task, output: Output, threads: int | None) -> bytes:
        with self.lock:
            scene = self.scene(bundle, blobs)
            try:
                return image_bytes(scene, task, output, threads, scratch=self.folder)
            except OmbrageError as error:
                raise _client_names(error, bundle, scene.source, self._place(bundle)) from None

    def scene(self, bundle: Bundle, blobs: dict):
        if bundle.digest in self.scenes:
            self.scenes.move_to_end(bundle.digest)
            return self.scenes[bundle.digest]
        place = self._place(bundle)
        try:
            scene = self._load(bundle, blobs, place)
        finally:
            shutil.rmtree(place, ignore_errors=True)
        self.scenes[bundle.digest] = scene
        while len(self.scenes) > SCENES_KEPT:
            self.scenes.popitem(last=False)
        return scene

    def _place(self, bundle: Bundle) -> str:
        return os.path.join(self.folder, bundle.digest[:24])

    def _load(self, bundle: Bundle, blobs: dict, place: str):
        from ..io.scene_file import load_scene

        os.makedirs(place, exist_ok=True)
        for rel, digest in bundle.files:
            if os.path.isabs(rel) or ".." in Path(rel).parts:
                raise SceneError(f"a file of the bundle is outside its folder: {rel}", bundle.source)
            path = Path(place) / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(blobs[digest])
        fd, scene_file = tempfile.mkstemp(prefix=".scene-", suffix=".toml", dir=place)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(bundle.text)
        try:
            with warnings.catch_warnings():        # the client has shown them when it loaded the scene
                warnings.simplefilter("ignore")
                scene = load_scene(scene_file, confine=place)
        except OmbrageError as error:
            raise _client_names(error, bundle, scene_file, place) from None
        read = {Path(os.path.relpath(f.path, os.path.realpath(place))).as_posix() for f in scene.inputs
                if f.kind != "scene file"}
        missing = sorted({rel for rel, _ in bundle.files} - read) or sorted(read - {rel for rel, _ in bundle.files})
        if missing:
            raise SceneError(f"cannot be rendered on a worker: {os.path.join(bundle.root, missing[0])} is not "
                             "read there as it is here (a file named by an absolute path or through a link, "
                             "inside a mesh file?)", bundle.source)
        return scene


def _client_names(error: OmbrageError, bundle: Bundle, scene_file: str, place: str) -> OmbrageError:
    """The error with the worker's paths replaced by the client's."""
    def client(text: str) -> str:
        text = text.replace(str(scene_file), bundle.source)
        for folder in {place, os.path.realpath(place)}:
            text = text.replace(folder, bundle.root)
        return text

    return type(error)(client(error.what), client(error.file), client(error.where))
