"""Tests of ombrage.io.meshes: real meshes, small hand-written files, and every bad input."""

from __future__ import annotations

import random
import struct
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage.errors import MeshError  # noqa: E402
from ombrage.io import meshes  # noqa: E402
from ombrage.io.meshes import MeshPart, MeshWarning, load_mesh  # noqa: E402

MESHES = Path(__file__).resolve().parents[2] / "shared" / "data" / "meshes"
needs_meshes = pytest.mark.skipif(not MESHES.is_dir(), reason=f"{MESHES} is missing")

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def write(path: Path, content) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def load_quiet(path) -> list[MeshPart]:
    """load_mesh, failing the test on any warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return load_mesh(path)


def check_part(part: MeshPart) -> None:
    """The dtype/shape contract of every MeshPart."""
    v = len(part.positions)
    assert part.positions.dtype == np.float64 and part.positions.shape == (v, 3)
    assert part.positions.flags.c_contiguous and part.faces.flags.c_contiguous
    assert part.faces.dtype == np.int32 and part.faces.ndim == 2 and part.faces.shape[1] == 3
    assert len(part.faces) > 0 and part.faces.min() >= 0 and part.faces.max() < v
    assert np.isfinite(part.positions).all()
    for a, width in ((part.normals, 3), (part.uvs, 2), (part.colors, 3)):
        assert a is None or (a.dtype == np.float64 and a.shape == (v, width))
    if part.colors is not None:
        assert part.colors.min() >= 0 and part.colors.max() <= 1


def bad(path, where: str | None = "", *words: str) -> MeshError:
    """load_mesh(path) must raise MeshError naming the file, `where` (None: any), and `words`."""
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    err = info.value
    assert err.file == str(path)
    assert where is None or err.where == where, err.line()
    for word in words:
        assert word in err.what, err.what
    assert "\n" not in err.line()
    return err


# ---------------------------------------------------------------- real meshes


@needs_meshes
@pytest.mark.parametrize(
    "name, vertices, triangles, normals, uvs",
    [
        ("stanford-bunny", 35947, 69451, False, False),
        ("spot", None, 5856, False, True),
        ("suzanne", 507, 968, True, False),
        ("beast", None, 64618, False, True),
        ("teapot", 3644, 6320, False, False),
    ],
)
def test_real_meshes(name, vertices, triangles, normals, uvs):
    parts = load_quiet(MESHES / f"{name}.obj")
    assert len(parts) == 1
    part = parts[0]
    check_part(part)
    assert part.faces.shape == (triangles, 3)
    if vertices is not None:
        assert len(part.positions) == vertices
    assert (part.normals is not None) == normals
    assert (part.uvs is not None) == uvs
    assert part.colors is None and part.material is None and part.name == name


@needs_meshes
def test_spot_keeps_file_vertices_first_and_splits_uv_seams():
    part = load_quiet(MESHES / "spot.obj")[0]
    file_v = np.array([line.split()[1:4] for line in (MESHES / "spot.obj").read_text().splitlines()
                       if line.startswith("v ")], float)
    assert len(part.positions) > len(file_v)  # seams split
    assert np.array_equal(part.positions[: len(file_v)], file_v)
    assert np.unique(part.positions, axis=0).shape[0] == len(file_v)
    lines = (MESHES / "spot.obj").read_text().splitlines()
    vt = np.array([s.split()[1:3] for s in lines if s.startswith("vt ")], float)
    corners = [c.split("/") for s in lines if s.startswith("f ") for c in s.split()[1:]]
    v_of, vt_of = (np.array([int(c[k]) - 1 for c in corners]) for k in (0, 1))
    assert np.array_equal(part.positions[part.faces.ravel()], file_v[v_of])  # every corner
    assert np.array_equal(part.uvs[part.faces.ravel()], vt[vt_of])  # keeps its own vt


@needs_meshes
def test_suzanne_normals_are_the_files():
    part = load_quiet(MESHES / "suzanne.obj")[0]
    lines = (MESHES / "suzanne.obj").read_text().splitlines()
    vn = np.array([s.split()[1:4] for s in lines if s.startswith("vn ")], float)
    first = next(s for s in lines if s.startswith("f ")).split()[1]  # "1//1"
    assert first.split("//")[0] == first.split("//")[1]
    assert np.allclose(part.normals, vn)


# ---------------------------------------------------------------- OBJ


def test_obj_triangle_and_fan(tmp_path):
    part = load_quiet(write(tmp_path / "t.obj", TRI))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2]] and part.name == "t"
    assert part.normals is None and part.uvs is None and part.colors is None
    pent = QUAD + "v -1 0.5 0\n# comment\n\nf 1 2 3 4 5\nf 1 2 3\n"
    part = load_quiet(write(tmp_path / "p.obj", pent))[0]
    assert part.faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 1, 2]]


def test_obj_negative_indices_normals_and_colours(tmp_path):
    text = ("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvn 0 0 1\n"
            "f -3//-1 -2//-1 -1//-1\n")
    part = load_quiet(write(tmp_path / "n.obj", text))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2]]
    assert np.allclose(part.normals, [[0, 0, 1]] * 3)
    assert np.allclose(part.colors, np.eye(3))
    part = load_quiet(write(tmp_path / "c.obj", text.replace(" 1 0 0\n", " 255 0 0\n", 1)))[0]
    assert np.allclose(part.colors[0], [1, 0, 0])


def test_obj_vertex_used_with_two_uvs_is_split(tmp_path):
    text = QUAD + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 0.5\nf 1/1 2/2 3/3\nf 1/4 3/3 4/1\n"
    part = load_quiet(write(tmp_path / "uv.obj", text))[0]
    check_part(part)
    assert len(part.positions) == 5  # vertex 1 appears with vt 1 and vt 4
    assert np.array_equal(part.positions[:4], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert np.array_equal(part.positions[4], [0, 0, 0])
    assert part.faces.tolist() == [[0, 1, 2], [4, 2, 3]]
    assert np.allclose(part.uvs[[0, 1, 2, 3, 4]], [[0, 0], [1, 0], [1, 1], [0, 0], [0.5, 0.5]])


def test_obj_forward_references_are_allowed(tmp_path):
    part = load_quiet(write(tmp_path / "fw.obj", "v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n"))[0]
    assert part.faces.tolist() == [[0, 1, 2]]


def test_obj_duplicates_and_zero_area_need_no_warning(tmp_path):
    text = "v 0 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 1\nf 1 3 4\n"
    part = load_quiet(write(tmp_path / "dup.obj", text))[0]
    assert len(part.positions) == 4 and len(part.faces) == 3


MTL = """# materials
newmtl red
Ka 0.1 0.0 0.0
Kd 0.8 0.1 0.1
Ks 0.5 0.5 0.5
Ns 64
d 0.5
map_Kd tex ture.png
newmtl green
Kd 0.1 0.8 0.1
Ke 0 0.2 0
Tr 0.25
newmtl blue
Kd 0.2
"""

GROUPS = """mtllib mats file.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 2 1 0
usemtl red
f 1 2 3
usemtl green
f 1 3 4
usemtl blue
f 2 5 6 3
usemtl red
f 2 6 3
"""


def test_obj_usemtl_groups_and_mtl(tmp_path):
    write(tmp_path / "mats file.mtl", MTL)
    write(tmp_path / "tex ture.png", b"png")
    parts = load_quiet(write(tmp_path / "g.obj", GROUPS))
    assert [p.name for p in parts] == ["red", "green", "blue"]
    for p in parts:
        check_part(p)
    red, green, blue = parts
    assert red.material == {"ambient": [0.1, 0.0, 0.0], "diffuse": [0.8, 0.1, 0.1],
                            "specular": [0.5, 0.5, 0.5], "shininess": 64.0, "opacity": 0.5,
                            "texture": str((tmp_path / "tex ture.png").resolve())}
    assert green.material == {"diffuse": [0.1, 0.8, 0.1], "emission": [0.0, 0.2, 0.0],
                              "opacity": 0.75}
    assert blue.material == {"diffuse": [0.2, 0.2, 0.2]}
    assert len(red.faces) == 2 and len(green.faces) == 1 and len(blue.faces) == 2
    # each part keeps only its vertices, in file order
    assert red.positions.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0]]
    assert red.faces.tolist() == [[0, 1, 2], [1, 3, 2]]
    assert blue.positions[blue.faces].tolist() == [
        [[1, 0, 0], [2, 0, 0], [2, 1, 0]], [[1, 0, 0], [2, 1, 0], [1, 1, 0]]]


def test_obj_faces_before_usemtl_form_their_own_part(tmp_path):
    write(tmp_path / "m.mtl", "newmtl a\nKd 1 0 0\n")
    parts = load_quiet(write(tmp_path / "x.obj", "mtllib m.mtl\n" + QUAD +
                             "f 1 2 3\nusemtl a\nf 1 3 4\n"))
    assert [(p.name, p.material) for p in parts] == [("x", None), ("a", {"diffuse": [1, 0, 0]})]


def test_missing_mtl_warns_and_loads(tmp_path):
    path = write(tmp_path / "g.obj", GROUPS)
    with pytest.warns(MeshWarning, match="not found"):
        parts = load_mesh(path)
    assert len(parts) == 3 and all(p.material is None for p in parts)


def test_broken_mtl_warns_and_loads(tmp_path):
    write(tmp_path / "mats file.mtl", "newmtl red\nKd 1 oops 0\n")
    with pytest.warns(MeshWarning, match="broken.*line 2"):
        parts = load_mesh(write(tmp_path / "g.obj", GROUPS))
    assert all(p.material is None for p in parts)
    write(tmp_path / "bin.mtl", b"\xff\xfe\x00garbage")
    with pytest.warns(MeshWarning, match="broken"):
        load_mesh(write(tmp_path / "b.obj", "mtllib bin.mtl\n" + TRI))


def test_missing_texture_warns_and_keeps_the_rest(tmp_path):
    write(tmp_path / "mats file.mtl", MTL)
    with pytest.warns(MeshWarning, match="tex ture.png"):
        red = load_mesh(write(tmp_path / "g.obj", GROUPS))[0]
    assert "texture" not in red.material and red.material["diffuse"] == [0.8, 0.1, 0.1]


def test_unknown_material_warns(tmp_path):
    write(tmp_path / "m.mtl", "newmtl a\nKd 1 0 0\n")
    with pytest.warns(MeshWarning, match="'b'"):
        parts = load_mesh(write(tmp_path / "x.obj", "mtllib m.mtl\nusemtl b\n" + TRI))
    assert parts[0].name == "b" and parts[0].material is None


def test_utf8_and_spaces_in_paths(tmp_path):
    folder = tmp_path / "dossier à espaces ü"
    write(folder / "matériau 1.mtl", "newmtl rouge é\nKd 1 0 0\nmap_Kd tëx.png\n")
    write(folder / "tëx.png", b"png")
    path = write(folder / "maillage été.obj",
                 "\ufeffmtllib matériau 1.mtl\nusemtl rouge é\n" + TRI)
    part = load_quiet(path)[0]
    assert part.name == "rouge é" and part.material["texture"] == str(folder / "tëx.png")
    assert len(part.positions) == 3  # the BOM did not hide the first vertex


def test_mixed_corner_forms_warn_and_drop_uvs(tmp_path):
    text = QUAD + "vt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n"
    with pytest.warns(MeshWarning, match="texture"):
        part = load_mesh(write(tmp_path / "m.obj", text))[0]
    assert part.uvs is None and len(part.faces) == 2


# ---------------------------------------------------------------- PLY, STL, OFF, GLB


def ply_ascii(vertex_props, vertices, faces, strips=None):
    head = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}"]
    head += [f"property {t} {n}" for t, n in vertex_props]
    if faces is not None:
        head += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    if strips is not None:
        head += [f"element tristrips {len(strips)}", "property list int int vertex_indices"]
    rows = [" ".join(map(str, v)) for v in vertices]
    rows += [" ".join(map(str, [len(f), *f])) for f in (faces or []) + (strips or [])]
    return "\n".join(head + ["end_header"] + rows) + "\n"


XYZ = [("float", "x"), ("float", "y"), ("float", "z")]
SQUARE = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 0.5, 0]]


def test_ply_ascii_attributes_and_polygons(tmp_path):
    props = XYZ + [("float", "nx"), ("float", "ny"), ("float", "nz"), ("float", "s"),
                   ("float", "t"), ("uchar", "red"), ("uchar", "green"), ("uchar", "blue")]
    verts = [v + [0, 0, 1, 0.5, 0.25, 255, 0, 51] for v in SQUARE]
    text = ply_ascii(props, verts, [[0, 1, 2], [0, 1, 2, 3], [0, 1, 2, 3, 4]])
    part = load_quiet(write(tmp_path / "a.ply", text))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2], [0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3],
                                   [0, 3, 4]]
    assert np.allclose(part.normals, [[0, 0, 1]] * 5)
    assert np.allclose(part.uvs, [[0.5, 0.25]] * 5)
    assert np.allclose(part.colors, [[1, 0, 0.2]] * 5)
    plain = load_quiet(write(tmp_path / "b.ply", ply_ascii(XYZ, SQUARE, [[0, 1, 2]])))[0]
    assert plain.normals is None and plain.uvs is None and plain.colors is None


def test_ply_texture_file(tmp_path):
    text = ply_ascii(XYZ + [("float", "u"), ("float", "v")], [v + [0.5, 1] for v in SQUARE],
                     [[0, 1, 2]]).replace("format ascii 1.0\n",
                                          "format ascii 1.0\ncomment TextureFile my tex.png\n")
    with pytest.warns(MeshWarning, match="my tex.png"):
        part = load_mesh(write(tmp_path / "t.ply", text))[0]
    assert part.material is None and np.allclose(part.uvs, [[0.5, 1]] * 5)
    write(tmp_path / "my tex.png", b"png")
    part = load_quiet(tmp_path / "t.ply")[0]
    assert part.material == {"texture": str(tmp_path / "my tex.png")}


def test_ply_triangle_strips(tmp_path):
    text = ply_ascii(XYZ, SQUARE, None, strips=[[0, 1, 3, 2, -1, 1, 2, 4]])
    part = load_quiet(write(tmp_path / "s.ply", text))[0]
    assert part.faces.tolist() == [[0, 1, 3], [3, 1, 2], [1, 2, 4]]  # odd ones flipped


def ply_binary(vertices, faces, normals=False):
    names = ["x", "y", "z"] + (["nx", "ny", "nz"] if normals else [])
    head = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertices)}",
            *[f"property float {n}" for n in names], f"element face {len(faces)}",
            "property list uchar int vertex_indices", "end_header"]
    body = b"".join(struct.pack(f"<{len(v)}f", *v) for v in vertices)
    body += b"".join(struct.pack(f"<B{len(f)}i", len(f), *f) for f in faces)
    return ("\n".join(head) + "\n").encode() + body


def test_ply_binary(tmp_path):
    verts = [v + [0, 0, 1] for v in SQUARE[:4]]
    part = load_quiet(write(tmp_path / "b.ply", ply_binary(verts, [[0, 1, 2], [0, 2, 3]], True)))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.allclose(part.normals, [[0, 0, 1]] * 4) and part.colors is None
    bad(write(tmp_path / "c.ply", ply_binary(SQUARE, [[0, 1, 2], [0, 2, 7]])), "face 1", "7")
    bad(write(tmp_path / "d.ply", ply_binary(SQUARE, [[0, 1, 2]])[:-5]))  # truncated


def test_stl_ascii_and_binary(tmp_path):
    ascii_stl = ("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                 "vertex 0 1 0\nendloop\nendfacet\nendsolid s\n")
    part = load_quiet(write(tmp_path / "a.stl", ascii_stl))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2]] and part.normals is None and part.name == "a"
    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
    part = load_quiet(write(tmp_path / "b.stl", b"\0" * 80 + struct.pack("<I", 2) + tri * 2))[0]
    assert part.positions.shape == (6, 3) and len(part.faces) == 2  # not merged
    nan = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, float("nan"), 0, 0, 1, 0, 0)
    bad(write(tmp_path / "n.stl", b"\0" * 80 + struct.pack("<I", 2) + tri + nan), "vertex 4",
        "non-finite")


def test_off(tmp_path):
    part = load_quiet(write(tmp_path / "q.off", "OFF\n# square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n"
                            "0 1 0\n4 0 1 2 3\n"))[0]
    check_part(part)
    assert part.faces.tolist() == [[0, 1, 2], [0, 2, 3]] and part.colors is None
    part = load_quiet(write(tmp_path / "c.off", "COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 "
                            "255\n0 1 0 0 0 255 255\n3 0 1 2\n"))[0]
    assert np.allclose(part.colors, np.eye(3))


def test_glb_scene_nodes_and_transforms(tmp_path):
    a = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    b = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 3, 2]],
                        process=False)
    b.vertex_normals = np.tile([0.0, 1.0, 1.0], (4, 1)) / np.sqrt(2)  # normals in the file
    scene = trimesh.Scene()
    scene.add_geometry(a, node_name="A", geom_name="a")
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    m[:3, 3] = [10, 0, 0]
    scene.add_geometry(b, node_name="B", geom_name="b", transform=m)
    path = write(tmp_path / "s.glb", scene.export(file_type="glb"))
    parts = {p.name: p for p in load_quiet(path)}
    assert set(parts) == {"A", "B"}
    for p in parts.values():
        check_part(p)
    assert np.allclose(parts["A"].positions, a.vertices) and parts["A"].normals is None
    assert np.allclose(parts["B"].positions, b.vertices * [2, 1, 1] + [10, 0, 0])
    assert np.allclose(parts["B"].normals, [[0, 1 / np.sqrt(2), 1 / np.sqrt(2)]] * 4)
    assert len(parts["B"].faces) == 2


def test_glb_material(tmp_path):
    from trimesh.visual import TextureVisuals
    from trimesh.visual.material import PBRMaterial

    mesh = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    mesh.visual = TextureVisuals(material=PBRMaterial(baseColorFactor=[255, 0, 0, 51],
                                                      emissiveFactor=[0.0, 0.5, 0.0]))
    part = load_quiet(write(tmp_path / "m.glb", mesh.export(file_type="glb")))[0]
    assert part.material == {"diffuse": [1.0, 0.0, 0.0], "opacity": 0.2,
                             "emission": [0.0, 0.5, 0.0]}


# ---------------------------------------------------------------- bad input


def test_missing_directory_empty_extension(tmp_path):
    bad(tmp_path / "nothing.obj", "", "no such file")
    (tmp_path / "dir.obj").mkdir()
    bad(tmp_path / "dir.obj", "", "directory")
    for ext in meshes.SUPPORTED_EXTENSIONS:
        bad(write(tmp_path / f"empty{ext}", b""), "", "empty")
    err = bad(write(tmp_path / "m.xyz", TRI), "", ".xyz")
    assert all(ext in err.what for ext in (".obj", ".ply", ".stl", ".off", ".glb", ".gltf"))
    bad(write(tmp_path / "noext", TRI), "", "supported")


def test_too_large(tmp_path, monkeypatch):
    from ombrage.io import files
    monkeypatch.setitem(files.LIMITS, "mesh file", 10)
    bad(write(tmp_path / "t.obj", TRI), "", "is too large (32 bytes; the limit for a mesh file is 10 bytes)")


@pytest.mark.parametrize("text, where, word", [
    ("v 0 0 0\nv 1 0 0\n", "", "no faces"),
    ("# nothing\n\n", "", "no faces"),
    (QUAD + "f 1 2 3\nf 1 2\n", "line 6", "2 vertices"),
    (QUAD + "f 1 2 3\nf\n", "line 6", "0 vertices"),
    (QUAD + "f 1 2 9\n", "line 5", "9"),
    (QUAD + "f 0 1 2\n", "line 5", "0"),
    (QUAD + "f -1 -2 -5\n", "line 5", "-5"),
    ("v 0 0 0\nf 1 2 4\nv 1 0 0\nv 0 1 0\n", "line 2", "4"),
    (QUAD + "f 1 2 3\nf 1 2 -9\n", "line 6", "-9"),
    (QUAD + "f 1/1 2/1 3/1\n", "line 5", "texture"),
    (QUAD + "vn 0 0 1\nf 1//1 2//2 3//1\n", "line 6", "normal"),
    ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "line 2", "vertex 2"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 inf\nf 1 2 3\n", "line 3", "vertex 3"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 nan\nf 1//1 2//1 3//1\n", "line 4", "normal 1"),
    ("v 0 0 abc\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1", "bad 'v' line: expected numbers"),
    ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1", "vertex"),
    (QUAD + "f 1 x 3\n", "line 5", "bad 'f' line: expected vertex indices (integers)"),
    (QUAD + "vt 0 0\nf 1/1 2//1 3/1/1\n", "line 6", "mix"),
    (QUAD + "f 1 2 99999999999\n", "line 5", "f"),
    (QUAD + "mtllib\n" + "f 1 2 3\n", "line 5", "mtllib"),
    ("v 0 0 0\n\x00\x00\x00\nf 1 1 1\n", "line 2", "binary"),
])
def test_bad_obj(tmp_path, text, where, word):
    bad(write(tmp_path / "bad.obj", text), where, word)


@pytest.mark.parametrize("faces, strips, where, word", [
    ([[0, 1, 2], [0, 1]], None, "face 1", "2 vertices"),
    ([[0, 1, 2], [0, 1, 9]], None, "face 1", "9"),
    ([[0, 1, 2, 3], [0, 1, -1]], None, "face 1", "-1"),
    (None, [[0, 1, 2, 7]], "tristrip 0", "7"),
    ([], None, "", "no faces"),
])
def test_bad_ply(tmp_path, faces, strips, where, word):
    bad(write(tmp_path / "bad.ply", ply_ascii(XYZ, SQUARE, faces, strips)), where, word)


def test_bad_ply_values(tmp_path):
    nan = [[0, 0, 0], [1, "nan", 0], [0, 1, 0]]
    bad(write(tmp_path / "n.ply", ply_ascii(XYZ, nan, [[0, 1, 2]])), "vertex 1", "non-finite")
    normal = [v + [0, 0, "inf"] for v in SQUARE]
    props = XYZ + [("float", "nx"), ("float", "ny"), ("float", "nz")]
    bad(write(tmp_path / "m.ply", ply_ascii(props, normal, [[0, 1, 2]])), "vertex 0", "normal")
    bad(write(tmp_path / "h.ply", "ply\nformat nonsense 1.0\nend_header\n"), "line 2", "format")
    header = ply_ascii(XYZ, SQUARE, [[0, 1, 2]])
    bad(write(tmp_path / "t.ply", header.replace("float y", "flaot y")), "line 5", "needs a type (char")
    bad(write(tmp_path / "l.ply", header.replace("list uchar int", "list uchar")), "line 8")
    bad(write(tmp_path / "x.ply", "not a ply\n"), "line 1", "PLY")
    bad(write(tmp_path / "d.ply", header.replace("-1 0.5 0\n", "-1 0.5\n")), "", "PLY")
    no_xyz = ply_ascii([("float", "a")], [[1], [2], [3]], [[0, 1, 2]])
    bad(write(tmp_path / "a.ply", no_xyz), "", "'x'")


@pytest.mark.parametrize("text, where, word", [
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "face 0", "2 vertices"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "face 0", "5"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n", "", "ends"),
    ("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "line 4", "expected numbers"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 nan\n3 0 1 2\n", "vertex 2", "non-finite"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "line 6", "4"),
    ("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "", "no faces"),
    ("PFF\n3 1 0\n", "line 1", "OFF"),
    ("OFF\n", "", "ends"),
])
def test_bad_off(tmp_path, text, where, word):
    bad(write(tmp_path / "bad.off", text), where, word)


def test_bad_stl_and_glb(tmp_path):
    bad(write(tmp_path / "z.stl", b"\0" * 80 + struct.pack("<I", 0)))
    bad(write(tmp_path / "t.stl", b"\0" * 80 + struct.pack("<I", 5) + b"\0" * 60))
    bad(write(tmp_path / "s.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n"))
    bad(write(tmp_path / "g.glb", b"glTF" + b"\x02\0\0\0" + b"\xff" * 40))
    bad(write(tmp_path / "g.gltf", '{"asset": {"version": "2.0"}, "meshes": [{}]'))


@pytest.mark.parametrize("ext", meshes.SUPPORTED_EXTENSIONS)
def test_binary_garbage(tmp_path, ext):
    rng = random.Random(ext)
    data = bytes(rng.randrange(256) for _ in range(4096))
    err = bad(write(tmp_path / f"garbage{ext}", data), None)
    assert err.what and (err.where.startswith("line ") or ext not in (".obj", ".off"))


FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@settings(max_examples=60, **FUZZ)
@given(data=st.binary(min_size=1, max_size=300),
       ext=st.sampled_from([".obj", ".ply", ".off", ".stl"]))
def test_random_bytes_give_mesh_error_or_parts(tmp_path, data, ext):
    path = write(tmp_path / f"fuzz{ext}", data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            parts = load_mesh(path)
        except MeshError as e:
            assert e.file == str(path) and "\n" not in e.line()
        else:
            for p in parts:
                check_part(p)


OBJ_WORDS = ["v", "vt", "vn", "f", "usemtl", "mtllib", "#", "0", "1", "-1", "2", "3", "1/1",
             "2//1", "1/1/1", "nan", "0.5", "x", "g", "s"]


@settings(max_examples=150, **FUZZ)
@given(st.lists(st.lists(st.sampled_from(OBJ_WORDS), min_size=1, max_size=6), max_size=12))
def test_random_obj_text_gives_mesh_error_or_valid_parts(tmp_path, lines):
    path = write(tmp_path / "fuzz.obj", "\n".join(" ".join(words) for words in lines) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            parts = load_mesh(path)
        except MeshError as e:
            assert e.file == str(path) and "\n" not in e.line()
        else:
            for p in parts:
                check_part(p)
