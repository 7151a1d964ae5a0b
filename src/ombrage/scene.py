"""A scene: objects (mesh + material + placement), lights, a camera and render settings.

Build one in Python or load one with ``ombrage.load_scene``; mutate it between renders.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import transforms
from .camera import Camera
from .errors import SceneError
from .lights import LIGHT_TYPES, AmbientLight, PointLight
from .material import Material
from .mesh import Mesh
from .values import WORLD_LIMIT, WORLD_MIN_SIZE, boolean, choice, integer, kind_of, number, vec3

__all__ = ["RenderSettings", "SceneObject", "Scene", "SHADINGS", "REFLECTIONS", "ENCODINGS", "trimesh_material"]

SHADINGS = ("flat", "gouraud", "phong")
REFLECTIONS = ("lambert", "phong", "blinn-phong")
ENCODINGS = ("linear", "srgb")
MAX_PIXELS = 16384 * 16384
BYTES_PER_PIXEL = 84        # a pixel's buffers and its PNG, for the MAX_PIXELS message (cli.memory_estimate)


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

    def validated(self, where: str = "render") -> "RenderSettings":
        """A copy with every value checked and converted to Python types (a numpy integer
        as ``width`` too: ``width * height`` is then never computed in uint8); SceneError
        naming the first bad key."""
        width, height = (integer(getattr(self, key), f"{where}.{key}", 1) for key in ("width", "height"))
        if width * height > MAX_PIXELS:
            raise SceneError(f"{width}x{height} is too large: its buffers would need "
                             f"{_gib(width * height * BYTES_PER_PIXEL)} GiB (at most {MAX_PIXELS} pixels)",
                             where=f"{where}.width")
        names = {key: choice(getattr(self, key), f"{where}.{key}", allowed)
                 for key, allowed in (("shading", SHADINGS), ("reflection", REFLECTIONS), ("encoding", ENCODINGS))}
        background = vec3(self.background, f"{where}.background", hi=1e30)    # float32 pixels stay finite
        flags = {key: boolean(getattr(self, key), f"{where}.{key}")
                 for key in ("cull_backfaces", "two_sided", "perspective_correct")}
        max_layers = integer(self.max_layers, f"{where}.max_layers", 1, 64)
        samples = integer(self.samples, f"{where}.samples")
        if samples not in (1, 4, 9, 16):
            raise SceneError(f"must be 1, 4, 9 or 16, got {samples}", where=f"{where}.samples")
        if width * height * samples > MAX_PIXELS:     # supersampling renders samples x pixels
            raise SceneError(f"{width}x{height} with {samples} samples per pixel is too large: its "
                             f"buffers would need {_gib(width * height * samples * BYTES_PER_PIXEL)} GiB "
                             f"(at most {MAX_PIXELS} samples in all)", where=f"{where}.samples")
        threads = None if self.threads is None else integer(self.threads, f"{where}.threads", 1)
        return RenderSettings(width=width, height=height, background=background, threads=threads, samples=samples,
                              max_layers=max_layers, **names, **flags)

    def check(self, where: str = "render") -> None:
        """Raise SceneError naming the first bad setting."""
        self.validated(where)


def _gib(n: int) -> str:
    """``n`` bytes in GiB for a message (a Python int of any size: never an OverflowError)."""
    return f"{n / 2**30:.1f}" if n < 2**1000 else f"about 10^{len(str(n >> 30)) - 1}"


@dataclass
class SceneObject:
    """A mesh placed in the world: fit (optional), then scale, rotate (X, Y, Z, degrees), translate."""

    mesh: Mesh
    material: Material | None = None        # None: Material(), or a trimesh mesh's own (its visual)
    translate: tuple = (0.0, 0.0, 0.0)
    rotate: tuple = (0.0, 0.0, 0.0)
    scale: object = 1.0
    fit: bool = False
    name: str = ""
    # how the scene file made the mesh, for writing it back (io/scene_writer.py):
    # {"primitive": NAME, PARAMETER: value, ...} or {"mesh": absolute path, "part": k,
    # "parts": n, "fit": bool, "file_material": Material of the part without overrides}
    origin: dict | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        trimesh = _is_trimesh(self.mesh)
        if trimesh and self.material is None:
            self.material = trimesh_material(self.mesh)
        if trimesh:
            self.mesh = Mesh.from_trimesh(self.mesh)
        if self.material is None:
            self.material = Material()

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

    def validated(self, where: str = "object") -> "SceneObject":
        """A copy with its placement checked and converted to Python numbers (the same
        mesh, its material validated); SceneError naming the first bad value."""
        if not isinstance(self.mesh, Mesh):
            raise SceneError(f"expected a Mesh, got {kind_of(self.mesh)}", where=f"{where}.mesh")
        if not isinstance(self.material, Material):
            raise SceneError(f"expected a Material, got {kind_of(self.material)}", where=f"{where}.material")
        material = self.material.validated(f"{where}.material")
        translate = vec3(self.translate, f"{where}.translate", hi=WORLD_LIMIT)
        rotate = vec3(self.rotate, f"{where}.rotate")
        scale = self.scale
        if isinstance(scale, (str, bytes)) or np.ndim(scale) == 0:
            scale = number(scale, f"{where}.scale")
            if scale == 0:
                raise SceneError("expected a non-zero number or 3 of them, got 0", where=f"{where}.scale")
        else:
            scale = vec3(scale, f"{where}.scale", what="a non-zero number or 3 of them")
            if not all(scale):
                raise SceneError(f"expected a non-zero number or 3 of them, got {list(scale)}",
                                 where=f"{where}.scale")
        placed = dataclasses.replace(self, material=material, translate=translate, rotate=rotate, scale=scale,
                                     fit=boolean(self.fit, f"{where}.fit"))
        placed._check_world_size(where)
        return placed

    def check(self, where: str = "object") -> None:
        """Raise SceneError naming the first bad value."""
        self.validated(where)

    def world_box(self) -> np.ndarray:
        """(2, 3) float64: the world-space box around the placed mesh (its used vertices)."""
        box = self.mesh.bounds()
        corners = _box_corners(box)
        with np.errstate(all="ignore"):
            world = transforms.transform_points(self.world_from_object(), corners)
        return np.array([world.min(axis=0), world.max(axis=0)])

    def _check_world_size(self, where: str) -> None:
        """SceneError if the placed mesh reaches beyond WORLD_LIMIT or is smaller than
        WORLD_MIN_SIZE: the kernels' squares of lengths would overflow or underflow."""
        if not len(self.mesh.faces):
            return
        with np.errstate(all="ignore"):
            box = self.world_box()
            reach = float(np.max(np.abs(box)))
            size = float(np.max(box[1] - box[0]))
        if not reach <= WORLD_LIMIT:
            raise SceneError(f"its world coordinates reach {reach:.3g}: at most {WORLD_LIMIT:g} are supported "
                             "(depths are float32, lighting squares lengths); scale the scene down", where=where)
        if 0 < size < WORLD_MIN_SIZE:
            raise SceneError(f"it is {size:.3g} across in the world: at least {WORLD_MIN_SIZE:g} is supported "
                             "(depths are float32, lighting squares lengths); scale the scene up", where=where)


@dataclass
class Scene:
    """Everything a frame needs. ``source`` is the file it came from (for messages);
    ``inputs``: every file it was read from (``InputFile(path, kind)`` rows: the scene file,
    meshes, MTL files, textures, glTF buffers), never to be overwritten by an output."""

    objects: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    camera: Camera = field(default_factory=Camera)
    render: RenderSettings = field(default_factory=RenderSettings)
    source: str = ""
    inputs: tuple = field(default=(), compare=False, repr=False)
    # the camera frames the objects (a bare mesh, a glTF without a camera): another image
    # size frames them anew (the command line's --width, --height)
    framed: bool = field(default=False, compare=False, repr=False)

    def validated(self) -> "Scene":
        """A copy of the scene with every value checked and converted to Python numbers
        (the same meshes and textures): what ``render`` draws. SceneError, naming this
        scene's file and the key, at the first invalid value."""
        try:
            for key, kind in (("render", RenderSettings), ("camera", Camera)):
                if not isinstance(getattr(self, key), kind):
                    raise SceneError(f"expected a {kind.__name__}, got {kind_of(getattr(self, key))}", where=key)
            render = self.render.validated()
            camera = self.camera.validated()
            lights = [_light(light, f"lights[{i}]") for i, light in enumerate(_sequence(self.lights, "lights",
                                                                                         "light"))]
            objects = [_object(obj, f"objects[{i}]") for i, obj in enumerate(_sequence(self.objects, "objects",
                                                                                       "SceneObject"))]
            with np.errstate(all="ignore"):
                reach = max((float(np.max(np.abs(o.world_box() - np.asarray(camera.position)))) for o in objects
                             if len(o.mesh.faces)), default=0.0)
            camera.check_view_of(reach)
        except SceneError as error:
            raise SceneError(error.what, error.file or self.source, error.where) from None
        return Scene(objects, lights, camera, render, self.source, self.inputs)

    def check(self) -> None:
        """Raise SceneError (naming this scene's file) at the first invalid value."""
        self.validated()

    @classmethod
    def from_trimesh(cls, source, lights=None, camera: Camera | None = None, **settings) -> "Scene":
        """A scene of a ``trimesh.Trimesh`` or ``trimesh.Scene``: one SceneObject per
        geometry node, placed by the scene graph's transform, with its visual's material,
        UVs, texture and vertex colours. ``lights`` (default: the default lights) and
        ``camera`` (default: framing the objects); ``settings``: RenderSettings keys."""
        if hasattr(source, "graph"):              # a trimesh.Scene: (geometry, world <- node, node name)
            nodes = [(source.geometry[source.graph[node][1]], source.graph[node][0], str(node))
                     for node in source.graph.nodes_geometry]
        else:
            nodes = [(source, None, "")]
        objects = [SceneObject(Mesh.from_trimesh(g, transform), trimesh_material(g), name=name)
                   for g, transform, name in nodes if _is_trimesh(g) and len(g.faces)]
        scene = cls(objects, list(lights) if lights is not None else cls.default_lights(), camera or Camera(),
                    RenderSettings(**settings))
        if camera is None:
            scene.frame_objects()
            scene.framed = True
        return scene

    def _repr_png_(self) -> bytes:
        """The scene rendered small (320 pixels wide at most), as PNG bytes: what Jupyter shows."""
        from .renderer import render

        width = min(self.render.width, 320)
        height = max(1, round(self.render.height * width / self.render.width))
        return render(self, width=width, height=height, samples=1)._repr_png_()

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


def _is_trimesh(mesh) -> bool:
    """Whether ``mesh`` is a trimesh.Trimesh (without importing trimesh)."""
    return type(mesh).__module__.startswith("trimesh") and hasattr(mesh, "vertices") and hasattr(mesh, "faces")


def trimesh_material(mesh) -> Material:
    """The Material of a trimesh mesh's visual: a texture's image and material (trimesh's
    SimpleMaterial: its colours and glossiness; a PBRMaterial: by docs/gltf.md's rule), or
    the default Material. Vertex colours come with the Mesh (they modulate p_a and p_d)."""

    material = getattr(getattr(mesh, "visual", None), "material", None)
    if material is None:
        return Material()
    values = {}
    if hasattr(material, "baseColorFactor") or hasattr(material, "baseColorTexture"):   # PBR
        from .io.gltf import shininess_of, specular_of

        base = np.asarray(material.baseColorFactor if material.baseColorFactor is not None else (255,) * 4,
                          np.float64)
        base = base / 255.0 if base.max() > 1 or np.asarray(material.baseColorFactor).dtype.kind == "u" else base
        metallic = 1.0 if material.metallicFactor is None else float(material.metallicFactor)
        roughness = 1.0 if material.roughnessFactor is None else float(material.roughnessFactor)
        values = dict(ambient=tuple(base[:3].tolist()), diffuse=tuple(base[:3].tolist()),
                      opacity=float(base[3]) if len(base) > 3 else 1.0,
                      specular=specular_of(base[:3], metallic, roughness, [0.04] * 3),
                      shininess=shininess_of(roughness))
        if material.emissiveFactor is not None:
            values["emission"] = tuple(float(e) for e in material.emissiveFactor)[:3]
        image = material.baseColorTexture
    else:                                                                                 # SimpleMaterial
        for key in ("ambient", "diffuse", "specular"):
            colour = getattr(material, key, None)
            if colour is not None:
                values[key] = tuple((np.asarray(colour, np.float64)[:3] / 255.0).tolist())
        if getattr(material, "glossiness", None) is not None:
            values["shininess"] = float(material.glossiness)
        image = getattr(material, "image", None)
    if image is not None and hasattr(image, "size"):
        from .io.textures import texture_from_array

        values["texture"] = texture_from_array(np.asarray(image.convert("RGBA")), False, name="trimesh texture")
    return Material(**values)


def _box_corners(box: np.ndarray) -> np.ndarray:
    lo, hi = box
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _sequence(items, where: str, kind: str) -> list:
    if not isinstance(items, (list, tuple)):
        raise SceneError(f"expected a list of {kind}s, got {kind_of(items)}", where=where)
    return list(items)


def _light(light, where: str):
    if not isinstance(light, tuple(LIGHT_TYPES.values())):
        raise SceneError(f"expected a light ({', '.join(c.__name__ for c in LIGHT_TYPES.values())}), got "
                         f"{kind_of(light)}", where=where)
    return light.validated(where)


def _object(obj, where: str) -> SceneObject:
    if isinstance(obj, Mesh):
        raise SceneError("expected a SceneObject, got a Mesh: place it as SceneObject(mesh, Material(...))",
                         where=where)
    if not isinstance(obj, SceneObject):
        raise SceneError(f"expected a SceneObject, got {kind_of(obj)}", where=where)
    return obj.validated(where)
