"""The scene file's keys as paths into a ``Scene``: ``render.shading``, ``camera.fov_y``,
``lights[1].position[0]``, ``objects[0].material.shininess``, ``lights[0].halo.radius``.

One vocabulary for the explorer's controls, animation tracks, command-line overrides and
error messages (``SceneError.where``). ``get_value`` reads a key as the scene file would
hold it (plain numbers, lists, strings, tables; None where unset); ``set_value`` changes
one, validated exactly as ``load_scene`` validates the file (the same conversions and the
same checks): a bad value raises SceneError naming the key's path, and changes nothing.

``set_value`` never changes an object in place: it replaces the one it changes (the
light, the material, the camera, the settings) by a new one, so a copy of the scene's
lists (``snapshot``) being rendered on another thread is never disturbed.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import inspect
import re
from dataclasses import dataclass
from pathlib import Path

from .errors import SceneError
from .io import scene_file as sf
from .io import scene_writer as sw
from .lights import LIGHT_TYPES
from .material import ALPHA_MODES, Halo
from .scene import ENCODINGS, REFLECTIONS, SHADINGS, Scene
from .texture import FILTERS, WRAPS

__all__ = [
    "Key",
    "add_light",
    "describe",
    "format_path",
    "get_value",
    "parse",
    "remove_light",
    "set_value",
    "snapshot",
]

_PATH = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\]|\.[A-Za-z_][A-Za-z0-9_]*)*")
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
COLOR_KEYS = {"background", "color", "ambient", "diffuse", "specular", "emission"}
PLACEMENT_KEYS = ("name", "fit", "scale", "rotate", "translate")
# None removes them: isotropic, no halo, a rectangle, a hard-edged spot, no range, the default map size
OPTIONAL_LIGHT_KEYS = ("direction", "halo", "radius", "inner_cutoff", "range", "shadow_map_size")
TEXTURE_SLOTS = sw.TEXTURE_SLOTS
# Ranges of the checks (scene.py, lights.py, material.py, io/scene_file.py), as hints for
# controls; the checks themselves decide. (low, high); None: no bound.
RANGES = {"fov_y": (0.0, 180.0), "cutoff": (0.0, 90.0), "inner_cutoff": (0.0, 90.0), "range": (0.0, None),
          "opacity": (0.0, 1.0), "alpha_cutoff": (0.0, 1.0),
          "shininess": (0.0, None), "exponent": (0.0, None), "intensity": (0.0, None), "density": (0.0, None),
          "radius": (0.0, None), "near": (0.0, None), "far": (0.0, None), "height": (0.0, None),
          "max_layers": (1, 64), "width": (1, 16384), "threads": (1, None), "samples": (1, 4096),
          "shadow_map_size": (16, 8192), "shadow_bias": (0.0, 64.0), "shadow_filter": (0, 8),
          **sf.PRIMITIVE_INT_RANGE}
CHOICES = {("render", "shading"): SHADINGS, ("render", "reflection"): REFLECTIONS,
           ("render", "encoding"): ENCODINGS, ("render", "samples"): (1, 4, 9, 16),
           ("camera", "projection"): ("perspective", "orthographic"), ("lights", "type"): tuple(LIGHT_TYPES),
           ("material", "alpha_mode"): ALPHA_MODES, ("material", "texture_filter"): FILTERS,
           ("material", "texture_wrap"): WRAPS, ("objects", "primitive"): tuple(sf.PRIMITIVES)}


def parse(path: str) -> tuple:
    """``"lights[1].position[0]"`` -> ``("lights", 1, "position", 0)``."""
    if not isinstance(path, str) or _PATH.fullmatch(path) is None:
        raise SceneError(f"not a key path: expected names joined by '.' and indices such as [0] "
                         f"(e.g. 'lights[1].position[0]'), got {path!r}", where=str(path))
    return tuple(name if name else int(index) for name, index in _PART.findall(path))


def format_path(parts) -> str:
    """The inverse of ``parse``."""
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


# --- where a key lives ----------------------------------------------------------------

@dataclass(frozen=True)
class _Target:
    """A key of one entity: ``entity`` ("render", "camera", "light", "object" or
    "material"), ``index`` (lights and objects), ``key`` its name, ``rest`` the parts
    inside its value (a component, a sub-key), ``path`` the whole path."""

    entity: str
    index: int | None
    key: str
    rest: tuple
    path: str


def _locate(scene: Scene, path: str) -> _Target:
    parts = parse(path)
    head = parts[0]
    if head in ("render", "camera"):
        schema = sf.RENDER_KEYS if head == "render" else sf.CAMERA_KEYS
        key = _key_in(parts, 1, schema, path)
        return _Target(head, None, key, parts[2:], path)
    if head in ("lights", "objects"):
        items = scene.lights if head == "lights" else scene.objects
        if len(parts) < 2 or not isinstance(parts[1], int):
            raise SceneError(f"expected an index: {head}[0] to {head}[{len(items) - 1}]", where=path)
        index = parts[1]
        if index >= len(items):
            raise SceneError(f"no such {head[:-1]}: the scene has {len(items)} ({head}[0] to "
                             f"{head}[{len(items) - 1}])" if items else f"no such {head[:-1]}: the scene has none",
                             where=path)
        if head == "lights":
            kind = sw.LIGHT_NAMES.get(type(items[index]), "point")
            key = _key_in(parts, 2, {**sf.COMMON_LIGHT_KEYS, **sf.LIGHT_KEYS[kind]}, path)
            return _Target("light", index, key, parts[3:], path)
        if len(parts) > 2 and parts[2] == "material":
            key = _key_in(parts, 3, sf.MATERIAL_KEYS, path)
            return _Target("material", index, key, parts[4:], path)
        key = _key_in(parts, 2, _object_schema(items[index]), path)
        return _Target("object", index, key, parts[3:], path)
    near = difflib.get_close_matches(str(head), list(sf.TOP_KEYS), n=1, cutoff=0.5)
    raise SceneError(f"unknown key {head!r}" + (f"; did you mean {near[0]!r}?" if near else
                                                 f"; valid keys: {', '.join(sf.TOP_KEYS)}"), where=path)


def _key_in(parts, at: int, schema: dict, path: str) -> str:
    if len(parts) <= at or not isinstance(parts[at], str):
        raise SceneError(f"expected a key of {format_path(parts[:at])}: {', '.join(sorted(schema))}", where=path)
    key = parts[at]
    if key not in schema:
        near = difflib.get_close_matches(key, list(schema), n=1, cutoff=0.5)
        hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(sorted(schema))}"
        raise SceneError(f"unknown key {key!r}{hint}", where=path)
    return key


def _object_schema(obj) -> dict:
    schema = {k: v for k, v in sf.OBJECT_KEYS.items() if k != "material"}
    origin = obj.origin or {}
    if "primitive" in origin:
        schema.update(sf.PRIMITIVE_KEYS[origin["primitive"]])
    return schema


# --- reading ------------------------------------------------------------------------

def get_value(scene: Scene, path: str):
    """The value of a key as the scene file holds it (None where the scene has none,
    e.g. an isotropic point light's direction)."""
    target = _locate(scene, path)
    value = _entity_value(scene, target)
    for depth, part in enumerate(target.rest):
        value = _step(value, part, target, depth)
    return copy.deepcopy(value)


def _step(value, part, target: _Target, depth: int):
    """value[part] (part: the depth-th of target.rest), or SceneError if it has none."""
    parts = parse(target.path)
    here = format_path(parts[:len(parts) - len(target.rest) + depth])
    if isinstance(part, int):
        if not isinstance(value, list) or part >= len(value):
            size = f"has {len(value)} components" if isinstance(value, list) else "is not a vector"
            raise SceneError(f"no component [{part}]: {here} {size}", where=target.path)
        return value[part]
    if not isinstance(value, dict) or part not in value:
        keys = f": {', '.join(value)}" if isinstance(value, dict) else ""
        raise SceneError(f"no key {part!r} in {here}{keys}", where=target.path)
    return value[part]


def _entity_value(scene: Scene, t: _Target):
    if t.entity == "render":
        return sw._plain(getattr(scene.render, t.key))
    if t.entity == "camera":
        return sw._plain(getattr(scene.camera, t.key))
    if t.entity == "light":
        light = scene.lights[t.index]
        if t.key == "type":
            return sw.LIGHT_NAMES[type(light)]
        value = getattr(light, t.key)
        return {"radius": value.radius, "intensity": value.intensity} if t.key == "halo" and value else sw._plain(value)
    obj = scene.objects[t.index]
    if t.entity == "object":
        origin = obj.origin or {}
        if t.key in PLACEMENT_KEYS:
            return sw._plain(getattr(obj, t.key))
        if t.key == "primitive":
            return origin.get("primitive")
        if t.key == "mesh":
            return origin.get("mesh")
        default = inspect.signature(sf.PRIMITIVES[origin["primitive"]]).parameters[t.key].default
        return sw._plain(origin.get(t.key, default))
    material = obj.material
    if t.key in ("texture_filter", "texture_wrap"):
        maps = [m for m in material.maps() if m is not None]
        return getattr(maps[0], t.key.split("_")[1]) if maps else None
    if t.key in TEXTURE_SLOTS:
        texture = getattr(material, t.key)
        return None if texture is None else texture.origin if texture.origin is not None else texture.name
    if t.key == "halo":
        return {"color": list(material.halo.color), "density": material.halo.density} if material.halo else None
    return sw._plain(getattr(material, t.key))


# --- writing ------------------------------------------------------------------------

def set_value(scene: Scene, path: str, value, check_path=None) -> None:
    """Sets a key (as the scene file would give it: numbers, lists, strings, tables; None
    removes an optional key: a halo, a texture, a point light's direction).

    Validated as ``load_scene`` validates the file; on a bad value SceneError naming
    ``path`` and the scene is unchanged. File paths (textures, meshes) are relative to the
    scene file's folder; ``check_path(path: Path, where: str)``, if given, is called with
    each resolved path before it is read (to refuse some: it raises SceneError)."""
    try:
        target = _locate(scene, path)
        if target.rest:
            value = _with_part(_entity_value(scene, target), target, value)
        candidate = _candidate(scene, target, value, check_path)
        candidate.check()
    except SceneError as error:
        raise SceneError(error.what, error.file or scene.source, error.where or path) from None
    scene.render, scene.camera = candidate.render, candidate.camera
    scene.lights[:], scene.objects[:] = candidate.lights, candidate.objects


def _with_part(whole, target: _Target, value):
    """The key's whole value with the part that ``target.rest`` names replaced by value."""
    if whole is None and target.key == "halo":             # a sub-key of a halo not there yet: from the defaults
        whole = {"color": list(Halo().color), "density": Halo().density} if target.entity == "material" \
            else {"radius": 0.3, "intensity": 0.5}
    whole = copy.deepcopy(whole)
    holder = whole
    for depth, part in enumerate(target.rest[:-1]):
        holder = _step(holder, part, target, depth)
    _step(holder, target.rest[-1], target, len(target.rest) - 1)            # it exists
    holder[target.rest[-1]] = value
    return whole


def _candidate(scene: Scene, t: _Target, value, check_path) -> Scene:
    """A new scene (new lists, the changed entity new, the others shared) with the key set."""
    new = Scene(list(scene.objects), list(scene.lights), scene.camera, scene.render, scene.source)
    w = sf._Where(scene.source, srgb=scene.render.encoding == "srgb")
    if t.entity == "render":
        new.render = _render(w, scene.render, t.key, value)
        if new.render.encoding != scene.render.encoding:
            new.objects = [_redecode(obj, new.render.encoding == "srgb") for obj in scene.objects]
    elif t.entity == "camera":
        table = {**sw.camera_table(scene.camera), t.key: value}
        new.camera = type(scene.camera)(**w.table("camera", table, sf.CAMERA_KEYS))
    elif t.entity == "light":
        new.lights[t.index] = _light(w, scene.lights[t.index], t, value)
    elif t.entity == "object":
        new.objects[t.index:t.index + 1] = _object(w, scene, t, value, check_path)
    else:
        obj = scene.objects[t.index]
        material = _material(w, scene, obj.material, t, value, check_path)
        new.objects[t.index] = dataclasses.replace(obj, material=material)
    return new


def _render(w, settings, key: str, value):
    table = {**sw.render_table(settings), key: value}
    if value is None:
        if key != "threads":
            w.fail(f"render.{key}", "must have a value (only threads can be removed: all cores)")
        del table[key]
    values = w.table("render", table, sf.RENDER_KEYS)
    if any(c < 0 for c in values.get("background", ())):                   # as load_scene
        w.fail("render.background", f"must be >= 0, got {list(values['background'])}")
    return type(settings)(**values)


def _redecode(obj, srgb: bool):
    """The object with its image textures read again for the new encoding (load_scene
    decodes them from sRGB when ``encoding = "srgb"``)."""
    from .io.textures import texture_from_file

    maps = {}
    for slot in TEXTURE_SLOTS:
        tex = getattr(obj.material, slot)
        if tex is not None and isinstance(tex.origin, str):
            maps[slot] = texture_from_file(tex.origin, srgb, tex.filter, tex.wrap)
    return dataclasses.replace(obj, material=dataclasses.replace(obj.material, **maps)) if maps else obj


def _light(w, light, t: _Target, value):
    table = {**sw.light_table(light, f"lights[{t.index}]")}
    if t.key == "type":
        keys = {**sf.COMMON_LIGHT_KEYS, **sf.LIGHT_KEYS.get(value, {})} if isinstance(value, str) else {}
        table = {k: v for k, v in table.items() if k in keys}
    if value is None:
        if t.key not in OPTIONAL_LIGHT_KEYS:
            w.fail(t.path, f"must have a value (only {', '.join(OPTIONAL_LIGHT_KEYS)} can be removed)")
        table.pop(t.key, None)
    else:
        table[t.key] = value
    return sf._light(w, f"lights[{t.index}]", table)


def _object(w, scene: Scene, t: _Target, value, check_path) -> list:
    obj = scene.objects[t.index]
    where = f"objects[{t.index}]"
    origin = obj.origin or {}
    if t.key in PLACEMENT_KEYS and t.key != "fit" or origin.get("parts", 1) == 1 and t.key == "fit":
        converted = w.convert(t.path, value, sf.OBJECT_KEYS[t.key])
        new = dataclasses.replace(obj, **{t.key: converted})
        new.check(where)
        if not sf._placeable(new):
            w.fail(where, sf.UNPLACEABLE)
        return [new]
    if origin.get("parts", 1) > 1:
        w.fail(t.path, f"is part {origin['part'] + 1} of the {origin['parts']} of {origin['mesh']}: its mesh "
                       "can only be changed in the scene file")
    table = sw.object_tables([obj], None)[0]
    if t.key == "primitive" and value != origin.get("primitive"):   # another one: its parameters at their defaults
        table = {k: v for k, v in table.items() if k not in sf.PRIMITIVE_KEYS.get(origin.get("primitive"), {})}
        table.pop("mesh", None)
    if t.key == "mesh":
        table.pop("primitive", None)
        table = {k: v for k, v in table.items() if k not in sf.PRIMITIVE_KEYS.get(origin.get("primitive"), {})}
        if isinstance(value, str) and check_path is not None:
            check_path(_folder(scene) / value, t.path)
    table[t.key] = value
    objects = sf._objects(w, where, table, _folder(scene), {})
    if len(objects) != 1:
        w.fail(t.path, f"the mesh file has {len(objects)} parts: a key changes one object; load a scene file "
                       "that names it instead")
    return objects


def _folder(scene: Scene) -> Path:
    return Path(scene.source).parent if scene.source else Path.cwd()


def _material(w, scene: Scene, material, t: _Target, value, check_path):
    where = f"objects[{t.index}].material"
    if t.key in TEXTURE_SLOTS:
        return dataclasses.replace(material, **{t.key: _texture(w, scene, material, t, value, check_path)})
    if t.key in ("texture_filter", "texture_wrap"):
        kind = t.key.split("_")[1]
        allowed = FILTERS if kind == "filter" else WRAPS
        value = w.convert(t.path, value, str)
        if value not in allowed:
            w.fail(t.path, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")
        maps = {slot: dataclasses.replace(tex, **{kind: value}) for slot, tex in zip(TEXTURE_SLOTS, material.maps())
                if tex is not None}
        return dataclasses.replace(material, **maps)
    if t.key == "halo":
        halo = None if value is None else Halo(**w.table(f"{where}.halo", value, sf.HALO_KEYS))
        new = dataclasses.replace(material, halo=halo)
    elif value is None:
        w.fail(t.path, "must have a value (only halos and maps can be removed)")
    else:
        new = dataclasses.replace(material, **{t.key: w.convert(t.path, value, sf.MATERIAL_KEYS[t.key])})
    new.check(where)
    return new


def _texture(w, scene: Scene, material, t: _Target, value, check_path):
    """The texture a map key names (None: no map), sampled as the material's maps are."""
    from .io.textures import texture_from_spec

    if value is None:
        return None
    value = w.convert(t.path, value, "texture")
    maps = [m for m in material.maps() if m is not None]
    filter, wrap = (maps[0].filter, maps[0].wrap) if maps else ("trilinear", "repeat")
    if isinstance(value, str) and check_path is not None:
        check_path(_folder(scene) / value, t.path)
    return texture_from_spec(value, _folder(scene), w.srgb, filter, wrap, t.path)


# --- lights: adding and removing ----------------------------------------------------

def add_light(scene: Scene, table, index: int | None = None) -> int:
    """Adds a light from its scene-file table (e.g. ``{"type": "point", "position":
    [1, 2, 3]}``, or just a type name) at ``index`` (default: last); returns its index."""
    table = {"type": table} if isinstance(table, str) else table
    index = len(scene.lights) if index is None else index
    if not (isinstance(index, int) and 0 <= index <= len(scene.lights)):
        raise SceneError(f"must be an index in [0, {len(scene.lights)}], got {index!r}", scene.source, "lights")
    w = sf._Where(scene.source, srgb=scene.render.encoding == "srgb")
    try:
        light = sf._light(w, f"lights[{index}]", table)
    except SceneError as error:
        raise SceneError(error.what, error.file or scene.source, error.where) from None
    scene.lights.insert(index, light)
    return index


def remove_light(scene: Scene, index: int) -> None:
    """Removes ``lights[index]``."""
    if not (isinstance(index, int) and 0 <= index < len(scene.lights)):
        raise SceneError(f"no such light: the scene has {len(scene.lights)}", scene.source, f"lights[{index}]")
    del scene.lights[index]


def snapshot(scene: Scene) -> Scene:
    """A copy that ``set_value`` on ``scene`` will not change (new lists; the objects in
    them shared, since set_value replaces rather than changes them)."""
    return Scene(list(scene.objects), list(scene.lights), scene.camera, scene.render, scene.source)


# --- the vocabulary of a scene --------------------------------------------------------

@dataclass(frozen=True)
class Key:
    """One key of a scene: its path, its kind ("number", "integer", "bool", "choice",
    "vec3", "color", "scale", "string", "texture", "table"), its value, the values it may
    take (choices) and the range its checks allow (low, high; None: no bound)."""

    path: str
    kind: str
    value: object
    choices: tuple | None = None
    low: float | None = None
    high: float | None = None


def describe(scene: Scene) -> list:
    """Every key of the scene, in the order of its file: [render], [camera], each light
    (its type's keys), each object (placement, primitive parameters, material)."""
    keys = []
    for head, schema in (("render", sf.RENDER_KEYS), ("camera", sf.CAMERA_KEYS)):
        keys += [_key(scene, f"{head}.{k}", kind, (head, k)) for k, kind in schema.items()]
    for i, light in enumerate(scene.lights):
        kind = sw.LIGHT_NAMES.get(type(light))
        schema = {**sf.COMMON_LIGHT_KEYS, **sf.LIGHT_KEYS.get(kind, {})}
        keys += [_key(scene, f"lights[{i}].{k}", v, ("lights", k)) for k, v in schema.items()]
    for i, obj in enumerate(scene.objects):
        schema = _object_schema(obj)
        schema.pop("mesh" if "primitive" in (obj.origin or {}) else "primitive", None)
        keys += [_key(scene, f"objects[{i}].{k}", v, ("objects", k)) for k, v in schema.items()]
        keys += [_key(scene, f"objects[{i}].material.{k}", v, ("material", k)) for k, v in sf.MATERIAL_KEYS.items()]
    return keys


def _key(scene: Scene, path: str, kind, family: tuple) -> Key:
    name = family[1]
    value = get_value(scene, path)
    choices = CHOICES.get(family)
    if choices is not None:
        label = "choice"
    elif kind is sf.VEC3:
        label = "color" if name in COLOR_KEYS else "vec3"
    else:
        label = {bool: "bool", int: "integer", float: "number", str: "string", dict: "table",
                 "texture": "texture", "scale": "scale"}[kind]
    low, high = RANGES.get(name, (None, None))
    if name == "height" and family[0] == "render":
        low, high = RANGES["width"]
    return Key(path, label, value, choices, low, high)
