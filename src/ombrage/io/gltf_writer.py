"""A ``Scene`` -> glTF 2.0 (.glb or a self-contained .gltf) with KHR_lights_punctual, its
camera and its materials; ``ombrage render`` of the written file gives the same image as
the scene, bit for bit (docs/gltf.md says how, and what other viewers see).

Two readers are written for. A glTF viewer (Blender, three.js) reads the core: meshes
(float32), node matrices, the camera, punctual lights and metallic-roughness materials
that the rule of docs/gltf.md maps back to the course's coefficients. ombrage reads, in
the ``extras`` that every viewer ignores, what the core cannot say exactly: the float64
vertices, each object's placement, the material's coefficients, the textures' float
texels, the render settings, the camera and every light as the scene file gives them.
``limits(scene)`` lists what a viewer other than ombrage will not show.
"""

from __future__ import annotations

import io
import json
import struct
from pathlib import Path

import numpy as np

from ..errors import ImageError, SceneError
from ..lights import AmbientLight, AreaLight, DirectionalLight, PointLight, SpotLight
from .gltf import DIELECTRIC_F0, MAX_SHININESS, OMBRAGE_EXTRAS
from .scene_writer import camera_table, light_table, render_table

__all__ = ["gltf_bytes", "write_gltf", "limits", "roughness_of"]

FLOAT, UINT32 = 5126, 5125
FILTERS = {"nearest": (9728, 9728), "bilinear": (9729, 9729), "trilinear": (9729, 9987)}   # (mag, min)
WRAPS = {"repeat": 10497, "clamp": 33071, "mirror": 33648}
PUNCTUAL = "KHR_lights_punctual"
USED = (PUNCTUAL, "KHR_materials_specular", "KHR_materials_emissive_strength")


def roughness_of(shininess: float) -> float:
    """The perceptual roughness whose lobe io/gltf.shininess_of maps to ``shininess``:
    n = 2 / roughness^4 - 2."""
    if shininess >= MAX_SHININESS:
        return (2.0 / (MAX_SHININESS + 2.0)) ** 0.25
    return (2.0 / (float(shininess) + 2.0)) ** 0.25


class _Builder:
    """The document and its one binary buffer, grown as the scene is written."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.doc = {"asset": {"version": "2.0", "generator": "ombrage"}, "scene": 0, "scenes": [{"nodes": []}],
                    "nodes": [], "meshes": [], "materials": [], "accessors": [], "bufferViews": [], "buffers": [],
                    "textures": [], "images": [], "samplers": [], "cameras": [],
                    "extensionsUsed": list(USED), "extensions": {PUNCTUAL: {"lights": []}}}

    def view(self, data: bytes) -> int:
        """A new bufferView of ``data`` (4-byte aligned); its index."""
        self.blob += bytes(-len(self.blob) % 4)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)})
        self.blob += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values: np.ndarray, kind: str, bounds: bool = False) -> int:
        """An accessor of float32 (or uint32 for "SCALAR" indices) ``values``; its index."""
        integer = kind == "SCALAR"
        data = np.ascontiguousarray(values, np.uint32 if integer else np.float32)
        item = {"bufferView": self.view(data.tobytes()), "componentType": UINT32 if integer else FLOAT,
                "count": int(len(data)), "type": kind}
        if bounds and len(data):
            item["min"], item["max"] = data.min(axis=0).tolist(), data.max(axis=0).tolist()
        self.doc["accessors"].append(item)
        return len(self.doc["accessors"]) - 1

    def node(self, node: dict) -> int:
        self.doc["nodes"].append(node)
        self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)
        return len(self.doc["nodes"]) - 1


def _matrix(m: np.ndarray) -> list:
    """A node's ``matrix``: column-major."""
    return np.asarray(m, np.float64).T.reshape(-1).tolist()


def _frame(forward, up=None) -> np.ndarray:
    """(4, 4) rotation whose -Z is ``forward`` and whose +Y is as near ``up`` as it can be."""
    f = np.asarray(forward, np.float64) / np.linalg.norm(forward)
    up = np.asarray(up if up is not None else ((0, 1, 0) if abs(f[1]) < 0.99 else (1, 0, 0)), np.float64)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = s, np.cross(s, f), -f
    return m


def gltf_bytes(scene, binary: bool = True) -> bytes:
    """The scene as a GLB (``binary``) or as a .gltf whose buffer is a data: URI."""
    scene = scene.validated()
    b = _Builder()
    textures: dict = {}
    for i, obj in enumerate(scene.objects):
        _object(b, obj, i, scene, textures)
    _camera(b, scene)
    for light in scene.lights:
        _light(b, light)
    b.doc["scenes"][0]["extras"] = {OMBRAGE_EXTRAS: {
        "render": render_table(scene.render), "camera": camera_table(scene.camera),
        "lights": [light_table(light, f"lights[{i}]") for i, light in enumerate(scene.lights)]}}
    b.doc["buffers"].append({"byteLength": len(b.blob)})
    doc = {k: v for k, v in b.doc.items() if v != []}
    if not binary:
        import base64

        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(b.blob)).decode()
        return json.dumps(doc, allow_nan=False).encode()
    text = json.dumps(doc, allow_nan=False).encode()
    text += b" " * (-len(text) % 4)
    blob = bytes(b.blob) + bytes(-len(b.blob) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON" + text
            + struct.pack("<I", len(blob)) + b"BIN\0" + blob)


def write_gltf(scene, path) -> Path:
    """Writes the scene to ``path`` (.glb or .gltf), atomically: an existing file is
    replaced only by a whole new one."""
    from .images import atomic_write

    path = Path(path)
    if path.suffix.lower() not in (".glb", ".gltf"):
        raise SceneError(f"unknown glTF file type {path.suffix or '(none)'!r}: expected .glb or .gltf", str(path))
    data = gltf_bytes(scene, binary=path.suffix.lower() == ".glb")
    try:
        atomic_write(path, lambda tmp: Path(tmp).write_bytes(data))
    except ImageError as error:
        raise SceneError(error.what, str(path)) from None
    return path


# --- objects ---------------------------------------------------------------------------

def _object(b: _Builder, obj, index: int, scene, textures: dict) -> None:
    mesh = obj.mesh
    if not len(mesh.faces):                 # nothing drawn (and glTF's accessors hold at least one value)
        return
    attributes = {"POSITION": b.accessor(mesh.positions, "VEC3", bounds=True),
                  "NORMAL": b.accessor(mesh.vertex_normals, "VEC3")}
    exact = {"POSITION": b.view(np.ascontiguousarray(mesh.positions, "<f8").tobytes())}
    if mesh.normals is not None:
        exact["NORMAL"] = b.view(np.ascontiguousarray(mesh.normals, "<f8").tobytes())
    if mesh.uvs is not None:
        uvs = np.asarray(mesh.uvs, np.float64)
        attributes["TEXCOORD_0"] = b.accessor(np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]]), "VEC2")
        exact["TEXCOORD_0"] = b.view(np.ascontiguousarray(uvs, "<f8").tobytes())
    if mesh.colors is not None:
        attributes["COLOR_0"] = b.accessor(mesh.colors, "VEC3")
        exact["COLOR_0"] = b.view(np.ascontiguousarray(mesh.colors, "<f8").tobytes())
    kept = {"float64": exact, "computed_normals": mesh.normals is None,
            "placement": {"translate": list(obj.translate), "rotate": list(obj.rotate),
                          "scale": obj.scale if np.ndim(obj.scale) == 0 else list(obj.scale), "fit": obj.fit,
                          "name": obj.name}}
    if isinstance(obj.origin, dict) and "primitive" in obj.origin:
        kept["origin"] = {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in obj.origin.items()}
    primitive = {"attributes": attributes, "indices": b.accessor(mesh.faces.reshape(-1), "SCALAR"),
                 "material": _material(b, obj.material, scene, textures), "extras": {OMBRAGE_EXTRAS: kept}}
    b.doc["meshes"].append({"name": mesh.name or obj.name or f"object {index}", "primitives": [primitive]})
    name = obj.name or mesh.name or f"object {index}"
    b.node({"name": name, "mesh": len(b.doc["meshes"]) - 1, "matrix": _matrix(obj.world_from_object())})


def _material(b: _Builder, material, scene, textures: dict) -> int:
    diffuse = np.clip(np.asarray(material.diffuse, np.float64), 0.0, 1.0)
    roughness = roughness_of(material.shininess)
    keep = (1.0 - roughness) ** 2
    f0 = np.asarray(material.specular, np.float64) / keep / DIELECTRIC_F0 if keep > 0 else np.zeros(3)
    emission = np.asarray(material.emission, np.float64)
    strength = max(1.0, float(emission.max()))
    mode = {"opaque": "OPAQUE", "mask": "MASK"}.get(material.alpha_mode, "BLEND" if material.transparent else "OPAQUE")
    out = {"pbrMetallicRoughness": {"baseColorFactor": [*diffuse.tolist(), float(material.opacity)],
                                    "metallicFactor": 0.0, "roughnessFactor": roughness},
           "emissiveFactor": (emission / strength).tolist(), "alphaMode": mode,
           "doubleSided": not scene.render.cull_backfaces,
           "extensions": {"KHR_materials_specular": {"specularColorFactor": f0.tolist()}}}
    if mode == "MASK":
        out["alphaCutoff"] = float(material.alpha_cutoff)
    if strength > 1.0:
        out["extensions"]["KHR_materials_emissive_strength"] = {"emissiveStrength": strength}
    kept = {k: (list(getattr(material, k)) if isinstance(getattr(material, k), tuple) else getattr(material, k))
            for k in ("ambient", "diffuse", "specular", "shininess", "emission", "opacity", "alpha_mode",
                      "alpha_cutoff")}
    kept = {k: [float(x) for x in v] if isinstance(v, list) else v for k, v in kept.items()}
    if material.halo is not None:
        kept["halo"] = {"color": list(material.halo.color), "density": material.halo.density}
    srgb = scene.render.encoding == "srgb"
    if material.texture is not None:
        out["pbrMetallicRoughness"]["baseColorTexture"] = {"index": _texture(b, material.texture, srgb, textures)}
    if material.emission_map is not None:
        out["emissiveTexture"] = {"index": _texture(b, material.emission_map, srgb, textures)}
    maps = {slot: _texture(b, getattr(material, slot), srgb, textures) for slot in ("specular_map", "opacity_map")
            if getattr(material, slot) is not None}
    if maps:
        kept["maps"] = maps
    out["extras"] = {OMBRAGE_EXTRAS: kept}
    b.doc["materials"].append(out)
    return len(b.doc["materials"]) - 1


def _texture(b: _Builder, texture, srgb: bool, textures: dict) -> int:
    """The glTF texture of a Texture (written once however many materials use it): a PNG of
    its texels for viewers, the float texels themselves for ombrage."""
    if id(texture) in textures:
        return textures[id(texture)]
    from PIL import Image

    from .images import to_bytes

    rgba = texture.rgba
    png = io.BytesIO()
    pixels = to_bytes(np.ascontiguousarray(rgba), "srgb" if srgb else "linear", 4, None, 1)
    Image.fromarray(pixels, "RGBA").save(png, format="PNG")
    b.doc["images"].append({"bufferView": b.view(png.getvalue()), "mimeType": "image/png"})
    mag, minify = FILTERS[texture.filter]
    b.doc["samplers"].append({"magFilter": mag, "minFilter": minify, "wrapS": WRAPS[texture.wrap],
                              "wrapT": WRAPS[texture.wrap]})
    data = np.ascontiguousarray(texture.data, "<f4")
    kept = {"texels": b.view(data.tobytes()), "shape": list(data.shape), "name": texture.name}
    if isinstance(texture.origin, dict):
        kept["origin"] = texture.origin
    b.doc["textures"].append({"source": len(b.doc["images"]) - 1, "sampler": len(b.doc["samplers"]) - 1,
                              "extras": {OMBRAGE_EXTRAS: kept}})
    textures[id(texture)] = len(b.doc["textures"]) - 1
    return textures[id(texture)]


# --- the camera and the lights ---------------------------------------------------------

def _camera(b: _Builder, scene) -> None:
    cam, s = scene.camera, scene.render
    aspect = s.width / s.height
    if cam.projection == "orthographic":
        item = {"type": "orthographic", "orthographic": {"xmag": cam.height / 2 * aspect, "ymag": cam.height / 2,
                                                         "znear": cam.near, "zfar": cam.far}}
    else:
        item = {"type": "perspective", "perspective": {"yfov": float(np.radians(cam.fov_y)), "aspectRatio": aspect,
                                                       "znear": cam.near, "zfar": cam.far}}
    b.doc["cameras"].append({"name": "camera", **item})
    world_from_view = np.linalg.inv(cam.view_from_world())
    b.node({"name": "camera", "camera": 0, "matrix": _matrix(world_from_view)})


def _punctual(b: _Builder, item: dict, matrix: np.ndarray, name: str) -> None:
    lights = b.doc["extensions"][PUNCTUAL]["lights"]
    lights.append({"name": name, **item})
    b.node({"name": name, "matrix": _matrix(matrix), "extensions": {PUNCTUAL: {"light": len(lights) - 1}}})


def _light(b: _Builder, light) -> None:
    """A light as viewers see it: point, spot and directional lights as themselves, an area
    light as its sample points, an ambient light not at all (glTF has none)."""
    common = {"color": list(light.color), "intensity": float(light.intensity)}
    index = len(b.doc["extensions"][PUNCTUAL]["lights"])
    if isinstance(light, DirectionalLight):
        _punctual(b, {"type": "directional", **common}, _frame(light.direction), f"light {index}")
        return
    if isinstance(light, AreaLight):
        for k, p in enumerate(light.sample_points()):
            m = np.eye(4)
            m[:3, 3] = p
            _punctual(b, {"type": "point", "color": list(light.color), "intensity": light.intensity / light.samples},
                      m, f"light {index} sample {k}")
        return
    if not isinstance(light, (PointLight, SpotLight)):
        return
    m = _frame(light.direction if getattr(light, "direction", None) is not None else (0, 0, -1))
    m[:3, 3] = light.position
    item = {"type": "point", **common}
    if isinstance(light, SpotLight):
        outer = float(np.radians(light.cutoff))
        inner = outer * (1 - 1e-6) if light.inner_cutoff is None else float(np.radians(light.inner_cutoff))
        item = {"type": "spot", **common, "spot": {"innerConeAngle": min(inner, outer * (1 - 1e-6)),
                                                   "outerConeAngle": outer}}
    if light.range is not None:
        item["range"] = float(light.range)
    _punctual(b, item, m, f"light {index}")


# --- what only ombrage shows -----------------------------------------------------------

def limits(scene) -> list:
    """What a glTF viewer other than ombrage will not show of this scene, one line each
    (empty: nothing; ombrage itself renders the written file as the scene, always)."""
    s, out = scene.render, []
    if s.reflection != "blinn-phong":
        out.append(f"reflection = {s.reflection!r}: viewers shade glTF's metallic-roughness model, nearest to "
                   "Blinn-Phong")
    if s.shading != "phong":
        out.append(f"shading = {s.shading!r}: viewers shade per pixel (Phong shading)")
    if tuple(s.background) != (0.0, 0.0, 0.0):
        out.append(f"background = {list(s.background)}: glTF has none (viewers draw their own)")
    for i, light in enumerate(scene.lights):
        where = f"lights[{i}]"
        if isinstance(light, AmbientLight):
            out.append(f"{where}: an ambient light: glTF has none")
        elif isinstance(light, AreaLight):
            out.append(f"{where}: an area light: viewers get its {light.samples} sample points as point lights")
        elif isinstance(light, (PointLight, SpotLight)):
            if tuple(light.attenuation) != (0.0, 0.0, 1.0):
                out.append(f"{where}: attenuation {list(light.attenuation)}: glTF's lights fall off as 1/d^2 "
                           "(attenuation [0, 0, 1])")
            if light.exponent and (isinstance(light, SpotLight) or light.direction is not None):
                out.append(f"{where}: exponent {light.exponent:g}: glTF's cones have no concentration exponent")
            if light.halo is not None:
                out.append(f"{where}: a halo: glTF has none")
    for i, obj in enumerate(scene.objects):
        out += _material_limits(obj.material, f"objects[{i}].material")
    return out


def _material_limits(m, where: str) -> list:
    out = []
    if m.halo is not None:
        out.append(f"{where}: a halo volume: glTF has none (viewers draw its surface)")
    if tuple(m.ambient) != tuple(m.diffuse):
        out.append(f"{where}: ambient differs from diffuse: glTF's base colour is both")
    if m.specular_map is not None or m.opacity_map is not None:
        out.append(f"{where}: a specular or opacity map: glTF has no such maps")
    if max(m.diffuse) > 1.0:
        out.append(f"{where}: diffuse above 1: glTF's base colour is at most 1")
    return out
