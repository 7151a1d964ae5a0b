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
    # glTF's defaults: metallic = roughness = 1 (no highlight: p_s = 0, docs/gltf.md), alphaMode OPAQUE
    assert part.material == {"ambient": [1.0, 0.0, 0.0], "diffuse": [1.0, 0.0, 0.0], "opacity": 0.2,
                             "emission": [0.0, 0.5, 0.0], "specular": [0.0, 0.0, 0.0], "shininess": 0.0,
                             "alpha_mode": "opaque", "alpha_cutoff": 0.5}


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


# ---------------------------------------------------------------- issue 16: formats, glTF, contents never shown

def _lines_of(parts):
    return [(p.positions.tolist(), p.faces.tolist(), None if p.normals is None else p.normals.tolist(),
             None if p.uvs is None else p.uvs.tolist(), p.name) for p in parts]


OBJ_LINE = st.one_of(
    st.tuples(st.just("v"), st.lists(st.integers(-9, 9), min_size=3, max_size=3)),
    st.tuples(st.just("vt"), st.lists(st.integers(0, 9), min_size=2, max_size=2)),
    st.tuples(st.just("vn"), st.lists(st.integers(-9, 9), min_size=3, max_size=3)),
    st.tuples(st.just("f"), st.lists(st.integers(1, 4), min_size=3, max_size=5)),
)


@settings(max_examples=80, derandomize=True, **FUZZ)
@given(lines=st.lists(OBJ_LINE, min_size=1, max_size=12), data=st.data())
def test_obj_line_continuations_and_trailing_comments_are_valid_obj(tmp_path, lines, data):
    """A line ending with a backslash goes on on the next one, and '#' on a line of numbers
    starts a comment: the file reads as the same file written plainly."""
    plain = QUAD + "".join(f"{key} {' '.join(map(str, nums))}\n" for key, nums in lines) + "f 1 2 3\n"
    fancy = QUAD
    for key, nums in lines:
        words = [key, *map(str, nums)]
        cut_at = data.draw(st.integers(1, len(words) - 1))          # a backslash after this word
        comment = data.draw(st.sampled_from(["", " # a comment", "# x\\y", "  #"]))
        fancy += " ".join(words[:cut_at]) + " \\\n   " + " ".join(words[cut_at:]) + comment + "\n"
    fancy += "f 1 2 3 # the last face\n"
    def load(folder, text):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                return _lines_of(load_mesh(write(tmp_path / folder / "m.obj", text)))
            except MeshError as e:
                return e.what, e.where
    assert load("fancy", fancy) == load("plain", plain)


def test_obj_continuation_counts_lines_from_its_first_and_names_keep_their_hash(tmp_path):
    bad(write(tmp_path / "c.obj", QUAD + "f 1 2 \\\n 9\n"), "line 5", "out of range")
    write(tmp_path / "m#1.mtl", "newmtl a#b\nKd 1 0 0\n")
    part = load_quiet(write(tmp_path / "h.obj", "mtllib m#1.mtl\nusemtl a#b\n" + TRI))[0]
    assert part.material == {"diffuse": [1.0, 0.0, 0.0]} and part.name == "a#b"
    part = load_quiet(write(tmp_path / "k.obj", "# a comment \\\n" + TRI))[0]      # a comment never goes on
    assert part.faces.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("index_type", ["float", "double"])
def test_ply_face_index_must_be_a_whole_number(tmp_path, index_type):
    ascii_ply = ply_ascii(XYZ, SQUARE[:3], [[0, 1, 2]]).replace("list uchar int", f"list uchar {index_type}")
    bad(write(tmp_path / "a.ply", ascii_ply.replace("3 0 1 2\n", "3 0 1 2.5\n")), "face 0",
        "vertex index 2.5 is not an integer")
    assert load_quiet(write(tmp_path / "w.ply", ascii_ply.replace("3 0 1 2\n", "3 0 1 2.0\n")))[0].faces.tolist() \
        == [[0, 1, 2]]
    code = "f" if index_type == "float" else "d"
    head = ply_binary(SQUARE[:3], []).split(b"end_header")[0].replace(b"element face 0", b"element face 1")
    head = head.replace(b"list uchar int", f"list uchar {index_type}".encode())
    body = b"".join(struct.pack("<3f", *v) for v in SQUARE[:3]) + struct.pack(f"<B3{code}", 3, 0, 1, 2.5)
    bad(write(tmp_path / "b.ply", head + b"end_header\n" + body), "face 0", "vertex index 2.5 is not an integer")


def test_ply_claiming_more_rows_than_its_bytes_ends_early(tmp_path):
    """A 200-byte PLY claiming 10^12 faces: "file ends inside", never "not enough memory"."""
    for fmt in ("binary_little_endian", "binary_big_endian", "ascii"):
        e = "<" if fmt == "binary_little_endian" else ">"
        head = (f"ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 1000000000000\nproperty list uchar int vertex_indices\nend_header\n").encode()
        if fmt == "ascii":
            body = b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
        else:
            body = struct.pack(f"{e}9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack(f"{e}B3i", 3, 0, 1, 2)
        assert len(head + body) < 300
        bad(write(tmp_path / f"{fmt}.ply", head + body), "",
            "file ends inside its 'face' element (1000000000000 promised")


def _sparse_gltf(tmp_path, with_base: bool, uri=None) -> dict:
    """A triangle whose POSITION accessor moves vertex 1 from (1, 0, 0) to (2, 0, 0) by a
    sparse patch (and, without a base bufferView, is zeros plus that patch)."""
    import base64
    import json
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    blob = pos + np.array([0, 1, 2], np.uint16).tobytes() + b"\0\0" + np.array([1], np.uint16).tobytes() + \
        b"\0\0" + np.array([[2, 0, 0]], np.float32).tobytes()
    accessor = {"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [2, 1, 0],
                "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123},
                           "values": {"bufferView": 3}}}
    if with_base:
        accessor["bufferView"] = 0
    if uri is None:
        uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    else:
        write(tmp_path / uri, blob)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
           "buffers": [{"uri": uri, "byteLength": len(blob)}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                           {"buffer": 0, "byteOffset": 36, "byteLength": 6},
                           {"buffer": 0, "byteOffset": 44, "byteLength": 2},
                           {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
           "accessors": [accessor, {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
    return write(tmp_path / "sparse.gltf", json.dumps(doc))


@pytest.mark.parametrize("with_base", [True, False], ids=["over-a-bufferView", "over-zeros"])
def test_gltf_sparse_accessors_apply(tmp_path, with_base):
    part = load_quiet(_sparse_gltf(tmp_path, with_base))[0]
    expected = [[0, 0, 0], [2, 0, 0], [0, 1, 0]] if with_base else [[0, 0, 0], [2, 0, 0], [0, 0, 0]]
    assert part.positions.tolist() == expected and part.faces.tolist() == [[0, 1, 2]]


def test_gltf_buffer_upwards_is_a_legal_relative_uri(tmp_path):
    (tmp_path / "models").mkdir()
    path = _sparse_gltf(tmp_path, True, uri="geometry.bin")
    moved = write(tmp_path / "models" / "m.gltf", path.read_text().replace('"geometry.bin"', '"../geometry.bin"'))
    assert load_quiet(moved)[0].positions.tolist() == [[0, 0, 0], [2, 0, 0], [0, 1, 0]]


def _glb(image: bytes | None = None) -> bytes:
    mesh = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    if image is not None:
        import io as _io

        from PIL import Image
        mesh.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [0, 1]],
                                                    image=Image.open(_io.BytesIO(image)))
    return mesh.export(file_type="glb")


@pytest.mark.parametrize("cut,words", [
    (lambda d: d[:60], ["not a valid GLB file", "truncated"]),
    (lambda d: d[:12] + b"\xff" * 8 + d[20:], ["not a valid GLB file", "chunk"]),
    (lambda d: d[:20] + b"\xff\xfe" + d[22:], ["not a valid GLB file", "invalid UTF-8"]),
    (lambda d: d[:4] + b"\x01\0\0\0" + d[8:], ["not a valid GLB file", "version 1"]),
    (lambda d: d[:8] + (len(d) + 100).to_bytes(4, "little") + d[12:], ["not a valid GLB file", "truncated"]),
], ids=["truncated", "bad-chunk-length", "bad-json", "version", "length"])
def test_broken_glb_says_what_is_wrong(tmp_path, cut, words):
    err = bad(write(tmp_path / "b.glb", cut(_glb())), "", *words)
    assert "module" not in err.what and "charset" not in err.what


def test_gltf_images_get_the_decompression_bomb_check(tmp_path):
    """A glTF's embedded image decoding to more than Pillow's pixel limit is left out with
    a warning, as a texture named by an MTL file is (before: decoded, or silently dropped)."""
    import io as _io
    import json

    from PIL import Image
    small = _io.BytesIO()
    Image.new("RGB", (4, 4), (255, 0, 0)).save(small, format="PNG")
    assert "texture" in load_quiet(write(tmp_path / "ok.glb", _glb(small.getvalue())))[0].material
    Image.new("1", (20000, 20000)).save(tmp_path / "bomb.png")         # 400 M pixels, a few KB
    gltf = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    gltf.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [0, 1]], image=Image.new("RGB", (4, 4)))
    files = gltf.export(file_type="gltf")
    doc = json.loads(files.pop("model.gltf"))
    for name, blob in files.items():
        write(tmp_path / name, blob)
    doc["images"] = [{"uri": "bomb.png"}]
    with pytest.warns(MeshWarning, match=r"texture 'bomb.png' is an image too large to decode safely \(.*400000000 pixels"):
        part = load_mesh(write(tmp_path / "bomb.gltf", json.dumps(doc)))[0]
    assert "texture" not in (part.material or {})


SECRET = "hunter2-s3cr3t"


@settings(max_examples=60, derandomize=True, **FUZZ)
@given(kind=st.sampled_from(["mtl-colour", "mtl-map", "mtl-number", "obj-v", "obj-f", "obj-vt", "off", "ply-header",
                             "ply-number"]),
       spot=st.integers(0, 2))
def test_messages_never_show_a_files_contents(tmp_path, kind, spot):
    """Whatever line of whichever file holds a secret, no warning or error quotes it (a
    file read as an MTL may be anything: ``mtllib secret.txt``)."""
    words = ["1", "0", "0"]
    words[spot] = SECRET
    text = {"mtl-colour": None, "mtl-map": None, "mtl-number": None,
            "obj-v": f"v {' '.join(words)}\n" + TRI, "obj-f": QUAD + f"f 1 2 {SECRET}\n",
            "obj-vt": TRI + f"vt {SECRET} 0\n",
            "off": f"OFF\n3 1 0\n0 0 0\n{' '.join(words)}\n0 1 0\n3 0 1 2\n",
            "ply-header": ply_ascii(XYZ, SQUARE[:3], [[0, 1, 2]]).replace("property float y", f"property {SECRET} y"),
            "ply-number": ply_ascii(XYZ, SQUARE[:3], [[0, 1, 2]]).replace("1 0 0\n", f"{' '.join(words)}\n")}[kind]
    if kind.startswith("mtl"):
        line = {"mtl-colour": f"Kd {' '.join(words)}", "mtl-map": f"map_Kd {SECRET}",
                "mtl-number": f"Ns {SECRET}"}[kind]
        write(tmp_path / "secret.txt", f"newmtl a\n{line}\n")
        path = write(tmp_path / "m.obj", "mtllib secret.txt\nusemtl a\n" + TRI)
    else:
        path = write(tmp_path / f"m.{kind.split('-')[0]}", text)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            load_mesh(path)
            said = ""
        except MeshError as e:
            said = e.line()
    said += " ".join(str(w.message) for w in caught)
    assert said and SECRET not in said and SECRET[:6] not in said, said


def test_a_missing_mtl_is_a_warning_whatever_the_reason(tmp_path):
    """A name too long for the file system raised OSError out of the loader: like a missing
    file, a link loop, a name under a file, a folder, it is one warning, and the mesh loads."""
    import os
    os.symlink(tmp_path / "loop.mtl", tmp_path / "loop.mtl")
    write(tmp_path / "file.txt", "x")
    (tmp_path / "dir.mtl").mkdir()
    for name in ("a" * 300 + ".mtl", "loop.mtl", "file.txt/sub.mtl", "missing.mtl", "dir.mtl"):
        path = write(tmp_path / "m.obj", f"mtllib {name}\n" + TRI)
        with pytest.warns(MeshWarning, match="material file .*: loaded without it"):
            parts = load_mesh(path)
        assert parts[0].faces.tolist() == [[0, 1, 2]]
