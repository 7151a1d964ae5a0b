"""Tests of the ``ombrage`` command: rendering, flags, AOVs, and one-line errors with status 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage import __version__  # noqa: E402
from ombrage.cli import main  # noqa: E402
from ombrage.frame import AOVS  # noqa: E402

SMALL = ["--width", "32", "--height", "24"]
SPHERE = '[[objects]]\nprimitive = "sphere"\nsegments = 12\nrings = 6\n'
TRI_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
PLANE = '[[objects]]\nprimitive = "plane"\nsize = 1.5\n'
AMBIENT = 'lights = [{type = "ambient", intensity = 1}]\n'   # top-level key: goes before any table


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def render_npy(tmp_path, capsys, scene_text: str, *flags, name="scene.toml") -> np.ndarray:
    """Renders scene_text to a .npy file (linear floats) and returns the (H, W, 3) pixels."""
    scene = write(tmp_path / name, scene_text)
    out = tmp_path / f"{scene.stem}-{len(list(tmp_path.iterdir()))}.npy"
    status, _, err = run(capsys, "render", scene, "-o", out, *SMALL, *flags)
    assert (status, err) == (0, "")
    return np.load(out)


def one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err
    return lines[0]


# ---------------------------------------------------------------- the command itself

def test_version(capsys):
    status, out, _ = run(capsys, "--version")
    assert status == 0 and out.strip() == f"ombrage {__version__}"


@pytest.mark.parametrize("argv", [["--help"], ["render", "--help"], ["-h"], ["render", "-h"]])
def test_help_on_every_command(capsys, argv):
    status, out, _ = run(capsys, *argv)
    assert status == 0 and out.startswith("usage: ombrage")
    if "render" in argv:
        for flag in ("--width", "--height", "--shading", "--reflection", "--encoding", "--aov", "-o"):
            assert flag in out


@pytest.mark.parametrize("argv,words", [
    ([], ["no command"]),
    (["paint"], ["invalid choice", "'paint'"]),
    (["render"], ["required"]),
    (["render", "x.toml"], ["-o/--output"]),
    (["render", "x.toml", "-o", "x.png", "--shading", "shiny"], ["--shading", "invalid choice"]),
    (["render", "x.toml", "-o", "x.png", "--reflection", "x"], ["--reflection", "invalid choice"]),
    (["render", "x.toml", "-o", "x.png", "--encoding", "gamma"], ["--encoding", "invalid choice"]),
    (["render", "x.toml", "-o", "x.png", "--width", "0"], ["--width", "positive integer"]),
    (["render", "x.toml", "-o", "x.png", "--height", "-4"], ["--height", "positive integer"]),
    (["render", "x.toml", "-o", "x.png", "--width", "ten"], ["--width", "expected an integer"]),
    (["render", "x.toml", "-o", "x.png", "--threads", "0"], ["--threads", "positive integer"]),
    (["render", "x.toml", "-o", "x.png", "--bogus"], ["unrecognized arguments", "--bogus"]),
])
def test_bad_command_lines_are_one_line_and_status_2(capsys, argv, words):
    status, out, err = run(capsys, *argv)
    line = one_error_line(err)
    assert status == 2 and out == ""
    assert all(w in line for w in words), line


# ---------------------------------------------------------------- rendering

def test_render_scene_to_png(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE)
    status, out, err = run(capsys, "render", scene, "-o", tmp_path / "out.png", *SMALL)
    assert (status, out, err) == (0, "", "")
    image = Image.open(tmp_path / "out.png")
    assert image.size == (32, 24) and image.mode == "RGB"
    pixels = np.asarray(image)
    assert pixels[12, 16].sum() > 0 and pixels[0, 0].sum() == 0          # sphere in the middle, black corner
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png", "scene.toml"]   # no temporary left


def test_size_from_the_file_and_flags_override_it(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", "[render]\nwidth = 20\nheight = 10\n" + SPHERE)
    assert run(capsys, "render", scene, "-o", tmp_path / "a.png")[0] == 0
    assert Image.open(tmp_path / "a.png").size == (20, 10)
    assert run(capsys, "render", scene, "-o", tmp_path / "b.png", "--height", "16", "--threads", "1")[0] == 0
    assert Image.open(tmp_path / "b.png").size == (20, 16)


def test_shading_and_reflection_flags_override_the_file(tmp_path, capsys):
    text = '[render]\nshading = "flat"\nreflection = "lambert"\n' + SPHERE
    flat = render_npy(tmp_path, capsys, text)
    assert np.array_equal(flat, render_npy(tmp_path, capsys, text.replace("flat", "phong"), "--shading", "flat"))
    phong = render_npy(tmp_path, capsys, text, "--shading", "phong")
    gouraud = render_npy(tmp_path, capsys, text, "--shading", "gouraud")
    assert not np.array_equal(flat, phong) and not np.array_equal(gouraud, phong)
    blinn = render_npy(tmp_path, capsys, text, "--shading", "phong", "--reflection", "blinn-phong")
    phong_refl = render_npy(tmp_path, capsys, text, "--shading", "phong", "--reflection", "phong")
    assert blinn.max() > phong.max() and not np.array_equal(blinn, phong_refl)      # speculars added


def test_encoding_srgb_from_the_file_or_the_flag(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE)
    srgb_scene = write(tmp_path / "srgb.toml", '[render]\nencoding = "srgb"\n' + SPHERE)
    for args in ([scene, "-o", tmp_path / "lin.png"], [scene, "-o", tmp_path / "flag.png", "--encoding", "srgb"],
                 [srgb_scene, "-o", tmp_path / "file.png"],
                 [srgb_scene, "-o", tmp_path / "back.png", "--encoding", "linear"]):
        assert run(capsys, "render", *args, *SMALL)[0] == 0
    lin, flag, file, back = (np.asarray(Image.open(tmp_path / n), np.int32)
                             for n in ("lin.png", "flag.png", "file.png", "back.png"))
    assert np.array_equal(flag, file) and np.array_equal(lin, back)
    assert np.all(flag >= lin) and np.any(flag > lin + 20)                 # sRGB brightens the mid-tones


def test_background(tmp_path, capsys):
    img = render_npy(tmp_path, capsys, "[render]\nbackground = [0.25, 0.5, 0.75]\n" + SPHERE)
    np.testing.assert_allclose(img[0, 0], [0.25, 0.5, 0.75], rtol=1e-6)


def test_orthographic_camera_height(tmp_path, capsys):
    def rows(text):
        img = render_npy(tmp_path, capsys, AMBIENT + text + SPHERE)
        return int(np.count_nonzero(img[:, 16, 0] > 0))
    assert rows('[camera]\nprojection = "orthographic"\nheight = 4\n') == 6     # radius 0.5 of 2 -> a quarter
    assert rows('[camera]\nprojection = "orthographic"\nheight = 1\n') == 24    # fills the view
    assert rows("[camera]\nfov_y = 45\n") in (11, 12, 13)


def test_camera_position_target_up(tmp_path, capsys):
    obj = SPHERE + "translate = [0.6, 0, 0]\n"
    right = render_npy(tmp_path, capsys, AMBIENT + obj)
    assert right[:, 24:].any() and not right[:, :8].any()                     # the sphere is on the right
    flipped = render_npy(tmp_path, capsys, AMBIENT + "[camera]\nup = [0, -1, 0]\n" + obj)
    assert flipped[:, :8].any() and not flipped[:, 24:].any()                 # upside down: on the left
    behind = render_npy(tmp_path, capsys, AMBIENT + "[camera]\nposition = [0, 0, -2.5]\n" + obj)
    assert behind[:, :8].any() and not behind[:, 24:].any()                   # seen from behind: on the left
    aside = render_npy(tmp_path, capsys, AMBIENT + "[camera]\ntarget = [0, 5, 0]\n" + obj)
    assert not aside.any()                                                    # looking away


def test_near_and_far_clip(tmp_path, capsys):
    def img(camera):
        return render_npy(tmp_path, capsys, AMBIENT + camera + SPHERE)
    assert not img("[camera]\nnear = 0.1\nfar = 1\n").any()
    assert not img("[camera]\nnear = 4\nfar = 10\n").any()
    assert img("[camera]\nnear = 1\nfar = 4\n").any()


def test_cull_backfaces_and_two_sided(tmp_path, capsys):
    # the plane faces +Z; the camera looks at its back from -Z, with the light behind the camera
    back = '[camera]\nposition = [0, 0, -2.5]\n[[lights]]\ntype = "point"\nposition = [0, 0, -3]\n' + PLANE
    lit_front = render_npy(tmp_path, capsys, back.replace("-2.5", "2.5").replace("-3", "3"))
    plain = render_npy(tmp_path, capsys, back)
    culled = render_npy(tmp_path, capsys, "[render]\ncull_backfaces = true\n" + back)
    two = render_npy(tmp_path, capsys, "[render]\ntwo_sided = true\n" + back)
    assert lit_front[12, 16, 0] > 0.3
    assert not culled.any()                               # the back is culled
    assert plain[12, 16, 0] < 0.05                        # the back, lit from behind its normal: dark
    assert two[12, 16, 0] > 0.3                           # two-sided: the back is lit as a front
    np.testing.assert_allclose(two[12, 16], lit_front[12, 16], rtol=1e-4)


def test_perspective_correct_key_is_used(tmp_path, capsys):
    # a plane seen at a grazing angle, Gouraud-shaded under a close light: the interpolation shows
    text = ('[render]\nshading = "gouraud"\n[camera]\nposition = [0, -1.2, 0.6]\n'
            '[[lights]]\ntype = "point"\nposition = [0, 0.7, 0.3]\nattenuation = [0, 0, 4]\n' + PLANE)
    correct = render_npy(tmp_path, capsys, text)
    affine = render_npy(tmp_path, capsys, "[render]\nperspective_correct = false\n" + text.replace("[render]\n", ""))
    assert correct.any() and not np.allclose(correct, affine)


def test_object_transform_keys_move_the_image(tmp_path, capsys):
    base = AMBIENT + SPHERE
    centre = render_npy(tmp_path, capsys, base)
    assert not render_npy(tmp_path, capsys, base + "translate = [0, 0, 5]\n").any()     # behind the camera
    big = render_npy(tmp_path, capsys, base + "scale = 3\n")
    tall = render_npy(tmp_path, capsys, base + "scale = [1, 3, 1]\n")
    assert np.count_nonzero(big[..., 0]) > 3 * np.count_nonzero(centre[..., 0])
    assert np.count_nonzero(tall[:, 16, 0]) == 24 and np.count_nonzero(tall[12, :, 0]) < 16
    lying = render_npy(tmp_path, capsys, base + "scale = [1, 3, 1]\nrotate = [0, 0, 90]\n")
    assert np.count_nonzero(lying[12, :, 0]) > 20 and np.count_nonzero(lying[:, 16, 0]) < 16
    fitted = render_npy(tmp_path, capsys, base.replace("segments", "radius = 3\nsegments") + "fit = true\n")
    np.testing.assert_array_equal(fitted > 0, centre > 0)                    # radius 3 fitted back to 0.5


def test_material_keys_reach_the_pixels(tmp_path, capsys):
    amb = AMBIENT + SPHERE
    img = render_npy(tmp_path, capsys, amb + "[objects.material]\nambient = [0.2, 0.4, 0.6]\n")
    np.testing.assert_allclose(img[12, 16], [0.2, 0.4, 0.6], rtol=1e-5)
    glow = render_npy(tmp_path, capsys, "lights = []\n" + SPHERE + "[objects.material]\nemission = [0, 1, 0]\n")
    np.testing.assert_allclose(glow[12, 16], [0, 1, 0])


@pytest.mark.parametrize("light", [
    'type = "ambient"\nintensity = 3\ncolor = [1, 0.5, 0.5]',
    'type = "point"\nposition = [0, 0, 3]',
    'type = "point"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\nexponent = 8',
    'type = "directional"\ndirection = [0, 0, -1]',
    'type = "spot"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\ncutoff = 20',
    'type = "area"\nposition = [0, 0, 3]\nu = [1, 0, 0]\nv = [0, 1, 0]\nsamples = 4',
    'type = "area"\nposition = [0, 0, 3]\nradius = 0.5\nsamples = 4',
])
def test_every_light_type_lights_the_sphere(tmp_path, capsys, light):
    img = render_npy(tmp_path, capsys, f"[[lights]]\n{light}\n" + SPHERE)
    assert img[12, 16, 0] > 0.2 and img[0, 0].sum() == 0


def test_light_direction_matters(tmp_path, capsys):
    def centre(light):
        return render_npy(tmp_path, capsys, f"[[lights]]\n{light}\n" + SPHERE)[12, 16, 0]
    iso = centre('type = "point"\nposition = [0, 0, 3]')
    assert centre('type = "point"\nposition = [0, 0, 3]\ndirection = [0, 0, 1]\nexponent = 2') < 1e-6
    assert 0 < centre('type = "point"\nposition = [0, 0, 3]\ndirection = [0, 1, -1]\nexponent = 2') < iso
    assert centre('type = "spot"\nposition = [0, 0, 3]\ndirection = [0, 0, 1]') == 0
    assert centre('type = "directional"\ndirection = [0, 0, 1]') == 0
    half = centre('type = "point"\nposition = [0, 0, 3]\nintensity = 0.5')
    assert centre('type = "point"\nposition = [0, 0, 3]\nintensity = 0.25') == pytest.approx(half / 2, rel=1e-5)
    near = centre('type = "point"\nposition = [0, 0, 3]\nattenuation = [0, 0, 1]')   # 1 / d^2, d = 2.5
    assert near == pytest.approx(iso / 2.5 ** 2, rel=3e-2)
    red = render_npy(tmp_path, capsys, '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\ncolor = [1, 0, 0]\n'
                     + SPHERE)[12, 16]
    assert red[0] > 0 and red[1] == red[2] == 0


def test_json_scene_renders_like_toml(tmp_path, capsys):
    toml = render_npy(tmp_path, capsys, '[[lights]]\ntype = "spot"\nposition = [0, 0, 3]\ndirection = [0, 0, -1]\n'
                      + SPHERE)
    doc = ('{"lights": [{"type": "spot", "position": [0, 0, 3], "direction": [0, 0, -1]}],'
           ' "objects": [{"primitive": "sphere", "segments": 12, "rings": 6}]}')
    assert np.array_equal(toml, render_npy(tmp_path, capsys, doc, name="scene.json"))


def test_bare_mesh_is_framed_and_flags_apply(tmp_path, capsys):
    mesh = write(tmp_path / "tri.obj", "v 10 10 5\nv 30 10 5\nv 10 30 5\nf 1 2 3\n")   # far from the origin
    for w, h in ((40, 10), (10, 40), (24, 24)):
        status, _, err = run(capsys, "render", mesh, "-o", tmp_path / "tri.npy", "--width", w, "--height", h,
                             "--shading", "flat")
        assert (status, err) == (0, "")
        img = np.load(tmp_path / "tri.npy")
        assert img.shape == (h, w, 3)
        covered = np.argwhere(img.sum(axis=2) > 0)
        lo, hi = covered.min(axis=0), covered.max(axis=0)
        assert np.all(lo > 0) and np.all(hi < [h - 1, w - 1])              # wholly in view ...
        assert np.all(np.abs((lo + hi) / 2 - [(h - 1) / 2, (w - 1) / 2]) <= 1.5)   # ... and centred
        assert np.max((hi - lo + 1) / [h, w]) >= 0.4                       # ... and not tiny


@pytest.mark.parametrize("name,text", [
    ("t.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    ("t.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
              "endloop\nendfacet\nendsolid t\n"),
    ("t.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
])
def test_other_mesh_formats(tmp_path, capsys, name, text):
    status, _, err = run(capsys, "render", write(tmp_path / name, text), "-o", tmp_path / "o.npy", *SMALL)
    assert (status, err) == (0, "")
    assert np.count_nonzero(np.load(tmp_path / "o.npy").sum(axis=2)) > 20


def test_aovs_are_written_beside_the_output(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE + "[objects.material]\nemission = [0.1, 0, 0]\n")
    status, _, err = run(capsys, "render", scene, "-o", tmp_path / "shot.png", *SMALL,
                         "--aov", "depth,normal,ambient,diffuse,specular,emission,shadow")
    assert (status, err) == (0, "")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["scene.toml", "shot.png"] + [f"shot.{a}.png" for a in AOVS])
    for a in AOVS:
        assert Image.open(tmp_path / f"shot.{a}.png").size == (32, 24)
    depth = np.asarray(Image.open(tmp_path / "shot.depth.png"))
    assert depth[12, 16, 0] == 255 and depth[0, 0, 0] == 0                  # near = white, empty = black
    emission = np.asarray(Image.open(tmp_path / "shot.emission.png"))
    assert emission[12, 16, 0] in (25, 26) and emission[12, 16, 1] == 0


def test_raw_aovs_in_npy(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE)
    assert run(capsys, "render", scene, "-o", tmp_path / "o.npy", *SMALL, "--aov", " depth , normal")[0] == 0
    depth, normal = np.load(tmp_path / "o.depth.npy"), np.load(tmp_path / "o.normal.npy")
    assert depth[12, 16] == pytest.approx(2.0, abs=0.05) and np.isinf(depth[0, 0])   # the sphere's front at z 0.5
    np.testing.assert_allclose(normal[12, 16], [0, 0, 1], atol=0.15)


def test_alpha_and_16_bits(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE)
    assert run(capsys, "render", scene, "-o", tmp_path / "a.png", *SMALL, "--alpha")[0] == 0
    rgba = np.asarray(Image.open(tmp_path / "a.png"))
    assert rgba.shape == (24, 32, 4) and rgba[12, 16, 3] == 255 and rgba[0, 0, 3] == 0
    assert run(capsys, "render", scene, "-o", tmp_path / "b.png", *SMALL, "--bits", "16")[0] == 0
    assert (tmp_path / "b.png").read_bytes()[24] == 16                     # IHDR bit depth


def test_existing_output_is_replaced_on_success(tmp_path, capsys):
    scene = write(tmp_path / "scene.toml", SPHERE)
    (tmp_path / "out.png").write_bytes(b"old")
    assert run(capsys, "render", scene, "-o", tmp_path / "out.png", *SMALL)[0] == 0
    assert Image.open(tmp_path / "out.png").size == (32, 24)


def test_warnings_are_one_line_and_the_render_goes_on(tmp_path, capsys):
    mesh = write(tmp_path / "tri.obj", "mtllib missing.mtl\n" + TRI_OBJ)
    status, _, err = run(capsys, "render", mesh, "-o", tmp_path / "o.png", *SMALL)
    assert status == 0 and (tmp_path / "o.png").exists()
    assert err.splitlines() == [f"warning: {mesh}: material file 'missing.mtl' not found: loaded without it"]
    status, _, err = run(capsys, "render", write(tmp_path / "empty.toml", ""), "-o", tmp_path / "e.png", *SMALL)
    assert status == 0 and err.startswith("warning: ") and "no objects" in err and len(err.splitlines()) == 1


# ---------------------------------------------------------------- bad input: one line, status 2, nothing written

BAD_SCENES = [
    # (file name, contents, extra flags, the expected line after "error: FILE: ")
    ("s.toml", "[render]\nwidht = 3\n", [], "render.widht: unknown key 'widht'; did you mean 'width'?"),
    ("s.toml", '[[lights]]\ntype = "ambient"\n[[lights]]\ntype = "spot"\ncutoff = 95\n', [],
     "lights[1].cutoff: must be in [0, 90] degrees, got 95.0"),
    ("s.toml", "[camera]\nnear = 0\n", [], "camera.near: must be > 0, got 0.0"),
    ("s.toml", "[camera]\nnear = 2\nfar = 1\n", [], "camera.far: must be greater than near (2.0), got 1.0"),
    ("s.toml", "[camera]\nup = [0, 0, 0]\n", [], "camera.up: must not be the zero vector"),
    ("s.toml", "[camera]\nfov_y = 190\n", [], "camera.fov_y: must be in (0, 180) degrees, got 190.0"),
    ("s.toml", '[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]\n', [],
     "lights[0].direction: must not be the zero vector"),
    ("s.toml", SPHERE + "[objects.material]\nshininess = -1\n", [],
     "objects[0].material.shininess: must be >= 0, got -1.0"),
    ("s.toml", SPHERE + "[objects.material]\ndiffuse = [1, -1, 1]\n", [],
     "objects[0].material.diffuse: must be >= 0, got [1.0, -1.0, 1.0]"),
    ("s.toml", '[[lights]]\ntype = "point"\ncolor = [1, -1, 1]\n', [],
     "lights[0].color: must be >= 0, got [1.0, -1.0, 1.0]"),
    ("s.toml", '[render]\nwidth = "big"\n', [], "render.width: expected an integer, got the string 'big'"),
    ("s.toml", "[render]\nwidth = 0\n", [], "render.width: must be a positive integer, got 0"),
    ("s.toml", "[render]\nwidth = 1000000\nheight = 1000000\n", [],
     "render.width: 1000000x1000000 is too large: its buffers would need 78231.1 GiB (at most 268435456 pixels)"),
    ("s.toml", "[render]\nwidth = \n", [], "line 2, column 9: invalid TOML: Invalid value"),
    ("s.json", '{"render": {"width": }}', [], "line 1, column 22: invalid JSON: Expecting value"),
    ("s.toml", '[[objects]]\nmesh = "gone.obj"\n', [], "objects[0].mesh: no such mesh file: {dir}/gone.obj"),
    ("s.toml", "[camera]\nposition = [0, nan, 1]\n", [], "camera.position[1]: expected a finite number, got nan"),
]


@pytest.fixture
def old_output(tmp_path):
    out = tmp_path / "out.png"
    out.write_bytes(b"precious")
    return out


def check_failed(tmp_path, before, out, status, err):
    assert status == 2
    line = one_error_line(err)
    assert out.read_bytes() == b"precious"
    assert sorted(tmp_path.iterdir()) == before                            # nothing else written
    return line


@pytest.mark.parametrize("name,text,flags,expected", BAD_SCENES, ids=lambda v: None)
def test_bad_scene_file(tmp_path, capsys, old_output, name, text, flags, expected):
    scene = write(tmp_path / name, text)
    before = sorted(tmp_path.iterdir())
    status, out, err = run(capsys, "render", scene, "-o", old_output, *SMALL[:0], *flags, "--aov", "depth")
    line = check_failed(tmp_path, before, old_output, status, err)
    assert line == f"error: {scene}: " + expected.format(dir=tmp_path)


@pytest.mark.parametrize("obj,expected", [
    ("", "empty file"),
    ("# nothing\n", "no faces in the file"),
    ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2: vertex 2 has a non-finite number"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "line 4: * 7 out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n", "line 4: * -9 out of range"),
])
def test_bad_mesh_file(tmp_path, capsys, old_output, obj, expected):
    mesh = write(tmp_path / "m.obj", obj)
    scene = write(tmp_path / "s.toml", '[[objects]]\nmesh = "m.obj"\n')
    before = sorted(tmp_path.iterdir())
    for source in (mesh, scene):                  # the mesh itself, and the mesh from a scene file
        status, _, err = run(capsys, "render", source, "-o", old_output)
        line = check_failed(tmp_path, before, old_output, status, err)
        head, _, tail = expected.partition(" * ")
        assert line.startswith(f"error: {mesh}: {head}") and tail in line, line


def test_bare_mesh_too_large_to_frame(tmp_path, capsys, old_output):
    mesh = write(tmp_path / "m.obj", "v 1e308 0 0\nv -1e308 0 0\nv 0 1 0\nf 1 2 3\n")
    before = sorted(tmp_path.iterdir())
    status, _, err = run(capsys, "render", mesh, "-o", old_output)
    line = check_failed(tmp_path, before, old_output, status, err)
    assert line.startswith(f"error: {mesh}: cannot be placed: its coordinates are too large")


def test_binary_garbage_mesh(tmp_path, capsys, old_output):
    mesh = tmp_path / "m.obj"
    mesh.write_bytes(b"v 0 0 0\n\xff\xfe\x00\x01garbage\n")
    before = sorted(tmp_path.iterdir())
    status, _, err = run(capsys, "render", mesh, "-o", old_output)
    assert check_failed(tmp_path, before, old_output, status, err).startswith(f"error: {mesh}: line 2: ")


@pytest.mark.parametrize("make,argv,expected", [
    (None, ["{d}/missing.toml", "-o", "{out}"], "error: {d}/missing.toml: no such file"),
    (None, ["{d}/missing.obj", "-o", "{out}"], "error: {d}/missing.obj: no such file"),
    ("dir.toml/", ["{d}/dir.toml", "-o", "{out}"], "error: {d}/dir.toml: is a directory, not a scene file"),
    ("x.txt", ["{d}/x.txt", "-o", "{out}"], "error: {d}/x.txt: unknown file type '.txt': expected a scene"),
    ("s.toml", ["{d}/s.toml", "-o", "{d}/s.toml"], "error: {d}/s.toml: refusing to overwrite the input file"),
    ("m.obj", ["{d}/m.obj", "-o", "{d}/m.obj"], "error: {d}/m.obj: refusing to overwrite the input file"),
    ("s.toml", ["{d}/s.toml", "-o", "{d}/out.jpg"], "error: {d}/out.jpg: unknown image format '.jpg'; use one of"),
    ("s.toml", ["{d}/s.toml", "-o", "{d}/no/such/dir/o.png"],
     "error: {d}/no/such/dir/o.png: the output folder '{d}/no/such/dir' does not exist"),
    ("s.toml", ["{d}/s.toml", "-o", "{d}/sub.png"], "error: {d}/sub.png: is a directory, not an image file"),
    ("s.toml", ["{d}/s.toml", "-o", "{out}", "--aov", "depth,colour"], "error: --aov: unknown AOV 'colour'; choose"),
    ("s.toml", ["{d}/s.toml", "-o", "{out}", "--width", "100000", "--height", "100000"],
     "error: --width: 100000x100000 is too large"),
    ("s.toml", ["{d}/s.toml", "-o", "{out}", "--height", "100000000"], "error: --height: 640x100000000 is too large"),
    ("m.obj", ["{d}/m.obj", "-o", "{out}", "--width", "300000", "--height", "300000"], "error: --width: "),
])
def test_bad_paths_and_flags(tmp_path, capsys, old_output, make, argv, expected):
    if make == "dir.toml/":
        (tmp_path / "dir.toml").mkdir()
    elif make == "m.obj":
        write(tmp_path / "m.obj", TRI_OBJ)
    elif make:
        write(tmp_path / make, SPHERE)
    (tmp_path / "sub.png").mkdir()
    before = sorted(tmp_path.iterdir())
    status, _, err = run(capsys, "render", *[a.format(d=tmp_path, out=old_output) for a in argv])
    line = check_failed(tmp_path, before, old_output, status, err)
    assert line.startswith(expected.format(d=tmp_path)), line
    if make in ("s.toml", "m.obj"):
        assert (tmp_path / make).read_text() == (SPHERE if make == "s.toml" else TRI_OBJ)   # input untouched


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs a non-root POSIX user")
def test_unwritable_output_folder(tmp_path, capsys):
    scene = write(tmp_path / "s.toml", SPHERE)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        status, _, err = run(capsys, "render", scene, "-o", locked / "o.png", *SMALL)
    finally:
        locked.chmod(0o700)
    assert status == 2 and one_error_line(err).startswith("error: ")


# ---------------------------------------------------------------- a real process

def _python_m(*argv, cwd):
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    return subprocess.run([sys.executable, "-m", "ombrage", *map(str, argv)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


def test_subprocess_bad_input_exits_2_without_traceback(tmp_path):
    write(tmp_path / "s.toml", '[[lights]]\ntype = "spot"\ncutoff = 120\n' + SPHERE)
    (tmp_path / "out.png").write_bytes(b"precious")
    done = _python_m("render", "s.toml", "-o", "out.png", cwd=tmp_path)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "error: s.toml: lights[0].cutoff: must be in [0, 90] degrees, got 120.0\n"
    assert (tmp_path / "out.png").read_bytes() == b"precious"


def test_subprocess_success_and_version(tmp_path):
    write(tmp_path / "s.toml", SPHERE)
    done = _python_m("render", "s.toml", "-o", "out.png", *SMALL, cwd=tmp_path)
    assert (done.returncode, done.stderr) == (0, "")
    assert Image.open(tmp_path / "out.png").size == (32, 24)
    done = _python_m("--version", cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == f"ombrage {__version__}"


def test_os_errors_while_writing_are_one_line(tmp_path, capsys, monkeypatch):
    """Whatever the OS refuses (permissions, a full disk) ends as one line naming the output."""
    import ombrage.io.images as images

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(tmp_path / ".o.png.x.part"))
    monkeypatch.setattr(images.tempfile, "mkstemp", refuse)
    scene = write(tmp_path / "s.toml", SPHERE)
    status, _, err = run(capsys, "render", scene, "-o", tmp_path / "o.png", *SMALL)
    assert status == 2 and one_error_line(err) == f"error: {tmp_path / 'o.png'}: cannot write: Permission denied"
    assert not (tmp_path / "o.png").exists()
