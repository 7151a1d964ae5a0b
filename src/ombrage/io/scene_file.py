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
spot: position, direction, cutoff (half-angle, degrees), exponent, attenuation,
inner_cutoff (degrees, optional: glTF's smooth edge, full light inside it, none at cutoff);
point and spot lights may have halo = { radius, intensity } (a glow around the light) and
range (glTF's: no light at that distance and beyond, a smooth window before it);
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
from ..texture import FILTERS, WRAPS, Texture
from .files import InputFiles
from .meshes import load_gltf_scene, load_mesh
from .textures import texture_from_array, texture_from_file, texture_from_spec

__all__ = ["load_scene", "read_scene", "scene_from_mesh", "scene_from_gltf", "read_document", "MESH_SUFFIXES"]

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
              "range": float, **SHADOW_KEYS},
    "directional": {"direction": VEC3, **SHADOW_KEYS},
    "spot": {"position": VEC3, "direction": VEC3, "cutoff": float, "exponent": float, "attenuation": VEC3,
             "halo": dict, "inner_cutoff": float, "range": float, **SHADOW_KEYS},
    "area": {"position": VEC3, "u": VEC3, "v": VEC3, "radius": float, "samples": int, "attenuation": VEC3,
             **SHADOW_KEYS},
}
OBJECT_KEYS = {"mesh": str, "primitive": str, "fit": bool, "translate": VEC3, "rotate": VEC3,
               "scale": "scale", "material": dict, "name": str}
PRIMITIVE_KEYS = {name: {p: (int if isinstance(v.default, int) else float)
                         for p, v in inspect.signature(fn).parameters.items()}
                  for name, fn in PRIMITIVES.items()}
TOP_KEYS = {"scene": dict, "render": dict, "camera": dict, "lights": list, "objects": list, "animation": dict}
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


def load_scene(path, *, confine=None, camera: str | None = None) -> Scene:
    """Reads and validates a scene file, a glTF scene (.glb, .gltf: its nodes, cameras and
    lights, ``camera``: the name of the one to look through, default the first) or a bare
    mesh file (auto-framed, default lights).

    ``confine``: a folder, for a server (the explorer): the scene file and every file it
    names (meshes, MTL files, textures, glTF buffers and images) must then lie inside it
    once links are resolved; a file outside is treated as a missing one (an error for
    what the scene file names and for glTF buffers, a warning for a mesh's MTL files and
    textures). Without it, relative names (upwards too) and absolute names work.
    ``Scene.inputs`` lists every file read (docs/files.md). An ``[animation]`` table is
    checked too; the scene is the still one (``ombrage.animation.load`` reads the frames).
    """
    return read_scene(path, confine=confine, camera=camera)[0]


def read_scene(path, *, confine=None, camera: str | None = None) -> tuple:
    """(the scene, its ``ombrage.animation.Animation`` or None): ``load_scene``'s work."""
    path = Path(path)
    files = InputFiles(confine)
    if path.suffix.lower() in (".glb", ".gltf"):
        return scene_from_gltf(path, files=files, camera=camera), None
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
        base, named = _base_scene(w, top, path.parent, camera)
        render = RenderSettings(**{**({} if base is None else _render_values(base.render)), **render_values})
        camera_values = w.table("camera", top.get("camera", {}), CAMERA_KEYS)
        camera = Camera(**camera_values) if base is None else _overridden_camera(w, base.camera, camera_values)
        lights = _lights(w, top, base, named)
        objects, cache = [] if base is None else list(base.objects), {}
        for i, item in enumerate(top.get("objects", [])):
            objects.extend(_objects(w, f"objects[{i}]", item, path.parent, cache))
    except SceneError as error:                        # checks of the parts do not know the file
        raise SceneError(error.what, error.file or str(path), error.where) from None
    if base is None and "lights" not in top:
        lights = Scene.default_lights()
    scene = Scene(objects, lights, camera, render, str(path), inputs=tuple(files.read))
    scene.check()
    if not objects:
        warnings.warn(f"{path}: the scene has no objects: the image will be only the background", UserWarning)
    animation = None
    if "animation" in top:
        from ..animation import from_table

        animation = from_table(scene, top["animation"], str(path))
    return scene, animation


SCENE_KEYS = {"gltf": str, "camera": str, "objects": bool, "lights": bool}


def _base_scene(w: _Where, top: dict, folder: Path, camera_name):
    """The glTF scene that ``[scene] gltf`` names (None without it), with its objects and
    lights unless ``objects = false`` or ``lights = false``."""
    values = w.table("scene", top.get("scene", {}), SCENE_KEYS)
    if "gltf" not in values:
        if len(values) or camera_name is not None:
            w.fail("scene" if values else "--camera", "names a glTF camera, objects or lights, but the scene has "
                   "no glTF: give [scene] gltf = \"FILE.glb\"")
        return None, {}
    gltf = w.files.locate(values["gltf"], folder, SceneError, w.file, "scene.gltf")
    if gltf.suffix.lower() not in (".glb", ".gltf"):
        w.fail("scene.gltf", f"expected a .glb or .gltf file, got {cut(gltf.name)!r}")
    w.files.check(gltf, "mesh file", SceneError, w.file, "scene.gltf", noun="glTF file")
    chosen = camera_name if camera_name is not None else values.get("camera")
    try:
        base, named = _gltf_scene(gltf, w.files, chosen, w.srgb)
    except SceneError as error:
        raise SceneError(error.what, w.file, "--camera" if camera_name is not None else "scene.camera") \
            if error.where == "--camera" else error from None
    if not values.get("objects", True):
        base.objects = []
    if not values.get("lights", True):
        base.lights, named = [], {}
    return base, named


def _render_values(render: RenderSettings) -> dict:
    return {k: getattr(render, k) for k in RENDER_KEYS if getattr(render, k) is not None}


def _overridden_camera(w: _Where, camera: Camera, values: dict) -> Camera:
    """The glTF's camera with the keys of the scene file's [camera] changed."""
    return Camera(**{**{k: getattr(camera, k) for k in CAMERA_KEYS}, **values})


def _lights(w: _Where, top: dict, base, named: dict) -> list:
    """The scene file's lights; with a glTF: its lights, each ``[[lights]]`` table that has
    ``gltf = "NAME"`` changing the keys it gives of the glTF light of that name, the others
    added after them."""
    tables = top.get("lights", [])
    if base is None:
        return [_light(w, f"lights[{i}]", item) for i, item in enumerate(tables)]
    lights = list(base.lights)
    for i, item in enumerate(tables):
        where = f"lights[{i}]"
        if isinstance(item, dict) and "gltf" in item:
            name = w.convert(f"{where}.gltf", item["gltf"], str)
            if name not in named or named[name] not in lights:
                w.fail(f"{where}.gltf", f"no light named {cut(name)!r} in the glTF; its lights: "
                                        f"{', '.join(map(repr, named)) if named else 'none'}")
            from .scene_writer import light_table

            old = named[name]
            own = light_table(old, where)
            if item.get("type", own["type"]) != own["type"]:
                own = {k: v for k, v in own.items() if k in COMMON_LIGHT_KEYS}
            lights[lights.index(old)] = _light(w, where, {**own, **{k: v for k, v in item.items() if k != "gltf"}})
        else:
            lights.append(_light(w, where, item))
    return lights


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
        file_material = _file_material(part.material, material_values, file, srgb, images, files)
        origin = {"mesh": str(Path(file).resolve()), "part": index, "parts": len(parts), "fit": fitted,
                  "file_material": Material(**file_material)}
        objects.append(SceneObject(mesh, Material(**{**file_material, **material_values}), **placement, origin=origin))
    return objects


def _file_material(material: dict | None, overridden, file: str, srgb: bool, images=None,
                   files: InputFiles | None = None) -> dict:
    """The keyword arguments of Material for a mesh file's own material dict (MeshPart's):
    its coefficients, its textures read (those that ``overridden`` keys replace are not)."""
    from .gltf import GltfImage, texture_of

    out = {k: v for k, v in (material or {}).items() if k in MATERIAL_KEYS and k not in TEXTURE_KEYS}
    if isinstance(out.get("halo"), dict):
        out["halo"] = Halo(**out["halo"])
    for key, value in (material or {}).items():
        if key not in TEXTURE_KEYS or key in overridden:
            continue
        try:
            if isinstance(value, (GltfImage, Texture)):               # a glTF's texture
                out[key] = texture_of(value, srgb)
            elif isinstance(value, np.ndarray):                        # an image inside the file
                out[key] = texture_from_array(value, srgb, name=f"{file} ({key})")
            else:
                out[key] = texture_from_file(value, srgb, cache=images, files=files)
        except ImageError as error:
            warnings.warn(f"{error.line()}: rendering without this texture", UserWarning)
    return out


def scene_from_mesh(path: Path, files: InputFiles | None = None, **settings) -> Scene:
    """A scene for a bare mesh file: fitted to the unit box, default lights, camera framing it."""
    files = files or InputFiles()
    objects = _from_parts(load_mesh(path, files), {}, {"fit": True}, str(path), files=files)
    if not all(_placeable(obj) for obj in objects):
        raise MeshError(UNPLACEABLE, str(path))
    scene = Scene(objects, Scene.default_lights(), Camera(),
                  RenderSettings(**settings), str(path), inputs=tuple(files.read))
    scene.frame_objects()
    scene.framed = True
    scene.check()
    return scene


def scene_from_gltf(path, files: InputFiles | None = None, camera: str | None = None, srgb: bool = False) -> Scene:
    """A glTF's default scene as its author set it up (see ``_gltf_scene``)."""
    return _gltf_scene(path, files, camera, srgb)[0]


def _gltf_scene(path, files: InputFiles | None, camera: str | None, srgb: bool) -> tuple:
    """A glTF's default scene as its author set it up (docs/gltf.md): every primitive of
    its node hierarchy placed in the world, its first camera (or the one named
    ``camera``), its KHR_lights_punctual lights. Without a camera, the camera frames the
    objects; without lights, the default lights; with neither, it is a bare mesh file
    (``scene_from_mesh``: fitted to the unit box). What ombrage's writer left in the
    file's extras (the render settings, the exact camera, lights, materials and
    placements) is read back, so that a converted scene renders as it did. Returns
    (Scene, {name: light} of the glTF's own lights)."""
    path = Path(path)
    files = files or InputFiles()
    gltf = load_gltf_scene(path, files)
    w = _Where(str(path), srgb=srgb, files=files)
    extras = gltf.ombrage or {}
    try:
        render = RenderSettings(**w.table("render", extras.get("render", {}), RENDER_KEYS))
        w.srgb = render.encoding == "srgb"
        chosen = _gltf_camera(w, gltf, camera, extras)
        lights = ([_light(w, f"lights[{i}]", t) for i, t in enumerate(extras["lights"])]
                  if isinstance(extras.get("lights"), list) else list(gltf.lights))
        objects = _gltf_objects(w, gltf, path)
    except SceneError as error:
        raise SceneError(error.what, error.file or str(path), error.where) from None
    if chosen is None and not lights and not extras:     # a bare mesh in all but name: as ever
        return scene_from_mesh(path, files=files), {}
    scene = Scene(objects, lights if chosen is None or lights else Scene.default_lights(), chosen or Camera(),
                  render, str(path), inputs=tuple(files.read))
    if chosen is None:
        scene.frame_objects()
        scene.framed = True
    for i, obj in enumerate(scene.objects):
        obj.check(f"objects[{i}]")
    scene.check()
    if not objects:
        warnings.warn(f"{path}: the scene has no objects: the image will be only the background", UserWarning)
    return scene, ({} if "lights" in extras else dict(zip(gltf.light_names, lights)))


def _gltf_camera(w: _Where, gltf, name, extras: dict):
    """The camera to look through: the one named ``name`` (SceneError naming the others if
    none is), else the exact one ombrage's writer kept, else the first, else None."""
    if name is not None:
        names = [n for n, _ in gltf.cameras]
        if name not in names:
            w.fail("--camera", f"no camera named {cut(name)!r} in the file; its cameras: "
                               f"{', '.join(map(repr, names)) if names else 'none'}")
        return gltf.cameras[names.index(name)][1]
    if isinstance(extras.get("camera"), dict):
        return Camera(**w.table("camera", extras["camera"], CAMERA_KEYS))
    return gltf.cameras[0][1] if gltf.cameras else None


def _gltf_material(w: _Where, values: dict | None, where: str, file: str) -> Material:
    """The Material of a glTF primitive's material dict (io/gltf.py), its values checked as
    a scene file's (the extras of a file are input like any other), its textures read."""
    if values is None:
        return Material()
    coefficients = w.table(where, {k: v for k, v in values.items() if k in MATERIAL_KEYS and k not in TEXTURE_KEYS},
                           MATERIAL_KEYS)
    if "halo" in coefficients:
        coefficients["halo"] = Halo(**w.table(f"{where}.halo", coefficients["halo"], HALO_KEYS))
    maps = _file_material({k: v for k, v in values.items() if k in TEXTURE_KEYS}, {}, file, w.srgb, w.images, w.files)
    return Material(**coefficients, **maps)


def _gltf_objects(w: _Where, gltf, path: Path) -> list:
    """A SceneObject per primitive: placed where its node puts it (its transform applied
    to the vertices), or as ombrage's writer recorded its placement."""
    objects, parts = [], len(gltf.primitives)
    for index, prim in enumerate(gltf.primitives):
        material = _gltf_material(w, prim.material, f"objects[{index}].material", str(path))
        kept = prim.ombrage or {}
        placement = kept.get("placement")
        if isinstance(placement, dict):
            values = w.table(f"objects[{index}]", placement, {k: OBJECT_KEYS[k] for k in
                                                              ("translate", "rotate", "scale", "fit", "name")})
            origin = kept.get("origin") if isinstance(kept.get("origin"), dict) and \
                kept["origin"].get("primitive") in PRIMITIVES else None
            mesh = Mesh(prim.positions, prim.faces, prim.normals, prim.uvs, prim.colors, prim.name)
            objects.append(SceneObject(mesh, material, **values, origin=origin))
            continue
        positions, faces, normals = prim.baked()
        origin = {"mesh": str(path.resolve()), "part": index, "parts": parts, "fit": False,
                  "file_material": material}
        objects.append(SceneObject(Mesh(positions, faces, normals, prim.uvs, prim.colors, prim.name), material,
                                   origin=origin))
    return objects

