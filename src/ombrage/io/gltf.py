"""glTF 2.0 (.gltf, .glb) made ready for trimesh: read, checked and resolved here.

trimesh turns a glTF into meshes well, but it opens the files a glTF names by itself,
decodes its images without the decompression-bomb check, ignores sparse accessors, and
reports a broken GLB as a missing Python module. So ombrage reads the container itself:
the GLB header and chunks are checked, the JSON parsed, every buffer and image file read
through ``InputFiles`` (the one file policy: regular files, size limits, confinement),
every image's size checked before it is decoded, and every sparse accessor written out
dense. trimesh then gets a .gltf document whose every file is served from memory.
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import warnings
from urllib.parse import unquote

import numpy as np

from ..errors import ImageError, MeshError, cut
from .images import check_image_size

__all__ = ["prepare_gltf"]

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942
COMPONENT_TYPES = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
GLB_BUFFER, SPARSE_BUFFER = "ombrage:glb-binary-chunk", "ombrage:dense-sparse-accessors"


class _Bad(Exception):
    """A structural problem of the document (becomes "not a valid glTF file (...)")."""


def prepare_gltf(src, warning) -> tuple[bytes, dict]:
    """(JSON document, {uri: bytes}) for ``trimesh.load(BytesIO(doc), file_type="gltf",
    resolver=...)``. ``src``: the mesh file (io/meshes.py ``_Source``); ``warning``: the
    warning class for recoverable problems (an image missing or too large: loaded without it)."""
    data = src.read()
    kind = "GLB" if data[:4] == GLB_MAGIC or src.path.suffix.lower() == ".glb" else "glTF"
    try:
        text, binary = _glb_chunks(data) if kind == "GLB" else (data, None)
        doc = _parse_json(text)
        resolver = {}
        buffers = _buffers(doc, binary, src, resolver)
        _images(doc, buffers, src, resolver, warning)
        _check_bufferless(doc, len(data) + sum(len(b) for b in buffers))
        _densify_sparse(doc, buffers, resolver)
    except _Bad as e:
        raise MeshError(f"not a valid {kind} file ({e})", src.file) from None
    return json.dumps(doc).encode(), resolver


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


def _buffers(doc: dict, binary, src, resolver: dict) -> list:
    """Every buffer's bytes (checked against its byteLength); each one is also put in
    ``resolver`` under the URI the document then gives it."""
    out = []
    for i, buffer in enumerate(_list(doc, "buffers")):
        uri = buffer.get("uri")
        if uri is None:
            if i != 0 or binary is None:
                raise _Bad(f"buffers[{i}] has no uri and there is no binary chunk for it")
            data, uri = binary, GLB_BUFFER
        elif not isinstance(uri, str):
            raise _Bad(f"buffers[{i}].uri must be a string")
        elif uri.startswith("data:"):
            data = _data_uri(uri, f"buffers[{i}]")
        else:
            data = _named_file(uri, src, "glTF buffer")
        length = buffer.get("byteLength")
        if not isinstance(length, int) or isinstance(length, bool) or not 0 <= length <= len(data):
            raise _Bad(f"buffers[{i}].byteLength {cut(length)} does not fit its {len(data)} bytes")
        buffer["uri"] = uri if not uri.startswith("data:") else f"ombrage:buffer-{i}"
        resolver[buffer["uri"]] = data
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


def _images(doc: dict, buffers: list, src, resolver: dict, warning) -> None:
    """Checks every image before trimesh decodes it: a file that cannot be read, or an
    image that is not readable or too large to decode safely, is left out with a warning."""
    from .meshes import texture_name

    for i, image in enumerate(_list(doc, "images")):
        uri, name = image.get("uri"), f"images[{i}]"
        try:
            if isinstance(uri, str) and uri.startswith("data:"):
                data = _data_uri(uri, name)
            elif isinstance(uri, str):
                name = texture_name(unquote(uri))
                data = src.files.read_bytes(src.files.locate(unquote(uri), src.path.parent, ImageError),
                                            "image file", ImageError)
                resolver[uri] = data
            elif "bufferView" in image:
                data = _view_bytes(doc, buffers, image["bufferView"], name)
            else:
                continue
            _check_image(data, name)
        except ImageError as e:
            why = "not found" if e.what == "no such file" else e.what
            warnings.warn(f"{src.file}: {name} {why}: loaded without it", warning)
            image.pop("uri", None)
            image.pop("bufferView", None)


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
    if component not in COMPONENT_TYPES:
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
        count, width = accessor.get("count"), COMPONENTS.get(accessor.get("type"))
        if not isinstance(count, int) or isinstance(count, bool) or count < 0 or width is None:
            raise _Bad(f"accessors[{i}]: bad count or type")
        if "bufferView" not in accessor:
            claimed += count * width * np.dtype(COMPONENT_TYPES.get(accessor.get("componentType"), "f4")).itemsize
            if claimed > max(1 << 20, 16 * stored):
                raise _Bad(f"accessors[{i}] claims {count} values with no data for them: the file ends early")


def _densify_sparse(doc: dict, buffers: list, resolver: dict) -> None:
    """Writes every sparse accessor out dense (its base values, zeros if it has none,
    with the sparse values put at their indices) in one new buffer: trimesh ignores
    ``sparse``, so it reads the values the file means."""
    dense, views = bytearray(), doc.setdefault("bufferViews", [])
    for i, accessor in enumerate(_list(doc, "accessors")):
        sparse = accessor.get("sparse")
        if sparse is None:
            continue
        where, count = f"accessors[{i}]", accessor.get("count")
        width, component = COMPONENTS.get(accessor.get("type")), accessor.get("componentType")
        if not isinstance(count, int) or count < 0 or width is None or component not in COMPONENT_TYPES:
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
        doc.setdefault("buffers", []).append({"uri": SPARSE_BUFFER, "byteLength": len(dense)})
        resolver[SPARSE_BUFFER] = bytes(dense)
        buffers.append(resolver[SPARSE_BUFFER])
