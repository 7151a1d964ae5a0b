"""One page's state and what its messages do, apart from the web server (no I/O here
except reading the scene files the page opens, under its folder).

A page holds a live Scene, changed only through ``keys`` (so a bad value changes
nothing), the display, an optional comparison, and a version that every change bumps.
``job(mode)`` takes a snapshot for a render on another thread; ``Job.run`` makes the
frame's image. The server runs one job at a time per page, the latest.
"""

from __future__ import annotations

import json
import math
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import keys as scene_keys
from ..errors import OmbrageError, SceneError
from . import frames
from .controls import controls, groups
from .paths import confiner

__all__ = ["MODES", "Job", "Page", "load", "presets"]

MODES = ("interactive", "exact")
ORBIT_DEGREES_PER_PIXEL = 0.4
MAX_COMPARE = 3


def presets() -> dict:
    """name -> scene file: every scene of the course gallery (``ombrage figures``)."""
    from ..gallery import figures_folder

    folder = figures_folder()
    return {path.stem: path for path in sorted(Path(folder).glob("*.toml"))} if Path(folder).is_dir() else {}


def load(path) -> object:
    """A scene file or a bare mesh, loaded (warnings kept for the page)."""
    from ..io.scene_file import load_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_scene(path)


@dataclass
class Job:
    """A render of a snapshot: ``run`` returns (header dict, image bytes, the Frame of
    the single view or None)."""

    scene: object
    mode: str
    display: str
    compare: tuple | None           # (key, values)
    version: int
    seq: int

    def run(self):
        from ..renderer import render

        started = time.perf_counter()
        exact = self.mode == "exact"
        scenes = [self.scene]
        labels = None
        if self.compare:
            key, values = self.compare
            scenes, labels = [], []
            for value in values:
                copy = scene_keys.snapshot(self.scene)
                scene_keys.set_value(copy, key, value)
                scenes.append(copy)
                labels.append(f"{key} = {value}")
        aovs = () if self.display == "color" else ((self.display,) if self.display != "depth" else ())
        size = {} if exact else _interactive_size(self.scene.render)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rendered = [render(s, aovs=aovs, **size) for s in scenes]
        images = [frames.display_pixels(f, self.display) for f in rendered]
        image = images[0] if len(images) == 1 else frames.side_by_side(images)
        data, mime = frames.encode(image, exact)
        header = {"type": "frame", "mode": self.mode, "mime": mime, "width": int(image.shape[1]),
                  "height": int(image.shape[0]), "display": self.display, "labels": labels,
                  "version": self.version, "seq": self.seq, "panels": len(images),
                  "server_ms": round(1000 * (time.perf_counter() - started), 2)}
        return header, data, (rendered[0] if exact and not self.compare and self.display == "color" else None)


def _interactive_size(settings) -> dict:
    """An interactive frame: no supersampling, at most INTERACTIVE_PIXELS pixels."""
    w, h = settings.width, settings.height
    scale = min(1.0, math.sqrt(frames.INTERACTIVE_PIXELS / (w * h)))
    return {"width": max(1, int(w * scale)), "height": max(1, int(h * scale)), "samples": 1}


class Page:
    """One browser page's scene and settings."""

    def __init__(self, scene, folder: Path, name: str = "") -> None:
        self._open(scene, folder, name)

    def _open(self, scene, folder: Path, name: str) -> None:
        self.scene = scene
        self.folder = Path(folder)
        self.name = name
        self.initial = scene_keys.snapshot(scene)
        self.display = "color"
        self.compare = None
        self.version = 0
        self.lock = threading.Lock()      # the exact frame, written by the render thread
        self.exact = None                 # (version, Frame) of the last exact colour frame

    # -- what the page is told ------------------------------------------------------
    def description(self, token: str = "") -> dict:
        items = controls(self.scene)
        return {"type": "scene", "name": self.name, "source": self.scene.source, "controls": items,
                "groups": groups(items), "presets": list(presets()), "displays": list(frames.DISPLAYS),
                "width": self.scene.render.width, "height": self.scene.render.height,
                "compare_keys": ["render.shading", "render.reflection", "render.perspective_correct",
                                 "render.two_sided", "camera.projection"]}

    def values(self, prefix: str) -> dict:
        """Every control's value under ``prefix`` (after a change that moves several)."""
        return {c["name"]: c["value"] for c in controls(self.scene) if c["name"].startswith(prefix)}

    # -- messages ---------------------------------------------------------------------
    def handle(self, message: dict):
        """Applies one message. Returns (replies (list of dicts), render mode or None,
        explain (x, y) or None)."""
        kind = message.get("type")
        handler = getattr(self, f"_on_{kind}", None) if isinstance(kind, str) else None
        if handler is None:
            raise ValueError(f"unknown message type {kind!r}")
        return handler(message)

    def _changed(self):
        self.version += 1

    def _on_set(self, m):
        key, value = m.get("key"), m.get("value")
        if not isinstance(key, str):
            raise TypeError("a set message needs a key")
        try:
            scene_keys.set_value(self.scene, key, _value(value), check_path=confiner(self.folder))
        except SceneError as error:
            return [{"type": "error", "key": key, "message": error.what, "where": error.where}], None, None
        self._changed()
        replies = [{"type": "ok", "key": key}]
        if key.endswith((".type", ".primitive", ".mesh", ".halo")) or _optional_change(key, value):
            replies.append(self.description())
        elif "[" in key.split(".")[-1]:                 # a component: the whole vector's controls follow
            replies.append({"type": "values", "values": self.values(key.rsplit("[", 1)[0])})
        return replies, _mode(m), None

    def _on_render(self, m):
        return [], _mode(m), None

    def _on_orbit(self, m):
        dx, dy = _number(m.get("dx", 0)), _number(m.get("dy", 0))
        cam = self.scene.camera
        target, position, up = (np.asarray(v, dtype=np.float64) for v in (cam.target, cam.position, cam.up))
        offset = position - target
        up_unit = up / np.linalg.norm(up)
        yaw = _rotation(up_unit, -math.radians(dx * ORBIT_DEGREES_PER_PIXEL))
        offset = yaw @ offset
        right = np.cross(offset, up_unit)
        if np.linalg.norm(right) > 0:
            pitched = _rotation(right / np.linalg.norm(right), math.radians(dy * ORBIT_DEGREES_PER_PIXEL)) @ offset
            angle = math.degrees(math.acos(np.clip(pitched @ up_unit / np.linalg.norm(pitched), -1, 1)))
            if 1.0 < angle < 179.0:                  # never over the pole (up would be parallel to the view)
                offset = pitched
        return self._camera({"camera.position": (target + offset).tolist()}, m)

    def _on_zoom(self, m):
        factor = _number(m.get("factor", 1))
        if not 0.01 <= factor <= 100:
            raise ValueError(f"zoom factor must be in [0.01, 100], got {factor}")
        cam = self.scene.camera
        target = np.asarray(cam.target, dtype=np.float64)
        changes = {"camera.position": (target + (np.asarray(cam.position) - target) * factor).tolist()}
        if cam.is_orthographic:
            changes["camera.height"] = cam.height * factor
        return self._camera(changes, m)

    def _camera(self, changes: dict, m):
        before = self.scene.camera
        try:
            for key, value in changes.items():
                scene_keys.set_value(self.scene, key, value)
        except SceneError as error:
            self.scene.camera = before
            return [{"type": "error", "key": "camera", "message": error.what, "where": error.where}], None, None
        self._changed()
        return [{"type": "values", "values": self.values("camera.")}], _mode(m), None

    def _on_display(self, m):
        value = m.get("value")
        if value not in frames.DISPLAYS:
            raise ValueError(f"unknown display {value!r}; choose from {', '.join(frames.DISPLAYS)}")
        self.display = value
        return [], _mode(m, "exact"), None

    def _on_compare(self, m):
        key, values = m.get("key"), m.get("values")
        if not key:
            self.compare = None
            return [], _mode(m, "exact"), None
        if not isinstance(values, list) or not 2 <= len(values) <= MAX_COMPARE:
            raise ValueError(f"a comparison needs 2 to {MAX_COMPARE} values")
        for value in values:                          # each must be valid: test them on a copy
            try:
                scene_keys.set_value(scene_keys.snapshot(self.scene), key, value)
            except SceneError as error:
                return [{"type": "error", "key": "compare", "message": error.what, "where": error.where}], None, None
        self.compare = (key, tuple(values))
        return [], _mode(m, "exact"), None

    def _on_preset(self, m):
        files = presets()
        name = m.get("name")
        if name not in files:
            raise ValueError(f"unknown preset {name!r}")
        try:
            scene = load(files[name])
        except OmbrageError as error:
            return [{"type": "error", "key": "preset", "message": error.line()}], None, None
        version = self.version
        self._open(scene, files[name].parent, name)
        self.version = version + 1
        return [self.description()], "exact", None

    def _on_reset(self, m):
        self.scene = scene_keys.snapshot(self.initial)
        self._changed()
        return [self.description()], "exact", None

    def _on_add_light(self, m):
        try:
            scene_keys.add_light(self.scene, m.get("light", "point"))
        except SceneError as error:
            return [{"type": "error", "key": "lights", "message": error.what}], None, None
        self._changed()
        return [self.description()], "exact", None

    def _on_remove_light(self, m):
        try:
            scene_keys.remove_light(self.scene, m.get("index"))
        except SceneError as error:
            return [{"type": "error", "key": "lights", "message": error.what}], None, None
        self._changed()
        return [self.description()], "exact", None

    def _on_explain(self, m):
        x, y = m.get("x"), m.get("y")
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (x, y)):
            raise ValueError("explain needs integer pixel coordinates x and y")
        return [], None, (x, y)

    # -- work for the render thread ---------------------------------------------------
    def job(self, mode: str, seq: int) -> Job:
        return Job(scene_keys.snapshot(self.scene), mode, self.display, self.compare, self.version, seq)

    def explain_job(self, x: int, y: int):
        """A function (for the render thread) giving the explain message of pixel (x, y)
        of the exact frame of the current state (panel by panel in a comparison)."""
        scene, version, compare = scene_keys.snapshot(self.scene), self.version, self.compare

        def run():
            from ..explain import explain
            from ..renderer import render

            px, target, label = x, scene, None
            if compare:
                key, values = compare
                width = scene.render.width + frames.GAP
                panel = min(x // width, len(values) - 1)
                px = x - panel * width
                target = scene_keys.snapshot(scene)
                scene_keys.set_value(target, key, values[panel])
                label = f"{key} = {values[panel]}"
            frame = None
            with self.lock:
                if self.exact and self.exact[0] == version and not compare:
                    frame = self.exact[1]
            if frame is None:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    frame = render(target)
            record = explain(target, px, y, frame=frame)
            return {"type": "explain", "x": x, "y": y, "panel": label, "record": record.to_dict(),
                    "lines": record.lines()}
        return run

    def keep_exact(self, version: int, frame) -> None:
        with self.lock:
            self.exact = (version, frame)

    def scene_toml(self) -> str:
        from ..io.scene_writer import scene_toml

        source = self.scene.source or "the explorer"
        return scene_toml(self.scene, None, f"Saved by ombrage explore from {source}.\n"
                                            f"Render it:  ombrage render scene.toml -o scene.png")


def _value(value):
    """A value from the page: a string that is a JSON table or array (a procedural
    texture typed in a text box) becomes one; an empty string, None."""
    if isinstance(value, str):
        text = value.strip()
        if text == "":
            return None
        if text[0] in "{[":
            try:
                return json.loads(text)
            except json.JSONDecodeError:
                return value
    return value


def _optional_change(key: str, value) -> bool:
    """Whether an optional key was added or removed (the controls then change)."""
    return key.rsplit(".", 1)[-1] in ("direction", "radius") and (value is None or isinstance(value, (list, dict)))


def _mode(m: dict, default: str = "interactive") -> str:
    mode = m.get("mode", default)
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    return mode


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {value!r}")
    return float(value)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)

