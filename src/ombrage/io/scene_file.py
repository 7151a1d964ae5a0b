"""Scene files (TOML, or JSON with the same schema) -> a validated ``Scene``.

Every key is checked: an unknown key names the closest valid one, a wrong type or a
value out of range names its place (``lights[2].cutoff``). Files are data only: nothing
in them is ever executed. Every key is optional (the defaults are those of the classes
named); paths are relative to the scene file's folder. "vec3" is an array of 3 numbers.

``[render]`` (RenderSettings): width, height (pixels), shading ("flat", "gouraud",
"phong"), reflection ("lambert", "phong", "blinn-phong"), background (vec3, linear),
encoding ("linear" or "srgb"), cull_backfaces, two_sided (light back faces with the
flipped normal), perspective_correct (interpolation), threads, samples (1, 4, 9, 16:
supersampling), max_layers (transparent layers kept per pixel).
``[camera]`` (Camera): projection ("perspective" or "orthographic"), position, target,
up (vec3), fov_y (degrees, perspective), height (world units seen, orthographic), near, far.
``[[lights]]``: type (required) and color (vec3), intensity; then by type:
ambient: nothing more; point: position, attenuation (vec3: constant, linear, quadratic),
direction + exponent (optional: anisotropic); directional: direction (of travel);
spot: position, direction, cutoff (half-angle, degrees), exponent, attenuation;
point and spot lights may have halo = { radius, intensity } (a glow around the light);
area: position, u and v (rectangle edges) or radius (a sphere), samples, attenuation;
every light but ambient: shadows (true: cast shadows, docs/shadows.md), shadow_map_size
(texels per side of each map), shadow_bias (texels), shadow_filter (PCF radius, texels).
Without a ``lights`` key, the default lights; ``lights = []`` means none.
``[[objects]]``: mesh (a file) or primitive (one of ``PRIMITIVES``, with that function's
parameters as keys, e.g. segments, rings), name, fit (centre, largest side 1), then
scale (a number or vec3), rotate (vec3, degrees about X, then Y, then Z), translate;
``[objects.material]`` (Material): ambient, diffuse, specular, emission (vec3 or one
number), shininess, opacity, halo (a table: color, density: a glowing volume), texture,
specular_map, emission_map, opacity_map (an image file or a procedural table, see
io/textures.py), texture_filter ("nearest", "bilinear", "trilinear"), texture_wrap
("repeat", "clamp", "mirror"); keys given override those of the mesh's own MTL/glTF
material.
``[animation]``: frames, fps, tracks (key, frames, values, interpolation) and orbit
(degrees): checked here, read by ``ombrage.animation`` (docs/animation.md).

Ranges where float64 and float32 cannot be right are errors with their reason: world
coordinates (placed vertices, the camera, lights) at most 1e30 in magnitude and objects at
least 1e-30 across (values.WORLD_LIMIT), fov_y at least 1e-6 degrees (camera.MIN_FOV_Y),
an orthographic height at least 1e-9 of the scene's size around the camera. The files a
scene names follow one policy (docs/files.md): ``load_scene(path, confine=folder)``.
"""

from __future__ import annotations

import difflib
import inspect
import json
import tomllib
import warnings
from pathlib import Path

import numpy as np

from ..camera import Camera
from ..errors import ImageError, MeshError, SceneError, cut
from ..lights import LIGHT_TYPES, LightHalo
from ..material import Halo, Material
from ..mesh import Mesh
from ..primitives import PRIMITIVES
from ..scene import RenderSettings, Scene, SceneObject
from ..texture import FILTERS, WRAPS
from .files import InputFiles
from .meshes import load_mesh
from .textures import texture_from_array, texture_from_file, texture_from_spec

__all__ = ["load_scene", "read_scene", "scene_from_mesh", "read_document", "MESH_SUFFIXES"]

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")

VEC3 = "3 numbers"
RENDER_KEYS = {"width": int, "height": int, "shading": str, "reflection": str, "background": VEC3,
               "encoding": str, "cull_backfaces": bool, "two_sided": bool, "perspective_correct": bool,
               "threads": int, "samples": int, "max_layers": int}
CAMERA_KEYS = {"projection": str, "position": VEC3, "target": VEC3, "up": VEC3, "fov_y": float,
               "height": float, "near": float, "far": float}
MATERIAL_KEYS = {"ambient": VEC3, "diffuse": VEC3, "specular": VEC3, "emission": VEC3,
                 "shininess": float, "opacity": float, "texture": "texture", "specular_map": "texture",
                 "emission_map": "texture", "opacity_map": "texture", "texture_filter": str, "texture_wrap": str,
                 "halo": dict,
                 "alpha_mode": str, "alpha_cutoff": float}
HALO_KEYS = {"color": VEC3, "density": float}
LIGHT_HALO_KEYS = {"radius": float, "intensity": float}
TEXTURE_KEYS = ("texture", "specular_map", "emission_map", "opacity_map")
COMMON_LIGHT_KEYS = {"type": str, "color": VEC3, "intensity": float}
SHADOW_KEYS = {"shadows": bool, "shadow_map_size": int, "shadow_bias": float, "shadow_filter": int}
LIGHT_KEYS = {
    "ambient": {},
    "point": {"position": VEC3, "attenuation": VEC3, "direction": VEC3, "exponent": float, "halo": dict,
              **SHADOW_KEYS},
    "directional": {"direction": VEC3, **SHADOW_KEYS},
    "spot": {"position": VEC3, "direction": VEC3, "cutoff": float, "exponent": float, "attenuation": VEC3,
             "halo": dict, **SHADOW_KEYS},
    "area": {"position": VEC3, "u": VEC3, "v": VEC3, "radius": float, "samples": int, "attenuation": VEC3,
             **SHADOW_KEYS},
}
OBJECT_KEYS = {"mesh": str, "primitive": str, "fit": bool, "translate": VEC3, "rotate": VEC3,
               "scale": "scale", "material": dict, "name": str}
PRIMITIVE_KEYS = {name: {p: (int if isinstance(v.default, int) else float)
                         for p, v in inspect.signature(fn).parameters.items()}
                  for name, fn in PRIMITIVES.items()}
TOP_KEYS = {"render": dict, "camera": dict, "lights": list, "objects": list, "animation": dict}
# (smallest, largest) value of each integer primitive parameter: enough faces to be a
# shape, not so many that building the mesh exhausts memory.
PRIMITIVE_INT_RANGE = {"segments": (3, 1024), "rings": (2, 1024), "divisions": (1, 1024), "subdivisions": (0, 7)}


class _Where:
    """Builds error messages for one file."""

    def __init__(self, file: str, srgb: bool = False, files: InputFiles | None = None) -> None:
        self.file = file
        self.srgb = srgb                 # image textures are sRGB-encoded (encoding = "srgb")
        self.images = {}                 # decoded image files, shared by the objects
        self.files = files or InputFiles()   # where named files may be; which ones were read

    def fail(self, where: str, what: str):
        raise SceneError(what, self.file, where)

    def table(self, where: str, value, schema: dict) -> dict:
        """Checks a table's keys against ``schema`` and converts each value."""
        if not isinstance(value, dict):
            self.fail(where, f"expected a table, got {_kind(value)}")
        out = {}
        for key, item in value.items():
            if key not in schema:
                near = _close(key, schema, cutoff=0.5)
                hint = f"; did you mean {near!r}?" if near else f"; valid keys: {', '.join(sorted(schema))}"
                self.fail(f"{where}.{cut(key)}" if where else cut(key), f"unknown key {cut(key)!r}{hint}")
            out[key] = self.convert(f"{where}.{key}" if where else key, item, schema[key])
        return out

    def convert(self, where: str, value, kind):
        if kind is bool:
            if not isinstance(value, bool):
                self.fail(where, f"expected true or false, got {_kind(value)}")
            return value
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                self.fail(where, f"expected an integer, got {_kind(value)}")
            if abs(value) >= 2**63:
                self.fail(where, f"integer too large ({len(str(abs(value)))} digits)")
            return value
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.fail(where, f"expected a number, got {_kind(value)}")
            try:
                value = float(value)
            except OverflowError:
                self.fail(where, f"number too large for a float ({len(str(abs(value)))} digits)")
            if not np.isfinite(value):
                self.fail(where, f"expected a finite number, got {value}")
            return value
        if kind is str:
            if not isinstance(value, str):
                self.fail(where, f"expected a string, got {_kind(value)}")
            return value
        if kind == "texture":
            if not isinstance(value, (str, dict)):
                self.fail(where, f"expected an image file name or a table like {{ checker = 8 }}, got {_kind(value)}")
            return value
        if kind is dict or kind is list:
            if not isinstance(value, kind):
                self.fail(where, f"expected {'a table' if kind is dict else 'an array of tables'}, got {_kind(value)}")
            return value
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if kind == "scale" and number:
            return self.convert(where, value, float)
        if kind in (VEC3, "scale"):
            grey = where.split(".")[-1] in MATERIAL_KEYS                # a material coefficient
            if number and grey:
                value = [value] * 3
            if not isinstance(value, list) or len(value) != 3:
                expected = "a number or 3 numbers [x, y, z]" if kind == "scale" or grey else "3 numbers [x, y, z]"
                self.fail(where, f"expected {expected}, got {_kind(value)}")
            return tuple(self.convert(f"{where}[{i}]", v, float) for i, v in enumerate(value))
        raise AssertionError(kind)


def _close(word, names, cutoff: float = 0.6) -> str | None:
    """The name among ``names`` closest to ``word`` (a typo's correction), or None; a word
    much longer than any name has none (and costs nothing: a 50 MB key is not compared)."""
    if not isinstance(word, str) or len(word) > 2 * max(map(len, names), default=0) + 8:
        return None
    near = difflib.get_close_matches(word, list(names), n=1, cutoff=cutoff)
    return near[0] if near else None


def _kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"the number {cut(value)}"
    if isinstance(value, str):
        return f"the string {cut(value)!r}"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def read_document(path: Path, files: InputFiles | None = None) -> dict:
    """Parses a .toml or .json file into a dict; syntax errors name line and column.
    ``files``: the policy it is read under (by default, anywhere)."""
    path = Path(path)
    data = (files or InputFiles()).read_bytes(path, "scene file", SceneError)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise SceneError("not a text file (invalid UTF-8)", str(path), f"line {line}") from None
    if path.suffix.lower() == ".json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise SceneError(f"invalid JSON: {e.msg}", str(path), f"line {e.lineno}, column {e.colno}") from None
        except (ValueError, RecursionError) as e:       # an integer of 4300 digits, arrays nested too deep
            raise SceneError(f"invalid JSON: {_first_line(e)}", str(path)) from None
        if not isinstance(doc, dict):
            raise SceneError("the top level must be an object", str(path))
        return doc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg, _, at = str(e).partition(" (at ")
        at = at.rstrip(")")
        if at == "end of document":
            lines = text.split("\n")
            at = f"line {len(lines)}, column {len(lines[-1]) + 1} (end of file)"
        raise SceneError(f"invalid TOML: {cut(msg)}", str(path), at) from None
    except (ValueError, RecursionError) as e:
        raise SceneError(f"invalid TOML: {cut(_first_line(e))}", str(path)) from None


def _first_line(error: Exception) -> str:
    return (str(error).split(";")[0].splitlines() or [type(error).__name__])[0]


def load_scene(path, *, confine=None) -> Scene:
    """Reads and validates a scene file (or a bare mesh file: auto-framed, default lights).

    ``confine``: a folder, for a server (the explorer): the scene file and every file it
    names (meshes, MTL files, textures, glTF buffers and images) must then lie inside it
    once links are resolved; a file outside is treated as a missing one (an error for
    what the scene file names and for glTF buffers, a warning for a mesh's MTL files and
    textures). Without it, relative names (upwards too) and absolute names work.
    ``Scene.inputs`` lists every file read (docs/files.md). An ``[animation]`` table is
    checked too; the scene is the still one (``ombrage.animation.load`` reads the frames).
    """
    return read_scene(path, confine=confine)[0]


def read_scene(path, *, confine=None) -> tuple:
    """(the scene, its ``ombrage.animation.Animation`` or None): ``load_scene``'s work."""
    path = Path(path)
    files = InputFiles(confine)
    if path.suffix.lower() in MESH_SUFFIXES:
        return scene_from_mesh(path, files=files), None
    if path.suffix.lower() not in (".toml", ".json"):
        raise SceneError(f"unknown file type {cut(path.suffix or '(none)')!r}: expected a scene (.toml, .json) "
                         f"or a mesh ({', '.join(MESH_SUFFIXES)})", str(path))
    doc = read_document(path, files)
    w = _Where(str(path), files=files)
    try:
        top = w.table("", doc, TOP_KEYS)
        render_values = w.table("render", top.get("render", {}), RENDER_KEYS)
        w.srgb = render_values.get("encoding") == "srgb"
        if any(c < 0 for c in render_values.get("background", ())):
            w.fail("render.background", f"must be >= 0, got {list(render_values['background'])}")
        render = RenderSettings(**render_values)
        camera = Camera(**w.table("camera", top.get("camera", {}), CAMERA_KEYS))
        lights = [_light(w, f"lights[{i}]", item) for i, item in enumerate(top.get("lights", []))]
        objects, cache = [], {}
        for i, item in enumerate(top.get("objects", [])):
            objects.extend(_objects(w, f"objects[{i}]", item, path.parent, cache))
    except SceneError as error:                        # checks of the parts do not know the file
        raise SceneError(error.what, error.file or str(path), error.where) from None
    scene = Scene(objects, lights if "lights" in top else Scene.default_lights(), camera, render, str(path),
                  inputs=tuple(files.read))
    scene.check()
    if not objects:
        warnings.warn(f"{path}: the scene has no objects: the image will be only the background", UserWarning)
    animation = None
    if "animation" in top:
        from ..animation import from_table

        animation = from_table(scene, top["animation"], str(path))
    return scene, animation


def _light(w: _Where, where: str, item):
    if not isinstance(item, dict):
        w.fail(where, f"expected a table, got {_kind(item)}")
    if "type" not in item:
        w.fail(where, f"missing key 'type': one of {', '.join(map(repr, LIGHT_TYPES))}")
    kind = item["type"]
    if not isinstance(kind, str) or kind not in LIGHT_TYPES:
        near = _close(kind, LIGHT_TYPES)
        hint = f"; did you mean {near!r}?" if near else ""
        w.fail(f"{where}.type", f"expected one of {', '.join(map(repr, LIGHT_TYPES))}, got {_kind(kind)}{hint}")
    values = w.table(where, item, {**COMMON_LIGHT_KEYS, **LIGHT_KEYS[kind]})
    values.pop("type")
    if "halo" in values:
        values["halo"] = LightHalo(**w.table(f"{where}.halo", values["halo"], LIGHT_HALO_KEYS))
    if kind == "area" and "radius" in values and ("u" in values or "v" in values):
        warnings.warn(f"{w.file}: {where}: 'radius' makes a spherical light: 'u' and 'v' are ignored", UserWarning)
    light = LIGHT_TYPES[kind](**values)
    light.check(where)
    return light


def _objects(w: _Where, where: str, item, folder: Path, cache: dict) -> list[SceneObject]:
    if not isinstance(item, dict):
        w.fail(where, f"expected a table, got {_kind(item)}")
    schema = dict(OBJECT_KEYS)
    name = w.convert(f"{where}.primitive", item["primitive"], str) if "primitive" in item else None
    if name is not None:
        if name not in PRIMITIVES:
            near = _close(name, PRIMITIVES)
            hint = f"did you mean {near!r}?" if near else f"choose from {', '.join(PRIMITIVES)}"
            w.fail(f"{where}.primitive", f"unknown primitive {cut(name)!r}; {hint}")
        schema.update(PRIMITIVE_KEYS[name])
    values = w.table(where, item, schema)
    if ("mesh" in values) == ("primitive" in values):
        w.fail(where, "give exactly one of 'mesh' (a file) or 'primitive' (a name)")
    material_values = _material(w, f"{where}.material", values.pop("material", {}), folder)
    placement = {k: values[k] for k in ("fit", "translate", "rotate", "scale", "name") if k in values}
    if name is not None:
        sizes = {k: values[k] for k in PRIMITIVE_KEYS[name] if k in values}
        for key, value in sizes.items():
            lo, hi = PRIMITIVE_INT_RANGE.get(key, (None, None))
            if lo is not None and not lo <= value <= hi:
                w.fail(f"{where}.{key}", f"must be an integer in [{lo}, {hi}], got {value}")
            if lo is None and value <= 0:
                w.fail(f"{where}.{key}", f"must be > 0, got {value}")
        objects = [SceneObject(PRIMITIVES[name](**sizes), Material(**material_values), **placement,
                               origin={"primitive": name, **sizes})]
    else:
        mesh_path = w.files.locate(values["mesh"], folder, SceneError, w.file, f"{where}.mesh")
        w.files.check(mesh_path, "mesh file", SceneError, w.file, f"{where}.mesh")
        if mesh_path not in cache:
            cache[mesh_path] = load_mesh(mesh_path, w.files)
        objects = _from_parts(cache[mesh_path], material_values, placement, str(mesh_path), w.srgb, w.images,
                              w.files)
    for obj in objects:           # here, where the place in the file is known (a mesh may give several)
        obj.check(where)
        if not _placeable(obj):
            w.fail(where, UNPLACEABLE)
    return objects


UNPLACEABLE = "cannot be placed: its coordinates are too large (the size of its bounding box overflows)"


def _placeable(obj: SceneObject) -> bool:
    """Whether the object's world transform is finite and invertible (a box of side inf is not)."""
    with np.errstate(all="ignore"):
        m = obj.world_from_object()
        try:
            return bool(np.all(np.isfinite(m)) and np.all(np.isfinite(np.linalg.inv(m[:3, :3]))))
        except np.linalg.LinAlgError:
            return False


def _material(w: _Where, where: str, value, folder: Path) -> dict:
    """The keyword arguments of Material for a ``[objects.material]`` table (textures loaded)."""
    values = w.table(where, value, MATERIAL_KEYS)
    filter, wrap = values.pop("texture_filter", "trilinear"), values.pop("texture_wrap", "repeat")
    for key, value, allowed in (("texture_filter", filter, FILTERS), ("texture_wrap", wrap, WRAPS)):
        if value not in allowed:                  # an error even where no map uses it
            w.fail(f"{where}.{key}", f"must be one of {', '.join(map(repr, allowed))}, got {cut(value)!r}")
    if "halo" in values:
        values["halo"] = Halo(**w.table(f"{where}.halo", values["halo"], HALO_KEYS))
    for key in TEXTURE_KEYS:
        if key in values:
            values[key] = texture_from_spec(values[key], folder, w.srgb, filter, wrap, f"{where}.{key}", w.images,
                                            w.files)
    return values


def _from_parts(parts, material_values: dict, placement: dict, file: str, srgb: bool = False,
                images=None, files: InputFiles | None = None) -> list[SceneObject]:
    """SceneObjects of a mesh file's parts: the file's materials, overridden per key.
    Several parts are fitted together (their common bounding box), by moving vertices."""
    meshes = [Mesh(p.positions, p.faces, p.normals, p.uvs, p.colors, p.name) for p in parts]
    placement_fit = False                         # fit done here, on the vertices (for io/scene_writer.py)
    if placement.get("fit", False) and len(meshes) > 1:
        whole = SceneObject(Mesh(np.concatenate([m.positions for m in meshes]),
                                 np.concatenate([m.faces + sum(len(n.positions) for n in meshes[:i])
                                                 for i, m in enumerate(meshes)])), fit=True)
        if not _placeable(whole):
            raise MeshError(UNPLACEABLE, file)
        fit = whole.fit_transform()
        for m in meshes:
            m.positions = m.positions @ fit[:3, :3].T + fit[:3, 3]
        placement, placement_fit = {**placement, "fit": False}, True
    objects, fitted = [], placement.get("fit", False) or placement_fit
    for index, (part, mesh) in enumerate(zip(parts, meshes)):
        file_material = {k: v for k, v in (part.material or {}).items() if k in MATERIAL_KEYS and k not in TEXTURE_KEYS}
        for key, tex_path in (part.material or {}).items():
            if key in TEXTURE_KEYS and key not in material_values:
                if isinstance(tex_path, np.ndarray):                 # an image inside the file (glTF)
                    file_material[key] = texture_from_array(tex_path, srgb, name=f"{file} ({key})")
                    continue
                try:
                    file_material[key] = texture_from_file(tex_path, srgb, cache=images, files=files)
                except ImageError as error:
                    warnings.warn(f"{error.line()}: rendering without this texture", UserWarning)
        origin = {"mesh": str(Path(file).resolve()), "part": index, "parts": len(parts), "fit": fitted,
                  "file_material": Material(**file_material)}
        objects.append(SceneObject(mesh, Material(**{**file_material, **material_values}), **placement, origin=origin))
    return objects


def scene_from_mesh(path: Path, files: InputFiles | None = None, **settings) -> Scene:
    """A scene for a bare mesh file: fitted to the unit box, default lights, camera framing it."""
    files = files or InputFiles()
    objects = _from_parts(load_mesh(path, files), {}, {"fit": True}, str(path), files=files)
    if not all(_placeable(obj) for obj in objects):
        raise MeshError(UNPLACEABLE, str(path))
    scene = Scene(objects, Scene.default_lights(), Camera(),
                  RenderSettings(**settings), str(path), inputs=tuple(files.read))
    scene.frame_objects()
    scene.check()
    return scene
