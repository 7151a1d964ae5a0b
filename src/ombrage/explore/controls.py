"""The page's controls, generated from the scene's keys (``keys.describe``): one per key,
``name`` = its path; a vector's components are controls of their own (``PATH[k]``)."""

from __future__ import annotations

from .. import keys as scene_keys

__all__ = ["controls", "groups"]

# slider (low, high, step) per key name, for dragging; the number box beside it takes any value
SLIDERS = {"shininess": (0, 256, 1), "intensity": (0, 4, 0.01), "fov_y": (5, 150, 0.5), "cutoff": (0, 90, 0.5),
           "exponent": (0, 128, 0.5), "opacity": (0, 1, 0.01), "alpha_cutoff": (0, 1, 0.01), "density": (0, 20, 0.1),
           "radius": (0.01, 2, 0.01), "height": (0.1, 10, 0.05), "near": (0.01, 10, 0.01), "far": (1, 1000, 1),
           "samples": (1, 64, 1), "segments": (3, 128, 1), "rings": (2, 64, 1), "divisions": (1, 64, 1),
           "subdivisions": (0, 5, 1), "major": (0.05, 2, 0.01), "minor": (0.01, 1, 0.01), "size": (0.1, 10, 0.05),
           "max_layers": (1, 64, 1)}
COMPONENT_SLIDERS = {"direction": (-1, 1, 0.01), "up": (-1, 1, 0.01), "attenuation": (0, 2, 0.01),
                     "rotate": (-180, 180, 1), "scale": (0.05, 4, 0.01), "emission": (0, 4, 0.01),
                     "u": (-4, 4, 0.01), "v": (-4, 4, 0.01)}
OPTIONAL = {"direction": [0.0, 0.0, -1.0], "halo": {}, "radius": 0.5}      # what "add" sets
HIDDEN = {"render.threads"}


def _label(path: str) -> str:
    return path.rsplit(".", 1)[-1]


def _group(path: str, scene) -> str:
    parts = scene_keys.parse(path)
    if parts[0] in ("render", "camera"):
        return parts[0]
    if parts[0] == "lights":
        return f"lights[{parts[1]}]"
    return f"objects[{parts[1]}].material" if len(parts) > 2 and parts[2] == "material" else f"objects[{parts[1]}]"


def _slider(path: str, name: str, value, kind: str):
    if path in ("render.width", "render.height"):
        return None                                   # a size is typed
    if kind == "color":
        return [0, 4 if name == "emission" else 1, 0.01]
    if name in SLIDERS:
        return list(SLIDERS[name])
    if kind in ("vec3", "scale") or name in COMPONENT_SLIDERS:
        if name in COMPONENT_SLIDERS:
            return list(COMPONENT_SLIDERS[name])
        reach = max(5.0, 2 * max((abs(v) for v in value), default=0.0)) if isinstance(value, list) else 5.0
        return [-round(reach), round(reach), 0.01]
    return None


def controls(scene) -> list:
    """One dict per key: name (the path), group, label, kind, value, choices, slider
    [low, high, step] (None: a number box alone), optional (None removes it: "add" sets
    ``default``); a halo's keys as its ``fields``."""
    out = []
    for key in scene_keys.describe(scene):
        if key.path in HIDDEN:
            continue
        name = _label(key.path)
        numeric = key.kind in ("number", "integer", "vec3", "color", "scale")
        item = {"name": key.path, "group": _group(key.path, scene), "label": name, "kind": key.kind,
                "value": key.value, "choices": list(key.choices) if key.choices else None,
                "slider": _slider(key.path, name, key.value, key.kind) if numeric else None,
                "optional": _optional(scene, key.path, name), "default": OPTIONAL.get(name)}
        if key.kind == "table":                       # a halo: its keys as controls of their own
            item["fields"] = _halo_fields(key.path, key.value)
        out.append(item)
    return out


def _optional(scene, path: str, name: str) -> bool:
    """Whether the key may be absent (None): halos, an area light's radius, a point light's direction."""
    if name == "direction":
        return scene_keys.get_value(scene, path.rsplit(".", 1)[0] + ".type") == "point"
    return name in ("halo", "radius")


def _halo_fields(path: str, value) -> list:
    names = ("color", "density") if ".material." in path else ("radius", "intensity")
    fields = []
    for name in names:
        v = value.get(name) if value else None
        kind = "color" if name == "color" else "number"
        fields.append({"name": f"{path}.{name}", "label": name, "kind": kind, "value": v,
                       "slider": _slider(f"{path}.{name}", name, v, kind)})
    return fields


def groups(items: list) -> list:
    """The group names in order."""
    return list(dict.fromkeys(item["group"] for item in items))
