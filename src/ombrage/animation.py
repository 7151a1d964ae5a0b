"""Animation: a scene file's ``[animation]`` table, and frame k as a still ``Scene``.

```toml
[animation]
frames = 120                 # frames 0 to 119
fps = 30.0                   # for videos and GIFs only

[[animation.tracks]]
key = "objects[0].material.shininess"   # any numeric or vector key (ombrage.keys)
frames = [0, 119]                        # key frames, increasing
values = [1.0, 128.0]                    # one value per key frame
interpolation = "linear"                 # "linear" | "step" | "smooth" (ease in and out)

[animation.orbit]                        # optional: a turntable
degrees = 360.0                          # the camera turns about its target, about its up vector
```

Frame k is the still scene of the file (the scene without its ``[animation]``) with every
tracked key set to its value at k, through ``ombrage.keys.set_value`` (validated as the
scene file is), then the orbit applied: the camera's position turned about the axis
through its target along its up vector, by ``degrees * k / frames`` (right-hand rule), so
that a 360-degree orbit loops without repeating a frame. Before its first key frame a
track holds its first value, after its last its last one. Between two key frames a and b,
``t = (k - a) / (b - a)``; linear gives ``(1 - t) va + t vb``, smooth the same with
``t`` replaced by ``t^2 (3 - 2t)`` (zero slope at both key frames), step ``va``; vectors
component by component; a key that holds an integer (``render.width``, a primitive's
``segments``) takes the nearest integer (halves up). A value is exactly its key frame's
value at the key frame and never leaves the interval of the two values around it.

This module is pure: no file is read or written here (``load`` reads the scene file
through ``ombrage.io.scene_file``). ``changes_at(k)`` is what makes frame k from the still
scene, as (key path, value) pairs: what the jobs ship to a Dask worker and what the
digest of a frame is made of.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from . import keys
from .errors import SceneError, cut
from .scene import Scene

__all__ = ["Animation", "Track", "Orbit", "INTERPOLATIONS", "MAX_FRAMES", "from_table", "load", "interpolate",
           "render_frames"]

INTERPOLATIONS = ("linear", "step", "smooth")
MAX_FRAMES = 1_000_000          # 9 hours at 30 fps: beyond, a typo
MAX_FPS = 1000.0
ANIMATION_KEYS = {"frames": int, "fps": float, "tracks": list, "orbit": dict}
TRACK_KEYS = {"key": str, "frames": list, "values": list, "interpolation": str}
ORBIT_KEYS = {"degrees": float}


@dataclass(frozen=True)
class Track:
    """One animated key: its path, key frames (increasing ints), one value per key frame
    (numbers, or tuples of numbers of one length), the interpolation, and whether the
    key holds integers (values rounded to the nearest)."""

    key: str
    frames: tuple
    values: tuple
    interpolation: str = "linear"
    integer: bool = False

    def value_at(self, k: int):
        """The track's value at frame k: a Python int, float or list of floats."""
        value = interpolate(self.frames, self.values, k, self.interpolation)
        if self.integer:
            return [math.floor(v + 0.5) for v in value] if isinstance(value, list) else math.floor(value + 0.5)
        return value


@dataclass(frozen=True)
class Orbit:
    """A turntable: the camera turns by ``degrees`` about its target over all frames."""

    degrees: float = 360.0


@dataclass
class Animation:
    """A still scene and how it changes: ``frames`` frames (0 to frames - 1) at ``fps``."""

    scene: Scene
    frames: int
    fps: float = 30.0
    tracks: tuple = ()
    orbit: Orbit | None = None
    source: str = field(default="", compare=False)

    def changes_at(self, k: int) -> list:
        """[(key path, value)]: what frame k sets on the still scene, in order (the tracks,
        then the camera's position for the orbit)."""
        self._check_frame(k)
        changes = [(track.key, track.value_at(k)) for track in self.tracks]
        if self.orbit is not None and self.orbit.degrees * k != 0:
            camera = [(path, value) for path, value in changes if path.startswith("camera")]
            moved = _apply(self.scene, camera, self.source, k) if camera else self.scene
            angle = self.orbit.degrees * k / self.frames
            changes.append(("camera.position", orbit_position(moved.camera, angle)))
        return changes

    def scene_at(self, k: int) -> Scene:
        """Frame k's still scene (a new Scene; the animation's scene is not changed)."""
        return _apply(self.scene, self.changes_at(k), self.source, k)

    def scenes(self, start: int = 0, stop: int | None = None) -> Iterator[tuple[int, Scene]]:
        """(k, frame k's scene) for k in [start, stop) (default: every frame)."""
        stop = self.frames if stop is None else stop
        for k in range(start, stop):
            yield k, self.scene_at(k)

    def _check_frame(self, k) -> None:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < self.frames:
            raise SceneError(f"no frame {cut(k)}: the animation has {self.frames} (0 to {self.frames - 1})",
                             self.source, "animation.frames")


def render_frames(animation: Animation, start: int = 0, stop: int | None = None, **overrides):
    """(k, Frame) for k in [start, stop): each frame rendered in this process (all cores);
    ``overrides`` as ``render``'s (width=, threads=, ...)."""
    from .renderer import render

    for k, scene in animation.scenes(start, stop):
        yield k, render(scene, **overrides)


def _apply(scene: Scene, changes, source: str, k: int) -> Scene:
    """A copy of ``scene`` with each (path, value) set; SceneError naming frame k."""
    out = keys.snapshot(scene)
    for path, value in changes:
        try:
            keys.set_value(out, path, value)
        except SceneError as error:
            raise SceneError(error.what, error.file or source, f"frame {k}: {error.where or path}") from None
    return out


def orbit_position(camera, degrees: float) -> list:
    """The camera's position turned by ``degrees`` about the axis through its target
    along its up vector (right-hand rule; Rodrigues' formula, float64)."""
    target = np.asarray(camera.target, np.float64)
    v = np.asarray(camera.position, np.float64) - target
    u = np.asarray(camera.up, np.float64)
    u = u / np.linalg.norm(u)
    theta = math.radians(degrees)
    turned = v * math.cos(theta) + np.cross(u, v) * math.sin(theta) + u * np.dot(u, v) * (1.0 - math.cos(theta))
    return [float(x) for x in turned + target]


def interpolate(frames, values, k, interpolation: str = "linear"):
    """The value at frame k of key ``values`` at key ``frames`` (see the module's doc)."""
    if k <= frames[0]:
        return _plain(values[0])
    if k >= frames[-1]:
        return _plain(values[-1])
    i = int(np.searchsorted(frames, k, side="right")) - 1          # frames[i] <= k < frames[i + 1]
    a, b = values[i], values[i + 1]
    if interpolation == "step" or k == frames[i]:
        return _plain(a)
    t = (k - frames[i]) / (frames[i + 1] - frames[i])
    if interpolation == "smooth":
        t = t * t * (3.0 - 2.0 * t)
    if isinstance(a, tuple):
        return [_between(x, y, t) for x, y in zip(a, b)]
    return _between(a, b, t)


def _between(a: float, b: float, t: float) -> float:
    """(1 - t) a + t b, exact at t = 0 and 1, never outside [min(a, b), max(a, b)]."""
    return float(min(max((1.0 - t) * a + t * b, min(a, b)), max(a, b)))


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


# --- the [animation] table --------------------------------------------------------------

def load(path, *, confine=None) -> Animation:
    """The animation of a scene file (its ``[animation]`` table; a file without one is an
    animation of one frame). Validated as ``load_scene`` validates the file."""
    from .io.scene_file import read_scene

    scene, animation = read_scene(path, confine=confine)
    return animation if animation is not None else Animation(scene, 1, source=scene.source)


def from_table(scene: Scene, table, file: str = "") -> Animation:
    """The ``[animation]`` table of a scene file, checked against ``scene`` (the still
    scene): unknown keys, types, frames out of range, key paths the scene lacks, values
    its keys refuse; SceneError naming the key (``animation.tracks[1].frames[0]``)."""
    from .io.scene_file import _Where

    w = _Where(file)
    values = w.table("animation", table, ANIMATION_KEYS)
    if "frames" not in values:
        w.fail("animation", "missing key 'frames': how many frames the animation has (e.g. frames = 120)")
    frames = values["frames"]
    if not 1 <= frames <= MAX_FRAMES:
        w.fail("animation.frames", f"must be an integer in [1, {MAX_FRAMES}], got {frames}")
    fps = values.get("fps", 30.0)
    if not 0 < fps <= MAX_FPS:
        w.fail("animation.fps", f"must be > 0 and at most {MAX_FPS:g}, got {fps:g}")
    tracks = tuple(_track(w, scene, f"animation.tracks[{i}]", item, frames)
                   for i, item in enumerate(values.get("tracks", [])))
    _check_overlaps(w, tracks)
    orbit = None
    if "orbit" in values:
        orbit = Orbit(**w.table("animation.orbit", values["orbit"], ORBIT_KEYS))
    return Animation(scene, frames, fps, tracks, orbit, source=file or scene.source)


def _track(w, scene: Scene, where: str, item, frames: int) -> Track:
    from .io.scene_file import _close

    values = w.table(where, item, TRACK_KEYS)
    for key in ("key", "frames", "values"):
        if key not in values:
            w.fail(where, f"missing key {key!r}: a track needs key, frames and values")
    path = values["key"]
    try:
        current = keys.get_value(scene, path)
    except SceneError as error:
        w.fail(f"{where}.key", f"{cut(path)!r}: {error.what}")
    if isinstance(current, (bool, str, dict)) or (isinstance(current, list) and not all(_is_number(c)
                                                                                      for c in current)):
        w.fail(f"{where}.key", f"{cut(path)!r} holds {_kind(current)}: tracks animate numbers and vectors only")
    integer = isinstance(current, int)
    key_frames = _key_frames(w, where, values["frames"], frames)
    key_values = _key_values(w, where, values["values"], len(key_frames), int if integer else float)
    interpolation = values.get("interpolation", "linear")
    if interpolation not in INTERPOLATIONS:
        near = _close(interpolation, INTERPOLATIONS)
        hint = f"; did you mean {near!r}?" if near else ""
        w.fail(f"{where}.interpolation", f"must be one of {', '.join(map(repr, INTERPOLATIONS))}, "
                                         f"got {cut(interpolation)!r}{hint}")
    track = Track(path, key_frames, key_values, interpolation, integer)
    for j, value in enumerate(key_values):            # each key frame's value, as the key checks it
        try:
            keys.set_value(keys.snapshot(scene), path, _plain(value))
        except SceneError as error:
            w.fail(f"{where}.values[{j}]", f"{cut(path)}: {error.what}")
    return track


def _key_frames(w, where: str, items, frames: int) -> tuple:
    if not items:
        w.fail(f"{where}.frames", "must list at least one key frame")
    out = []
    for j, item in enumerate(items):
        k = w.convert(f"{where}.frames[{j}]", item, int)
        if not 0 <= k < frames:
            w.fail(f"{where}.frames[{j}]", f"{k} is not a frame of the animation (frames = {frames}: "
                                           f"0 to {frames - 1})")
        if out and k <= out[-1]:
            w.fail(f"{where}.frames[{j}]", f"key frames must increase: {k} comes after {out[-1]}")
        out.append(k)
    return tuple(out)


def _key_values(w, where: str, items, count: int, kind) -> tuple:
    if len(items) != count:
        w.fail(f"{where}.values", f"expected one value per key frame ({count}), got {len(items)}")
    out = []
    for j, item in enumerate(items):
        here = f"{where}.values[{j}]"
        if isinstance(item, list):
            if not item:
                w.fail(here, "expected a number or a vector of numbers, got an empty array")
            value = tuple(w.convert(f"{here}[{c}]", v, kind) for c, v in enumerate(item))
        else:
            value = w.convert(here, item, kind)
        if out and _shape(value) != _shape(out[0]):
            w.fail(here, f"expected {_shape_text(out[0])} like values[0], got {_shape_text(value)}")
        out.append(value)
    return tuple(out)


def _check_overlaps(w, tracks) -> None:
    """Two tracks may not set the same key, nor a key and a part of it."""
    for i, track in enumerate(tracks):
        parts = keys.parse(track.key)
        for j, other in enumerate(tracks[:i]):
            theirs = keys.parse(other.key)
            n = min(len(parts), len(theirs))
            if parts[:n] == theirs[:n]:
                w.fail(f"animation.tracks[{i}].key", f"{track.key!r} is already animated by animation.tracks[{j}] "
                                                     f"({other.key!r}): one track per key")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _shape(value):
    return len(value) if isinstance(value, tuple) else None


def _shape_text(value) -> str:
    return f"a vector of {len(value)}" if isinstance(value, tuple) else "a number"


def _kind(value) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return f"the string {cut(value)!r}"
    if isinstance(value, dict):
        return "a table"
    return "an array that is not all numbers"
