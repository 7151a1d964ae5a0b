"""A ``Scene`` -> a scene file (TOML or JSON) that ``load_scene`` reads back as the same
scene: the same image, bit for bit.

Every key is written out (nothing is left to a default that might change). Meshes are
written as what made them (``SceneObject.origin``, which the scene-file loader records):
a primitive by its parameters, a mesh file by its path; textures by their file's path or
their procedural table (``Texture.origin``). Paths are relative to the written file's
folder (``relative_to``) or absolute (``relative_to=None``). Whatever a scene file cannot
say (a mesh or a texture made from arrays in Python) is a SceneError naming its place.

The TOML is written by hand for this one schema, in the style of the examples (vectors
on one line, small tables inline); tests read every output back with ``tomllib``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from ..errors import ImageError, SceneError
from ..lights import LIGHT_TYPES, AreaLight
from ..material import Material

__all__ = [
    "camera_table",
    "light_table",
    "material_table",
    "object_tables",
    "render_table",
    "scene_dict",
    "scene_toml",
    "texture_spec",
    "toml_text",
    "write_scene",
]

TEXTURE_SLOTS = ("texture", "specular_map", "emission_map", "opacity_map")
LIGHT_NAMES = {cls: name for name, cls in LIGHT_TYPES.items()}
RENDER_FIELDS = ("width", "height", "shading", "reflection", "background", "encoding", "cull_backfaces",
                 "two_sided", "perspective_correct", "threads", "samples", "max_layers")
CAMERA_FIELDS = ("projection", "position", "target", "up", "fov_y", "height", "near", "far")
SHADOW_FIELDS = ("shadows", "shadow_map_size", "shadow_bias", "shadow_filter")     # shadow_map_size None: not written
LIGHT_FIELDS = {  # the scene file's keys of each type, in the order written (type, color, intensity first)
    "ambient": (),
    "point": ("position", "attenuation", "direction", "exponent", "halo", "range", *SHADOW_FIELDS),
    "directional": ("direction", *SHADOW_FIELDS),
    "spot": ("position", "direction", "cutoff", "exponent", "attenuation", "halo", "inner_cutoff", "range",
             *SHADOW_FIELDS),
    "area": ("position", "u", "v", "radius", "samples", "attenuation", *SHADOW_FIELDS),
}
MATERIAL_FIELDS = ("ambient", "diffuse", "specular", "emission", "shininess", "opacity", "alpha_mode",
                   "alpha_cutoff", "halo") + TEXTURE_SLOTS


def _plain(value):
    """Numbers, vectors and tables as plain Python values (numpy scalars become float/int)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if hasattr(value, "tolist"):                    # numpy arrays and scalars
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, int) or (hasattr(value, "dtype") and value.dtype.kind in "iu"):
        return int(value)
    return float(value)


def render_table(settings) -> dict:
    """The ``[render]`` table of RenderSettings (threads left out when None: all cores)."""
    table = {key: _plain(getattr(settings, key)) for key in RENDER_FIELDS}
    if table["threads"] is None:
        del table["threads"]
    return table


def camera_table(camera) -> dict:
    return {key: _plain(getattr(camera, key)) for key in CAMERA_FIELDS}


def light_table(light, where: str = "light") -> dict:
    """One ``[[lights]]`` table: type, color, intensity, then the keys of its type (a key
    whose value is None, such as an isotropic point light's direction, left out; an area
    light with a radius is a sphere: its u and v are not written)."""
    kind = LIGHT_NAMES.get(type(light))
    if kind is None:
        raise SceneError(f"cannot be written to a scene file: {type(light).__name__} is not a light type of "
                         f"the scene file ({', '.join(LIGHT_TYPES)})", where=where)
    table = {"type": kind, "color": _plain(light.color), "intensity": _plain(light.intensity)}
    for key in LIGHT_FIELDS[kind]:
        value = getattr(light, key)
        if value is None or (isinstance(light, AreaLight) and light.radius is not None and key in ("u", "v")):
            continue
        if key == "halo":
            value = {"radius": value.radius, "intensity": value.intensity}
        table[key] = _plain(value)
    return table


def texture_spec(texture, relative_to, where: str):
    """A texture as a scene file names it: its file's path or its procedural table."""
    origin = getattr(texture, "origin", None)
    if isinstance(origin, dict):
        return _plain(origin)
    if isinstance(origin, str):
        return _path(origin, relative_to)
    raise SceneError("cannot be written to a scene file: the texture was made from an array, not from an "
                     "image file or a procedural table (save it as an image and name that file)", where=where)


def _path(absolute: str, relative_to) -> str:
    """``absolute`` as written: relative to the folder ``relative_to`` (with / separators),
    or absolute if that is None (or on another drive)."""
    if relative_to is None:
        return str(absolute)
    try:
        return Path(os.path.relpath(absolute, Path(relative_to).resolve())).as_posix()
    except ValueError:
        return str(absolute)


def material_table(material: Material, relative_to, where: str, keys=MATERIAL_FIELDS, own=None) -> dict:
    """The ``[objects.material]`` table: coefficients, halo, maps and their sampling (one
    texture_filter and texture_wrap for all the maps, as the scene file has). ``own``: the
    mesh file's own material: a map that is its own is not written (the file gives it)."""
    table = {}
    keys = [k for k in keys if not (k in TEXTURE_SLOTS and own is not None and getattr(material, k) is not None
                                    and getattr(material, k) is getattr(own, k))]
    for key in keys:
        value = getattr(material, key)
        if key in TEXTURE_SLOTS:
            if value is not None:
                table[key] = texture_spec(value, relative_to, f"{where}.{key}")
        elif key == "halo":
            if value is not None:
                table[key] = {"color": _plain(value.color), "density": _plain(value.density)}
        else:
            table[key] = _plain(value)
    maps = [getattr(material, key) for key in keys if key in TEXTURE_SLOTS and getattr(material, key) is not None]
    for attribute in ("filter", "wrap"):
        values = {getattr(tex, attribute) for tex in maps}
        if len(values) > 1:
            raise SceneError(f"cannot be written to a scene file: its maps have different {attribute}s "
                             f"({', '.join(sorted(values))}); a scene file gives one texture_{attribute} for all",
                             where=f"{where}.texture_{attribute}")
        if values:
            table[f"texture_{attribute}"] = values.pop()
    return table


def _placement(obj) -> dict:
    table = {"fit": bool(obj.fit), "scale": _plain(obj.scale), "rotate": _plain(obj.rotate),
             "translate": _plain(obj.translate)}
    if obj.name:
        table = {"name": obj.name, **table}
    return table


def _groups(objects) -> list:
    """[(first index, objects)]: each object alone, or the run of parts of one mesh file entry."""
    groups, i = [], 0
    while i < len(objects):
        origin = objects[i].origin or {}
        parts = origin.get("parts", 1) if "mesh" in origin else 1
        run = objects[i:i + parts]
        complete = len(run) == parts and all((o.origin or {}).get("mesh") == origin.get("mesh")
                                             and (o.origin or {}).get("part") == k for k, o in enumerate(run))
        if parts > 1 and (origin.get("part") != 0 or not complete):
            raise SceneError(f"cannot be written to a scene file: it is part {origin.get('part', 0) + 1} of the "
                             f"{parts} of {origin.get('mesh')}, whose parts a scene file loads all together",
                             where=f"objects[{i}]")
        groups.append((i, run))
        i += len(run)
    return groups


def object_tables(objects, relative_to) -> list:
    """The ``[[objects]]`` tables (one per primitive, one per mesh file however many parts)."""
    return [_object_table(run, first, relative_to) for first, run in _groups(objects)]


def _object_table(run, first: int, relative_to) -> dict:
    where = f"objects[{first}]"
    obj, origin = run[0], run[0].origin
    if not origin or ("primitive" not in origin and "mesh" not in origin):
        raise SceneError("cannot be written to a scene file: its mesh was made in Python, not from a mesh file "
                         "or a primitive (set SceneObject.origin, e.g. {'primitive': 'sphere', 'segments': 32})",
                         where=where)
    if "primitive" in origin:                # every parameter, the defaults too
        table = {"primitive": origin["primitive"], **_primitive_parameters(origin)}
    else:
        table = {"mesh": _path(origin["mesh"], relative_to)}
    placements = [_placement(o) for o in run]
    if any(p != placements[0] for p in placements):
        raise SceneError(f"cannot be written to a scene file: the parts of {origin['mesh']} are placed differently",
                         where=where)
    table.update(placements[0])
    if "mesh" in origin:
        table["fit"] = bool(origin.get("fit", obj.fit)) if len(run) > 1 else bool(obj.fit)
    table["material"] = _group_material(run, relative_to, f"{where}.material")
    return table


def _primitive_parameters(origin: dict) -> dict:
    import inspect

    from ..primitives import PRIMITIVES

    signature = inspect.signature(PRIMITIVES[origin["primitive"]]).parameters
    return {k: _plain(origin.get(k, p.default)) for k, p in signature.items()}


def _group_material(run, relative_to, where: str) -> dict:
    """The material table of an entry. Several parts of a mesh file: each key their values
    agree on is written (it overrides every part's); a key they differ on is left out, so
    that each part takes its own file's value again, which each must then have."""
    if len(run) == 1:
        return material_table(run[0].material, relative_to, where, own=(run[0].origin or {}).get("file_material"))
    table = {}
    for key in MATERIAL_FIELDS:
        values = [getattr(o.material, key) for o in run]
        if all(_same(v, values[0]) for v in values):
            table.update(material_table(run[0].material, relative_to, where, keys=(key,)))
            continue
        for k, o in enumerate(run):
            own = getattr(o.origin.get("file_material") or Material(), key)
            if not _same(values[k], own):
                raise SceneError(f"cannot be written to a scene file: the parts of {o.origin['mesh']} have "
                                 f"different values of {key!r} that are not all their file's own",
                                 where=f"{where}.{key}")
    maps = [t for o in run for t in o.material.maps() if t is not None]
    for attribute in ("filter", "wrap"):
        values = {getattr(t, attribute) for t in maps}
        if len(values) == 1:
            table[f"texture_{attribute}"] = values.pop()
    return table


def _same(a, b) -> bool:
    """Whether two material values are the same for a scene file (textures by origin)."""
    if hasattr(a, "data") or hasattr(b, "data"):
        return a is b or (a is not None and b is not None and a.origin is not None and a.origin == b.origin
                          and a.filter == b.filter and a.wrap == b.wrap)
    return _plain(a if not hasattr(a, "__dataclass_fields__") else vars(a)) == \
        _plain(b if not hasattr(b, "__dataclass_fields__") else vars(b))


def scene_dict(scene, relative_to=None) -> dict:
    """The scene as the document a scene file holds (plain dicts, lists, numbers, strings).
    relative_to: the folder that paths are written relative to (None: absolute paths)."""
    try:
        return {"render": render_table(scene.render), "camera": camera_table(scene.camera),
                "lights": [light_table(light, f"lights[{i}]") for i, light in enumerate(scene.lights)],
                "objects": object_tables(scene.objects, relative_to)}
    except SceneError as error:
        raise SceneError(error.what, error.file or scene.source, error.where) from None


def scene_toml(scene, relative_to=None, header: str = "") -> str:
    """The scene as TOML text (see ``scene_dict``); ``header``: comment lines to put first."""
    return toml_text(scene_dict(scene, relative_to), header)


def write_scene(scene, path) -> Path:
    """Writes the scene to ``path`` (.toml or .json), paths relative to its folder;
    atomically: an existing file is replaced only by a whole new one."""
    from .images import atomic_write

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise SceneError(f"unknown scene file type {suffix or '(none)'!r}: expected .toml or .json", str(path))
    document = scene_dict(scene, path.parent)
    if suffix == ".json":
        text = json.dumps(document, indent=2) + "\n"
    else:
        text = toml_text(document, f"Written by ombrage from {scene.source}" if scene.source else "")
    try:
        atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    except ImageError as error:
        raise SceneError(error.what, str(path)) from None
    return path


# --- TOML text ----------------------------------------------------------------------

def toml_text(document: dict, header: str = "") -> str:
    """A scene document as TOML: [render], [camera], then [[lights]] and [[objects]] (with
    their [objects.material]); small tables (halos, procedural textures) inline."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if "lights" in document and not document["lights"]:
        lines.append("lights = []")
    for name in ("render", "camera"):
        if name in document:
            lines += ["", f"[{name}]", *_pairs(document[name])]
    for name in ("lights", "objects"):
        for table in document.get(name, []):
            simple = {k: v for k, v in table.items() if k != "material"}
            lines += ["", f"[[{name}]]", *_pairs(simple)]
            if "material" in table:
                lines += [f"[{name}.material]", *_pairs(table["material"])]
    return "\n".join(lines).lstrip("\n") + "\n"


def _pairs(table: dict) -> list:
    return [f"{_key(k)} = {_value(v)}" for k, v in table.items()]


def _key(key: str) -> str:
    return key if key and all(c.isascii() and (c.isalnum() or c in "_-") for c in key) else _string(key)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise SceneError(f"cannot write the non-finite number {value} to a scene file")
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }" if value else "{}"
    raise SceneError(f"cannot write {type(value).__name__} to a scene file")


def _string(text: str) -> str:
    """A TOML basic string: JSON's escapes are TOML's, less DEL, which TOML wants escaped."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")
