"""Read triangle meshes: OBJ (+MTL), PLY, STL, OFF, glTF/GLB -> a list of MeshPart.

Vertices are never merged or reordered (the renderer computes its own normals); the only
change is that an OBJ vertex used with several ``vt``/``vn`` is split, the extra copies
going after the file's vertices (a vertex no face uses gets uv/normal 0). Polygons are
fan-triangulated in file order. An OBJ with several materials gives one part each, with
only the vertices that part uses, in file order.

Every bad input raises MeshError(what, file, where). ``where`` is ``line N`` (from 1) for
OBJ/OFF/MTL text problems, else ``face i`` / ``vertex i`` counting from 0 in file order.
Recoverable problems (missing or broken MTL, missing texture) give a MeshWarning.
"""

from __future__ import annotations

import io
import os
import re
import stat
import struct
import warnings
from array import array
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MeshError, cut
from .files import LIMITS, InputFiles, not_regular, os_reason

__all__ = ["MeshPart", "MeshWarning", "load_mesh", "SUPPORTED_EXTENSIONS", "MAX_FILE_BYTES"]

SUPPORTED_EXTENSIONS = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")
MAX_FILE_BYTES = LIMITS["mesh file"]  # bigger files are refused (io/files.py): 10M triangles < 1 GiB


class MeshWarning(UserWarning):
    """A recoverable problem in a mesh file; loading went on without the broken piece."""


@dataclass(frozen=True)
class MeshPart:
    """One material's worth of triangles.

    positions (V, 3) float64, faces (F, 3) int32 indices into positions (counter-clockwise as
    in the file), normals (V, 3) float64 | None (only if the file had vertex normals),
    uvs (V, 2) float64 | None, colors (V, 3) float64 in [0, 1] | None, material: dict with
    some of "ambient", "diffuse", "specular", "emission" (3-lists), "shininess", "opacity"
    (floats), "texture" (absolute path str), or None; name: the material's, the glTF node's,
    or the file's stem.
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    uvs: np.ndarray | None
    colors: np.ndarray | None
    material: dict | None
    name: str


class _Source:
    """The mesh file being read: its path, its name as given (for messages), and the
    policy it and the files it names are read under (io/files.py)."""

    def __init__(self, path: Path, file: str, files: InputFiles) -> None:
        self.path, self.file, self.files = path, file, files
        with self.open() as fh:                             # refused here unless a regular file
            self.size = os.fstat(fh.fileno()).st_size

    def open(self):
        """The file, opened anew in binary (checked again: it is a regular file)."""
        return self.files.open(self.path, "mesh file", MeshError)

    def text(self):
        """The file, opened anew as UTF-8 text (a BOM skipped)."""
        return io.TextIOWrapper(self.open(), encoding="utf-8-sig")

    def read(self) -> bytes:
        with self.open() as fh:
            return fh.read()


def load_mesh(path, files: InputFiles | None = None) -> list[MeshPart]:
    """Load a mesh file as one MeshPart per material (or per glTF node's primitive, its
    transform applied); at least one. ``files``: the policy it and the files it names
    (MTL, textures, glTF buffers) are read under (io/files.py; by default, anywhere:
    relative names are relative to its folder)."""
    readers = {".obj": _read_obj, ".ply": _read_ply, ".off": _read_off, ".glb": _read_gltf, ".gltf": _read_gltf}
    return _load(path, files, lambda ext: readers.get(ext, _read_trimesh))


def load_gltf_scene(path, files: InputFiles | None = None):
    """A .glb or .gltf file's default scene (io/gltf.GltfScene: primitives in their nodes'
    space, cameras, lights), every array checked as ``load_mesh`` checks them."""
    return _load(path, files, lambda ext: _read_gltf_scene)


def _load(path, files, reader_of):
    """Opens the mesh file ``path`` and runs ``reader_of(extension)(source)`` on it: every
    failure, whatever the reader, is one MeshError naming the file."""
    file = os.fspath(path)
    p = Path(file)
    src = _Source(p, file, files or InputFiles())
    ext = p.suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise MeshError(f"unsupported mesh type '{cut(p.suffix)}' (supported: "
                        f"{', '.join(SUPPORTED_EXTENSIONS)})", file)
    if src.size == 0:
        raise MeshError("empty file", file)
    reader = reader_of(ext)
    try:
        with np.errstate(all="ignore"):
            return reader(src)
    except MeshError as e:
        raise MeshError(e.what + _looks_like(src, ext), e.file, e.where) from None
    except MemoryError:
        raise MeshError("not enough memory to load this mesh", file) from None
    except OSError as e:
        raise MeshError(os_reason(e), file) from None
    except Exception as e:  # whatever trimesh/numpy say about a malformed file
        if os.environ.get("OMBRAGE_DEBUG"):
            raise
        raise MeshError(f"not a valid {ext[1:].upper()} file ({type(e).__name__}: {_no_quotes(e)})"
                        + _looks_like(src, ext), file) from None


def _no_quotes(error: Exception) -> str:
    """The first line of an exception's message without its quoted parts (bytes of the
    file: a message never shows a file's contents), at most 200 characters."""
    text = (str(error).strip().splitlines() or [""])[0]
    return re.sub(r"b?'[^']*'|b?\"[^\"]*\"", "'…'", text)[:200]


def _looks_like(src: _Source, ext: str) -> str:
    """" (the content looks like a PLY file: ...)" when the first bytes are another type's."""
    looks = _sniff(src)                 # "no faces" from a PLY named .obj: say what it is
    if not looks or looks == ext or {looks, ext} == {".glb", ".gltf"}:
        return ""
    kind = looks[1:].upper()
    article = "an" if kind in ("OBJ", "OFF", "STL") else "a"
    return f" (the content looks like {article} {kind} file: is the extension wrong?)"


def _sniff(src: _Source) -> str | None:
    """The mesh type the first bytes of the file suggest (None if unclear)."""
    try:
        with src.open() as fh:
            head = fh.read(4096)
        size = src.size
    except (OSError, MeshError):
        return None
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if head.startswith(b"glTF"):
        return ".glb"
    if text.startswith(b"ply") and b"end_header" in head:
        return ".ply"
    if re.match(rb"(ST)?C?N?OFF\s", text):
        return ".off"
    if text.lower().startswith(b"solid") and b"facet" in head:
        return ".stl"
    if len(head) >= 84 and size == 84 + 50 * int.from_bytes(head[80:84], "little"):
        return ".stl"
    if text.startswith(b"{") and b'"asset"' in head:
        return ".gltf"
    if b"\0" not in head and re.search(rb"^[ \t]*f[ \t]+\S+[ \t]+\S+[ \t]+\S+", head, re.M) and \
            re.search(rb"^[ \t]*v[ \t]+\S+[ \t]+\S+[ \t]+\S+", head, re.M):
        return ".obj"
    return None


def _part(file, name, positions, faces, normals=None, uvs=None, colors=None, material=None):
    """Check and convert to the MeshPart dtypes; name the first non-finite vertex or bad face."""
    arrays = {"coordinate": positions, "normal": normals, "texture coordinate": uvs,
              "colour": colors}
    arrays = {k: None if a is None else np.ascontiguousarray(a, np.float64)
              for k, a in arrays.items()}
    for what, a in arrays.items():
        if a is None or np.isfinite(np.add.reduce(a, axis=None)):     # one pass, no mask: the common case
            continue
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))                # (or a sum that overflowed)
        if bad.size:
            raise MeshError(f"non-finite {what} {a[bad[0]].tolist()}", file, f"vertex {bad[0]}")
    faces = np.asarray(faces).reshape(-1, 3)
    if not len(faces):
        raise MeshError("no faces in the file", file)
    if faces.min() < 0 or faces.max() >= len(positions):
        faces = faces.astype(np.int64)
        bad = np.flatnonzero(((faces < 0) | (faces >= len(positions))).any(axis=1))
        raise MeshError(f"vertex index out of range in {faces[bad[0]].tolist()} (there are "
                        f"{len(positions)} vertices)", file, f"face {bad[0]}")
    c = arrays["colour"]
    return MeshPart(arrays["coordinate"], np.ascontiguousarray(faces, np.int32), arrays["normal"],
                    arrays["texture coordinate"], None if c is None else np.clip(c, 0, 1),
                    material, name)


def _fan(values, counts) -> np.ndarray:
    """(T, 3) fan triangles of polygons whose corner `values` are stored one after another."""
    counts = np.asarray(counts, np.int64)
    if (counts == 3).all():
        return np.asarray(values).reshape(-1, 3)
    ntri = counts - 2
    owner = np.repeat(np.arange(len(counts)), ntri)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    first = (np.cumsum(counts) - counts)[owner]
    return np.asarray(values)[np.stack([first, first + k, first + k + 1], axis=1)]


def _polygons(file, flat, counts, nverts) -> np.ndarray:
    """Validate polygons (`flat` indices, `counts` per polygon) and fan them into (T, 3) int64."""
    flat, counts = np.asarray(flat, np.int64), np.asarray(counts, np.int64)
    small = np.flatnonzero(counts < 3)
    if small.size:
        i = small[0]
        raise MeshError(f"has {counts[i]} vertices, needs at least 3", file, f"face {i}")
    bad = np.flatnonzero((flat < 0) | (flat >= nverts))
    if bad.size:
        i = int(np.searchsorted(np.cumsum(counts), bad[0], side="right"))
        raise MeshError(f"vertex index {flat[bad[0]]} out of range (there are {nverts} "
                        "vertices)", file, f"face {i}")
    return _fan(flat, counts)


def _text(src: _Source, kind: str) -> str:
    """The file as text; invalid UTF-8 (binary garbage) names its line."""
    data, file = src.read(), src.file
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise MeshError(f"not a text {kind} file (invalid UTF-8)", file, f"line {line}") from None


def _nth_line(src: _Source, key: str, i: int) -> int:
    """The line number of the i-th (from 0) line starting with `key` (for error messages)."""
    with src.text() as fh:
        for no, line in _obj_lines(fh):
            if line.split(None, 1)[:1] == [key]:
                i -= 1
                if i < 0:
                    return no
    return 0


class _FormatError(ValueError):
    """A problem of a text mesh's line, in ombrage's words (other ValueErrors, float()'s,
    quote the file: a message never shows a file's contents)."""


_OBJ_DATA = ("v", "vt", "vn", "vp", "f", "l", "p")  # lines of numbers: a '#' on them starts a comment


def _obj_lines(fh):
    """(line number, text) of an OBJ's logical lines: a line ending with a backslash goes on
    on the next one (numbered by its first line), and a '#' on a line of numbers starts a
    comment (names, as in usemtl or mtllib, may hold a '#')."""
    pending, first = "", 0
    for no, line in enumerate(fh, 1):
        if "\\" in line:
            body = line.rstrip("\r\n \t")
            if body.endswith("\\") and not (pending + body).lstrip().startswith("#"):
                pending, first = pending + body[:-1] + " ", first or no
                continue
        if pending:
            line, no, pending, first = pending + line, first, "", 0
        if "#" in line:
            head = line.split("#", 1)[0]
            if (head.split(None, 1) or [""])[0] in _OBJ_DATA:
                line = head
        yield no, line
    if pending:
        yield first, pending


def _obj_face(parts, line, tables, corners) -> None:
    """Append one "f v/vt/vn ..." line's 1-based indices (negative ones made absolute)."""
    slashes = parts[-1].count("/")
    has = (True, slashes > 0 and "//" not in parts[-1], slashes == 2)
    nums = [int(s) for s in " ".join(parts[1:]).replace("/", " ").split()]
    per = sum(has)
    if len(nums) != per * (len(parts) - 1) or line.count("/") != slashes * (len(parts) - 1):
        raise _FormatError("face corners mix the v, v/vt, v//vn forms")
    k = 0
    for table, out, width, what, present in zip(tables, corners, (3, 2, 3),
                                                ("vertex", "texture coordinate", "normal"), has):
        if present:
            size = len(table) // width
            for i in nums[k::per]:
                if i < 0 and i + size < 0:
                    raise _FormatError(f"{what} index {i} out of range (there are {size} so far)")
                out.append(i if i >= 0 else i + size + 1)
            k += 1


# "f" lines whose corners are all of one form, positive indices: (pattern, numbers per
# corner, the corner arrays (v, vt, vn) they go to)
_UNIFORM_FACES = ((re.compile(r"\s*f(?:\s+\d+/\d+/\d+)+\s*"), 3, (0, 1, 2)),      # v/vt/vn
                  (re.compile(r"\s*f(?:\s+\d+//\d+)+\s*"), 2, (0, 2)),            # v//vn
                  (re.compile(r"\s*f(?:\s+\d+/\d+)+\s*"), 2, (0, 1)))             # v/vt


class _FaceLines:
    """"f" lines of per-corner indices of one uniform form ("v/vt/vn", "v//vn", "v/vt"),
    kept until a line of another form (or the end, or 4096 lines) and then parsed
    together by numpy into the corner arrays: twice as fast as ``_obj_face`` a line at a
    time (docs/meshes.md). Any other line is read after a flush, so that the corners stay
    in the file's order."""

    def __init__(self, corners, file):
        self.corners, self.file, self.lines, self.form = corners, file, [], None

    def add(self, no: int, line: str) -> bool:
        """Keeps the line and returns True if it is of a uniform form; else flushes and
        returns False."""
        form = next((f for f in _UNIFORM_FACES if f[0].fullmatch(line)), None)
        if form is not self.form or len(self.lines) >= 4096:
            self.flush()
            self.form = form
        if form is not None:
            self.lines.append((no, line))
        return form is not None

    def flush(self) -> None:
        if not self.lines:
            return
        _, per, columns = self.form
        nums = np.array(" ".join(line for _, line in self.lines).replace("/", " ").replace("f", " ").split(),
                        np.int64)
        if nums.size and nums.max() > np.iinfo(np.int32).max:          # as array("i") says it, with the line
            no = next(no for no, line in self.lines if max(map(int, re.findall(r"\d+", line))) >= 2 ** 31)
            raise MeshError("bad 'f' line: an index too large", self.file, f"line {no}")
        for k, column in enumerate(columns):
            self.corners[column].frombytes(nums[k::per].astype(np.int32).tobytes())
        self.lines = []


def _parse_obj(src: _Source):
    """Stream the OBJ into compact arrays (no copy of the text is kept in memory)."""
    file = src.file
    v, vt, vn, rgb = (array("d") for _ in range(4))
    cv, ct, cn = (array("i") for _ in range(3))  # per corner: raw v / vt / vn numbers
    counts = array("i")  # per polygon: its number of corners
    runs, libs = [], []  # (first polygon, material name); mtllib names
    faces = _FaceLines((cv, ct, cn), file)
    try:
        with src.text() as fh:
            for no, line in _obj_lines(fh):
                parts = line.split()
                key = parts[0] if parts else ""
                try:
                    if key == "v":
                        x = [float(s) for s in parts[1:]]
                        if len(x) not in (3, 4, 6):
                            raise _FormatError("a vertex needs 3 (or 6 with colour) numbers")
                        v.extend(x[:3])
                        rgb.extend(x[3:] if len(x) == 6 else ())
                    elif key == "f":
                        n = len(parts) - 1
                        if n < 3:
                            raise _FormatError(f"a face has {n} vertices, needs at least 3")
                        if "/" not in line and "-" not in line:     # the common "f 1 2 3"
                            faces.flush()
                            cv.extend(map(int, parts[1:]))
                        elif not faces.add(no, line):
                            _obj_face(parts, line, (v, vt, vn), (cv, ct, cn))
                        counts.append(n)
                    elif key == "vt":
                        x = [float(s) for s in parts[1:]]
                        if not 1 <= len(x) <= 3:
                            raise _FormatError("a texture coordinate needs 1 to 3 numbers")
                        vt.extend((x + [0.0])[:2])
                    elif key == "vn":
                        x = [float(s) for s in parts[1:]]
                        if len(x) != 3:
                            raise _FormatError("a normal needs 3 numbers")
                        vn.extend(x)
                    elif key == "usemtl":
                        runs.append((len(counts), " ".join(parts[1:])))
                    elif key == "mtllib":
                        libs.append(line.split(None, 1)[1].strip())
                    elif "\x00" in line:
                        raise MeshError("binary data in a text OBJ file", file, f"line {no}")
                except (ValueError, OverflowError, IndexError) as e:   # never quoting the file's text
                    what = e if isinstance(e, (_FormatError, OverflowError)) else (
                        "expected vertex indices (integers)" if key == "f" else "expected numbers")
                    raise MeshError(f"bad '{key}' line: {what}", file, f"line {no}") from None
        faces.flush()
    except UnicodeDecodeError:
        _text(src, "OBJ")  # raises, naming the line
    if not counts:
        raise MeshError("no faces in the file", file)
    return v, vt, vn, rgb, (cv, ct, cn), counts, runs, libs


def _read_obj(src: _Source) -> list[MeshPart]:
    p, file = src.path, src.file
    v, vt, vn, rgb, corners, counts, runs, libs = _parse_obj(src)
    counts = np.frombuffer(counts, np.int32)
    tables = [np.frombuffer(t).reshape(-1, w) for t, w in ((v, 3), (vt, 2), (vn, 3))]
    for table, key, what in zip(tables, ("v", "vt", "vn"), ("vertex", "texture coordinate",
                                                            "normal")):
        bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
        if bad.size:
            raise MeshError(f"{what} {bad[0] + 1} has a non-finite number", file,
                            f"line {_nth_line(src, key, bad[0])}")
    idx = [None, None, None]  # 0-based per-corner v, vt, vn (None: not every corner has one)
    for k, (raw, what) in enumerate(zip(corners, ("vertex", "texture coordinate", "normal"))):
        if len(raw) != len(corners[0]):
            if raw:
                warnings.warn(f"{file}: only some faces have {what}s: ignored", MeshWarning)
            continue
        idx[k] = np.frombuffer(raw, np.int32) - 1
        bad = np.flatnonzero((idx[k] < 0) | (idx[k] >= len(tables[k])))
        if bad.size:
            i = int(np.searchsorted(np.cumsum(counts), bad[0], side="right"))
            raise MeshError(f"{what} index {idx[k][bad[0]] + 1} out of range (the file has "
                            f"{len(tables[k])})", file, f"line {_nth_line(src, 'f', i)}")
    positions, nv = tables[0], len(tables[0])
    colors = np.frombuffer(rgb).reshape(-1, 3) if len(rgb) == len(v) else None
    if rgb and colors is None:
        warnings.warn(f"{file}: only some vertices have colours: ignored", MeshWarning)
    colors = colors / 255 if colors is not None and colors.max() > 1 else colors
    extra = [None, None]  # uvs, normals per output vertex
    corner = idx[0]
    if idx[1] is not None or idx[2] is not None:  # split v used with several vt/vn
        uniq, inv = _unique_corners([i for i in idx if i is not None], [len(t) for t, i in zip(tables, idx)
                                                                        if i is not None])
        first = np.r_[True, uniq[1:, 0] != uniq[:-1, 0]]  # one copy per v keeps its place
        slot = uniq[:, 0].copy()
        slot[~first] = nv + np.arange(np.count_nonzero(~first))
        origin = np.concatenate([np.arange(nv), uniq[~first, 0]])
        positions, corner = positions[origin], slot[inv.reshape(-1)]
        colors = None if colors is None else colors[origin]
        col = 1
        for k in (1, 2):
            if idx[k] is not None:
                extra[k - 1] = np.zeros((len(origin), tables[k].shape[1]))
                extra[k - 1][slot] = tables[k][uniq[:, col]]
                col += 1
    faces = _fan(corner, counts)

    names, ids = {None: 0}, [0]
    for _, name in runs:
        ids.append(names.setdefault(name, len(names)))
    lengths = np.diff([0] + [s for s, _ in runs] + [len(counts)])
    tri_mat = np.repeat(np.repeat(ids, lengths), counts - 2)
    used = set(np.unique(tri_mat).tolist())
    materials, loaded = _read_mtls(src, libs)
    parts = []
    for name, i in names.items():
        if i not in used:
            continue
        if name and loaded and name not in materials:
            warnings.warn(f"{file}: material '{name}' is not in its MTL files", MeshWarning)
        f, keep = faces, slice(None)
        if len(used) > 1:  # each part keeps only its own vertices, in file order
            keep, f = np.unique(faces[tri_mat == i], return_inverse=True)
        pick = [None if a is None else a[keep] for a in (colors, *extra)]
        parts.append(_part(file, name or p.stem, positions[keep], f.reshape(-1, 3), pick[2],
                           pick[1], pick[0], materials.get(name)))
    return parts


def _unique_corners(columns, sizes) -> tuple:
    """np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True) for index columns
    in [0, size): the same rows, in the same (lexicographic) order, from one int64 key per
    corner, (v * size_vt + vt) * size_vn + vn, where those keys fit (a 1-D unique is many
    times faster than one over rows)."""
    if float(np.prod([max(size, 1) for size in sizes], dtype=np.float64)) >= 2.0 ** 62:
        return np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True)
    key = np.zeros(len(columns[0]), np.int64)
    for column, size in zip(columns, sizes):
        key = key * max(size, 1) + column
    uniq_key, inv = np.unique(key, return_inverse=True)
    uniq = np.empty((len(uniq_key), len(columns)), np.int64)
    for k in range(len(columns) - 1, -1, -1):
        uniq_key, uniq[:, k] = np.divmod(uniq_key, max(sizes[k], 1))
    return uniq, inv


_MTL_COLOURS = {"Ka": "ambient", "Kd": "diffuse", "Ks": "specular", "Ke": "emission"}


def _read_mtls(src: _Source, libs) -> tuple[dict, bool]:
    """{material name: material dict} from the OBJ's mtllib files; warns and skips broken ones
    (a missing MTL file is a warning whatever the reason, a name too long included)."""
    materials, loaded, file, folder = {}, False, src.file, src.path.parent
    for lib in libs:
        split = lib.split()  # "mtllib a.mtl b.mtl", unless a file is named "a.mtl b.mtl"
        if _is_file(folder / lib) or not all(_is_file(folder / n) for n in split):
            split = [lib]
        for name in split:
            try:
                path = src.files.locate(name, folder, MeshError, file)
                with src.files.open(path, "material file", MeshError) as fh:
                    data = fh.read()
            except MeshError as e:
                why = "not found" if e.what == "no such file" else e.what
                warnings.warn(f"{file}: material file '{cut(name)}' {why}: loaded without it", MeshWarning)
                continue
            except OSError as e:
                warnings.warn(f"{file}: material file '{cut(name)}' {os_reason(e)}: loaded without it",
                              MeshWarning)
                continue
            try:
                materials.update(_read_mtl(data, path, src))
                loaded = True
            except ValueError as e:
                warnings.warn(f"{file}: material file '{cut(name)}' is broken ({e}): loaded without "
                              "it", MeshWarning)
    return materials, loaded


def _why_not(path: Path, kind: str = "image file") -> str:
    """Why ``path`` cannot be read as a ``kind``, for a warning: "not found", "is a
    directory, not an image file", "has a name too long for the file system", ..."""
    try:
        return not_regular(os.stat(path).st_mode, kind) or "not found"
    except OSError as e:
        reason = os_reason(e)
        return "not found" if reason == "no such file" else reason
    except ValueError:
        return "not found"


def _is_file(path: Path) -> bool:
    """Whether ``path`` names an existing regular file (False for a name too long, too)."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


MAX_MTL_BYTES = LIMITS["material file"]
_MTL_MAPS = {"map_Kd": "texture", "map_Ks": "specular_map", "map_Ke": "emission_map", "map_d": "opacity_map"}
# the suffixes of image file names: a texture name is quoted in a message only if it has
# one, so that no other line of a file read as an MTL (mtllib secret.txt) is ever shown
IMAGE_NAME_SUFFIXES = (".png", ".jpg", ".jpeg", ".tga", ".bmp", ".tif", ".tiff", ".gif", ".webp", ".ppm",
                       ".pgm", ".pnm", ".dds", ".exr", ".hdr", ".ktx", ".ktx2", ".jp2", ".psd", ".sgi", ".ico")


def texture_name(name: str, origin: str = "") -> str:
    """How a message names a texture file that a mesh file names: 'NAME' (cut short) if
    it has an image suffix, else without the name (it may be any line of a file)."""
    if Path(name).suffix.lower() in IMAGE_NAME_SUFFIXES:
        return f"texture '{cut(name)}'" + (f" (from {origin})" if origin else "")
    return "a texture named " + (f"in {origin}" if origin else "by it") + " (not an image file name)"


def _read_mtl(data: bytes, mtl: Path, src: _Source) -> dict:
    """The materials of an MTL file's bytes; ValueError (never quoting the file) if broken."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ValueError(f"line {line}: not UTF-8 text") from None
    materials, cur = {}, None
    for no, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        key, args = parts[0], parts[1:]
        try:
            if key == "newmtl":
                cur = materials.setdefault(" ".join(args), {})
            elif cur is None:
                continue
            elif key in _MTL_COLOURS:
                x = [float(a) for a in args]
                if len(x) not in (1, 3):
                    raise ValueError(f"'{key}' needs 1 or 3 numbers, got {len(x)}")
                cur[_MTL_COLOURS[key]] = x * 3 if len(x) == 1 else x
            elif key == "Ns":
                cur["shininess"] = float(args[0])
            elif key in ("d", "Tr"):
                cur["opacity"] = float(args[-1]) if key == "d" else 1.0 - float(args[-1])
            elif key in _MTL_MAPS and args:
                _mtl_map(cur, key, args, mtl, src, no)
        except IndexError:
            raise ValueError(f"line {no}: '{key}' needs a value") from None
        except ValueError as e:
            what = str(e) if str(e).startswith("'") else f"'{key}' needs numbers"
            raise ValueError(f"line {no}: {what}") from None
    return materials


def _mtl_map(material: dict, key: str, args: list, mtl: Path, src: _Source, no: int) -> None:
    """A map_* line: the texture's path in ``material``, or a warning (loaded without it)."""
    rel = " ".join(args).replace("\\", "/")          # "map_Kd -s 1 1 1 tex.png": the file is the last word
    name = rel if _is_file(mtl.parent / rel) else args[-1]
    origin = f"{mtl.name}, line {no}"
    if src.files.outside(mtl.parent / name):
        warnings.warn(f"{src.file}: {texture_name(name, origin)} is outside the folder {src.files.confine} that "
                      "this scene may read from: loaded without it", MeshWarning)
    elif _is_file(mtl.parent / name):
        material[_MTL_MAPS[key]] = str((mtl.parent / name).resolve())
    else:
        warnings.warn(f"{src.file}: {texture_name(rel, origin)} {_why_not(mtl.parent / name)}: loaded without it",
                      MeshWarning)


def _ply_lists(a, file, elem: str) -> tuple[np.ndarray, np.ndarray]:
    """A PLY list property as parsed -> (flat int64 indices, count per row). Indices
    stored as floats must be whole numbers (2.5 is an error, not vertex 2)."""
    if isinstance(a, tuple):  # our binary reader: (flat values, counts)
        flat, counts = np.asarray(a[0]), np.asarray(a[1], np.int64)
    else:
        if a.dtype.names:  # binary: records (count, values)
            a = a[a.dtype.names[-1]]
        if a.dtype == object:  # ascii with rows of different lengths
            counts = np.fromiter(map(len, a), np.int64, len(a))
            flat = np.concatenate([np.zeros(0, np.int64), *a])
        else:
            a = np.asarray(a).reshape(len(a), -1)
            flat, counts = a.reshape(-1), np.full(len(a), a.shape[1])
    if flat.dtype.kind == "f":
        bad = np.flatnonzero(~np.isfinite(flat) | (flat != np.round(flat)) | (np.abs(flat) >= 2**62))
        if bad.size:
            row = int(np.searchsorted(np.cumsum(counts), bad[0], side="right"))
            raise MeshError(f"vertex index {float(flat[bad[0]]):g} is not an integer", file, f"{elem} {row}")
    return flat.astype(np.int64), counts


def _strips(file, flat, counts, nverts) -> np.ndarray:
    """Triangle strips (-1 restarts a strip) -> (T, 3), every other triangle flipped."""
    bad = np.flatnonzero((flat < -1) | (flat >= nverts))
    if bad.size:
        i = int(np.searchsorted(np.cumsum(counts), bad[0], side="right"))
        raise MeshError(f"vertex index {flat[bad[0]]} out of range (there are {nverts} "
                        "vertices)", file, f"tristrip {i}")
    seq = np.insert(flat, np.cumsum(counts)[:-1], -1)
    idx = np.arange(len(seq))
    start = np.maximum.accumulate(np.where(seq < 0, idx, -1)) + 1
    tri = np.stack([seq[:-2], seq[1:-1], seq[2:]], axis=1)
    keep = (tri >= 0).all(axis=1)
    odd = ((idx[:-2] - start[:-2]) % 2 == 1)[keep]
    tri = tri[keep]
    tri[odd] = tri[odd][:, [1, 0, 2]]
    return tri


_PLY_TYPES = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8",
              "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"}
_PLY_FORMATS = {"ascii", "binary_little_endian", "binary_big_endian"}


def _check_ply_header(head: bytes, file) -> str | None:
    """Name the first bad header line (trimesh's are cryptic); the TextureFile comment if any."""
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        raise MeshError("not a PLY file (no 'ply' ... 'end_header' header)", file, "line 1")
    element = texture = None
    for no, line in enumerate(head[:end].decode("utf-8", "replace").splitlines(), 1):
        w = line.split()
        key = w[0] if w else ""
        ok = {"ply": no == 1, "format": len(w) == 3 and w[1] in _PLY_FORMATS,
              "element": len(w) == 3 and w[2].isdigit(), "comment": True, "obj_info": True,
              "property": element is not None and (
                  len(w) == 3 and w[1] in _PLY_TYPES or len(w) == 5 and w[1] == "list"
                  and w[2] in _PLY_TYPES and w[3] in _PLY_TYPES)}.get(key, False)
        if not ok:                              # its words named only if they are PLY's own
            what = {"format": "a format line needs one of ascii, binary_little_endian, binary_big_endian and a "
                              "version", "element": "an element line needs a name and a count",
                    "property": "a property line needs a type (char, uchar, short, ushort, int, uint, float, double, "
                                "or int8 ... float64) and a name, after an element line",
                    "ply": "'ply' must be the first line only"}.get(key, "unknown keyword")
            raise MeshError(f"bad PLY header line ({what})", file, f"line {no}")
        element = w[1] if key == "element" else element
        if w[:2] == ["comment", "TextureFile"]:
            texture = line.split("TextureFile", 1)[1].strip()
    return texture


_PLY_DTYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
               "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
               "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _ply_elements(header: bytes, e: str) -> list:
    """[(name, count, [(property, dtype or (count dtype, item dtype))])] of a checked header."""
    elements = []
    for line in header.decode("utf-8", "replace").splitlines():
        w = line.split()
        if w[:1] == ["element"]:
            elements.append((w[1], int(w[2]), []))
        elif w[:1] == ["property"] and elements:
            kind = (e + _PLY_DTYPES[w[2]], e + _PLY_DTYPES[w[3]]) if w[1] == "list" else e + _PLY_DTYPES[w[1]]
            elements[-1][2].append((w[-1], kind))
    return elements


def _ply_numbers(tokens, dtype, file, where) -> np.ndarray:
    """ASCII tokens -> an array of ``dtype`` (integers must be whole numbers)."""
    try:
        values = np.array(tokens, dtype=bytes).astype(np.float64) if len(tokens) else np.zeros(0)
    except ValueError:
        raise MeshError("expected numbers", file, where()) from None
    if np.dtype(dtype).kind in "iu":
        whole = np.isfinite(values) & (values == np.round(values))
        if not whole.all():
            raise MeshError(f"expected an integer, got {float(values[~whole][0]):g}", file, where())
        info = np.iinfo(np.dtype(dtype))
        if len(values) and (values.min() < info.min or values.max() > info.max):
            raise MeshError(f"integer out of range for {np.dtype(dtype).name}", file, where())
        return values.astype(np.dtype(dtype).newbyteorder("="))
    return values


def _is_number(token: bytes) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


def _read_ply_ascii(data: bytes, file) -> dict:
    """An ASCII PLY (header checked already) -> {element: {"data": columns}}, one row per line;
    list properties give (flat values, count per row)."""
    try:
        return _parse_ply_ascii(data, file)
    except MeshError as e:                        # "not a valid PLY file (line 14: ...)"
        if e.where.startswith("line "):
            raise MeshError(f"not a valid PLY file ({e.where}: {e.what})", e.file) from None
        raise


def _parse_ply_ascii(data: bytes, file) -> dict:
    end = data.index(b"end_header")
    start = data.index(b"\n", end) + 1 if b"\n" in data[end:] else len(data)
    first = data[:start].count(b"\n") + 1        # the line number of the first data line
    try:
        text = data[start:]
        text.decode("utf-8")
    except UnicodeDecodeError as e:
        raise MeshError("not a text PLY file (invalid UTF-8 in its data)", file,
                        f"line {first + data[start:start + e.start].count(chr(10).encode())}") from None
    lines = text.split(b"\n")
    numbers = [i for i, line in enumerate(lines) if line.strip()]
    if len(numbers) != len(lines):
        lines = [lines[i] for i in numbers]
    cur, raw = 0, {}
    for name, count, props in _ply_elements(data[:end], ""):
        chunk = lines[cur:cur + count]
        if len(chunk) < count:
            raise MeshError(f"file ends inside its '{name}' element ({count} promised, {len(chunk)} found)",
                            file)

        def where(r=None, base=cur):
            return f"line {first + numbers[base + (r or 0)]}"
        columns = {}
        scalars = all(isinstance(kind, str) for _, kind in props)
        single = len(props) == 1 and not scalars
        tokens = b" ".join(chunk).split() if scalars or single else None
        if scalars:
            k = len(props)
            if len(tokens) != count * k:
                r = next(r for r, line in enumerate(chunk) if len(line.split()) != k)
                raise MeshError(f"a '{name}' row needs {k} numbers, got {len(chunk[r].split())}", file, where(r))
            values = _ply_numbers(tokens, "f8", file, where).reshape(count, k)
            for j, (prop, kind) in enumerate(props):
                columns[prop] = (_ply_numbers(np.array(tokens[j::k]), kind, file, where)
                                 if np.dtype(kind).kind in "iu" else values[:, j])
        elif single and tokens and _is_number(tokens[0]) and \
                len(tokens) == count * (int(float(tokens[0])) + 1) and int(float(tokens[0])) >= 0:
            n = int(float(tokens[0]))                 # every row of the same length: vectorized
            prop, (ctype, itype) = props[0]
            table = _ply_numbers(tokens, itype, file, where).reshape(count, n + 1)
            if not np.all(table[:, 0] == n):
                single = False
            else:
                columns[prop] = (table[:, 1:].reshape(-1), np.full(count, n, np.int64))
        else:
            single = False
        if not scalars and not columns:             # rows of different lengths, or more properties
            values = {prop: [] for prop, _ in props}
            lengths = {prop: [] for prop, kind in props if isinstance(kind, tuple)}
            for r, line in enumerate(chunk):
                t, at = line.split(), 0
                for prop, kind in props:
                    if at >= len(t):
                        raise MeshError(f"the '{name}' row ends early", file, where(r))
                    if isinstance(kind, tuple):
                        n = _ply_numbers(t[at:at + 1], kind[0], file, lambda row=r: where(row))[0]
                        if n < 0 or at + 1 + n > len(t):
                            raise MeshError(f"a list of {n} values has {len(t) - at - 1}", file, where(r))
                        values[prop].extend(t[at + 1:at + 1 + int(n)])
                        lengths[prop].append(int(n))
                        at += 1 + int(n)
                    else:
                        values[prop].append(t[at])
                        at += 1
                if at != len(t):
                    raise MeshError(f"a '{name}' row has {len(t) - at} numbers too many", file, where(r))
            for prop, kind in props:
                flat = _ply_numbers(values[prop], kind[1] if isinstance(kind, tuple) else kind, file, where)
                columns[prop] = (flat, np.asarray(lengths[prop], np.int64)) if isinstance(kind, tuple) else flat
        raw[name] = {"data": columns}
        cur += count
    if cur < len(lines):
        warnings.warn(f"{file}: {len(lines) - cur} lines after the last element: ignored", MeshWarning)
    return raw


def _read_ply_binary(data: bytes, big: bool, file) -> dict:
    """A binary PLY (header checked already) -> {element: {"data": columns}}. Elements of
    scalars are one structured array; a list property gives (flat values, count per row),
    its rows of any lengths (trimesh's reader needs them all the same)."""
    e = ">" if big else "<"
    end = data.index(b"end_header")
    pos = data.index(b"\n", end) + 1 if b"\n" in data[end:] else len(data)
    elements = _ply_elements(data[:end], e)
    raw = {}
    for name, count, props in elements:
        if all(isinstance(kind, str) for _, kind in props):
            dtype = np.dtype([(prop, kind) for prop, kind in props])
            if pos + count * dtype.itemsize > len(data):
                raise MeshError(f"file ends inside its '{name}' element ({count} promised)", file)
            raw[name] = {"data": np.frombuffer(data, dtype, count, pos)}
            pos += count * dtype.itemsize
        else:
            smallest = sum(np.dtype(kind[0] if isinstance(kind, tuple) else kind).itemsize for _, kind in props)
            if pos + count * smallest > len(data):     # before allocating anything for its rows
                raise MeshError(f"file ends inside its '{name}' element ({count} promised, room for at most "
                                f"{(len(data) - pos) // max(smallest, 1)})", file)
            raw[name] = {"data": (columns := {})}
            pos = _ply_binary_rows(data, pos, count, props, columns, name, file)
    if pos != len(data):
        warnings.warn(f"{file}: {len(data) - pos} bytes after the last element: ignored", MeshWarning)
    return raw


def _ply_binary_rows(data: bytes, pos: int, count: int, props, columns: dict, name: str, file) -> int:
    """Reads ``count`` rows of an element with list properties into columns; returns the end."""
    short = MeshError(f"file ends inside its '{name}' element ({count} promised)", file)
    if count == 0:
        for prop, kind in props:
            columns[prop] = (np.zeros(0), np.zeros(0, np.int64)) if isinstance(kind, tuple) else np.zeros(0)
        return pos
    # the rows as long as the first one: one structured read, if every count agrees
    fields, at = [], pos
    for prop, kind in props:
        if isinstance(kind, tuple):
            if at + np.dtype(kind[0]).itemsize > len(data):
                raise short
            n = int(np.frombuffer(data, kind[0], 1, at)[0])
            fields += [(f"{prop} n", kind[0]), (prop, kind[1], (max(n, 0),))]
            at += np.dtype(kind[0]).itemsize + max(n, 0) * np.dtype(kind[1]).itemsize
        else:
            fields.append((prop, kind))
            at += np.dtype(kind).itemsize
    row = np.dtype(fields)
    if row.itemsize and pos + count * row.itemsize <= len(data):
        rows = np.frombuffer(data, row, count, pos)
        if all(np.all(rows[f"{p} n"] == rows[f"{p} n"][0]) for p, k in props if isinstance(k, tuple)):
            for prop, kind in props:
                if isinstance(kind, tuple):
                    columns[prop] = (rows[prop].reshape(-1), np.full(count, rows[f"{prop} n"][0], np.int64))
                else:
                    columns[prop] = rows[prop]
            return pos + count * row.itemsize
    # rows of different lengths: walk them (only the counts are read one by one)
    if len(props) == 1:
        prop, (ctype, itype) = props[0]
        cs, size = np.dtype(ctype).itemsize, np.dtype(itype).itemsize
        starts, counts = np.empty(count, np.int64), np.empty(count, np.int64)
        unpack = struct.Struct(ctype[0] + np.dtype(ctype).char).unpack_from
        at = pos
        try:
            for i in range(count):
                n = unpack(data, at)[0]
                if n < 0 or n != int(n):
                    raise MeshError(f"bad list length {n}", file, f"{name} {i}")
                starts[i], counts[i] = at, n
                at += cs + int(n) * size
        except struct.error:
            raise short from None
        if at > len(data):
            raise short
        keep = np.ones(at - pos, bool)  # the bytes of the values: all but the counts
        for k in range(cs):
            keep[starts - pos + k] = False
        values = np.frombuffer(np.frombuffer(data, np.uint8, at - pos, pos)[keep].tobytes(), itype)
        columns[prop] = (values, counts)
        return at
    values = {prop: [] for prop, _ in props}
    lengths = {prop: [] for prop, kind in props if isinstance(kind, tuple)}
    formats = {k: struct.Struct(k[0] + np.dtype(k).char) for _, kind in props
               for k in (kind if isinstance(kind, tuple) else (kind,))}
    at = pos
    try:
        for i in range(count):
            for prop, kind in props:
                if isinstance(kind, tuple):
                    n = formats[kind[0]].unpack_from(data, at)[0]
                    at += formats[kind[0]].size
                    if n < 0 or n != int(n):
                        raise MeshError(f"bad list length {n}", file, f"{name} {i}")
                    values[prop].extend(np.frombuffer(data, kind[1], int(n), at).tolist())
                    lengths[prop].append(int(n))
                    at += int(n) * formats[kind[1]].size
                else:
                    values[prop].append(formats[kind].unpack_from(data, at)[0])
                    at += formats[kind].size
    except (struct.error, ValueError):
        raise short from None
    for prop, kind in props:
        columns[prop] = ((np.asarray(values[prop]), np.asarray(lengths[prop], np.int64))
                         if isinstance(kind, tuple) else np.asarray(values[prop]))
    return at


def _read_ply(src: _Source) -> list[MeshPart]:
    p, file = src.path, src.file
    with src.open() as fh:
        texture = _check_ply_header(fh.read(1 << 16), file)
        fh.seek(0)
        head = fh.read(1 << 16)
        fmt = re.search(rb"^format[ \t]+(\S+)", head, re.M)
        fh.seek(0)
        if fmt and fmt[1] != b"ascii":  # our readers: trimesh's reject lists of mixed lengths
            raw = _read_ply_binary(fh.read(), fmt[1] == b"binary_big_endian", file)
        else:
            raw = _read_ply_ascii(fh.read(), file)
    vd = raw.get("vertex", {}).get("data")
    names = set() if vd is None else set(vd.keys() if isinstance(vd, dict) else vd.dtype.names)
    if not {"x", "y", "z"} <= names:
        raise MeshError("no vertices with 'x', 'y', 'z' properties in the file", file)

    def columns(*keys):
        return np.column_stack([vd[k] for k in keys]) if set(keys) <= names else None

    positions, normals = columns("x", "y", "z"), columns("nx", "ny", "nz")
    uvs = next((uv for k in ("texture_u texture_v", "u v", "s t", "texture_s texture_t")
                if (uv := columns(*k.split())) is not None), None)
    colors = columns("red", "green", "blue")
    if colors is not None and vd["red"].dtype.kind in "ui":
        colors = colors / np.iinfo(vd["red"].dtype).max
    tris = []
    for elem in ("face", "tristrips"):
        d = raw.get(elem, {}).get("data")
        if d is None or not len(d):
            continue
        key = next((k for k in ("vertex_indices", "vertex_index")
                    if k in (d.keys() if isinstance(d, dict) else d.dtype.names)), None)
        if key is None:
            raise MeshError(f"the '{elem}' element has no vertex_indices list", file)
        flat, counts = _ply_lists(d[key], file, elem)
        tris.append(_polygons(file, flat, counts, len(positions)) if elem == "face"
                    else _strips(file, flat, counts, len(positions)))
    faces = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    material = None
    if texture and src.files.outside(p.parent / texture):
        warnings.warn(f"{file}: {texture_name(texture)} is outside the folder {src.files.confine} that this "
                      "scene may read from: loaded without it", MeshWarning)
    elif texture and _is_file(p.parent / texture):
        material = {"texture": str((p.parent / texture).resolve())}
    elif texture:
        warnings.warn(f"{file}: {texture_name(texture)} {_why_not(p.parent / texture)}: loaded without it",
                      MeshWarning)
    return [_part(file, p.stem, positions, faces, normals, uvs, colors, material)]


def _read_off(src: _Source) -> list[MeshPart]:
    p, file = src.path, src.file
    try:
        with src.text() as fh:  # streamed, like the OBJ
            rows = ((no, s.split("#", 1)[0].split()) for no, s in enumerate(fh, 1))
            return _parse_off(file, p.stem, ((no, t) for no, t in rows if t))
    except UnicodeDecodeError:
        _text(src, "OFF")  # raises, naming the line


def _parse_off(file, name, rows) -> list[MeshPart]:
    no, head = next(rows, (1, [""]))
    kind = re.fullmatch(r"(ST)?(C)?(N)?OFF", head[0])
    if not kind:
        raise MeshError("not an OFF file (it must start with OFF, COFF or NOFF)", file,
                        f"line {no}")
    positions, normals, colors, flat, counts = (array("d"), array("d"), array("d"),
                                                 array("q"), array("q"))
    need = 3 + 3 * bool(kind[3]) + 3 * bool(kind[2])  # x y z [nx ny nz] [r g b [a]]
    try:
        sizes = head[1:] or next(rows)[1]
        if len(sizes) < 2:
            raise _FormatError("the header needs the numbers of vertices and faces")
        nv, nf = int(sizes[0]), int(sizes[1])
        for _ in range(nv):
            no, t = next(rows)
            x = [float(s) for s in t]
            if len(x) < need:
                raise _FormatError(f"a {kind[0]} vertex needs {need} numbers, got {len(x)}")
            positions.extend(x[:3])
            normals.extend(x[3:6] if kind[3] else ())
            colors.extend(x[6 if kind[3] else 3:][:3] if kind[2] else ())
        for _ in range(nf):
            no, t = next(rows)
            n = int(t[0])
            if len(t) < n + 1:
                raise _FormatError(f"a face of {n} vertices needs {n} indices, got {len(t) - 1}")
            flat.extend(int(s) for s in t[1:n + 1])
            counts.append(n)
    except StopIteration:
        raise MeshError("file ends before all the vertices and faces its header promises",
                        file) from None
    except UnicodeDecodeError:
        raise
    except (ValueError, OverflowError) as e:
        raise MeshError(str(e) if isinstance(e, (_FormatError, OverflowError)) else "expected numbers", file,
                        f"line {no}") from None
    faces = _polygons(file, flat, counts, len(positions) // 3)
    colors = np.frombuffer(colors).reshape(-1, 3) if kind[2] else None
    colors = colors / 255 if colors is not None and colors.size and colors.max() > 1 else colors
    return [_part(file, name, np.frombuffer(positions).reshape(-1, 3), faces,
                  np.frombuffer(normals).reshape(-1, 3) if kind[3] else None, None, colors)]


def _read_trimesh(src: _Source) -> list[MeshPart]:
    """STL via trimesh (one part; trimesh's guesses at garbage give odd messages: the
    file's kind is checked first)."""
    import trimesh  # imported when needed: it is slow to import

    p, file = src.path, src.file
    data = src.read()
    head = data[:1024]
    count = int.from_bytes(head[80:84], "little") if len(head) >= 84 else -1
    binary = len(data) == 84 + 50 * count
    if not binary and not (head.lstrip().lower().startswith(b"solid") and b"\0" not in head):
        raise MeshError("not an STL file (neither 'solid' text nor binary STL of the size "
                        "its triangle count gives)", file)
    loaded = trimesh.load(io.BytesIO(data), file_type="stl", process=False, maintain_order=True)
    meshes = [loaded] if isinstance(loaded, trimesh.Trimesh) else list(loaded.geometry.values())
    parts = [_part(file, p.stem, g.vertices, g.faces) for g in meshes
             if isinstance(g, trimesh.Trimesh) and len(g.faces)]
    if not parts:
        raise MeshError("no faces in the file", file)
    return parts


def _read_gltf(src: _Source) -> list[MeshPart]:
    """glTF, GLB (io/gltf.py): one part per primitive of the default scene's nodes, each
    node's transform applied."""
    from .gltf import primitives, read_document

    parts = []
    for prim in primitives(read_document(src, MeshWarning), MeshWarning):
        positions, faces, normals = prim.baked()
        parts.append(_part(src.file, prim.name, positions, faces, normals, prim.uvs, prim.colors, prim.material))
    if not parts:
        raise MeshError("no faces in the file", src.file)
    return parts


def _read_gltf_scene(src: _Source):
    """The GltfScene of a glTF, each primitive's arrays checked and converted (``_part``)."""
    from .gltf import read_document, read_scene

    scene = read_scene(read_document(src, MeshWarning), MeshWarning)
    for prim in scene.primitives:
        part = _part(src.file, prim.name, prim.positions, prim.faces, prim.normals, prim.uvs, prim.colors)
        prim.positions, prim.faces, prim.normals = part.positions, part.faces, part.normals
        prim.uvs, prim.colors = part.uvs, part.colors
    return scene
