"""What a job is made of: the still scenes it starts from (``Bundle``: a scene file's text
and the files it reads, as a worker needs them) and its images (``Task``: which scene,
what changes on it, which file it becomes, and the digest that says whether an image
already written is still right).

A task's digest is the SHA-256 of everything its image depends on: the still scene as a
scene file (every key written out, paths relative to the folder of the files it reads),
the SHA-256 of each of those files (meshes, MTL files, textures, glTF buffers), the
changes of the frame (key paths and values), the image format, and ombrage's version.
Not in it: the thread count and where the job runs (the image is the same bit for bit),
nor where the files are (moving a whole project keeps its frames).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OmbrageError, SceneError
from ..scene import Scene

__all__ = ["Output", "Bundle", "Task", "Job", "bundle_of", "animation_job", "scenes_job", "frame_name",
           "apply_changes", "label_error", "ClusterError", "DIGEST_FORMAT"]

DIGEST_FORMAT = 1            # bump when what a digest covers changes: every frame is rendered again


class ClusterError(OmbrageError):
    """A job that the cluster could not run (not the scene's fault), or no Dask to run it."""


@dataclass(frozen=True)
class Output:
    """How each image is written: its format (".png", ".npy", ".exr"), PNG bit depth, alpha."""

    suffix: str = ".png"
    bits: int = 8
    alpha: bool = False


@dataclass(frozen=True)
class Bundle:
    """A still scene as it travels: ``text`` a TOML scene file whose paths are relative to
    ``root``; ``files`` ((relative path, SHA-256), ...) the files it reads; ``source`` and
    ``root`` the client's scene file and folder (for messages); ``digest`` of text and files."""

    text: str
    files: tuple
    root: str
    source: str
    digest: str


@dataclass(frozen=True)
class Task:
    """One image: ``index`` (a frame number, or an input's rank), ``name`` (its file in the
    output folder), ``scene`` (its bundle's digest), ``changes`` ((key path, value), ...) set
    on that scene, ``digest`` (see the module), ``label`` ("frame 12", or "" for a still)."""

    index: int
    name: str
    scene: str
    changes: tuple
    digest: str
    label: str = ""


@dataclass
class Job:
    """Tasks and what they need: bundles by digest, the loaded still scenes by bundle digest
    (what this process renders), the client's path of each file by its SHA-256 (what is
    shipped to workers), and the output format."""

    tasks: list
    bundles: dict
    scenes: dict
    paths: dict
    output: Output = field(default_factory=Output)


def _sha256_file(path: str) -> str:
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _digest(*parts) -> str:
    return hashlib.sha256(json.dumps(parts, separators=(",", ":")).encode()).hexdigest()


def bundle_of(scene: Scene) -> tuple[Bundle, dict]:
    """The scene as a Bundle, and {SHA-256: client path} of the files it reads. SceneError
    if the scene cannot be written as a scene file (a mesh made in Python)."""
    from ..io.scene_writer import scene_toml

    files = sorted({f.path for f in scene.inputs if f.kind != "scene file"})
    root = os.path.commonpath([os.path.dirname(p) for p in files]) if files else \
        os.path.dirname(os.path.abspath(scene.source or "scene.toml"))
    text = scene_toml(scene, relative_to=root)
    digests = {path: _sha256_file(path) for path in files}
    rows = tuple((Path(os.path.relpath(path, root)).as_posix(), digests[path]) for path in files)
    bundle = Bundle(text, rows, root, scene.source, _digest(text, rows))
    return bundle, {digest: path for path, digest in digests.items()}


def frame_name(k: int, frames: int, suffix: str = ".png") -> str:
    """0000.png ...: four digits, or as many as the last frame needs."""
    return f"{k:0{max(4, len(str(frames - 1)))}d}{suffix}"


def _task_digest(bundle: Bundle, changes, output: Output) -> str:
    from .. import __version__

    return _digest(DIGEST_FORMAT, __version__, bundle.digest, [list(c) for c in changes], output.suffix,
                   output.bits, output.alpha)


def animation_job(animation, start: int, stop: int, output: Output = Output()) -> Job:
    """The frames [start, stop) of an ``ombrage.animation.Animation`` as a Job: one bundle
    (the still scene), and frame k's changes (``Animation.changes_at``)."""
    bundle, paths = bundle_of(animation.scene)
    tasks = []
    for k in range(start, stop):
        changes = tuple((path, value) for path, value in animation.changes_at(k))
        tasks.append(Task(k, frame_name(k, animation.frames, output.suffix), bundle.digest, changes,
                          _task_digest(bundle, changes, output), f"frame {k}"))
    return Job(tasks, {bundle.digest: bundle}, {bundle.digest: animation.scene}, paths, output)


def scenes_job(named_scenes, output: Output = Output()) -> Job:
    """A Job of still scenes: [(file name, Scene)] -> one image each, unchanged."""
    tasks, bundles, scenes, paths = [], {}, {}, {}
    for index, (name, scene) in enumerate(named_scenes):
        bundle, files = bundle_of(scene)
        bundles.setdefault(bundle.digest, bundle)
        scenes.setdefault(bundle.digest, scene)
        paths.update(files)
        tasks.append(Task(index, name, bundle.digest, (), _task_digest(bundle, (), output)))
    return Job(tasks, bundles, scenes, paths, output)


def apply_changes(scene: Scene, changes, label: str = "") -> Scene:
    """A copy of ``scene`` with each (key path, value) set (``ombrage.keys.set_value``)."""
    from .. import keys

    out = keys.snapshot(scene)
    for path, value in changes:
        try:
            keys.set_value(out, path, value)
        except SceneError as error:
            raise label_error(error, label, scene.source) from None
    return out


def label_error(error: OmbrageError, label: str, source: str = "") -> OmbrageError:
    """The error with ``label`` ("frame 12") put first in its place, and the scene's file
    named if it names none."""
    where = f"{label}: {error.where}" if label and error.where else (label or error.where)
    return type(error)(error.what, error.file or source, where)
