"""glTF 2.0 (.gltf, .glb) read as a scene: checked, resolved and mapped onto the course's.

trimesh turns a glTF into meshes, but it opens the files a glTF names by itself, decodes
its images without the decompression-bomb check, ignores sparse accessors, texture
transforms, samplers, cameras and KHR_lights_punctual, and reports a broken GLB as a
missing Python module. So ombrage reads glTF itself: the GLB header and chunks are
checked, the JSON parsed, every buffer and image file read through ``InputFiles`` (the one
file policy: regular files, size limits, confinement), every image's size checked before
it is decoded, every sparse accessor written out dense (``read_document``); then the
default scene's node hierarchy, primitives, materials, cameras and lights are read
(``read_scene``) by the rules of docs/gltf.md. What ombrage's own writer
(io/gltf_writer.py) left in the ``extras`` is read back exactly.
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import warnings
from dataclasses import dataclass, field
from urllib.parse import unquote

import numpy as np

from ..camera import Camera
from ..errors import ImageError, MeshError, cut
from ..lights import DirectionalLight, PointLight, SpotLight
from ..texture import Texture
from .images import check_image_size

__all__ = ["Document", "read_document", "GltfPrimitive", "GltfScene", "read_scene", "SUPPORTED_EXTENSIONS",
           "OMBRAGE_EXTRAS"]

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942
COMPONENT_TYPES = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
# The extensions ombrage reads (docs/gltf.md); a file that requires any other one is refused.
SUPPORTED_EXTENSIONS = ("KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_materials_specular",
                        "KHR_materials_ior", "KHR_texture_transform")
OMBRAGE_EXTRAS = "ombrage"      # the key, in an element's "extras", of what only ombrage reads (io/gltf_writer.py)


class _Bad(Exception):
    """A structural problem of the document (becomes "not a valid glTF file (...)")."""


@dataclass
class Document:
    """A checked glTF: its JSON ``doc`` (sparse accessors written out dense), every
    buffer's bytes, every image's bytes (None: left out, with a warning) and the file."""

    doc: dict
    buffers: list
    images: list
    file: str
    kind: str                   # "GLB" or "glTF"

    def bad(self, what: str) -> MeshError:
        return MeshError(f"not a valid {self.kind} file ({what})", self.file)

    def items(self, key: str) -> list:
        return self.doc.get(key, [])


def read_document(src, warning) -> Document:
    """The glTF of ``src`` (the mesh file, io/meshes.py ``_Source``) read and checked:
    every buffer and image file read under the file policy, every image's size checked
    before it is decoded; ``warning``: the class of the warnings for recoverable problems
    (an image missing or too large: loaded without it). MeshError for a broken file."""
    data = src.read()
    kind = "GLB" if data[:4] == GLB_MAGIC or src.path.suffix.lower() == ".glb" else "glTF"
    try:
        text, binary = _glb_chunks(data) if kind == "GLB" else (data, None)
        doc = _parse_json(text)
        for key in ("scenes", "nodes", "meshes", "materials", "textures", "samplers", "cameras", "images",
                    "accessors", "bufferViews", "buffers"):
            _list(doc, key)
        missing = _unsupported_required(doc)
        if missing:
            raise MeshError(f"it requires the extension {cut(str(missing))}, which ombrage does not support (it "
                            f"reads {', '.join(SUPPORTED_EXTENSIONS)})", src.file)
        buffers = _buffers(doc, binary, src)
        images = _images(doc, buffers, src, warning)
        _check_bufferless(doc, len(data) + sum(len(b) for b in buffers))
        _densify_sparse(doc, buffers)
    except _Bad as e:
        raise MeshError(f"not a valid {kind} file ({e})", src.file) from None
    return Document(doc, buffers, images, src.file, kind)


def _unsupported_required(doc: dict):
    """The first extension the file requires that ombrage does not read, or None."""
    required = doc.get("extensionsRequired", [])
    if not isinstance(required, list):
        raise _Bad("'extensionsRequired' must be an array of names")
    return next((name for name in required if name not in SUPPORTED_EXTENSIONS), None)


def _glb_chunks(data: bytes) -> tuple[bytes, bytes | None]:
    """The JSON chunk and the binary chunk (or None) of a GLB file, every length checked."""
    if len(data) < 20 or data[:4] != GLB_MAGIC:
        raise _Bad("it does not start with the 'glTF' magic and a 12-byte header")
    version, length = np.frombuffer(data, "<u4", 2, 4)
    if version != 2:
        raise _Bad(f"version {version}: only glTF 2 is supported")
    if length != len(data):
        raise _Bad(f"its header gives a length of {length} bytes, the file has {len(data)}"
                   + (": it is truncated" if length > len(data) else ""))
    view, chunks, at = memoryview(data), [], 12
    while at < len(data):
        if at + 8 > len(data):
            raise _Bad(f"a chunk header at byte {at} is cut short")
        size, kind = np.frombuffer(data, "<u4", 2, at)
        if at + 8 + int(size) > len(data):
            raise _Bad(f"the chunk at byte {at} claims {size} bytes, past the end of the file")
        chunks.append((int(kind), view[at + 8:at + 8 + int(size)]))
        at += 8 + int(size)
    if not chunks or chunks[0][0] != JSON_CHUNK:
        raise _Bad("its first chunk is not the JSON chunk")
    binary = [c for k, c in chunks[1:] if k == BIN_CHUNK]
    if len(binary) > 1:
        raise _Bad("it has more than one binary chunk")
    return bytes(chunks[0][1]), (bytes(binary[0]) if binary else None)     # trimesh needs bytes


def _parse_json(text: bytes) -> dict:
    try:
        doc = json.loads(bytes(text).decode("utf-8-sig"))
    except UnicodeDecodeError as e:
        raise _Bad(f"invalid UTF-8 at byte {e.start}") from None
    except json.JSONDecodeError as e:
        raise _Bad(f"invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None
    except (ValueError, RecursionError) as e:
        raise _Bad(f"invalid JSON: {type(e).__name__}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("asset"), dict):
        raise _Bad("no 'asset' object at the top level")
    version = doc["asset"].get("version")
    if not isinstance(version, str) or not version.startswith("2"):
        raise _Bad(f"asset.version {cut(version)}: only glTF 2 is supported")
    return doc


def _lookup(table: dict, key):
    """table[key], or None (for a key of any JSON type: a list is no error here)."""
    return table.get(key) if isinstance(key, (int, str)) and not isinstance(key, bool) else None


def _list(doc: dict, key: str) -> list:
    items = doc.get(key, [])
    if not isinstance(items, list) or not all(isinstance(item, dict) for item in items):
        raise _Bad(f"'{key}' must be an array of objects")
    return items


def _data_uri(uri: str, where: str) -> bytes:
    head, comma, payload = uri.partition(",")
    if not comma or not head.endswith(";base64"):
        raise _Bad(f"{where}: a data: URI must be base64-encoded")
    try:
        return base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise _Bad(f"{where}: invalid base64 data") from None


def _named_file(uri: str, src, kind: str) -> bytes:
    """The bytes of a file that the glTF names by ``uri`` (relative to its folder), read
    under the file policy; MeshError naming the glTF if it cannot be."""
    try:
        path = src.files.locate(unquote(uri), src.path.parent, MeshError, src.file)
        return src.files.read_bytes(path, kind, MeshError)
    except MeshError as e:
        if e.file == src.file:                          # outside the confining folder
            raise
        why = "is missing" if e.what == "no such file" else e.what
        raise MeshError(f"the file '{cut(uri)}' it refers to {why}", src.file) from None


def _buffers(doc: dict, binary, src) -> list:
    """Every buffer's bytes (checked against its byteLength): the GLB's binary chunk, a
    data: URI's or a file's."""
    out = []
    for i, buffer in enumerate(_list(doc, "buffers")):
        uri = buffer.get("uri")
        if uri is None:
            if i != 0 or binary is None:
                raise _Bad(f"buffers[{i}] has no uri and there is no binary chunk for it")
            data = binary
        elif not isinstance(uri, str):
            raise _Bad(f"buffers[{i}].uri must be a string")
        elif uri.startswith("data:"):
            data = _data_uri(uri, f"buffers[{i}]")
        else:
            data = _named_file(uri, src, "glTF buffer")
        length = buffer.get("byteLength")
        if not isinstance(length, int) or isinstance(length, bool) or not 0 <= length <= len(data):
            raise _Bad(f"buffers[{i}].byteLength {cut(length)} does not fit its {len(data)} bytes")
        out.append(data)
    return out


def _view_bytes(doc: dict, buffers: list, index, where: str) -> memoryview:
    views = _list(doc, "bufferViews")
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(views):
        raise _Bad(f"{where}: bufferView {cut(index)} does not exist")
    view = views[index]
    buffer, start, length = view.get("buffer"), view.get("byteOffset", 0), view.get("byteLength")
    if not (isinstance(buffer, int) and 0 <= buffer < len(buffers) and isinstance(start, int)
            and isinstance(length, int) and 0 <= start and 0 <= length and start + length <= len(buffers[buffer])):
        raise _Bad(f"bufferViews[{index}] does not fit in its buffer")
    return memoryview(buffers[buffer])[start:start + length]


def _images(doc: dict, buffers: list, src, warning) -> list:
    """Every image's bytes, each checked before anything decodes it: a file that cannot be
    read, or an image that is not readable or too large to decode safely, is left out
    (None) with a warning."""
    from .meshes import texture_name

    out = []
    for i, image in enumerate(_list(doc, "images")):
        uri, name, data = image.get("uri"), f"images[{i}]", None
        try:
            if isinstance(uri, str) and uri.startswith("data:"):
                data = _data_uri(uri, name)
            elif isinstance(uri, str):
                name = texture_name(unquote(uri))
                data = src.files.read_bytes(src.files.locate(unquote(uri), src.path.parent, ImageError),
                                            "image file", ImageError)
            elif "bufferView" in image:
                data = bytes(_view_bytes(doc, buffers, image["bufferView"], name))
            if data is not None:
                _check_image(data, name)
        except ImageError as e:
            why = "not found" if e.what == "no such file" else e.what
            warnings.warn(f"{src.file}: {name} {why}: loaded without it", warning)
            data = None
        out.append(data)
    return out


def _check_image(data, name: str) -> None:
    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:     # the header only: nothing decoded
                size = image.size
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as e:
        raise ImageError(f"is an image too large to decode safely ({e})", name) from None
    except Exception as e:
        raise ImageError(f"is not a readable image ({type(e).__name__})", name) from None
    check_image_size(size, name)


def _accessor_array(doc: dict, buffers: list, view, offset, count: int, component, width: int,
                    where: str) -> np.ndarray:
    """(count, width) values of componentType ``component`` at bufferView ``view``."""
    if _lookup(COMPONENT_TYPES, component) is None:
        raise _Bad(f"{where}: unknown componentType {cut(component)}")
    dtype = np.dtype(COMPONENT_TYPES[component])
    data = _view_bytes(doc, buffers, view, where)
    stride = doc["bufferViews"][view].get("byteStride") or dtype.itemsize * width
    if not isinstance(offset, int) or offset < 0 or not isinstance(stride, int) or stride < dtype.itemsize * width:
        raise _Bad(f"{where}: bad byteOffset or byteStride")
    if count and offset + (count - 1) * stride + dtype.itemsize * width > len(data):
        raise _Bad(f"{where}: {count} values do not fit in bufferView {view}")
    raw = np.frombuffer(data, np.uint8, len(data) - offset, offset) if count else np.zeros(0, np.uint8)
    rows = np.lib.stride_tricks.as_strided(raw, (count, dtype.itemsize * width), (stride, 1))
    return np.ascontiguousarray(rows).view(dtype).reshape(count, width)


def _check_bufferless(doc: dict, stored: int) -> None:
    """An accessor without a bufferView is zeros (plus its sparse values): refuse those
    that claim far more values than the file holds (a 200-byte file claiming 10**12
    vertices), before anything is allocated for them."""
    claimed = 0
    for i, accessor in enumerate(_list(doc, "accessors")):
        count, width = accessor.get("count"), _lookup(COMPONENTS, accessor.get("type"))
        if not isinstance(count, int) or isinstance(count, bool) or count < 0 or width is None:
            raise _Bad(f"accessors[{i}]: bad count or type")
        if "bufferView" not in accessor:
            item = np.dtype(_lookup(COMPONENT_TYPES, accessor.get("componentType")) or "f4").itemsize
            claimed += count * width * item
            if claimed > max(1 << 20, 16 * stored):
                raise _Bad(f"accessors[{i}] claims {count} values with no data for them: the file ends early")


def _densify_sparse(doc: dict, buffers: list) -> None:
    """Writes every sparse accessor out dense (its base values, zeros if it has none,
    with the sparse values put at their indices) in one new buffer, once, when the file
    is read: every later read of the accessor is then a plain one."""
    dense, views = bytearray(), doc.setdefault("bufferViews", [])
    for i, accessor in enumerate(_list(doc, "accessors")):
        sparse = accessor.get("sparse")
        if sparse is None:
            continue
        where, count = f"accessors[{i}]", accessor.get("count")
        width, component = _lookup(COMPONENTS, accessor.get("type")), accessor.get("componentType")
        if not isinstance(count, int) or count < 0 or width is None or _lookup(COMPONENT_TYPES, component) is None:
            raise _Bad(f"{where}: bad count, type or componentType")
        if "bufferView" in accessor:
            values = _accessor_array(doc, buffers, accessor["bufferView"], accessor.get("byteOffset", 0), count,
                                     component, width, where).copy()
        else:
            values = np.zeros((count, width), COMPONENT_TYPES[component])
        try:
            k, indices, patch = sparse["count"], sparse["indices"], sparse["values"]
            at = _accessor_array(doc, buffers, indices["bufferView"], indices.get("byteOffset", 0), k,
                                 indices["componentType"], 1, f"{where}.sparse.indices")[:, 0].astype(np.int64)
            new = _accessor_array(doc, buffers, patch["bufferView"], patch.get("byteOffset", 0), k, component,
                                  width, f"{where}.sparse.values")
        except (KeyError, TypeError):
            raise _Bad(f"{where}.sparse needs count, indices and values") from None
        if len(at) and (at.min() < 0 or at.max() >= count):
            raise _Bad(f"{where}.sparse: index {int(at.max())} out of range (the accessor has {count} values)")
        values[at] = new
        start = len(dense)
        dense += values.tobytes() + bytes(-len(values.tobytes()) % 4)
        views.append({"buffer": len(buffers), "byteOffset": start, "byteLength": values.nbytes})
        accessor.pop("sparse")
        accessor.update(bufferView=len(views) - 1, byteOffset=0)
    if dense:
        doc.setdefault("buffers", []).append({"byteLength": len(dense)})
        buffers.append(bytes(dense))


# --- accessors -------------------------------------------------------------------------

NORMALIZED = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}     # normalized integers: v / max


def _is_index(value, size: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < size


def accessor(d: Document, index, where: str, widths=None, floats: bool = True) -> np.ndarray:
    """Accessor ``index`` as a (count, width) array: float64 (normalized integers divided
    by their largest value) or, with ``floats=False``, its integers. ``widths``: the
    numbers of components allowed; ``where``: who refers to it, for messages."""
    accessors = d.items("accessors")
    if not _is_index(index, len(accessors)):
        raise d.bad(f"{where}: accessor {cut(index)} does not exist")
    a, at = accessors[index], f"accessors[{index}]"
    count, width, component = a.get("count"), _lookup(COMPONENTS, a.get("type")), a.get("componentType")
    if width is None or _lookup(COMPONENT_TYPES, component) is None:
        raise d.bad(f"{at}: bad type or componentType")
    if widths is not None and width not in widths:
        raise d.bad(f"{where}: accessor {index} has {width} components, expected {' or '.join(map(str, widths))}")
    try:
        if "bufferView" in a:
            values = _accessor_array(d.doc, d.buffers, a["bufferView"], a.get("byteOffset", 0), count, component,
                                     width, at)
        else:
            values = np.zeros((count, width), COMPONENT_TYPES[component])
    except _Bad as e:
        raise d.bad(str(e)) from None
    if not floats:
        return values.astype(np.int64)
    out = values.astype(np.float64)
    if a.get("normalized") is True and component in NORMALIZED:
        out = np.maximum(out / NORMALIZED[component], -1.0)
    return out


def _view_array(d: Document, view, dtype, shape, where: str) -> np.ndarray:
    """The whole bufferView ``view`` as an array of ``dtype`` and ``shape`` (ombrage's extras)."""
    try:
        data = _view_bytes(d.doc, d.buffers, view, where)
    except _Bad as e:
        raise d.bad(str(e)) from None
    dtype = np.dtype(dtype)
    if len(data) != dtype.itemsize * int(np.prod(shape)):
        raise d.bad(f"{where}: bufferView {view} does not hold {shape} values")
    return np.frombuffer(bytes(data), dtype).reshape(shape).copy()


# --- the node hierarchy ----------------------------------------------------------------

def _numbers(value, size: int, default, what: str, d: Document) -> np.ndarray:
    if value is None and default is not None:
        return np.asarray(default, np.float64)
    try:
        out = np.asarray(value, np.float64)
    except (TypeError, ValueError):
        out = np.zeros(0)
    if out.shape != (size,) or not np.all(np.isfinite(out)):
        raise d.bad(f"{what} must be {size} finite numbers")
    return out


def quaternion_matrix(q) -> np.ndarray:
    """(3, 3) rotation of the unit quaternion (x, y, z, w) (normalized first)."""
    x, y, z, w = np.asarray(q, np.float64) / (np.linalg.norm(q) or 1.0)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def local_matrix(node: dict, where: str, d: Document) -> np.ndarray:
    """(4, 4) parent <- node: its ``matrix`` (column-major), else T * R * S."""
    if "matrix" in node:
        return _numbers(node["matrix"], 16, None, f"{where}.matrix", d).reshape(4, 4).T.copy()
    m = np.eye(4)
    m[:3, :3] = (quaternion_matrix(_numbers(node.get("rotation"), 4, (0, 0, 0, 1), f"{where}.rotation", d))
                 * _numbers(node.get("scale"), 3, (1, 1, 1), f"{where}.scale", d))
    m[:3, 3] = _numbers(node.get("translation"), 3, (0, 0, 0), f"{where}.translation", d)
    return m


def walk(d: Document) -> list:
    """[(node index, world <- node (4, 4))] of the default scene (``scene``, else the first;
    without scenes, every node that is nobody's child), parents before children."""
    nodes, scenes = d.items("nodes"), d.items("scenes")
    choice = d.doc.get("scene", 0)
    if scenes:
        if not _is_index(choice, len(scenes)):
            raise d.bad(f"scene {cut(choice)} does not exist")
        roots = scenes[choice].get("nodes", [])
        if not isinstance(roots, list):
            raise d.bad(f"scenes[{choice}].nodes must be an array of node indices")
    else:
        children = {c for n in nodes for c in (n.get("children") or []) if isinstance(c, int)}
        roots = [i for i in range(len(nodes)) if i not in children]
    out, seen = [], set()
    stack = [(r, np.eye(4), f"scenes[{choice}].nodes") for r in reversed(list(roots))]
    while stack:
        index, parent, where = stack.pop()
        if not _is_index(index, len(nodes)):
            raise d.bad(f"{where}: node {cut(index)} does not exist")
        if index in seen:
            raise d.bad(f"nodes[{index}] appears twice in the hierarchy (a node has one parent, and no cycle)")
        seen.add(index)
        world = parent @ local_matrix(nodes[index], f"nodes[{index}]", d)
        out.append((index, world))
        for child in reversed(list(nodes[index].get("children") or [])):
            stack.append((child, world, f"nodes[{index}].children"))
    return out


# --- primitives ------------------------------------------------------------------------

TRIANGLES, STRIP, FAN = 4, 5, 6


@dataclass
class GltfImage:
    """A texture of the file: the image's bytes and how to sample it (the glTF sampler)."""

    data: bytes
    filter: str
    wrap: str
    name: str


@dataclass
class GltfPrimitive:
    """One drawn mesh primitive, in its node's space: positions (V, 3), faces (F, 3) int64,
    normals, uvs (V, 2, ombrage's convention: v = 0 at the bottom), colors (V, 3) or None;
    ``world`` (4, 4) world <- node; ``material``: a material dict as io/meshes.py's
    MeshPart has (textures as GltfImage or Texture); ``ombrage``: what an ombrage writer
    left in the primitive's extras (placement, origin) or None."""

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    uvs: np.ndarray | None
    colors: np.ndarray | None
    material: dict | None
    name: str
    world: np.ndarray
    ombrage: dict | None = None

    def baked(self) -> tuple:
        """(positions, faces, normals) in world space: the node's transform applied (normals
        by its inverse transpose; faces turned over where it mirrors, as glTF says)."""
        m = self.world
        positions = self.positions @ m[:3, :3].T + m[:3, 3]
        normals, faces = self.normals, self.faces
        if normals is not None:
            normals = normals @ np.linalg.inv(m[:3, :3])
            length = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
        if np.linalg.det(m[:3, :3]) < 0:
            faces = faces[:, [0, 2, 1]]
        return positions, faces, normals


def primitives(d: Document, warning) -> list:
    """Every triangle primitive of the default scene's nodes, in the hierarchy's order."""
    out, meshes, nodes = [], d.items("meshes"), d.items("nodes")
    for index, world in walk(d):
        node = nodes[index]
        if "mesh" not in node:
            continue
        m = node["mesh"]
        if not _is_index(m, len(meshes)):
            raise d.bad(f"nodes[{index}]: mesh {cut(m)} does not exist")
        prims = meshes[m].get("primitives", [])
        if not isinstance(prims, list) or not all(isinstance(p, dict) for p in prims):
            raise d.bad(f"meshes[{m}].primitives must be an array of objects")
        name = str(node.get("name") or meshes[m].get("name") or f"node {index}")
        for k, prim in enumerate(prims):
            where = f"meshes[{m}].primitives[{k}]"
            mode = prim.get("mode", TRIANGLES)
            if mode not in (TRIANGLES, STRIP, FAN):
                warnings.warn(f"{d.file}: {where} draws points or lines (mode {cut(mode)}): left out", warning)
                continue
            got = _primitive(d, prim, where, mode, warning)
            if got is not None:
                out.append(GltfPrimitive(*got, name=name if len(prims) == 1 else f"{name} {k}", world=world,
                                         ombrage=_extras(prim)))
    return out


def _extras(item: dict) -> dict | None:
    extras = item.get("extras")
    value = extras.get(OMBRAGE_EXTRAS) if isinstance(extras, dict) else None
    return value if isinstance(value, dict) else None


def _primitive(d: Document, prim: dict, where: str, mode: int, warning):
    """(positions, faces, normals, uvs, colors, material) of one primitive, or None (no faces)."""
    attributes = prim.get("attributes")
    if not isinstance(attributes, dict) or "POSITION" not in attributes:
        raise d.bad(f"{where} has no POSITION attribute")
    positions = accessor(d, attributes["POSITION"], f"{where}.POSITION", (3,))
    n = len(positions)
    if "indices" in prim:
        flat = accessor(d, prim["indices"], f"{where}.indices", (1,), floats=False)[:, 0]
    else:
        flat = np.arange(n, dtype=np.int64)
    bad = np.flatnonzero((flat < 0) | (flat >= n))
    if bad.size:
        raise MeshError(f"index {int(flat[bad[0]])} out of range (the primitive has {n} vertices)", d.file,
                        f"{where}.indices[{int(bad[0])}]")
    faces = _triangles(flat, mode)
    if not len(faces):
        return None
    material, texcoord, transform = _material(d, prim.get("material"), warning)
    normals = _optional(d, attributes, "NORMAL", where, (3,), n)
    uvs = _optional(d, attributes, f"TEXCOORD_{texcoord}", where, (2,), n)
    colors = _optional(d, attributes, "COLOR_0", where, (3, 4), n)
    extra = _extras(prim) or {}
    exact = extra.get("float64") if isinstance(extra.get("float64"), dict) else {}
    positions = _exact(d, exact, "POSITION", positions, where)
    normals, colors = _exact(d, exact, "NORMAL", normals, where), _exact(d, exact, "COLOR_0", colors, where)
    if extra.get("computed_normals") is True:          # ombrage computed them: it computes them again
        normals = None
    uvs = _exact(d, exact, "TEXCOORD_0", uvs, where) if "TEXCOORD_0" in exact else _ombrage_uvs(uvs, transform)
    return positions, faces, normals, uvs, None if colors is None else np.clip(colors[:, :3], 0, 1), material


def _exact(d: Document, exact: dict, key: str, values, where: str):
    """The float64 copy of an attribute that ombrage's writer keeps in the extras (the
    float32 accessor rounds it), else the accessor's values."""
    if key not in exact or values is None:
        return values
    return _view_array(d, exact[key], "<f8", values.shape, f"{where}.extras")


def _optional(d: Document, attributes: dict, key: str, where: str, widths, n: int):
    if key not in attributes:
        return None
    values = accessor(d, attributes[key], f"{where}.{key}", widths)
    if len(values) != n:
        raise d.bad(f"{where}.{key} has {len(values)} values for {n} positions")
    return values


def _triangles(flat: np.ndarray, mode: int) -> np.ndarray:
    """(F, 3) triangles of a list, strip or fan of indices (counter-clockwise kept)."""
    if mode == TRIANGLES:
        return flat[:len(flat) - len(flat) % 3].reshape(-1, 3)
    if len(flat) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(flat) - 2)
    if mode == FAN:
        return np.stack([np.full_like(k, flat[0]), flat[k + 1], flat[k + 2]], axis=1)
    tris = np.stack([flat[k], flat[k + 1], flat[k + 2]], axis=1)
    tris[1::2] = tris[1::2][:, [1, 0, 2]]                       # every other triangle of a strip turns over
    return tris


def _ombrage_uvs(uvs, transform):
    """glTF's UVs (v = 0 at the top), through KHR_texture_transform if any, as ombrage's
    (v = 0 at the bottom)."""
    if uvs is None:
        return None
    if transform is not None:
        uvs = uvs @ transform[:2, :2].T + transform[:2, 2]
    return np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])


# --- materials -------------------------------------------------------------------------

MIN_FILTERS = {9728: "nearest", 9729: "bilinear", 9984: "trilinear", 9985: "trilinear", 9986: "trilinear",
               9987: "trilinear"}
WRAP_MODES = {10497: "repeat", 33071: "clamp", 33648: "mirror"}
DIELECTRIC_F0 = 0.04            # the reflectance at normal incidence of glTF's default dielectric (ior 1.5)
MAX_SHININESS = 1024.0


def shininess_of(roughness: float) -> float:
    """The Blinn-Phong exponent n whose lobe is as wide as glTF's GGX lobe of this
    perceptual roughness: alpha = roughness^2, n = 2 / alpha^2 - 2 (Walter et al. 2007's
    correspondence), at most 1024."""
    alpha2 = float(roughness) ** 4
    return MAX_SHININESS if alpha2 <= 2.0 / (MAX_SHININESS + 2.0) else 2.0 / alpha2 - 2.0


def specular_of(base, metallic: float, roughness: float, f0_dielectric) -> tuple:
    """p_s: the reflectance at normal incidence (the dielectric's F0, or the base colour for a
    metal, mixed by ``metallic``) times (1 - roughness)^2, the part of it a rough surface
    keeps in its highlight (none at roughness 1)."""
    f0 = np.asarray(f0_dielectric, np.float64) * (1.0 - metallic) + np.asarray(base, np.float64) * metallic
    return tuple(float(x) for x in f0 * (1.0 - roughness) ** 2)


def _factor(value, default: float, what: str, d: Document, lo: float = 0.0, hi: float = 1.0) -> float:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise d.bad(f"{what} must be a number in [{lo:g}, {hi:g}], got {cut(value)}")
    return float(value)


def _material(d: Document, index, warning):
    """(material dict, texcoord set, KHR_texture_transform matrix or None) of a primitive's
    material (None: the primitive has none, ombrage's default material applies)."""
    if index is None:
        return None, 0, None
    materials = d.items("materials")
    if not _is_index(index, len(materials)):
        raise d.bad(f"material {cut(index)} does not exist")
    mat, where = materials[index], f"materials[{index}]"
    pbr, ext = _table(mat, "pbrMetallicRoughness", where, d), _table(mat, "extensions", where, d)
    base = _numbers(pbr.get("baseColorFactor"), 4, (1, 1, 1, 1), f"{where}.baseColorFactor", d)
    metallic = _factor(pbr.get("metallicFactor"), 1.0, f"{where}.metallicFactor", d)
    roughness = _factor(pbr.get("roughnessFactor"), 1.0, f"{where}.roughnessFactor", d)
    spec = _table(ext, "KHR_materials_specular", where, d)
    ior = _factor(_table(ext, "KHR_materials_ior", where, d).get("ior"), 1.5, f"{where}.ior", d, 1.0, 1e6)
    f0 = (((ior - 1) / (ior + 1)) ** 2 * _factor(spec.get("specularFactor"), 1.0, f"{where}.specularFactor", d)
          * _numbers(spec.get("specularColorFactor"), 3, (1, 1, 1), f"{where}.specularColorFactor", d))
    strength = _factor(_table(ext, "KHR_materials_emissive_strength", where, d).get("emissiveStrength"), 1.0,
                       f"{where}.emissiveStrength", d, 0.0, 1e30)
    mode = mat.get("alphaMode", "OPAQUE")
    if mode not in ("OPAQUE", "MASK", "BLEND"):
        raise d.bad(f"{where}.alphaMode must be OPAQUE, MASK or BLEND, got {cut(mode)}")
    out = {"ambient": base[:3].tolist(), "diffuse": base[:3].tolist(),
           "specular": list(specular_of(base[:3], metallic, roughness, f0)), "shininess": shininess_of(roughness),
           "emission": (_numbers(mat.get("emissiveFactor"), 3, (0, 0, 0), f"{where}.emissiveFactor", d)
                        * strength).tolist(),
           "opacity": float(np.clip(base[3], 0, 1)), "alpha_mode": mode.lower(),
           "alpha_cutoff": _factor(mat.get("alphaCutoff"), 0.5, f"{where}.alphaCutoff", d, 0.0, 1e30)}
    out["alpha_cutoff"] = min(out["alpha_cutoff"], 1.0)
    texcoord, transform = 0, None
    maps = {"texture": pbr.get("baseColorTexture"), "emission_map": mat.get("emissiveTexture")}
    exact = _extras(mat) or {}
    maps.update({k: {"index": v} for k, v in _table(exact, "maps", where, d).items()
                 if k in ("specular_map", "opacity_map")})
    first = None
    for key, info in maps.items():
        if info is None:
            continue
        value, coord, matrix = _texture(d, info, f"{where}.{key}")
        if first is None:
            first, texcoord, transform = key, coord, matrix
        elif coord != texcoord or not _same_matrix(matrix, transform):
            warnings.warn(f"{d.file}: {where}: its {key} uses other texture coordinates than its {first}: ombrage "
                          f"gives a mesh one set, the {first}'s", warning)
        if value is not None:
            out[key] = value
    out.update({k: exact[k] for k in ("ambient", "diffuse", "specular", "shininess", "emission", "opacity",
                                      "alpha_mode", "alpha_cutoff", "halo") if k in exact})
    return out, texcoord, transform


def _table(item: dict, key: str, where: str, d: Document) -> dict:
    """``item[key]``, a JSON object ({} if absent)."""
    value = item.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise d.bad(f"{where}.{key} must be an object")
    return value


def _same_matrix(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))


def _texture(d: Document, info, where: str):
    """(GltfImage, or Texture (ombrage's exact texels), or None: the image is left out;
    texcoord set; UV matrix or None)."""
    textures, samplers = d.items("textures"), d.items("samplers")
    if not isinstance(info, dict) or not _is_index(info.get("index"), len(textures)):
        raise d.bad(f"{where}: texture {cut(info.get('index') if isinstance(info, dict) else info)} does not exist")
    tex = textures[info["index"]]
    texcoord, transform = info.get("texCoord", 0), None
    tt = _table(info, "extensions", where, d).get("KHR_texture_transform")
    if isinstance(tt, dict):
        texcoord, transform = tt.get("texCoord", texcoord), _uv_matrix(tt, where, d)
    sampler = {}
    if "sampler" in tex:
        if not _is_index(tex["sampler"], len(samplers)):
            raise d.bad(f"{where}: sampler {cut(tex['sampler'])} does not exist")
        sampler = samplers[tex["sampler"]]
    filter, wrap = _sampling(sampler, where, d)
    exact = _extras(tex) or {}
    if "texels" in exact:
        shape = tuple(exact.get("shape", ()))
        data = _view_array(d, exact["texels"], "<f4", shape, f"{where}.extras")
        origin = exact.get("origin") if isinstance(exact.get("origin"), dict) else None
        return Texture(data, filter=filter, wrap=wrap, name=str(exact.get("name", "")), origin=origin), texcoord, \
            transform
    source = tex.get("source")
    if not _is_index(source, len(d.images)):
        raise d.bad(f"{where}: image {cut(source)} does not exist")
    data = d.images[source]
    image = None if data is None else GltfImage(data, filter, wrap, f"{d.file} (images[{source}])")
    return image, texcoord, transform


def _sampling(sampler: dict, where: str, d: Document) -> tuple:
    """(filter, wrap) of a glTF sampler: minification with mipmaps is trilinear, without
    bilinear or nearest (the magnification filter decides when there is none); ombrage
    wraps both axes alike: wrapS's mode (a warning when wrapT differs)."""
    min_filter, mag_filter = sampler.get("minFilter"), sampler.get("magFilter")
    if not all(isinstance(v, (int, type(None))) for v in (min_filter, mag_filter)):
        raise d.bad(f"{where}: a sampler's filters must be integers")
    filter = MIN_FILTERS.get(min_filter, "nearest" if mag_filter == 9728 else "trilinear")
    wrap_s, wrap_t = sampler.get("wrapS", 10497), sampler.get("wrapT", 10497)
    if not isinstance(wrap_s, int) or not isinstance(wrap_t, int) or wrap_s not in WRAP_MODES \
            or wrap_t not in WRAP_MODES:
        raise d.bad(f"{where}: unknown wrap mode {cut(wrap_s if wrap_s not in WRAP_MODES else wrap_t)}")
    if wrap_t != wrap_s:
        warnings.warn(f"{d.file}: {where}: wraps its two axes differently ({WRAP_MODES[wrap_s]}, "
                      f"{WRAP_MODES[wrap_t]}): ombrage wraps both as the first", UserWarning)
    return filter, WRAP_MODES[wrap_s]


def _uv_matrix(tt: dict, where: str, d: Document) -> np.ndarray | None:
    """KHR_texture_transform's (3, 3) matrix T * R * S (glTF's UV space), None if identity."""
    offset = _numbers(tt.get("offset"), 2, (0, 0), f"{where}.offset", d)
    rotation = float(_numbers([tt.get("rotation", 0.0)], 1, None, f"{where}.rotation", d)[0])
    scale = _numbers(tt.get("scale"), 2, (1, 1), f"{where}.scale", d)
    if not offset.any() and rotation == 0 and np.all(scale == 1):
        return None
    c, s = np.cos(rotation), np.sin(rotation)
    translation = np.array([[1, 0, offset[0]], [0, 1, offset[1]], [0, 0, 1]])
    turn = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) if rotation else np.eye(3)
    return translation @ turn @ np.diag([scale[0], scale[1], 1.0])


def texture_of(image, srgb: bool) -> Texture:
    """The Texture of a GltfImage, decoded as an image file is (io/images.decode_texels: the
    same compact texels, the same values), or an exact Texture as it is."""
    if isinstance(image, Texture):
        return image
    from .images import decode_texels

    texels = decode_texels(io.BytesIO(image.data), image.name, srgb)
    return Texture(texels=texels, filter=image.filter, wrap=image.wrap, name=image.name)


# --- cameras and lights ----------------------------------------------------------------

INFINITE_FAR = 1e5              # zfar of a camera that has none, as a multiple of its znear


def _pose(world: np.ndarray) -> tuple:
    """(position, forward, up) of a node: its origin, its -Z and +Y axes in the world."""
    forward, up = -world[:3, 2], world[:3, 1]
    return (tuple(world[:3, 3].tolist()), tuple((forward / (np.linalg.norm(forward) or 1.0)).tolist()),
            tuple((up / (np.linalg.norm(up) or 1.0)).tolist()))


def camera(d: Document, index, world: np.ndarray, where: str) -> Camera:
    """The ombrage Camera of glTF camera ``index`` seen through a node (aspect: the image's)."""
    cameras = d.items("cameras")
    if not _is_index(index, len(cameras)):
        raise d.bad(f"{where}: camera {cut(index)} does not exist")
    cam, at = cameras[index], f"cameras[{index}]"
    position, forward, up = _pose(world)
    kind = cam.get("type")
    props = cam.get(kind) if isinstance(kind, str) and kind in ("perspective", "orthographic") else None
    if not isinstance(props, dict):
        raise d.bad(f"{at} must be 'perspective' or 'orthographic' with its parameters")
    common = dict(position=position, target=tuple(np.add(position, forward).tolist()), up=up)
    far = props.get("zfar")
    if kind == "perspective":
        near = _factor(props.get("znear"), 0.0, f"{at}.znear", d, 0.0, 1e30)
        yfov = _factor(props.get("yfov"), 0.0, f"{at}.yfov", d, 0.0, np.pi)
        return Camera(**common, projection="perspective", fov_y=float(np.degrees(yfov)), near=near,
                      far=near * INFINITE_FAR if far is None else _factor(far, 0.0, f"{at}.zfar", d, 0.0, 1e30))
    far = _factor(far, 0.0, f"{at}.zfar", d, 0.0, 1e30)
    near = _factor(props.get("znear"), 0.0, f"{at}.znear", d, 0.0, 1e30) or far * 1e-6
    return Camera(**common, projection="orthographic", height=2 * _factor(props.get("ymag"), 0.0, f"{at}.ymag", d,
                                                                          0.0, 1e30),
                  near=near, far=far)


def _light_list(d: Document) -> list:
    ext = _table(_table(d.doc, "extensions", "the document", d), "KHR_lights_punctual", "extensions", d)
    lights = ext.get("lights", [])
    if not isinstance(lights, list) or not all(isinstance(light, dict) for light in lights):
        raise d.bad("KHR_lights_punctual.lights must be an array of objects")
    return lights


def light(d: Document, index, world: np.ndarray, where: str):
    """The ombrage light of KHR_lights_punctual light ``index`` placed by a node (docs/gltf.md)."""
    lights = _light_list(d)
    if not _is_index(index, len(lights)):
        raise d.bad(f"{where}: light {cut(index)} does not exist")
    item, at = lights[index], f"KHR_lights_punctual.lights[{index}]"
    position, direction, _ = _pose(world)
    common = dict(color=tuple(_numbers(item.get("color"), 3, (1, 1, 1), f"{at}.color", d).tolist()),
                  intensity=_factor(item.get("intensity"), 1.0, f"{at}.intensity", d, 0.0, 1e30))
    kind = item.get("type")
    if kind == "directional":
        return DirectionalLight(direction=direction, **common)
    positional = dict(position=position, attenuation=(0.0, 0.0, 1.0), **common,
                      range=None if item.get("range") is None else _factor(item["range"], 0, f"{at}.range", d, 0, 1e30))
    if kind == "point":
        return PointLight(**positional)
    if kind == "spot":
        cone = _table(item, "spot", at, d)
        outer = _factor(cone.get("outerConeAngle"), np.pi / 4, f"{at}.spot.outerConeAngle", d, 0.0, np.pi / 2)
        inner = _factor(cone.get("innerConeAngle"), 0.0, f"{at}.spot.innerConeAngle", d, 0.0, outer)
        return SpotLight(direction=direction, cutoff=float(np.degrees(outer)),
                         inner_cutoff=float(np.degrees(inner)), exponent=0.0, **positional)
    raise d.bad(f"{at}.type must be 'point', 'spot' or 'directional', got {cut(kind)}")


# --- the scene -------------------------------------------------------------------------

@dataclass
class GltfScene:
    """What a glTF's default scene holds, as ombrage's: its primitives, its cameras
    (name, Camera) in the hierarchy's order, its lights (names beside them) and what an
    ombrage writer left in the scene's extras (the exact settings, camera and lights)."""

    primitives: list
    cameras: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    light_names: list = field(default_factory=list)
    ombrage: dict | None = None


def read_scene(d: Document, warning) -> GltfScene:
    """The default scene of a checked glTF: primitives, cameras and lights."""
    scene = GltfScene(primitives(d, warning))
    nodes, cameras = d.items("nodes"), d.items("cameras")
    for index, world in walk(d):
        node, where = nodes[index], f"nodes[{index}]"
        if "camera" in node:
            cam = node["camera"]
            name = str(cameras[cam].get("name") or node.get("name") or f"camera {cam}") \
                if _is_index(cam, len(cameras)) else ""
            scene.cameras.append((name, camera(d, cam, world, where)))
        punctual = _table(node, "extensions", where, d).get("KHR_lights_punctual")
        if isinstance(punctual, dict) and "light" in punctual:
            scene.lights.append(light(d, punctual["light"], world, where))
            item = _light_list(d)[punctual["light"]]
            scene.light_names.append(str(item.get("name") or node.get("name") or f"light {punctual['light']}"))
    scenes = d.items("scenes")
    if scenes and _is_index(d.doc.get("scene", 0), len(scenes)):
        scene.ombrage = _extras(scenes[d.doc.get("scene", 0)])
    return scene
