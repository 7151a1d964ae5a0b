"""Robustness (issue #7): every bad input gets one clear line, nothing is lost, output is deterministic.

What test_cli.py, test_scene_file.py and test_io_meshes.py already check is not repeated
here; this file fills the gaps: the command line end to end on bad meshes of every
format, geometry edge cases rendered without NaN, textures that are corrupt or
decompression bombs, all-or-nothing writes (Ctrl-C and SIGTERM included), and byte-for-byte
determinism across runs, thread counts, triangle orders and the numba cache.

Slow checks (10 million triangles, a cold numba cache) run only with OMBRAGE_SLOW=1.
"""

from __future__ import annotations

import os
import random
import resource
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage import cli  # noqa: E402
from ombrage.cli import main  # noqa: E402
from ombrage.errors import ImageError  # noqa: E402
from ombrage.io import images  # noqa: E402
from ombrage.io.images import atomic_write, read_image, write_image  # noqa: E402
from ombrage.texture import mip_shapes, pack_bytes  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src"
SLOW = pytest.mark.skipif(os.environ.get("OMBRAGE_SLOW") != "1", reason="slow: set OMBRAGE_SLOW=1")
SMALL = ["--width", "32", "--height", "24"]
SPHERE = '[[objects]]\nprimitive = "sphere"\nsegments = 12\nrings = 6\n'
TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
TRI_OBJ = TRI + "f 1 2 3\n"
AMBIENT = 'lights = [{type = "ambient", intensity = 1}]\n'
SHADINGS = ("flat", "gouraud", "phong")


def write(path: Path, content) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_bytes(content)
    return path


def run(capsys, *argv) -> tuple[int, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert out == ""
    return status, err


def error_line(err: str) -> str:
    """The single line of a failed command: 'error: ...', never a traceback."""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


def warning_lines(err: str) -> list[str]:
    lines = err.splitlines()
    assert all(line.startswith("warning: ") for line in lines), err
    return lines


def finite_npy(path: Path) -> np.ndarray:
    img = np.load(path)
    assert np.all(np.isfinite(img)), f"non-finite pixels in {path}"
    return img


def png(path: Path, size=(4, 4), colour=(255, 0, 0)) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.new("RGB", size, colour).save(path)
    return path


@pytest.fixture
def old_output(tmp_path):
    out = tmp_path / "out.png"
    out.write_bytes(b"precious")
    return out


def assert_failed(tmp_path, before, out, status, err) -> str:
    """Status 2, one line, the old output intact, nothing else written (no temporary left)."""
    assert status == 2, err
    line = error_line(err)
    assert out.read_bytes() == b"precious"
    assert sorted(tmp_path.iterdir()) == before, "a file was left behind"
    return line


# ---------------------------------------------------------------- mesh files, end to end

def ply_header(fmt, nv, nf, strips=0, double=False):
    t = "double" if double else "float"
    head = f"ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty {t} x\nproperty {t} y\nproperty {t} z\n"
    if nf:
        head += f"element face {nf}\nproperty list uchar int vertex_indices\n"
    if strips:
        head += f"element tristrips {strips}\nproperty list int int vertex_indices\n"
    return (head + "end_header\n").encode()


def ply_binary(vertices, faces) -> bytes:
    body = b"".join(struct.pack("<3f", *v) for v in vertices)
    body += b"".join(struct.pack("<B", len(f)) + struct.pack(f"<{len(f)}i", *f) for f in faces)
    return ply_header("binary_little_endian", len(vertices), len(faces)) + body


def stl_binary(triangles) -> bytes:
    out = b"\0" * 80 + struct.pack("<I", len(triangles))
    for tri in triangles:
        out += struct.pack("<12fH", 0, 0, 1, *[c for v in tri for c in v], 0)
    return out


def glb(vertices, faces) -> bytes:
    import trimesh
    return trimesh.Trimesh(vertices, faces, process=False).export(file_type="glb")


GOOD_TRI = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
NAN_TRI = [[0, 0, 0], [float("nan"), 0, 0], [0, 1, 0]]
INF_TRI = [[0, 0, 0], [1, 0, 0], [0, float("inf"), 0]]

BAD_MESHES = [
    # (file name, content, words the line must contain after "error: FILE: ")
    ("empty.ply", b"", ["empty file"]),
    ("empty.stl", b"", ["empty file"]),
    ("truncated.ply", ply_binary(GOOD_TRI, [[0, 1, 2]])[:-5], ["file ends inside its 'face' element"]),
    ("truncated-header.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n", ["not a PLY file"]),
    ("truncated.stl", stl_binary([GOOD_TRI])[:-20], ["not an STL file"]),
    ("truncated.glb", glb(GOOD_TRI, [[0, 1, 2]])[:100], ["GLB"]),
    ("truncated.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", ["ends before"]),
    ("truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2", ["line 4", "2 vertices"]),
    ("garbage.ply", bytes(random.Random(1).randrange(256) for _ in range(3000)), []),
    ("garbage.glb", b"glTF" + bytes(random.Random(2).randrange(256) for _ in range(3000)), ["GLB"]),
    ("garbage.gltf", bytes(random.Random(3).randrange(256) for _ in range(3000)), ["glTF"]),
    ("ply-named.obj", ply_binary(GOOD_TRI, [[0, 1, 2]]), ["looks like a PLY file"]),
    ("obj-named.ply", TRI_OBJ, ["not a PLY file", "looks like an OBJ file"]),
    ("obj-named.stl", TRI_OBJ, ["not an STL file", "looks like an OBJ file"]),
    ("obj-named.gltf", TRI_OBJ, ["invalid JSON", "looks like an OBJ file"]),
    ("off-named.obj", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ["no faces", "looks like an OFF file"]),
    ("mesh.txt", TRI_OBJ, ["unknown file type '.txt'"]),
    ("nan.stl", stl_binary([NAN_TRI]), ["vertex 1", "non-finite coordinate"]),
    ("inf.stl", stl_binary([INF_TRI]), ["vertex 2", "non-finite"]),
    ("nan.glb", glb(NAN_TRI, [[0, 1, 2]]), ["vertex 1", "non-finite"]),
    ("inf.ply", ply_binary(INF_TRI, [[0, 1, 2]]), ["vertex 2", "non-finite"]),
    ("inf.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n", ["vertex 2", "non-finite"]),
    ("range.ply", ply_binary(GOOD_TRI, [[0, 1, 3]]), ["face 0", "out of range"]),
    ("negative.ply", ply_binary(GOOD_TRI, [[0, 1, 2], [0, -4, 1]]), ["face 1", "-4"]),
    ("negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", ["face 0", "-1"]),
    ("negative.obj", TRI + "f 1 2 3\nf -1 -2 -4\n", ["line 5", "-4"]),
    ("strip-range.ply", ply_header("ascii", 3, 0, strips=1) + b"0 0 0\n1 0 0\n0 1 0\n4 0 1 2 -2\n",
     ["tristrip 0", "-2"]),
    ("two.ply", ply_binary(GOOD_TRI, [[0, 1, 2], [0, 1]]), ["face 1", "needs at least 3"]),
    ("one.obj", TRI + "f 1\n", ["line 4", "1 vertices"]),
    ("nofaces.ply", ply_header("ascii", 3, 0) + b"0 0 0\n1 0 0\n0 1 0\n", ["no faces"]),
    ("nofaces.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", ["no faces"]),
    ("nofaces.stl", stl_binary([]), ["no faces"]),
    ("points.obj", TRI + "p 1 2 3\nl 1 2\n", ["no faces"]),
]


@pytest.mark.parametrize("name,content,words", BAD_MESHES, ids=[m[0] for m in BAD_MESHES])
def test_bad_mesh_files_end_to_end(tmp_path, capsys, old_output, name, content, words):
    """As a bare mesh and from a scene file: status 2, one line naming the mesh, nothing written."""
    mesh = write(tmp_path / name, content)
    scene = write(tmp_path / "scene.toml", f'[[objects]]\nmesh = "{name}"\n')
    before = sorted(tmp_path.iterdir())
    sources = [mesh] if name.endswith(".txt") else [mesh, scene]
    for source in sources:
        status, err = run(capsys, "render", source, "-o", old_output, *SMALL, "--aov", "depth")
        line = assert_failed(tmp_path, before, old_output, status, err)
        assert line.startswith(f"error: {mesh}: "), line
        for word in words:
            assert word in line, line


def test_mesh_file_too_large_to_read_is_refused_before_reading(tmp_path, capsys, old_output, monkeypatch):
    from ombrage.io import files
    monkeypatch.setitem(files.LIMITS, "mesh file", 100)
    mesh = write(tmp_path / "m.ply", ply_binary(GOOD_TRI * 5, [[0, 1, 2]]))
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", mesh, "-o", old_output)
    assert "is too large" in assert_failed(tmp_path, before, old_output, status, err)


QUADS = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n"
GOOD_MESHES = [
    # meshes that must render (the renderer computes what it needs), with no NaN
    ("ngon.obj", QUADS + "f 1 2 3 5 4\n"),
    ("quad.ply", ply_header("ascii", 4, 1) + b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
    ("zero-area.obj", QUADS + "f 1 2 3\nf 1 1 1\nf 1 2 2\nf 1 2 1\n"),
    ("collinear-and-good.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n2 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n"),
    ("duplicates.obj", TRI + TRI + "f 1 2 3\nf 4 5 6\nf 1 2 3\n"),
    ("strips.ply", ply_header("ascii", 5, 0, strips=1) + b"0 0 0\n1 0 0\n0 1 0\n1 1 0\n0.5 2 0\n6 0 1 2 3 -1 4\n"),
    ("zero-normals.obj", TRI + "vn 0 0 0\nf 1//1 2//1 3//1\n"),
    ("unused-vertices.obj", TRI + "v 1e300 1e300 1e300\nf 1 2 3\n"),
    ("only-degenerate.obj", TRI + "f 1 1 1\nf 2 2 3\n"),
    ("binary.ply", ply_binary([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2, 3]])),
    ("binary.stl", stl_binary([GOOD_TRI, [[1, 0, 0], [1, 1, 0], [0, 1, 0]]])),
    ("mesh.glb", glb(GOOD_TRI, [[0, 1, 2]])),
]


@pytest.mark.parametrize("name,content", GOOD_MESHES, ids=[m[0] for m in GOOD_MESHES])
def test_unusual_but_valid_meshes_render_without_nan(tmp_path, capsys, name, content):
    mesh = write(tmp_path / name, content)
    for shading in SHADINGS:
        status, err = run(capsys, "render", mesh, "-o", tmp_path / "o.npy", *SMALL, "--shading", shading,
                          "--aov", "normal,diffuse,specular")
        assert (status, err) == (0, ""), err
        for out in ("o.npy", "o.normal.npy", "o.diffuse.npy", "o.specular.npy"):
            finite_npy(tmp_path / out)
    img = finite_npy(tmp_path / "o.npy")
    if "degenerate" not in name and "collinear" not in name:
        assert img.any(), "the mesh should be visible"


def test_binary_ply_with_polygons_and_strips_of_mixed_lengths(tmp_path, capsys):
    """Valid binary PLYs that trimesh's reader rejects (it needs every list of one length)."""
    quad_and_tri = ply_binary([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 2, 0]], [[0, 1, 2, 3], [3, 2, 4]])
    strips = ply_header("binary_big_endian", 5, 0, strips=2) + \
        b"".join(struct.pack(">3f", *v) for v in [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.5, 2, 0]]) + \
        struct.pack(">i4i", 4, 0, 1, 2, 3) + struct.pack(">i3i", 3, 2, 3, 4)
    for name, data in (("mixed.ply", quad_and_tri), ("strips.ply", strips)):
        mesh = write(tmp_path / name, data)
        status, err = run(capsys, "render", mesh, "-o", tmp_path / "o.npy", *SMALL)
        assert (status, err) == (0, "")
        assert finite_npy(tmp_path / "o.npy").any()


def test_gltf_files_it_refers_to(tmp_path, capsys, old_output):
    import json

    import trimesh
    files = trimesh.Trimesh(GOOD_TRI, [[0, 1, 2]], process=False).export(file_type="gltf")
    doc = json.loads(files.pop("model.gltf"))
    for name, data in files.items():
        write(tmp_path / name, data)
    doc["images"] = [{"uri": "gone.png"}]
    ok = write(tmp_path / "img.gltf", json.dumps(doc))
    status, err = run(capsys, "render", ok, "-o", tmp_path / "o.npy", *SMALL)
    assert status == 0 and warning_lines(err) == [f"warning: {ok}: texture 'gone.png' not found: loaded without it"]
    doc["buffers"][0]["uri"] = "gone.bin"
    gone = write(tmp_path / "buf.gltf", json.dumps(doc))
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", gone, "-o", old_output)
    assert assert_failed(tmp_path, before, old_output, status, err) == \
        f"error: {gone}: the file 'gone.bin' it refers to is missing"


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_files_that_never_end_are_not_read(tmp_path, capsys, old_output):
    mesh = write(tmp_path / "m.obj", "mtllib /dev/zero\n" + TRI_OBJ)
    status, err = run(capsys, "render", mesh, "-o", tmp_path / "o.png", *SMALL)
    assert status == 0 and warning_lines(err) == [
        f"warning: {mesh}: material file '/dev/zero' is a character device, not a material file: loaded without it"]
    write(tmp_path / "m.mtl", "newmtl a\nmap_Kd /dev/zero\n")
    write(tmp_path / "t.obj", "mtllib m.mtl\nusemtl a\n" + TRI_OBJ)
    assert run(capsys, "render", tmp_path / "t.obj", "-o", tmp_path / "o.png", *SMALL)[0] == 0
    scene = write(tmp_path / "s.toml", SPHERE + '[objects.material]\ntexture = "/dev/zero"\n')
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert status == 2 and "/dev/zero is a character device, not a texture file" in error_line(err)
    scene = write(tmp_path / "s.toml", '[[objects]]\nmesh = "/dev/zero"\n')
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert status == 2 and "/dev/zero is a character device, not a mesh file" in error_line(err)


def test_utf8_and_spaces_in_every_path(tmp_path, capsys):
    folder = tmp_path / "dossier é ü 日本"
    png(folder / "tex ü.png")
    write(folder / "matériau 1.mtl", "newmtl rouge\nKd 1 1 1\nmap_Kd tex ü.png\n")
    write(folder / "maillage ü.obj", "mtllib matériau 1.mtl\nusemtl rouge\n" + TRI +
          "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    scene = write(folder / "scène 1.toml", AMBIENT + '[[objects]]\nmesh = "maillage ü.obj"\nfit = true\n'
                  '[[objects]]\nprimitive = "plane"\n[objects.material]\ntexture = "tex ü.png"\nambient = 1\n')
    out = folder / "sortie é 1.png"
    status, err = run(capsys, "render", scene, "-o", out, *SMALL, "--aov", "depth")
    assert (status, err) == (0, "")
    assert Image.open(out).size == (32, 24) and (folder / "sortie é 1.depth.png").exists()
    red = np.asarray(Image.open(out))
    assert red[..., 0].max() > 200 and red[..., 1].max() == 0              # the red texture was used
    # and an error about such a file names it intact, on one line
    write(folder / "cassé ü.obj", "v 0 0 0\nf 1 2 3\n")
    status, err = run(capsys, "render", folder / "cassé ü.obj", "-o", out)
    assert status == 2 and error_line(err).startswith(f"error: {folder / 'cassé ü.obj'}: line 2: ")


# ---------------------------------------------------------------- MTL and textures: warn, render without

TEXTURED_OBJ = "mtllib m.mtl\nusemtl a\n" + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"


def bomb(path: Path) -> Path:
    """A small PNG that decodes to more pixels than Pillow allows (a decompression bomb)."""
    Image.new("1", (20000, 20000)).save(path)             # 400 M pixels > 2 * MAX_IMAGE_PIXELS
    assert path.stat().st_size < 1 << 20
    return path


@pytest.fixture(scope="module")
def bad(tmp_path_factory) -> dict:
    """{name: path} of image files that cannot be used as textures (made once: the bomb takes a second)."""
    return bad_images(tmp_path_factory.mktemp("bad-images"))


def bad_images(folder: Path) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    good = png(folder / "good.png").read_bytes()
    files = {
        "corrupt.png": b"\x89PNG\r\n\x1a\n" + bytes(random.Random(4).randrange(256) for _ in range(200)),
        "truncated.png": good[: len(good) // 2],
        "empty.png": b"",
        "text.png": b"this is not an image\n",
    }
    for name, data in files.items():
        write(folder / name, data)
    bomb(folder / "bomb.png")
    return {name: folder / name for name in [*files, "bomb.png"]}


@pytest.mark.parametrize("mtl,expected", [
    (None, "material file 'm.mtl' not found: loaded without it"),
    ("newmtl a\nKd 1 x 0\n", "material file 'm.mtl' is broken (line 2: "),
    (b"\xff\xfe\x00\x01 garbage", "material file 'm.mtl' is broken ("),
    ("newmtl a\nKd 1 0 0\nmap_Kd missing.png\n", "texture 'missing.png' (from m.mtl, line 3) not found: loaded without it"),
    ("newmtl b\nKd 1 0 0\n", "material 'a' is not in its MTL files"),
])
def test_broken_mtl_warns_once_then_renders(tmp_path, capsys, mtl, expected):
    mesh = write(tmp_path / "m.obj", TEXTURED_OBJ)
    if mtl is not None:
        write(tmp_path / "m.mtl", mtl)
    status, err = run(capsys, "render", mesh, "-o", tmp_path / "o.npy", *SMALL)
    assert status == 0
    lines = warning_lines(err)
    assert len(lines) == 1 and lines[0].startswith(f"warning: {mesh}: {expected}"), err
    assert finite_npy(tmp_path / "o.npy").any()


@pytest.mark.parametrize("name", ["corrupt.png", "truncated.png", "empty.png", "text.png", "bomb.png"])
def test_bad_texture_from_mtl_warns_and_renders_as_without_it(tmp_path, capsys, bad, name):
    write(tmp_path / "m.obj", TEXTURED_OBJ)
    write(tmp_path / "m.mtl", f"newmtl a\nKd 0.2 0.9 0.4\nmap_Kd {bad[name]}\n")
    status, err = run(capsys, "render", tmp_path / "m.obj", "-o", tmp_path / "with.png", *SMALL)
    assert status == 0
    (line,) = warning_lines(err)
    assert line.startswith(f"warning: {bad[name]}: ") and line.endswith("rendering without this texture"), line
    if name == "bomb.png":
        assert "too large to decode safely" in line
    write(tmp_path / "m.mtl", "newmtl a\nKd 0.2 0.9 0.4\n")
    assert run(capsys, "render", tmp_path / "m.obj", "-o", tmp_path / "without.png", *SMALL) == (0, "")
    assert (tmp_path / "with.png").read_bytes() == (tmp_path / "without.png").read_bytes()


@pytest.mark.parametrize("name,words", [
    ("corrupt.png", ["not a readable image"]), ("truncated.png", ["not a readable image"]),
    ("empty.png", ["not a readable image"]), ("text.png", ["not a readable image"]),
    ("bomb.png", ["too large to decode safely", "400000000 pixels"]), ("missing.png", ["no such texture file"]),
])
def test_bad_texture_in_a_scene_is_an_error(tmp_path, capsys, old_output, bad, name, words):
    texture = bad["bomb.png"].parent / name
    scene = write(tmp_path / "s.toml", SPHERE + f'[objects.material]\ntexture = "{texture}"\n')
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    line = assert_failed(tmp_path, before, old_output, status, err)
    assert line.startswith(f"error: {scene}: objects[0].material.texture"), line
    assert str(texture) in line and all(w in line for w in words), line


def test_read_image_errors_name_the_file(tmp_path, bad):
    import warnings
    for name, path in bad.items():
        with warnings.catch_warnings():
            warnings.simplefilter("error")                 # a bomb is refused, not merely warned about
            with pytest.raises(ImageError) as info:
                read_image(path)
        assert info.value.file == str(path) and "\n" not in info.value.line(), name
    nan_tiff = tmp_path / "nan.tiff"
    Image.fromarray(np.array([[0.5, np.nan]], np.float32), mode="F").save(nan_tiff)
    with pytest.raises(ImageError, match="non-finite"):
        read_image(nan_tiff)
    ok_tiff = tmp_path / "ok.tiff"
    Image.fromarray(np.array([[0.25, 2.0]], np.float32), mode="F").save(ok_tiff)
    np.testing.assert_allclose(read_image(ok_tiff)[..., 0], [[0.25, 2.0]])


# ---------------------------------------------------------------- scene values: the gaps

@pytest.mark.parametrize("text,where,words", [
    ("[render]\nwidth = 8192\nheight = 8192\nsamples = 16\n", "render.samples",
     ["8192x8192 with 16 samples per pixel is too large", "84.0 GiB"]),
    ('[camera]\nposition = [0, 0, 1e300]\n', "camera.position", ["at most 1e30"]),
    ('[camera]\nposition = [0, 0, 1e-200]\n', "camera.target", ["too close"]),
    ('[camera]\nup = [0, 1e-200, 0]\n', "camera.up", ["length between"]),
    ('[camera]\nup = [0, 1e200, 0]\n', "camera.up", ["length between"]),
    ('[camera]\nposition = [1e20, 0, 0]\nup = [1, 0, 0]\n', "camera.up", ["parallel"]),
    ('[camera]\nfov_y = -10\n', "camera.fov_y", ["(0, 180)"]),
    ('[[lights]]\ntype = "point"\nintensity = 1e20\ncolor = [1e20, 1, 1]\n', "lights[0].intensity",
     ["at most 1e30"]),
    ('[[lights]]\ntype = "spot"\ncutoff = 90.000001\n', "lights[0].cutoff", ["[0, 90]"]),
    ("[render]\nbackground = [1e31, 0, 0]\n", "render.background", ["at most 1e30"]),
    (SPHERE + "[objects.material]\nemission = 1e31\n", "objects[0].material.emission", ["at most 1e30"]),
    (SPHERE + "[objects.material]\nspecular = [0, -0.5, 0]\n", "objects[0].material.specular", [">= 0"]),
    (SPHERE + "[objects.material]\nemission = -1\n", "objects[0].material.emission", [">= 0"]),
    (SPHERE + '[objects.material]\ntexture = "gone.png"\n', "objects[0].material.texture",
     ["no such texture file", "gone.png"]),
    (SPHERE + '[objects.material]\nspecular_map = { checker = 0 }\n', "objects[0].material.specular_map.checker",
     ["[1, 1024]"]),
    ('[[objects]]\nmesh = "sub/gone.ply"\n', "objects[0].mesh", ["no such mesh file"]),
    ("[render]\nwidth = 3\nwidth = 4\n", "line 3, column 10", ["invalid TOML"]),
])
def test_more_bad_scene_values(tmp_path, capsys, old_output, text, where, words):
    scene = write(tmp_path / "s.toml", text)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    line = assert_failed(tmp_path, before, old_output, status, err)
    assert line.startswith(f"error: {scene}: {where}: "), line
    assert all(w in line for w in words), line


def test_samples_flag_that_makes_the_render_too_large_is_named(tmp_path, capsys, old_output):
    scene = write(tmp_path / "s.toml", "[render]\nwidth = 8000\nheight = 8000\n" + SPHERE)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output, "--samples", "16")
    assert assert_failed(tmp_path, before, old_output, status, err).startswith(
        "error: --samples: 8000x8000 with 16 samples per pixel is too large")


def test_a_render_larger_than_the_free_memory_is_refused_before_allocating(tmp_path, capsys, old_output,
                                                                            monkeypatch):
    monkeypatch.setattr(cli, "_available_memory", lambda: 1 << 20)            # 1 MiB left
    scene = write(tmp_path / "s.toml", "[render]\nwidth = 400\nheight = 300\n" + SPHERE)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    line = assert_failed(tmp_path, before, old_output, status, err)
    assert line == (f"error: {scene}: render.width: 400x300 would need about 0.0 GiB of memory, "
                    "but only 0.0 GiB is available")
    status, err = run(capsys, "render", scene, "-o", old_output, "--width", "800", "--samples", "4")
    line = assert_failed(tmp_path, before, old_output, status, err)
    assert line.startswith("error: --width: 800x300 with 4 samples per pixel would need about")
    assert cli._available_memory() == 1 << 20
    monkeypatch.undo()
    assert cli._available_memory() is None or cli._available_memory() > 1 << 20


def test_many_renders_and_animations_are_checked_for_memory_too(tmp_path, capsys, monkeypatch):
    """``render A B -o DIR/`` and ``animate``: the same pre-check, per input, before any
    image is rendered: one line naming the file that does not fit, nothing written."""
    monkeypatch.setattr(cli, "_available_memory", lambda: 3 << 20)            # 16x12 fits, 400x300 does not
    small = write(tmp_path / "small.toml", "[render]\nwidth = 16\nheight = 12\n" + SPHERE)
    large = write(tmp_path / "large.toml", "[render]\nwidth = 400\nheight = 300\n" + SPHERE)
    moving = write(tmp_path / "moving.toml", "[render]\nwidth = 400\nheight = 300\n" + SPHERE
                   + "[animation]\nframes = 3\n[animation.orbit]\ndegrees = 90.0\n")
    out = tmp_path / "out"
    out.mkdir()
    for argv in (("render", small, large, "-o", f"{out}/"), ("animate", moving, "-o", f"{out}/")):
        status, err = run(capsys, *argv)
        assert status == 2, err
        line = error_line(err)
        assert line.startswith(f"error: {argv[2] if argv[0] == 'render' else moving}: render.width: 400x300 "
                               "would need about"), line
        assert list(out.iterdir()) == []
    monkeypatch.undo()
    status, err = run(capsys, "render", small, large, "-o", f"{out}/", "--quiet")
    assert status == 0, err
    assert {"large.png", "small.png"} <= {p.name for p in out.iterdir()}


def test_json_scene_errors_are_one_line_too(tmp_path, capsys, old_output):
    for text, expected in [
        ('{"render": {"width": 32,}}', "line 1, column 25: invalid JSON"),
        ('{"lights": [{"type": "spot", "cutof": 3}]}', "lights[0].cutof: unknown key 'cutof'; did you mean 'cutoff'?"),
        ('{"camera": {"near": 2, "far": 1}}', "camera.far: must be greater than near"),
        ('{"render": {"width": [32]}}', "render.width: expected an integer, got an array of 1"),
        ('{"objects": [{"primitive": "sphere", "scale": null}]}', "objects[0].scale: expected a number or 3"),
    ]:
        scene = write(tmp_path / "s.json", text)
        before = sorted(tmp_path.iterdir())
        status, err = run(capsys, "render", scene, "-o", old_output)
        assert assert_failed(tmp_path, before, old_output, status, err).startswith(f"error: {scene}: {expected}")


def test_the_scene_format_never_executes_code():
    """Scene and mesh readers are data only: no pickle, eval, exec, yaml or numpy pickles."""
    io_dir = SRC / "ombrage" / "io"
    for path in [*io_dir.glob("*.py"), SRC / "ombrage" / "cli.py"]:
        text = path.read_text(encoding="utf-8")
        for word in ("pickle", "eval(", "exec(", "yaml", "marshal", "allow_pickle=True", "__import__"):
            assert word not in text, f"{path.name} uses {word}"


# ---------------------------------------------------------------- geometry edge cases: no NaN

FLOOR = '[[objects]]\nprimitive = "plane"\nsize = 20\nrotate = [-90, 0, 0]\n'
BALL = '[[objects]]\nprimitive = "sphere"\nsegments = 12\nrings = 6\n'


def render_all(tmp_path, capsys, text, *flags) -> dict:
    """Renders the scene with every shading and reflection model (+ AOVs); all must be finite."""
    scene = write(tmp_path / "g.toml", text)
    images = {}
    for shading in SHADINGS:
        for reflection in ("lambert", "phong", "blinn-phong"):
            status, err = run(capsys, "render", scene, "-o", tmp_path / "g.npy", "--width", "40", "--height", "30",
                              "--shading", shading, "--reflection", reflection, "--aov",
                              "depth,normal,emission,ambient,diffuse,specular", *flags)
            assert (status, err) == (0, ""), err
            images[shading, reflection] = finite_npy(tmp_path / "g.npy")
            for aov in ("normal", "emission", "ambient", "diffuse", "specular"):
                finite_npy(tmp_path / f"g.{aov}.npy")
            depth = np.load(tmp_path / "g.depth.npy")
            assert not np.isnan(depth).any() and np.all(depth[np.isfinite(depth)] > 0)
    return images


def test_camera_inside_an_object(tmp_path, capsys):
    inside = '[camera]\nposition = [0, 0, 0]\ntarget = [0, 0, -1]\nnear = 0.01\n'
    for img in render_all(tmp_path, capsys, inside + BALL).values():
        assert np.all(img > 0)                                     # the inside, everywhere (ambient)
    for img in render_all(tmp_path, capsys, "[render]\ncull_backfaces = true\n" + inside + BALL).values():
        assert not img.any()                                       # back faces only: all culled


def test_triangles_crossing_and_behind_the_near_plane(tmp_path, capsys):
    crossing = '[camera]\nposition = [0, 0.3, 0.5]\ntarget = [0, 0.3, -1]\nnear = 0.1\n' + FLOOR
    for img in render_all(tmp_path, capsys, crossing).values():
        rows = img.sum(axis=(1, 2)) > 0
        assert rows[-1] and not rows[0]                            # the floor below the horizon only
    tiny = '[camera]\nposition = [0, 1e-6, 0]\ntarget = [0, 1e-6, -1]\nnear = 1e-9\nfar = 1e-4\n' + FLOOR
    for img in render_all(tmp_path, capsys, tiny).values():
        assert img[-1].any()
    behind = '[camera]\nposition = [0, 0, 0]\ntarget = [0, 0, -1]\n' + BALL + "translate = [0, 0, 2]\n"
    for img in render_all(tmp_path, capsys, behind).values():
        assert not img.any()


def test_a_light_exactly_on_the_surface(tmp_path, capsys):
    # (0, 0, 0.5) is a vertex of the sphere, on the pixel ray through the centre: d = 0 there
    for light in ('type = "point"\nposition = [0, 0, 0.5]\nattenuation = [0, 0, 1]',
                  'type = "spot"\nposition = [0, 0, 0.5]\ndirection = [0, 0, -1]\ncutoff = 90\nattenuation = [0, 1, 0]',
                  'type = "point"\nposition = [0, 0, 0.5]\ndirection = [0, 0, -1]\nexponent = 2',
                  'type = "area"\nposition = [0, 0, 0.5]\nradius = 0.01\nsamples = 8\nattenuation = [0, 0, 1]'):
        render_all(tmp_path, capsys, f"[[lights]]\n{light}\n" + BALL)
    plane = '[[lights]]\ntype = "point"\nposition = [0, 0, 0]\nattenuation = [0, 0, 1]\n' + \
            '[[objects]]\nprimitive = "plane"\nsize = 1.5\n'              # a light in the plane itself
    for img in render_all(tmp_path, capsys, plane).values():
        assert not img.any()                                       # N.L = 0 everywhere, and d = 0 at the centre


def test_shininess_zero_and_cutoff_0_and_90(tmp_path, capsys):
    point = '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\n'
    shiny0 = render_all(tmp_path, capsys, point + BALL + "[objects.material]\nshininess = 0\n")
    lambert = shiny0["phong", "lambert"]
    for (shading, reflection), img in shiny0.items():           # n = 0: the specular term is p_s * I * F
        if reflection != "lambert" and shading == "phong":
            assert np.all(img >= lambert - 1e-6) and img.max() > lambert.max()
    ambient = 'lights = [{type = "ambient", intensity = 0.2}, '
    spot0 = render_all(tmp_path, capsys, ambient + '{type = "spot", position = [0, 0, 3], direction = [0, 0, -1], '
                       'cutoff = 0, exponent = 0}]\n' + '[[objects]]\nprimitive = "plane"\n')
    alone = render_all(tmp_path, capsys, 'lights = [{type = "ambient", intensity = 0.2}]\n'
                       '[[objects]]\nprimitive = "plane"\n')
    for key, img in spot0.items():                               # a cone of 0 degrees lights nothing
        np.testing.assert_allclose(img, alone[key], atol=2e-3)
    spot90 = render_all(tmp_path, capsys, ambient + '{type = "spot", position = [0, 0, 0.01], direction = [0, 0, -1], '
                        'cutoff = 90, exponent = 0}]\n' + '[[objects]]\nprimitive = "plane"\n')
    for key, img in spot90.items():                              # 90 degrees: the whole half space
        covered = alone[key].sum(axis=2) > 0
        assert np.all(img.sum(axis=2)[covered] > alone[key].sum(axis=2)[covered])


def test_zero_length_normals_and_an_empty_scene(tmp_path, capsys):
    write(tmp_path / "z.obj", TRI + "v 1 1 0\nvn 0 0 0\nf 1//1 2//1 3//1\nf 2//1 4//1 3//1\n")
    for img in render_all(tmp_path, capsys, '[[objects]]\nmesh = "z.obj"\nfit = true\n').values():
        assert img.any()
    scene = write(tmp_path / "e.toml", "objects = []\n[render]\nbackground = [0.1, 0.2, 0.3]\n")
    status, err = run(capsys, "render", scene, "-o", tmp_path / "e.npy", *SMALL, "--aov", "normal")
    assert status == 0 and len(warning_lines(err)) == 1 and "no objects" in err
    np.testing.assert_allclose(finite_npy(tmp_path / "e.npy"), np.broadcast_to([0.1, 0.2, 0.3], (24, 32, 3)),
                               rtol=1e-6)


# ---------------------------------------------------------------- nothing lost

def test_atomic_write_turns_os_errors_into_image_errors(tmp_path):
    target = write(tmp_path / "o.png", b"precious")

    def full_disk(tmp):
        Path(tmp).write_bytes(b"half")
        raise OSError(28, "No space left on device")
    with pytest.raises(ImageError) as info:
        atomic_write(target, full_disk)
    assert info.value.line() == f"{target}: cannot write: No space left on device"
    assert target.read_bytes() == b"precious" and sorted(tmp_path.iterdir()) == [target]

    def interrupted(tmp):
        Path(tmp).write_bytes(b"half")
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, interrupted)
    assert target.read_bytes() == b"precious" and sorted(tmp_path.iterdir()) == [target]
    with pytest.raises(ImageError, match="output folder does not exist"):
        atomic_write(tmp_path / "no" / "o.png", lambda tmp: None)


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_atomic_write_gives_ordinary_permissions(tmp_path):
    umask = os.umask(0o027)
    try:
        write_image(tmp_path / "new.png", np.zeros((2, 2, 3)))
        assert (tmp_path / "new.png").stat().st_mode & 0o777 == 0o640          # not mkstemp's 0o600
    finally:
        os.umask(umask)
    old = write(tmp_path / "old.npy", b"x")
    old.chmod(0o604)
    write_image(old, np.zeros((2, 2, 3)))
    assert old.stat().st_mode & 0o777 == 0o604 and np.load(old).shape == (2, 2, 3)


def test_a_failure_while_writing_the_aovs_leaves_every_output_as_it_was(tmp_path, capsys, old_output, monkeypatch):
    from ombrage.frame import Frame
    scene = write(tmp_path / "s.toml", SPHERE)
    (tmp_path / "out.depth.png").write_bytes(b"old depth")
    before = sorted(tmp_path.iterdir())
    real = Frame.save_aovs

    def fail_after_one(self, path, names, *args, **kwargs):
        real(self, path, names[:1], *args, **kwargs)                      # one AOV written, then the disk fills
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(Frame, "save_aovs", fail_after_one)
    status, err = run(capsys, "render", scene, "-o", old_output, *SMALL, "--aov", "depth,normal")
    assert assert_failed(tmp_path, before, old_output, status, err) == \
        f"error: {old_output}: cannot write: No space left on device"
    assert (tmp_path / "out.depth.png").read_bytes() == b"old depth"


def test_image_errors_while_writing_name_the_requested_file(tmp_path, capsys, old_output, monkeypatch):
    scene = write(tmp_path / "s.toml", SPHERE)
    before = sorted(tmp_path.iterdir())
    real = images.os.replace

    def refuse(src, dst):
        if str(dst).endswith(".normal.png"):
            raise PermissionError(13, "Permission denied")
        return real(src, dst)
    monkeypatch.setattr(images.os, "replace", refuse)
    status, err = run(capsys, "render", scene, "-o", old_output, *SMALL, "--aov", "depth,normal")
    assert assert_failed(tmp_path, before, old_output, status, err) == \
        f"error: {tmp_path / 'out.normal.png'}: cannot write: Permission denied"


def test_interrupt_and_internal_errors_in_process(tmp_path, capsys, old_output, monkeypatch):
    import ombrage.renderer
    scene = write(tmp_path / "s.toml", SPHERE)
    before = sorted(tmp_path.iterdir())

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(ombrage.renderer, "render", interrupted)
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert status == 130 and error_line(err) == "error: interrupted; nothing was written"
    assert sorted(tmp_path.iterdir()) == before and old_output.read_bytes() == b"precious"

    def bug(*args, **kwargs):
        raise ValueError("something\nwent wrong")
    monkeypatch.setattr(ombrage.renderer, "render", bug)
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert status == 1 and error_line(err) == (
        f"error: {scene}: internal error (ValueError: something went wrong); this is a bug in ombrage "
        "(set OMBRAGE_DEBUG=1 for the traceback)")
    assert sorted(tmp_path.iterdir()) == before and old_output.read_bytes() == b"precious"
    monkeypatch.setenv("OMBRAGE_DEBUG", "1")
    with pytest.raises(ValueError):
        main(["render", str(scene), "-o", str(old_output)])


def test_refuses_to_overwrite_its_inputs_through_links_and_textures(tmp_path, capsys):
    scene = write(tmp_path / "s.toml", SPHERE + '[objects.material]\ntexture = "tex.png"\n')
    tex = png(tmp_path / "tex.png")
    tex_bytes, scene_bytes = tex.read_bytes(), scene.read_bytes()
    os.symlink(scene, tmp_path / "link.png")
    os.link(scene, tmp_path / "hard.png")
    cases = [(["-o", tmp_path / "link.png"], f"error: {tmp_path / 'link.png'}: refusing to overwrite the input file"),
             (["-o", tmp_path / "hard.png"], f"error: {tmp_path / 'hard.png'}: refusing to overwrite the input file"),
             (["-o", tex], f"error: {tex}: refusing to overwrite {tex}, a texture of the scene"),
             (["-o", tmp_path / "tex.npy", "--aov", "diffuse"], None)]
    for flags, expected in cases:
        status, err = run(capsys, "render", scene, *flags, *SMALL)
        if expected is None:
            assert status == 0
        else:
            assert status == 2 and error_line(err) == expected
        assert tex.read_bytes() == tex_bytes and scene.read_bytes() == scene_bytes
    mesh = write(tmp_path / "m.obj", "mtllib m.mtl\nusemtl a\n" + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    write(tmp_path / "m.mtl", "newmtl a\nmap_Kd tex.png\n")
    write(tmp_path / "t.toml", '[[objects]]\nmesh = "m.obj"\n')
    for source in (mesh, tmp_path / "t.toml"):            # a texture named by an MTL file, too
        status, err = run(capsys, "render", source, "-o", tmp_path / "shot.png", "--aov", "depth", *SMALL)
        assert status == 0
        status, err = run(capsys, "render", source, "-o", tmp_path / "tex.png", *SMALL)
        assert status == 2 and "a texture of the scene" in error_line(err)
    assert tex.read_bytes() == tex_bytes


def _python_m(*argv, cwd, env=None, **kwargs):
    env = {**os.environ, "PYTHONPATH": str(SRC), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1", **(env or {})}
    return subprocess.Popen([sys.executable, "-m", "ombrage", *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd, env=env, **kwargs)


def _wait_until_rendering(proc, timeout=60.0):
    """Waits until numba's worker threads exist (the render has begun), or a few seconds."""
    task = Path(f"/proc/{proc.pid}/task")
    start = time.monotonic()
    if not task.is_dir():
        time.sleep(6)
        return
    while time.monotonic() - start < timeout and proc.poll() is None:
        try:
            if len(list(task.iterdir())) >= 2:
                break
        except FileNotFoundError:
            break
        time.sleep(0.02)
    time.sleep(0.5)


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_render_leaves_nothing_and_keeps_the_old_output(tmp_path, sig):
    write(tmp_path / "s.toml", "[render]\nwidth = 3000\nheight = 3000\nsamples = 4\n"
          '[[objects]]\nprimitive = "sphere"\nsegments = 256\nrings = 128\n')
    (tmp_path / "out.png").write_bytes(b"precious")
    (tmp_path / "out.depth.png").write_bytes(b"old depth")
    before = sorted(tmp_path.iterdir())
    proc = _python_m("render", "s.toml", "-o", "out.png", "--aov", "depth,normal", "--threads", "2", cwd=tmp_path)
    try:
        _wait_until_rendering(proc)
        assert proc.poll() is None, "the render ended before it could be interrupted"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130 and out == ""
    assert err == "error: interrupted; nothing was written\n"
    assert sorted(tmp_path.iterdir()) == before
    assert (tmp_path / "out.png").read_bytes() == b"precious"
    assert (tmp_path / "out.depth.png").read_bytes() == b"old depth"


# ---------------------------------------------------------------- deterministic

DETERMINISM_SCENE = """\
[render]
width = 96
height = 72
samples = 4
shading = "phong"
[camera]
position = [0.4, 0.5, 2.2]
[[lights]]
type = "ambient"
intensity = 0.1
[[lights]]
type = "spot"
position = [-1, 2, 1]
direction = [1, -2, -1]
cutoff = 40
[[lights]]
type = "area"
position = [1, 1, 2]
samples = 8
[[objects]]
mesh = "bunny.obj"
fit = true
rotate = [0, 30, 0]
[objects.material]
texture = { checker = 8 }
specular = 0.4
shininess = 24
[[objects]]
primitive = "torus"
translate = [0, -0.5, 0]
"""


def _bunny_like(order_seed=None) -> str:
    """An irregular mesh without normals (the renderer computes them: summation order matters)."""
    rng = np.random.default_rng(7)
    from ombrage import primitives
    m = primitives.icosphere(0.5, 3)
    pos = m.positions * (1 + 0.15 * rng.random((len(m.positions), 1)))
    faces = m.faces if order_seed is None else m.faces[np.random.default_rng(order_seed).permutation(len(m.faces))]
    return "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in pos.tolist()) + \
        "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces.tolist())


def _outputs(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.suffix in (".png", ".npy")}


def test_same_bytes_across_runs_and_thread_counts(tmp_path):
    write(tmp_path / "bunny.obj", _bunny_like())
    write(tmp_path / "s.toml", DETERMINISM_SCENE)
    results = []
    for run_no, threads in enumerate(("1", "2", "2")):
        folder = tmp_path / f"run{run_no}"
        folder.mkdir()
        procs = [_python_m("render", "../s.toml", "-o", f"out{suffix}", "--threads", threads, "--aov",
                           "depth,normal,specular", cwd=folder) for suffix in (".png", ".npy")]
        for proc in procs:
            out, err = proc.communicate(timeout=300)
            assert (proc.returncode, err) == (0, ""), err
        results.append(_outputs(folder))
    assert len(results[0]) == 8
    assert results[0] == results[1] == results[2]


def test_same_bytes_whatever_the_triangle_order(tmp_path, capsys):
    write(tmp_path / "s.toml", DETERMINISM_SCENE)
    outputs = []
    for seed in (None, 1, 2):
        write(tmp_path / "bunny.obj", _bunny_like(seed))
        for suffix in (".png", ".npy"):
            status, err = run(capsys, "render", tmp_path / "s.toml", "-o", tmp_path / f"o{seed}{suffix}",
                              "--aov", "normal")
            assert (status, err) == (0, "")
        outputs.append([(tmp_path / f"o{seed}{s}").read_bytes() for s in (".png", ".npy", ".normal.npy")])
    assert outputs[0] == outputs[1] == outputs[2]


@SLOW
def test_same_bytes_with_and_without_the_numba_cache(tmp_path):
    """A cold cache (a fresh NUMBA_CACHE_DIR: everything compiled), then that cache warm, then the default one."""
    write(tmp_path / "bunny.obj", _bunny_like())
    write(tmp_path / "s.toml", DETERMINISM_SCENE)
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    results = []
    for run_no, env in enumerate(({"NUMBA_CACHE_DIR": str(cache)}, {"NUMBA_CACHE_DIR": str(cache)}, {})):
        folder = tmp_path / f"run{run_no}"
        folder.mkdir()
        proc = _python_m("render", "../s.toml", "-o", "out.npy", "--aov", "depth,normal,diffuse", cwd=folder, env=env)
        out, err = proc.communicate(timeout=900)
        assert (proc.returncode, err) == (0, ""), err
        results.append(_outputs(folder))
        if run_no == 0:
            assert any(cache.rglob("*.nbi")), "the cold run should have filled the fresh cache"
    assert results[0] == results[1] == results[2]


# ---------------------------------------------------------------- 10 million triangles

def big_ply(path: Path, triangles: int) -> Path:
    """A binary PLY height field of exactly ``triangles`` triangles."""
    side = int(np.ceil(np.sqrt(triangles / 2)))
    i, j = np.meshgrid(np.arange(side + 1), np.arange(side + 1), indexing="ij")
    x, y = j / side - 0.5, i / side - 0.5
    verts = np.stack([x, y, 0.1 * np.sin(8 * x) * np.cos(8 * y)], -1).reshape(-1, 3).astype("<f4")
    a = (i[:-1, :-1] * (side + 1) + j[:-1, :-1]).reshape(-1)
    tris = np.concatenate([np.stack([a, a + 1, a + side + 2], 1), np.stack([a, a + side + 2, a + side + 1], 1)])
    face = np.zeros(triangles, dtype=[("n", "u1"), ("v", "<i4", (3,))])
    face["n"], face["v"] = 3, tris[:triangles]
    with open(path, "wb") as fh:
        fh.write(ply_header("binary_little_endian", len(verts), triangles))
        fh.write(verts.tobytes())
        fh.write(face.tobytes())
    return path


@SLOW
def test_ten_million_triangles(tmp_path):
    big_ply(tmp_path / "big.ply", 10_000_000)
    start = time.monotonic()
    proc = _python_m("render", "big.ply", "-o", "big.npy", "--width", "1024", "--height", "768", cwd=tmp_path)
    out, err = proc.communicate(timeout=900)
    seconds = time.monotonic() - start
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20          # KiB -> GiB
    print(f"\n10M triangles: {seconds:.1f} s, peak resident memory {peak:.2f} GiB")
    assert (proc.returncode, err) == (0, ""), err
    img = finite_npy(tmp_path / "big.npy")
    assert img.shape == (768, 1024, 3) and (img.sum(axis=2) > 0).mean() > 0.3


# ---------------------------------------------------------------- issue 16: one policy for every file an input names

import json  # noqa: E402
import shutil  # noqa: E402

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ombrage.errors import MeshError, SceneError  # noqa: E402
from ombrage.io.scene_file import load_scene  # noqa: E402


@pytest.fixture
def never_blocks():
    """Fails the test instead of hanging (a FIFO opened for reading waits for a writer)."""
    def timeout(signum, frame):
        raise TimeoutError("blocked: a reader waited on a file")
    previous = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(60)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def _gltf_files(folder: Path, image: str = "albedo.png", buffer: str = "geometry.bin") -> Path:
    """A textured triangle as .gltf + its buffer file + its image file."""
    import trimesh
    mesh = trimesh.Trimesh(GOOD_TRI, [[0, 1, 2]], process=False)
    mesh.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [0, 1]], image=Image.new("RGB", (4, 4), "red"))
    files = mesh.export(file_type="gltf")
    doc = json.loads(files.pop("model.gltf"))
    for item in doc["buffers"]:
        write(folder / item["uri"], files[item["uri"]])
    os.replace(folder / doc["buffers"][0]["uri"], folder / buffer)
    doc["buffers"][0]["uri"] = buffer
    png(folder / image, colour=(255, 0, 0))
    doc["images"] = [{"uri": image}]
    return write(folder / "m.gltf", json.dumps(doc))


def _special(tmp_path: Path, kind: str, name: str) -> Path:
    """A file ``name`` that is not a regular file: a FIFO, a link to /dev/zero, a folder."""
    path = tmp_path / name
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "zero":
        os.symlink("/dev/zero", path)
    else:
        path.mkdir()
    return path


SPECIAL = {"fifo": "is a named pipe (FIFO), not a", "zero": "is a character device, not a", "dir": "is a directory, not a"}
# (what names the file, its name, how the CLI ends: an error or a warning, the kind in the message)
NAMED = [
    ("command line", "s.toml", "error", "scene file"),
    ("command line", "m.obj", "error", "mesh file"),
    ("scene", "m.obj", "error", "mesh file"),
    ("scene", "t.png", "error", "texture file"),
    ("obj", "m.mtl", "warning", "material file"),
    ("mtl", "t.png", "warning", "image file"),
    ("ply", "t.png", "warning", "image file"),
    ("gltf buffer", "g.bin", "error", "glTF buffer"),
    ("gltf image", "t.png", "warning", "image file"),
]


@pytest.mark.skipif(not hasattr(os, "mkfifo") or not Path("/dev/zero").exists(), reason="POSIX special files")
@pytest.mark.parametrize("kind", sorted(SPECIAL))
@pytest.mark.parametrize("named_by,name,outcome,noun", NAMED, ids=[f"{n[0]}:{n[1]}" for n in NAMED])
def test_every_reader_refuses_what_is_not_a_regular_file(tmp_path, capsys, old_output, never_blocks,
                                                         kind, named_by, name, outcome, noun):
    """A FIFO (blocked for ever), a link to /dev/zero (read until memory ran out), a folder
    ("no such file", "empty file"): named by whatever, each is refused by what it is, an
    error or a warning as a missing file would be, and nothing hangs."""
    special = _special(tmp_path, kind, name)
    if named_by == "command line":
        source = special
    elif named_by == "scene":
        key = "mesh" if noun == "mesh file" else None
        text = f'[[objects]]\nmesh = "{name}"\n' if key else SPHERE + f'[objects.material]\ntexture = "{name}"\n'
        source = write(tmp_path / "scene.toml", text)
    elif named_by in ("obj", "mtl"):
        mtl = name if named_by == "obj" else "real.mtl"
        if named_by == "mtl":
            write(tmp_path / mtl, f"newmtl a\nmap_Kd {name}\n")
        source = write(tmp_path / "mesh.obj", f"mtllib {mtl}\nusemtl a\n" + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    elif named_by == "ply":
        source = write(tmp_path / "mesh.ply", ply_header("ascii", 3, 1).replace(
            b"format ascii 1.0\n", f"format ascii 1.0\ncomment TextureFile {name}\n".encode()) +
            b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    else:
        shutil.rmtree(special) if special.is_dir() and not special.is_symlink() else special.unlink()
        source = _gltf_files(tmp_path, image=name if "image" in named_by else "albedo.png",
                             buffer=name if "buffer" in named_by else "geometry.bin")
        (tmp_path / name).unlink()
        _special(tmp_path, kind, name)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", source, "-o", old_output, *SMALL)
    said = SPECIAL[kind]
    if outcome == "error":
        line = assert_failed(tmp_path, before, old_output, status, err)
        assert said in line and noun in line, line
    else:
        assert status == 0 and old_output.read_bytes() != b"precious"
        (line,) = warning_lines(err)
        assert said in line and ("loaded without it" in line or "rendering without this texture" in line), line


def test_a_scene_file_too_large_is_refused_before_it_is_read(tmp_path, capsys, old_output, monkeypatch):
    from ombrage.io import files
    monkeypatch.setitem(files.LIMITS, "scene file", 100)
    scene = write(tmp_path / "s.toml", SPHERE * 3)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert assert_failed(tmp_path, before, old_output, status, err) == \
        f"error: {scene}: is too large ({len(SPHERE * 3)} bytes; the limit for a scene file is 100 bytes)"


OVERWRITES = [("albedo.png", "a texture"), ("geometry.npy", "a glTF buffer")]


@pytest.mark.parametrize("target,kind", OVERWRITES, ids=[o[0] for o in OVERWRITES])
def test_no_output_overwrites_a_file_the_input_names(tmp_path, capsys, target, kind):
    """`ombrage render m.gltf -o albedo.png` overwrote the glTF's own texture: every file the
    scene was read from (Scene.inputs) is protected, as the outputs and their AOVs."""
    gltf = _gltf_files(tmp_path, buffer="geometry.npy")
    scene = write(tmp_path / "s.toml", '[[objects]]\nmesh = "m.gltf"\n')
    saved = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    stem = Path(target).stem
    for source in (gltf, scene):
        for flags in (["-o", tmp_path / target], ["-o", tmp_path / f"x{Path(target).suffix}", "--aov", "depth"]):
            if "--aov" in flags:
                os.replace(tmp_path / target, tmp_path / f"x.depth{Path(target).suffix}")
                gltf.write_text(gltf.read_text().replace(target, f"x.depth{Path(target).suffix}"))
            status, err = run(capsys, "render", source, *flags, *SMALL)
            assert status == 2 and "a file of the scene" not in err and f"{kind} of the scene" in error_line(err)
            if "--aov" in flags:
                os.replace(tmp_path / f"x.depth{Path(target).suffix}", tmp_path / target)
                gltf.write_text(gltf.read_text().replace(f"x.depth{Path(target).suffix}", target))
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == saved and stem


def test_no_output_overwrites_an_mtl_file_or_a_link_to_an_input(tmp_path, capsys):
    write(tmp_path / "odd.png", "newmtl a\nKd 1 0 0\n")                 # an MTL file with a .png name
    mesh = write(tmp_path / "m.obj", "mtllib odd.png\nusemtl a\n" + TRI_OBJ)
    os.symlink(tmp_path / "odd.png", tmp_path / "link.png")
    for target in ("odd.png", "link.png"):
        status, err = run(capsys, "render", mesh, "-o", tmp_path / target, *SMALL)
        assert status == 2 and "a material (MTL) file of the scene" in error_line(err)
    assert (tmp_path / "odd.png").read_text() == "newmtl a\nKd 1 0 0\n"


def test_a_server_confines_every_file_to_the_scene_folder(tmp_path):
    """load_scene(path, confine=folder): a name that leads outside (upwards, absolute, or
    through a link) is refused as a missing file would be: an error for what the scene
    names and for glTF buffers, a warning for a mesh's MTL files and textures."""
    inside, outside = tmp_path / "scene", tmp_path / "elsewhere"
    inside.mkdir()
    outside.mkdir()
    write(outside / "m.obj", TRI_OBJ)
    png(outside / "t.png")
    write(outside / "o.mtl", "newmtl a\nKd 1 0 0\n")
    os.symlink(outside / "m.obj", inside / "link.obj")
    for text, where in (('[[objects]]\nmesh = "../elsewhere/m.obj"\n', "objects[0].mesh"),
                        (f'[[objects]]\nmesh = "{outside / "m.obj"}"\n', "objects[0].mesh"),
                        ('[[objects]]\nmesh = "link.obj"\n', "objects[0].mesh"),
                        (SPHERE + '[objects.material]\ntexture = "../elsewhere/t.png"\n', "objects[0].material.texture")):
        scene = write(inside / "s.toml", text)
        assert load_scene(scene).objects                                  # the command line reads them
        with pytest.raises(SceneError) as info:
            load_scene(scene, confine=inside)
        assert info.value.where == where and "is outside the folder" in info.value.what, info.value.line()
    with pytest.raises(SceneError, match="is outside the folder"):
        load_scene(write(outside / "s.toml", SPHERE), confine=inside)
    write(inside / "m.mtl", f"newmtl a\nmap_Kd {outside / 't.png'}\n")
    for obj in ("mtllib ../elsewhere/o.mtl\nusemtl a\n", "mtllib m.mtl\nusemtl a\n"):
        write(inside / "m.obj", obj + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
        scene = write(inside / "s.toml", '[[objects]]\nmesh = "m.obj"\n')
        with pytest.warns(UserWarning, match="is outside the folder .* loaded without it"):
            confined = load_scene(scene, confine=inside)
        assert confined.objects[0].material.texture is None
    gltf = _gltf_files(outside)

    def gltf_inside(buffers_outside: bool, image_outside: bool) -> None:
        doc = json.loads(gltf.read_text())
        for item in doc["buffers"]:
            if buffers_outside:
                item["uri"] = "../elsewhere/" + item["uri"]
            else:
                shutil.copy(outside / item["uri"], inside / item["uri"])
        doc["images"][0]["uri"] = ("../elsewhere/" if image_outside else "") + doc["images"][0]["uri"]
        write(inside / "m.gltf", json.dumps(doc))
    scene = write(inside / "s.toml", '[[objects]]\nmesh = "m.gltf"\n')
    gltf_inside(True, True)
    assert load_scene(scene).objects[0].material.texture is not None     # upwards: fine for the command line
    with pytest.raises(MeshError, match="is outside the folder"):
        load_scene(scene, confine=inside)
    gltf_inside(False, True)
    with pytest.warns(UserWarning, match="is outside the folder"):
        assert load_scene(scene, confine=inside).objects[0].material.texture is None
    assert {Path(f.path).name for f in load_scene(scene).inputs} >= {"s.toml", "m.gltf", "geometry.bin", "albedo.png"}


def test_a_name_too_long_is_blamed_on_that_file_not_the_output(tmp_path, capsys, old_output):
    long = "n" * 300 + ".png"
    scene = write(tmp_path / "s.toml", SPHERE + f'[objects.material]\ntexture = "{long}"\n')
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    line = assert_failed(tmp_path, before, old_output, status, err)
    assert line.startswith(f"error: {scene}: objects[0].material.texture: ") and "name too long" in line, line
    assert f"{old_output}" not in line
    mesh = write(tmp_path / "m.obj", f"mtllib {'m' * 300}.mtl\n" + TRI_OBJ)
    status, err = run(capsys, "render", mesh, "-o", tmp_path / "o.png", *SMALL)
    assert status == 0 and "has a name too long for the file system: loaded without it" in warning_lines(err)[0]
    status, err = run(capsys, "render", tmp_path / ("x" * 300 + ".obj"), "-o", old_output)
    assert status == 2 and error_line(err).endswith("has a name too long for the file system")


def test_a_full_disk_while_writing_npy_says_why(tmp_path):
    """numpy's writer said "750000 requested and 24968 written": the OS's reason now, in a
    real subprocess whose file size limit plays the full disk (EFBIG, as ENOSPC would be)."""
    write(tmp_path / "s.toml", SPHERE)
    (tmp_path / "out.npy").write_bytes(b"precious")
    code = ("import resource, signal, sys\nsignal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))\n"
            "from ombrage.cli import main\nsys.exit(main(sys.argv[1:]))\n")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    done = subprocess.run([sys.executable, "-c", code, "render", "s.toml", "-o", "out.npy", "--width", "200",
                           "--height", "150"], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 2 and done.stderr == "error: out.npy: cannot write: File too large\n", done.stderr
    assert (tmp_path / "out.npy").read_bytes() == b"precious" and sorted(p.name for p in tmp_path.iterdir()) == \
        ["out.npy", "s.toml"]


# ---------------------------------------------------------------- issue 16: signals that end the process

SLOW_WRITE = """
import os, sys, time
from pathlib import Path
from ombrage.cli import main
from ombrage.frame import Frame
real = Frame.save_aovs
def slow(self, path, names, *args, **kwargs):
    out = real(self, path, names, *args, **kwargs)
    Path(os.environ["READY"]).write_text(str(path))     # the staging folder holds the image and its AOVs
    time.sleep(120)
    return out
Frame.save_aovs = slow
sys.exit(main(sys.argv[1:]))
"""
STOPS = ["SIGHUP", "SIGQUIT", "SIGALRM", "SIGUSR1", "SIGUSR2", "SIGXCPU"]


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
@pytest.mark.parametrize("name,stderr_closed", [(s, False) for s in STOPS] + [("SIGHUP", True)],
                         ids=STOPS + ["SIGHUP-terminal-gone"])
def test_a_signal_during_the_write_removes_the_staging_folder(tmp_path, name, stderr_closed):
    """SIGHUP (a closed terminal, a dropped ssh session) and every other signal that ends a
    process left the hidden .part folder behind; each is now handled as SIGINT and SIGTERM
    are: nothing written, the old outputs kept, nothing left, status 130."""
    write(tmp_path / "s.toml", SPHERE)
    (tmp_path / "out.png").write_bytes(b"precious")
    (tmp_path / "out.depth.png").write_bytes(b"old depth")
    ready = tmp_path.parent / f"{tmp_path.name}-ready"
    env = {**os.environ, "PYTHONPATH": str(SRC), "READY": str(ready)}
    proc = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, "render", "s.toml", "-o", "out.png", "--aov",
                             "depth,normal", *SMALL], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        start = time.monotonic()
        while not ready.exists() and proc.poll() is None and time.monotonic() - start < 120:
            time.sleep(0.05)
        assert ready.exists(), proc.communicate()[1]
        staging = tmp_path / Path(ready.read_text()).parent
        assert staging.name.endswith(".part") and len(list(staging.iterdir())) == 3
        if stderr_closed:
            proc.stderr.close()
        proc.send_signal(getattr(signal, name))
        proc.wait(timeout=60)
        err = "" if stderr_closed else proc.stderr.read()
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert stderr_closed or err == "error: interrupted; nothing was written\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.depth.png", "out.png", "s.toml"]
    assert (tmp_path / "out.png").read_bytes() == b"precious"
    assert (tmp_path / "out.depth.png").read_bytes() == b"old depth"


# ---------------------------------------------------------------- issue 16: a read-only install without a home

def test_a_read_only_install_without_a_writable_home_falls_back_to_a_private_cache(tmp_path):
    """numba's "cannot cache function ... no locator available" failed every render of a
    read-only install for a user without a writable home: now one warning, and the kernels
    cached in a private temporary folder. The package is copied where its folders cannot
    be written (read-only, and a file named __pycache__ in each: root can write anywhere
    else); HOME is a path under a file; NUMBA_CACHE_DIR is unset."""
    package = tmp_path / "install" / "ombrage"
    shutil.copytree(SRC / "ombrage", package, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in [package, *[p for p in package.rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_text("")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    code = ("import warnings\nwith warnings.catch_warnings(record=True) as caught:\n"
            "    warnings.simplefilter('always')\n    import ombrage, ombrage.renderer\n"
            "    from ombrage import primitives\n    box = primitives.sphere(0.5, 8, 4).bounds()\n"
            "print(ombrage.__file__)\nprint(box.tolist())\n"
            "print('|'.join(str(w.message) for w in caught if issubclass(w.category, UserWarning)))\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CACHE_DIR", "XDG_CACHE"))}
    env.update(PYTHONPATH=str(package.parent), HOME="/dev/null/home", TMPDIR=str(temporary))
    for mode in (0o555, 0o555):                                             # twice: the second run reads the cache
        for path in [package, *package.rglob("*")]:
            path.chmod(mode if path.is_dir() else 0o444)
        try:
            done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        finally:
            for path in [package, *package.rglob("*")]:
                path.chmod(0o755 if path.is_dir() else 0o644)
        assert done.returncode == 0, done.stderr[-3000:]
        where, box, warned = done.stdout.splitlines()
        assert where == str(package / "__init__.py") and box == "[[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]]"
        cache = temporary / f"ombrage-numba-cache-{os.getuid()}"
        assert warned == (f"numba cannot cache ombrage's kernels beside them nor in your home folder (neither is "
                          f"writable): they are cached in {cache} (set NUMBA_CACHE_DIR to choose)")
        assert any(cache.rglob("*.nbi")) and (cache.stat().st_mode & 0o777) == 0o700


# ---------------------------------------------------------------- issue 16: a small near plane

def test_a_perspective_far_near_beyond_the_z_buffers_precision_is_refused(tmp_path, capsys, old_output):
    """near = 1e-7, far = 1000 let back faces show through (float32 z_ndc keeps 2^-25 w / near
    of the distance): a perspective far / near above camera.MAX_DEPTH_RATIO is an error naming
    camera.near, or camera.far where far is farther from its default than near from its
    own; an orthographic view (z linear in depth) keeps any."""
    from ombrage.camera import MAX_DEPTH_RATIO

    assert MAX_DEPTH_RATIO == 1e5
    reason = ": the z-buffer cannot order surfaces over a larger far / near (raise near or lower far)"
    for near, far, message in (
            (1e-7, 1000, "camera.near: must be at least far / 100000 = 0.01 (far = 1000) in a perspective view, "
                         "got 1e-07"),
            (1e-9, 1e9, "camera.near: must be at least far / 100000 = 10000 (far = 1e+09) in a perspective view, "
                        "got 1e-09"),
            (0.1, 1e300, "camera.far: must be at most 100000 times near = 10000 (near = 0.1) in a perspective view, "
                         "got 1e+300"),
            (0.01, 1000.1, "camera.far: must be at most 100000 times near = 1000 (near = 0.01) in a perspective view, "
                           "got 1000.1")):
        scene = write(tmp_path / "s.toml", f"[camera]\nnear = {near!r}\nfar = {far!r}\n" + SPHERE)
        before = sorted(tmp_path.iterdir())
        status, err = run(capsys, "render", scene, "-o", old_output)
        assert message + reason in assert_failed(tmp_path, before, old_output, status, err)
    for text in ("near = 0.01\nfar = 1000\n", 'projection = "orthographic"\nnear = 1e-9\nfar = 1000\n'):
        scene = write(tmp_path / "s.toml", "[camera]\n" + text + SPHERE)
        assert run(capsys, "render", scene, "-o", tmp_path / "ok.png", "--width", "8", "--height", "8")[0] == 0


def _quads(near: float, depth: float, gap: float, back: bool = True):
    """Camera at the origin looking down -z (far = near * MAX_DEPTH_RATIO): an emissive red
    quad facing it at distance ``depth``, a larger blue one ``gap`` behind it (if ``back``)."""
    from ombrage import Camera, Material, RenderSettings, Scene, SceneObject, primitives
    from ombrage.camera import MAX_DEPTH_RATIO

    def quad(colour, distance, size):
        return SceneObject(primitives.plane(1.0), Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0),
                                                           emission=colour), translate=(0, 0, -distance), scale=size)
    objects = ([quad((0, 0, 1), depth + gap, depth * 0.8)] if back else []) + [quad((1, 0, 0), depth, depth * 0.5)]
    camera = Camera(position=(0, 0, 0), target=(0, 0, -1), near=near, far=near * MAX_DEPTH_RATIO)
    return Scene(objects, [], camera=camera, render=RenderSettings(width=48, height=36, threads=2))


@pytest.mark.parametrize("near", [1e-9, 1e-3, 1.0])
def test_at_the_largest_far_near_the_nearer_of_two_close_quads_is_drawn(near):
    """At the largest far / near accepted, from 10 near to the far plane, a quad hides one
    parallel to it behind, 2 x the documented resolution (2^-25 w / near of w) away: the
    frame is red exactly where the front quad alone covers pixels (the ray from the eye
    through the pixel centre meets it first), blue elsewhere on the back quad."""
    from ombrage import render
    from ombrage.camera import MAX_DEPTH_RATIO

    for depth in near * MAX_DEPTH_RATIO * np.array([1e-4, 1e-3, 1e-2, 0.1, 0.5, 0.9]):
        gap = 2 * 2.0 ** -25 * depth / near * depth
        both = render(_quads(near, depth, gap)).color
        covered = render(_quads(near, depth, gap, back=False)).color[..., 3] > 0      # the front quad alone
        behind = ~covered & (both[..., 3] > 0)
        assert covered.sum() > 100 and behind.sum() > 100, depth
        assert np.array_equal(both[covered][:, :3], np.tile([1.0, 0.0, 0.0], (covered.sum(), 1))), depth
        assert np.array_equal(both[behind][:, :3], np.tile([0.0, 0.0, 1.0], (behind.sum(), 1))), depth


def test_at_the_largest_far_near_a_sphere_shows_no_back_face():
    """A lit sphere (back faces drawn) at 10 to 1000 near, with far = MAX_DEPTH_RATIO near,
    is the same image as with near and far tight around it: the same face wins every pixel.
    (Farther, the front and back faces meeting at the silhouette come within the z-buffer's
    resolution there: 1 pixel of 2744 differs at 10^4 near.)"""
    from ombrage import Camera, PointLight, RenderSettings, Scene, SceneObject, primitives, render
    from ombrage.camera import MAX_DEPTH_RATIO

    for distance in (10.0, 100.0, 1000.0):
        images = []
        for near, far in ((1.0, MAX_DEPTH_RATIO), (0.7 * distance, 1.3 * distance)):
            ball = SceneObject(primitives.sphere(0.5, 48, 24), translate=(0.1 * distance, 0, -distance),
                               scale=0.4 * distance)
            images.append(render(Scene([ball], [PointLight(position=(distance, distance, 0))],
                                       camera=Camera(position=(0, 0, 0), target=(0, 0, -1), near=near, far=far),
                                       render=RenderSettings(width=160, height=120, threads=2))).color)
        assert (images[0][..., 3] > 0).sum() > 2000 and np.array_equal(images[0], images[1]), distance


# ---------------------------------------------------------------- issue 16: the pre-flight memory estimate

MEASURE = """
import gc, json, sys
from pathlib import Path
from ombrage import cli
from ombrage.io.scene_file import load_scene
def status(key):
    return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(key))
folder, width, height, samples, aovs, suffix = sys.argv[1:7]
scene, args = Path(folder) / "s.toml", (["--aov", aovs] if aovs else []) + ["--samples", samples]
assert cli.main(["render", str(scene), "-o", f"{folder}/warm{suffix}", "--width", "16", "--height", "16"] + args) == 0
gc.collect()
with open("/proc/self/clear_refs", "w") as fh:          # the peak (VmHWM) starts again from here
    fh.write("5")
before = status("VmRSS:")
assert cli.main(["render", str(scene), "-o", f"{folder}/out{suffix}", "--width", width, "--height", height] + args) == 0
peak = status("VmHWM:") - before
settings = load_scene(scene).render
settings.width, settings.height, settings.samples = int(width), int(height), int(samples)
print(json.dumps({"peak": peak, "estimate": cli.memory_estimate(settings, aovs.split(",") if aovs else [], suffix)}))
"""
ALL_AOVS = "depth,normal,emission,ambient,diffuse,specular"


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="Linux: /proc/self/status VmHWM")
@pytest.mark.parametrize("width,height,samples,aovs,suffix", [
    (1000, 800, 1, "", ".png"), (1000, 800, 1, "normal", ".png"), (1000, 800, 1, ALL_AOVS, ".png"),
    (1000, 800, 1, "diffuse", ".npy"), (500, 400, 4, "depth", ".png"), (500, 400, 4, "normal,specular", ".png"),
], ids=["plain", "normal", "all-six", "diffuse-npy", "4-samples-depth", "4-samples-normal"])
def test_the_memory_estimate_bounds_the_measured_peak(tmp_path, width, height, samples, aovs, suffix):
    """The estimate the command line checks before allocating anything is at least the peak
    resident memory a fresh process measures for the render beyond a warm-up (and at most
    twice it): 16384x16384 with --aov normal passed the old check (80 bytes a pixel against
    201 measured) and was killed later."""
    write(tmp_path / "s.toml", '[[objects]]\nprimitive = "sphere"\nsegments = 32\nrings = 16\n'
          '[[objects]]\nprimitive = "plane"\nsize = 8\ntranslate = [0, 0, -1]\n')
    env = {**os.environ, "PYTHONPATH": str(SRC), "OMBRAGE_THREADS": "2"}
    done = subprocess.run([sys.executable, "-c", MEASURE, str(tmp_path), str(width), str(height), str(samples), aovs,
                           suffix], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.splitlines()[-1])
    assert result["peak"] <= result["estimate"] <= 2 * result["peak"], result


def test_the_memory_check_counts_the_textures(tmp_path, capsys, old_output, monkeypatch):
    png(tmp_path / "big.png", size=(1000, 1000))
    scene = write(tmp_path / "s.toml", "[render]\nwidth = 64\nheight = 48\n" + SPHERE
                  + '[objects.material]\ntexture = "big.png"\n')
    loaded = load_scene(scene)
    frame_only = cli.memory_estimate(loaded.render, [], ".png")
    texture_bytes = pack_bytes(cli.scene_textures(loaded))
    assert texture_bytes == sum(h * w * 16 for h, w in mip_shapes(1000, 1000))     # the mipmaps, to be made
    monkeypatch.setattr(cli, "_available_memory", lambda: frame_only + texture_bytes // 2)
    before = sorted(tmp_path.iterdir())
    status, err = run(capsys, "render", scene, "-o", old_output)
    assert "64x48 and 1.0 million texels of textures would need about" in assert_failed(tmp_path, before, old_output,
                                                                                         status, err)


MEASURE_TEXTURES = """
import gc, json, sys
from pathlib import Path
from ombrage import cli
from ombrage.texture import pack_bytes
def status(key):
    return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(key))
folder = Path(sys.argv[1])
assert cli.main(["render", str(folder / "warm.toml"), "-o", str(folder / "warm.png")]) == 0
gc.collect()
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")
start, seen, check = status("VmRSS:"), {}, cli._check_memory
def measured_check(settings, aovs, suffix, textures):
    gc.collect()
    seen["loaded"] = status("VmRSS:") - start                 # the scene, textures decoded
    seen["load_peak"] = status("VmHWM:") - start
    seen["stored"] = sum({id(t.texels): t.texels.codes.nbytes for t in textures}.values())
    seen["estimate"] = cli.memory_estimate(settings, aovs, suffix, pack_bytes(textures))
    with open("/proc/self/clear_refs", "w") as fh:            # the frame's peak from here
        fh.write("5")
    seen["before"] = status("VmRSS:")
    check(settings, aovs, suffix, textures)
cli._check_memory = measured_check
assert cli.main(["render", str(folder / "s.toml"), "-o", str(folder / "out.png")]) == 0
seen["frame_peak"] = status("VmHWM:") - seen.pop("before")
print(json.dumps(seen))
"""


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="Linux: /proc/self/status VmHWM")
@pytest.mark.parametrize("filter_,maps", [("nearest", 1), ("trilinear", 1), ("trilinear", 2)])
def test_a_big_texture_costs_a_few_bytes_a_texel_and_the_estimate_counts_it(tmp_path, filter_, maps):
    """A 3000x3000 PNG texture (the 9000x9000 of issue 16 cost 55-75 bytes a texel) on a 64x48
    frame: its texels are stored as 4 bytes each (8-bit RGBA codes), plus 16/3 for the float32
    mipmaps of trilinear; decoding costs at most Pillow's own 4 bytes more, for a moment, and
    a frame's first use of two textures one more copy of one. The memory check runs on the
    loaded scene: its estimate (the frame, and the mipmaps and moves texture.pack_bytes
    counts) is at least the peak measured from there, at most twice it."""
    n = 3000
    y, x = np.mgrid[0:n, 0:n]
    for k in range(maps):
        Image.fromarray(np.stack([(x // 64 % 2) * 255, (y // 64 % 2) * 255, np.full_like(x, 100 * k)], -1)
                        .astype(np.uint8)).save(tmp_path / f"big{k}.png")
    png(tmp_path / "small.png", size=(16, 16))
    scene = ('[render]\nwidth = 64\nheight = 48\n[[objects]]\nprimitive = "sphere"\n[objects.material]\n'
             f'texture_filter = "{filter_}"\n')
    write(tmp_path / "warm.toml", scene + 'texture = "small.png"\n')
    write(tmp_path / "s.toml", scene + "".join(f'{key} = "big{k}.png"\n' for k, key in
                                               zip(range(maps), ("texture", "specular_map"))))
    env = {**os.environ, "PYTHONPATH": str(SRC), "OMBRAGE_THREADS": "2"}
    done = subprocess.run([sys.executable, "-c", MEASURE_TEXTURES, str(tmp_path)], capture_output=True, text=True,
                          env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    seen, texels = json.loads(done.stdout.splitlines()[-1]), maps * n * n
    mipmaps = 16 / 3 if filter_ == "trilinear" else 0
    assert seen["stored"] == 4 * texels
    assert seen["loaded"] <= 4.1 * texels and seen["load_peak"] <= 8.5 * texels, seen
    assert seen["frame_peak"] <= seen["estimate"] <= 2 * seen["frame_peak"] + (4 << 20), seen
    moved = 4 * n * n if maps > 1 else 0        # two textures are gathered into one array, one at a time
    assert seen["loaded"] + seen["frame_peak"] <= (4 + mipmaps + 0.3) * texels + moved + (8 << 20), seen


# ---------------------------------------------------------------- issue 16: extreme coordinates in mesh files

def _sphere_obj(scale_exp: int = 0, normals_exp: int | None = None) -> str:
    from ombrage import primitives
    m = primitives.sphere(0.5, 16, 8)
    text = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in np.ldexp(m.positions, scale_exp).tolist())
    if normals_exp is None:
        return text + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in m.faces.tolist())
    text += "".join(f"vn {x!r} {y!r} {z!r}\n" for x, y, z in np.ldexp(m.vertex_normals, normals_exp).tolist())
    return text + "".join(f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}\n" for a, b, c in m.faces.tolist())


def _bare(tmp_path, name, text, shading="phong"):
    from ombrage.renderer import render
    return render(load_scene(write(tmp_path / name, text)), width=32, height=32, shading=shading).color


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(k=st.integers(-500, 500), shading=st.sampled_from(["flat", "gouraud", "phong"]))
def test_a_mesh_at_any_scale_keeps_its_normals(tmp_path, k, shading):
    """A bare mesh is fitted to the unit box: at 2**k (1e77: unlit; 1e155: black; 1e-100:
    unlit before) it renders bit for bit as at scale 1. Normals are computed after a
    power-of-two scaling of the coordinates (exact), never from overflowing cross products."""
    assert np.array_equal(_bare(tmp_path, "k.obj", _sphere_obj(k), shading),
                          _bare(tmp_path, "one.obj", _sphere_obj(0), shading))


@pytest.mark.parametrize("k", [515, 800, -600, -800])
def test_a_mesh_fitted_from_beyond_2_to_the_512_keeps_its_normals(tmp_path, k):
    assert np.array_equal(_bare(tmp_path, "k.obj", _sphere_obj(k)), _bare(tmp_path, "one.obj", _sphere_obj(0)))


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(k=st.integers(-1070, 1023), shading=st.sampled_from(["gouraud", "phong"]))
def test_file_normals_of_any_length_are_unit_normals(tmp_path, k, shading):
    """`vn 1e308 1e308 1e308` (and 1e-320) was unlit: each file normal is scaled by a power
    of two before its length is taken, so it is the unit normal it points along."""
    assert np.array_equal(_bare(tmp_path, "n.obj", _sphere_obj(0, k), shading),
                          _bare(tmp_path, "n1.obj", _sphere_obj(0, 0), shading))
