"""Tests of ombrage.animation: interpolation (exact values), the orbit, the [animation]
table's validation (one message naming the key), and frame k = the still scene at k,
rendered by ``ombrage render``, byte for byte."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ombrage import animation as A
from ombrage import keys
from ombrage.cli import main
from ombrage.errors import SceneError
from ombrage.io.scene_file import load_scene
from ombrage.io.scene_writer import write_scene

ROOT = Path(__file__).resolve().parents[1]
SPOT = ROOT / "examples" / "meshes" / "spot.obj"

BASE = """
[render]
width = 48
height = 36

[camera]
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
fov_y = 30.0

[[lights]]
type = "ambient"
intensity = 0.2

[[lights]]
type = "point"
position = [2.0, 2.0, 3.0]

[[lights]]
type = "directional"
direction = [1.0, 0.0, -1.0]
intensity = 0.0

[[objects]]
primitive = "sphere"
radius = 0.5
segments = 12
rings = 6
[objects.material]
diffuse = [0.6, 0.5, 0.4]
specular = 0.5
shininess = 10.0
"""


def scene_file(tmp_path, animation: str, base: str = BASE, name: str = "anim.toml") -> Path:
    path = tmp_path / name
    path.write_text(base + "\n" + animation, encoding="utf-8")
    return path


def load(tmp_path, animation: str, base: str = BASE) -> A.Animation:
    return A.load(scene_file(tmp_path, animation, base))


def track(key, frames, values, interpolation=None, count=11) -> str:
    text = f"[animation]\nframes = {count}\n\n[[animation.tracks]]\nkey = {key!r}\nframes = {frames}\nvalues = {values}\n"
    return text + (f"interpolation = {interpolation!r}\n" if interpolation else "")


# ---------------------------------------------------------------- interpolation

@pytest.mark.parametrize("interpolation,expected", [
    ("linear", [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]),
    ("step", [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 10]),
    ("smooth", [10 * t * t * (3 - 2 * t) for t in np.arange(11) / 10]),
])
def test_interpolations_give_the_formula(tmp_path, interpolation, expected):
    anim = load(tmp_path, track("objects[0].material.shininess", [0, 10], [0.0, 10.0], interpolation))
    got = [dict(anim.changes_at(k))["objects[0].material.shininess"] for k in range(11)]
    assert got == pytest.approx(expected, abs=1e-12)
    assert got[0] == 0.0 and got[10] == 10.0                       # exactly the key values at the key frames
    assert [anim.scene_at(k).objects[0].material.shininess for k in range(11)] == got


def test_smooth_has_zero_slope_at_the_key_frames():
    near = A.interpolate((0, 1000), (0.0, 1.0), 1, "smooth")
    assert near < 1e-5                                                 # linear: 1e-3
    assert A.interpolate((0, 1000), (0.0, 1.0), 500, "smooth") == pytest.approx(0.5)


def test_before_the_first_and_after_the_last_key_frame_the_value_holds(tmp_path):
    anim = load(tmp_path, track("lights[1].intensity", [3, 5, 8], [1.0, 3.0, 2.0]))
    got = [dict(anim.changes_at(k))["lights[1].intensity"] for k in range(11)]
    assert got == pytest.approx([1.0, 1.0, 1.0, 1.0, 2.0, 3.0, 3.0 - 1 / 3, 3.0 - 2 / 3, 2.0, 2.0, 2.0], abs=1e-15)
    assert got[:4] == [1.0] * 4 and got[5] == 3.0 and got[8:] == [2.0] * 3


def test_vectors_are_interpolated_component_by_component(tmp_path):
    anim = load(tmp_path, track("lights[1].position", [0, 4], [[0.0, 0.0, 4.0], [4.0, -8.0, 4.0]]))
    assert anim.scene_at(1).lights[1].position == (1.0, -2.0, 4.0)
    assert anim.scene_at(3).lights[1].position == (3.0, -6.0, 4.0)
    anim = load(tmp_path, track("lights[1].position[0]", [0, 4], [0.0, 4.0]))       # one component
    assert anim.scene_at(2).lights[1].position == (2.0, 2.0, 3.0)


def test_integer_keys_take_the_nearest_integer(tmp_path):
    anim = load(tmp_path, track("objects[0].segments", [0, 4], [8, 10]))
    assert [dict(anim.changes_at(k))["objects[0].segments"] for k in range(5)] == [8, 9, 9, 10, 10]  # 8.5 -> 9
    assert len(anim.scene_at(4).objects[0].mesh.faces) > len(anim.scene_at(0).objects[0].mesh.faces)
    anim = load(tmp_path, track("render.width", [0, 10], [40, 60]))
    assert [anim.scene_at(k).render.width for k in (0, 5, 10)] == [40, 50, 60]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=5), st.integers(0, 60),
       st.sampled_from(A.INTERPOLATIONS))
def test_a_value_never_leaves_its_key_values(values, k, interpolation):
    frames = tuple(range(0, 15 * len(values), 15))
    value = A.interpolate(frames, tuple(values), k, interpolation)
    i = min(max(0, k // 15), len(values) - 1)
    j = min(i + 1, len(values) - 1)
    assert min(values[i], values[j]) <= value <= max(values[i], values[j])
    if k in frames:
        assert value == values[frames.index(k)]


def test_the_animation_does_not_change_its_scene(tmp_path):
    anim = load(tmp_path, track("objects[0].material.shininess", [0, 10], [1.0, 100.0]))
    before = keys.get_value(anim.scene, "objects[0].material.shininess")
    anim.scene_at(5)
    assert keys.get_value(anim.scene, "objects[0].material.shininess") == before == 10.0


def test_frames_iterator_and_rendered_frames(tmp_path):
    anim = load(tmp_path, track("lights[1].intensity", [0, 10], [0.0, 1.0]))
    assert [k for k, _ in anim.scenes()] == list(range(11))
    assert [k for k, _ in anim.scenes(3, 6)] == [3, 4, 5]
    frames = dict(A.render_frames(anim, 0, 11, width=16, height=12))
    assert frames[0].color[..., :3].sum() < frames[10].color[..., :3].sum()
    with pytest.raises(SceneError, match="no frame 11"):
        anim.scene_at(11)


def test_a_file_without_animation_is_one_frame(tmp_path):
    anim = A.load(scene_file(tmp_path, ""))
    assert anim.frames == 1 and anim.changes_at(0) == []


# ---------------------------------------------------------------- orbit

def test_orbit_turns_the_camera_about_its_up_vector(tmp_path):
    anim = load(tmp_path, "[animation]\nframes = 4\n[animation.orbit]\ndegrees = 360.0\n")
    assert anim.changes_at(0) == []                                       # frame 0 is the still scene
    positions = [np.array(anim.scene_at(k).camera.position) for k in range(4)]
    expected = [(0, 0, 3), (3, 0, 0), (0, 0, -3), (-3, 0, 0)]           # right-hand rule about +Y
    for got, want in zip(positions, expected):
        assert got == pytest.approx(want, abs=1e-12)
        assert np.linalg.norm(got) == pytest.approx(3.0, rel=1e-15)
    assert anim.scene_at(2).camera.up == (0.0, 1.0, 0.0) and anim.scene_at(2).camera.target == (0.0, 0.0, 0.0)


def test_orbit_turns_the_tracked_camera(tmp_path):
    text = track("camera.target", [0, 3], [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]], count=4)
    anim = load(tmp_path, text + "[animation.orbit]\ndegrees = 90.0\n")
    cam = anim.scene_at(3).camera                                       # 67.5 degrees about the moved target
    assert cam.target == (0.0, 1.0, 0.0)
    offset = np.array(cam.position) - np.array(cam.target)
    assert offset == pytest.approx([3 * math.sin(math.radians(67.5)), -1.0, 3 * math.cos(math.radians(67.5))])


# ---------------------------------------------------------------- the table's validation

BAD = [
    ("[animation]\nfram = 3\n", "animation.fram: unknown key 'fram'; did you mean 'frames'?"),
    ("[animation]\nfps = 3\n", "animation: missing key 'frames'"),
    ("[animation]\nframes = 0\n", "animation.frames: must be an integer in [1, 1000000], got 0"),
    ("[animation]\nframes = 'ten'\n", "animation.frames: expected an integer, got the string 'ten'"),
    ("[animation]\nframes = 2\nfps = -1\n", "animation.fps: must be > 0 and at most 1000, got -1"),
    ("[animation]\nframes = 2\ntracks = 3\n", "animation.tracks: expected an array of tables, got the number 3"),
    ("[animation]\nframes = 2\ntracks = [1]\n", "animation.tracks[0]: expected a table, got the number 1"),
    ("animation = 3\n", "animation: expected a table, got the number 3"),
    (track("lights[5].position", [0], [[1, 2, 3]]), "animation.tracks[0].key: 'lights[5].position': no such light"),
    (track("objects[0].material.shine", [0], [1]),
     "animation.tracks[0].key: 'objects[0].material.shine': unknown key 'shine'; did you mean 'shininess'?"),
    (track("lights[1]..x", [0], [1]), "animation.tracks[0].key: 'lights[1]..x': not a key path"),
    (track("render.shading", [0], [1]),
     "animation.tracks[0].key: 'render.shading' holds the string 'phong': tracks animate numbers and vectors only"),
    (track("render.cull_backfaces", [0], [1]), "holds a boolean: tracks animate numbers and vectors only"),
    (track("lights[1].intensity", [0, 11], [1, 2]),
     "animation.tracks[0].frames[1]: 11 is not a frame of the animation (frames = 11: 0 to 10)"),
    (track("lights[1].intensity", [-1, 2], [1, 2]), "animation.tracks[0].frames[0]: -1 is not a frame"),
    (track("lights[1].intensity", [4, 4], [1, 2]),
     "animation.tracks[0].frames[1]: key frames must increase: 4 comes after 4"),
    (track("lights[1].intensity", [0, 1.5], [1, 2]), "animation.tracks[0].frames[1]: expected an integer, got the number 1.5"),
    (track("lights[1].intensity", [], []), "animation.tracks[0].frames: must list at least one key frame"),
    (track("lights[1].intensity", [0, 5], [1]), "animation.tracks[0].values: expected one value per key frame (2), got 1"),
    (track("lights[1].intensity", [0, 5], [1, [1, 2, 3]]),
     "animation.tracks[0].values[1]: expected a number like values[0], got a vector of 3"),
    (track("lights[1].intensity", [0, 5], [1, "x"]), "animation.tracks[0].values[1]: expected a number, got the string 'x'"),
    (track("lights[1].intensity", [0, 5], [1, -2]), "animation.tracks[0].values[1]: lights[1].intensity: must be >= 0"),
    (track("lights[1].position", [0, 5], [[1, 2, 3], [1, 2]]),
     "animation.tracks[0].values[1]: expected a vector of 3 like values[0], got a vector of 2"),
    (track("lights[1].position", [0, 5], [[1, 2, 3], [1, 2, 3e300]]),
     "animation.tracks[0].values[1]: lights[1].position"),
    (track("objects[0].segments", [0, 5], [8, 8.5]),
     "animation.tracks[0].values[1]: expected an integer, got the number 8.5"),
    (track("objects[0].segments", [0, 5], [8, 2000]), "animation.tracks[0].values[1]: objects[0].segments: must be an integer in [3, 1024]"),
    (track("lights[1].intensity", [0, 5], [1, 2], "linaer"),
     "animation.tracks[0].interpolation: must be one of 'linear', 'step', 'smooth', got 'linaer'; did you mean 'linear'?"),
    (track("lights[1].intensity", [0], [1]).replace("values", "valeurs"),
     "animation.tracks[0].valeurs: unknown key 'valeurs'; did you mean 'values'?"),
    ("[animation]\nframes = 2\n[[animation.tracks]]\nkey = 'camera.fov_y'\n",
     "animation.tracks[0]: missing key 'frames': a track needs key, frames and values"),
    ("[animation]\nframes = 2\n[animation.orbit]\ndegree = 3\n",
     "animation.orbit.degree: unknown key 'degree'; did you mean 'degrees'?"),
    ("[animation]\nframes = 2\n[animation.orbit]\ndegrees = 'x'\n",
     "animation.orbit.degrees: expected a number, got the string 'x'"),
    (track("camera.position", [0], [[0, 0, 3]]) + "[[animation.tracks]]\nkey = 'camera.position[0]'\nframes = [0]\n"
     "values = [1]\n", "animation.tracks[1].key: 'camera.position[0]' is already animated by animation.tracks[0] "
                       "('camera.position'): one track per key"),
]


@pytest.mark.parametrize("text,expected", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_animation_tables_name_the_key(tmp_path, capsys, text, expected):
    top = text.startswith("animation =")                                # a top-level key goes first
    path = scene_file(tmp_path, "", text + BASE) if top else scene_file(tmp_path, text)
    with pytest.raises(SceneError) as caught:
        A.load(path)
    assert caught.value.line().startswith(f"{path}: ")
    assert expected in caught.value.line(), caught.value.line()
    # and so does `ombrage render` of the file (every key of a scene file is checked), one line, status 2
    out = tmp_path / "still.png"
    status = main(["render", str(path), "-o", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and expected in err and not out.exists()


def test_a_frame_that_cannot_be_made_names_its_frame(tmp_path):
    # the key values are valid, the value between them is not: a directional light of no direction
    anim = load(tmp_path, track("lights[2].direction", [0, 10], [[1.0, 0.0, -1.0], [-1.0, 0.0, 1.0]]))
    anim.scene_at(4)
    with pytest.raises(SceneError) as caught:
        anim.scene_at(5)
    assert caught.value.where.startswith("frame 5: lights[2].direction"), caught.value.line()
    assert caught.value.file == anim.source


def test_render_of_an_animated_file_renders_its_still_scene(tmp_path, capsys):
    animated = scene_file(tmp_path, track("objects[0].material.shininess", [0, 10], [1.0, 100.0]))
    still = scene_file(tmp_path, "", name="still.toml")
    for path in (animated, still):
        assert main(["render", str(path), "-o", str(tmp_path / f"{path.stem}.png")]) == 0
    assert (tmp_path / "anim.png").read_bytes() == (tmp_path / "still.png").read_bytes()


# ---------------------------------------------------------------- frame k = the still scene at k

RICH = f"""
[render]
width = 64
height = 48
shading = "gouraud"

[camera]
position = [0.0, 0.4, 3.0]
target = [0.0, 0.0, 0.0]
fov_y = 35.0

[[lights]]
type = "ambient"
intensity = 0.2

[[lights]]
type = "spot"
position = [1.5, 2.0, 2.0]
direction = [-1.5, -2.0, -2.0]
cutoff = 40.0

[[objects]]
mesh = "{SPOT.as_posix()}"
fit = true
translate = [-0.4, 0.0, 0.0]

[[objects]]
primitive = "torus"
translate = [0.5, 0.0, 0.0]
scale = 0.3
[objects.material]
diffuse = [0.3, 0.6, 0.9]
opacity = 0.7

[animation]
frames = 6

[[animation.tracks]]
key = "objects[0].rotate[1]"
frames = [0, 5]
values = [0.0, 150.0]
interpolation = "smooth"

[[animation.tracks]]
key = "objects[1].material.opacity"
frames = [0, 2, 5]
values = [0.2, 1.0, 0.5]
interpolation = "step"

[[animation.tracks]]
key = "lights[1].cutoff"
frames = [0, 5]
values = [15.0, 45.0]

[[animation.tracks]]
key = "objects[1].segments"
frames = [0, 5]
values = [6, 24]

[[animation.tracks]]
key = "camera.fov_y"
frames = [1, 4]
values = [35.0, 28.0]

[animation.orbit]
degrees = 120.0
"""


def test_frame_k_is_the_still_scene_at_k_rendered_by_ombrage_render(tmp_path, capsys):
    """Each frame written by `ombrage animate` has the bytes `ombrage render` writes for
    that frame's still scene, written as a scene file (ombrage.io.scene_writer)."""
    path = tmp_path / "rich.toml"
    path.write_text(RICH, encoding="utf-8")
    assert main(["animate", str(path), "-o", str(tmp_path / "frames") + "/"]) == 0
    anim = A.load(path)
    images = set()
    for k in range(anim.frames):
        still = write_scene(anim.scene_at(k), tmp_path / f"still_{k}.toml")
        assert "[animation]" not in still.read_text()
        assert main(["render", str(still), "-o", str(tmp_path / f"still_{k}.png")]) == 0
        frame = (tmp_path / "frames" / f"{k:04d}.png").read_bytes()
        assert frame == (tmp_path / f"still_{k}.png").read_bytes(), k
        images.add(frame)
    assert len(images) == anim.frames                                 # every frame differs: the test can fail
    assert capsys.readouterr().err == ""


def test_the_still_scene_is_the_file_without_its_animation(tmp_path):
    path = tmp_path / "rich.toml"
    path.write_text(RICH, encoding="utf-8")
    anim = A.load(path)
    scene = load_scene(path)
    assert keys.get_value(scene, "objects[1].segments") == keys.get_value(anim.scene, "objects[1].segments")
    assert anim.frames == 6 and anim.fps == 30.0 and anim.orbit == A.Orbit(120.0) and len(anim.tracks) == 5
