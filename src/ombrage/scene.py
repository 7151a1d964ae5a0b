"""A scene: objects (mesh + material + placement), lights, a camera and render settings.

Build one in Python or load one with ``ombrage.load_scene``; mutate it between renders.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import transforms
from .camera import Camera
from .errors import SceneError
from .lights import AmbientLight, PointLight
from .material import Material
from .mesh import Mesh

__all__ = ["RenderSettings", "SceneObject", "Scene", "SHADINGS", "REFLECTIONS", "ENCODINGS"]

SHADINGS = ("flat", "gouraud", "phong")
REFLECTIONS = ("lambert", "phong", "blinn-phong")
ENCODINGS = ("linear", "srgb")
MAX_PIXELS = 16384 * 16384


@dataclass
class RenderSettings:
    """The ``[render]`` table. ``threads`` None: all cores (or $OMBRAGE_THREADS)."""

    width: int = 640
    height: int = 480
    shading: str = "phong"
    reflection: str = "blinn-phong"
    background: tuple = (0.0, 0.0, 0.0)
    encoding: str = "linear"
    cull_backfaces: bool = False
    two_sided: bool = False
    perspective_correct: bool = True
    threads: int | None = None
    samples: int = 1            # supersampling: 1, 4, 9 or 16 samples per pixel (a regular grid)
    max_layers: int = 8         # transparent layers kept per pixel (beyond: merged into the last)

    def check(self, where: str = "render") -> None:
        for key in ("width", "height"):
            value = getattr(self, key)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value <= 0:
                raise SceneError(f"must be a positive integer, got {value!r}", where=f"{where}.{key}")
        if self.width * self.height > MAX_PIXELS:
            raise SceneError(f"{self.width}x{self.height} is too large: its buffers would need "
                             f"{self.width * self.height * 64 / 2**30:.1f} GiB (at most {MAX_PIXELS} pixels)",
                             where=f"{where}.width")
        for key, allowed in (("shading", SHADINGS), ("reflection", REFLECTIONS), ("encoding", ENCODINGS)):
            if getattr(self, key) not in allowed:
                raise SceneError(f"must be one of {', '.join(map(repr, allowed))}, got {getattr(self, key)!r}",
                                 where=f"{where}.{key}")
        bg = np.asarray(self.background, dtype=np.float64)
        if bg.shape != (3,) or not np.all(np.isfinite(bg)):
            raise SceneError(f"expected 3 finite numbers, got {self.background!r}", where=f"{where}.background")
        if np.any(np.abs(bg) > 1e30):                # float32 pixels: keep every value finite
            raise SceneError(f"must be at most 1e30, got {bg.tolist()}", where=f"{where}.background")
        if isinstance(self.max_layers, bool) or not isinstance(self.max_layers, int) or not 1 <= self.max_layers <= 64:
            raise SceneError(f"must be an integer in [1, 64], got {self.max_layers!r}", where=f"{where}.max_layers")
        if self.samples not in (1, 4, 9, 16):
            raise SceneError(f"must be 1, 4, 9 or 16, got {self.samples!r}", where=f"{where}.samples")
        if self.width * self.height * self.samples > MAX_PIXELS:     # supersampling renders samples x pixels
            raise SceneError(f"{self.width}x{self.height} with {self.samples} samples per pixel is too large: its "
                             f"buffers would need {self.width * self.height * self.samples * 64 / 2**30:.1f} GiB "
                             f"(at most {MAX_PIXELS} samples in all)", where=f"{where}.samples")
        if self.threads is not None and (not isinstance(self.threads, int) or self.threads < 1):
            raise SceneError(f"must be a positive integer, got {self.threads!r}", where=f"{where}.threads")


@dataclass
class SceneObject:
    """A mesh placed in the world: fit (optional), then scale, rotate (X, Y, Z, degrees), translate."""

    mesh: Mesh
    material: Material = field(default_factory=Material)
    translate: tuple = (0.0, 0.0, 0.0)
    rotate: tuple = (0.0, 0.0, 0.0)
    scale: object = 1.0
    fit: bool = False
    name: str = ""
    # how the scene file made the mesh, for writing it back (io/scene_writer.py):
    # {"primitive": NAME, PARAMETER: value, ...} or {"mesh": absolute path, "part": k,
    # "parts": n, "fit": bool, "file_material": Material of the part without overrides}
    origin: dict | None = field(default=None, compare=False, repr=False)

    def fit_transform(self) -> np.ndarray:
        """(4, 4): centre the bounding box on the origin, largest side 1 (identity unless fit)."""
        if not self.fit:
            return np.eye(4)
        lo, hi = self.mesh.bounds()
        side = float(np.max(hi - lo))
        return transforms.scale(1.0 / side if side > 0 else 1.0) @ transforms.translate(-(lo + hi) / 2)

    def world_from_object(self) -> np.ndarray:
        """(4, 4) float64 object -> world."""
        return (transforms.translate(self.translate) @ transforms.rotate_xyz(self.rotate)
                @ transforms.scale(self.scale) @ self.fit_transform())

    def check(self, where: str) -> None:
        self.material.check(f"{where}.material")
        for key in ("translate", "rotate"):
            v = np.asarray(getattr(self, key), dtype=np.float64)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise SceneError(f"expected 3 finite numbers, got {getattr(self, key)!r}", where=f"{where}.{key}")
        s = np.asarray(self.scale, dtype=np.float64)
        if s.shape not in ((), (3,)) or not np.all(np.isfinite(s)) or np.any(s == 0):
            raise SceneError(f"expected a non-zero number or 3 of them, got {self.scale!r}", where=f"{where}.scale")


@dataclass
class Scene:
    """Everything a frame needs. ``source`` is the file it came from (for messages)."""

    objects: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    camera: Camera = field(default_factory=Camera)
    render: RenderSettings = field(default_factory=RenderSettings)
    source: str = ""

    def check(self) -> None:
        """Raise SceneError (naming this scene's file) at the first invalid value."""
        try:
            self.render.check()
            _check_camera(self.camera)
            for i, light in enumerate(self.lights):
                light.check(f"lights[{i}]")
            for i, obj in enumerate(self.objects):
                obj.check(f"objects[{i}]")
        except SceneError as error:
            error.file = error.file or self.source
            raise SceneError(error.what, error.file, error.where) from None

    @staticmethod
    def default_lights() -> list:
        """A soft ambient light and a white key light above and to the right of the camera."""
        return [AmbientLight(intensity=0.15), PointLight(position=(2.0, 2.0, 3.0), intensity=1.0)]

    def frame_objects(self, margin: float = 1.0) -> None:
        """Aim the camera at the objects' world bounding sphere so that all of them fit."""
        boxes = [np.array([transforms.transform_points(o.world_from_object(), o.mesh.bounds())]).reshape(2, 3)
                 for o in self.objects if len(o.mesh.faces)]
        if not boxes:
            return
        corners = np.concatenate([_box_corners(b) for b in boxes])
        centre = (corners.min(axis=0) + corners.max(axis=0)) / 2
        radius = float(np.max(np.linalg.norm(corners - centre, axis=1))) or 1.0
        cam = self.camera
        half = np.radians(min(cam.fov_y, cam.fov_y * self.render.width / self.render.height) / 2)
        distance = margin * radius / np.sin(half)
        cam.target = tuple(centre)
        cam.position = tuple(centre + np.array([0.0, 0.0, distance]))
        cam.height = 2 * margin * radius
        cam.near, cam.far = max(distance - 2 * radius, distance * 1e-3), distance + 2 * radius


def _box_corners(box: np.ndarray) -> np.ndarray:
    lo, hi = box
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _check_camera(cam: Camera, where: str = "camera") -> None:
    if cam.projection not in ("perspective", "orthographic"):
        raise SceneError(f"must be 'perspective' or 'orthographic', got {cam.projection!r}", where=f"{where}.projection")
    for key in ("position", "target", "up"):
        v = np.asarray(getattr(cam, key), dtype=np.float64)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise SceneError(f"expected 3 finite numbers, got {getattr(cam, key)!r}", where=f"{where}.{key}")
    forward = np.subtract(cam.target, cam.position, dtype=np.float64)
    if not np.any(forward):
        raise SceneError("position and target are the same point", where=f"{where}.target")
    length = np.linalg.norm(forward)             # look_at normalizes it: neither overflow nor underflow
    if not (np.isfinite(length) and length > 0):
        raise SceneError(f"position and target are too {'far apart' if length else 'close'} to give a view "
                         "direction in float64", where=f"{where}.target")
    up = np.asarray(cam.up, dtype=np.float64)
    if not np.any(up):
        raise SceneError("must not be the zero vector", where=f"{where}.up")
    if not 1e-100 <= np.linalg.norm(up) <= 1e100:
        raise SceneError(f"must have a length between 1e-100 and 1e100, got {cam.up!r}", where=f"{where}.up")
    if np.linalg.norm(np.cross(forward / length, up)) <= 1e-9 * np.linalg.norm(up):
        raise SceneError("is parallel to the view direction (target - position)", where=f"{where}.up")
    if not (0.0 < cam.fov_y < 180.0):
        raise SceneError(f"must be in (0, 180) degrees, got {cam.fov_y!r}", where=f"{where}.fov_y")
    if not (np.isfinite(cam.height) and cam.height > 0):
        raise SceneError(f"must be > 0, got {cam.height!r}", where=f"{where}.height")
    if not (np.isfinite(cam.near) and cam.near > 0):
        raise SceneError(f"must be > 0, got {cam.near!r}", where=f"{where}.near")
    if not (np.isfinite(cam.far) and cam.far > cam.near):
        raise SceneError(f"must be greater than near ({cam.near}), got {cam.far!r}", where=f"{where}.far")
