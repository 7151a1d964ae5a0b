"""Tests of ombrage.io.scene_file: every key of the schema, TOML and JSON, and every bad input."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage import transforms  # noqa: E402
from ombrage.camera import Camera  # noqa: E402
from ombrage.errors import MeshError, SceneError  # noqa: E402
from ombrage.io.scene_file import load_scene  # noqa: E402
from ombrage.lights import AmbientLight, AreaLight, DirectionalLight, PointLight, SpotLight  # noqa: E402
from ombrage.material import Material  # noqa: E402
from ombrage.primitives import PRIMITIVES  # noqa: E402
from ombrage.scene import RenderSettings, Scene  # noqa: E402

SPHERE = '[[objects]]\nprimitive = "sphere"\nsegments = 8\nrings = 4\n'
TRI_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
TWO_PART_OBJ = ("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 2 1 0\n"
                "usemtl red\nf 1 2 3\nusemtl blue\nf 4 5 6\n")
MTL = "newmtl red\nKd 1 0 0\nKs 0.1 0.2 0.3\nNs 10\nnewmtl blue\nKd 0 0 1\n"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def load(tmp_path, text: str, name: str = "scene.toml") -> Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # a valid scene with objects gives no warning
        return load_scene(write(tmp_path / name, text))


def error(tmp_path, text: str, name: str = "scene.toml", kind=SceneError):
    path = write(tmp_path / name, text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(kind) as info:
            load_scene(path)
    return path, info.value


# ---------------------------------------------------------------- defaults and every key

def test_empty_file_gives_every_default_and_warns(tmp_path):
    with pytest.warns(UserWarning, match="no objects"):
        scene = load_scene(write(tmp_path / "empty.toml", ""))
    assert scene.render == RenderSettings()
    assert scene.camera == Camera()
    assert scene.lights == Scene.default_lights()
    assert scene.objects == []
    assert scene.source == str(tmp_path / "empty.toml")


def test_render_table_every_key(tmp_path):
    scene = load(tmp_path, """
[render]
width = 33
height = 21
shading = "gouraud"
reflection = "lambert"
background = [0.1, 0.2, 0.3]
encoding = "srgb"
cull_backfaces = true
two_sided = true
perspective_correct = false
threads = 2
""" + SPHERE)
    assert scene.render == RenderSettings(33, 21, "gouraud", "lambert", (0.1, 0.2, 0.3), "srgb",
                                          True, True, False, 2)


@pytest.mark.parametrize("key,value", [("shading", "flat"), ("shading", "phong"), ("reflection", "phong"),
                                       ("reflection", "blinn-phong"), ("encoding", "linear")])
def test_render_choices(tmp_path, key, value):
    assert getattr(load(tmp_path, f'[render]\n{key} = "{value}"\n' + SPHERE).render, key) == value


def test_camera_table_every_key(tmp_path):
    scene = load(tmp_path, """
[camera]
projection = "orthographic"
position = [1, 2, 3]
target = [0, 0.5, 0]
up = [0, 0, 1]
fov_y = 30
height = 4.5
near = 0.5
far = 50
""" + SPHERE)
    cam = scene.camera
    assert cam == Camera((1.0, 2.0, 3.0), (0.0, 0.5, 0.0), (0.0, 0.0, 1.0), "orthographic", 30.0, 4.5, 0.5, 50.0)
    assert cam.is_orthographic
    assert isinstance(cam.fov_y, float) and isinstance(cam.near, float)
    # the orthographic matrix: height 4.5 seen vertically
    np.testing.assert_allclose(cam.clip_from_view(1.0)[1, 1], 2 / 4.5)


def test_camera_perspective_is_the_default(tmp_path):
    cam = load(tmp_path, "[camera]\nfov_y = 60\n" + SPHERE).camera
    assert not cam.is_orthographic
    np.testing.assert_allclose(cam.clip_from_view(1.0)[1, 1], 1 / np.tan(np.radians(30)))


def test_every_light_type_and_key(tmp_path):
    scene = load(tmp_path, """
[[lights]]
type = "ambient"
color = [0.5, 0.6, 0.7]
intensity = 0.2

[[lights]]
type = "point"
position = [1, 2, 3]
attenuation = [1, 0.1, 0.01]
color = [1, 0.9, 0.8]
intensity = 2

[[lights]]
type = "point"
position = [0, 1, 0]
direction = [0, -1, 0]
exponent = 4

[[lights]]
type = "directional"
direction = [0, 0, -1]
intensity = 0.5

[[lights]]
type = "spot"
position = [0, 3, 0]
direction = [0, -1, 0]
cutoff = 25
exponent = 2
attenuation = [1, 0, 0.5]

[[lights]]
type = "area"
position = [0, 2, 1]
u = [1, 0, 0]
v = [0, 0, 2]
samples = 4
attenuation = [1, 0, 0]

[[lights]]
type = "area"
position = [0, 2, 0]
radius = 0.25
samples = 9
""" + SPHERE)
    L = scene.lights
    assert [type(x) for x in L] == [AmbientLight, PointLight, PointLight, DirectionalLight, SpotLight,
                                    AreaLight, AreaLight]
    assert L[0] == AmbientLight(color=(0.5, 0.6, 0.7), intensity=0.2)
    assert L[1] == PointLight(color=(1.0, 0.9, 0.8), intensity=2.0, position=(1.0, 2.0, 3.0),
                              attenuation=(1.0, 0.1, 0.01))
    assert L[1].direction is None and L[1].exponent == 0.0               # isotropic
    assert L[2].direction == (0.0, -1.0, 0.0) and L[2].exponent == 4.0   # anisotropic
    assert L[3] == DirectionalLight(intensity=0.5, direction=(0.0, 0.0, -1.0))
    assert L[4] == SpotLight(position=(0.0, 3.0, 0.0), direction=(0.0, -1.0, 0.0), cutoff=25.0, exponent=2.0,
                             attenuation=(1.0, 0.0, 0.5))
    assert L[5] == AreaLight(position=(0.0, 2.0, 1.0), u=(1.0, 0.0, 0.0), v=(0.0, 0.0, 2.0), samples=4)
    assert L[5].radius is None
    assert L[6].radius == 0.25 and L[6].samples == 9


def test_light_behaviour_follows_the_keys(tmp_path):
    """What each light key means, through the lights' own illuminate()/emitters()."""
    L = load(tmp_path, """
[[lights]]
type = "point"
position = [0, 1, 0]
direction = [0, -1, 0]
exponent = 4
[[lights]]
type = "spot"
position = [0, 1, 0]
direction = [0, -1, 0]
cutoff = 30
exponent = 0
[[lights]]
type = "area"
position = [0, 2, 0]
u = [2, 0, 0]
v = [0, 0, 4]
samples = 16
[[lights]]
type = "area"
position = [0, 2, 0]
radius = 0.5
samples = 8
""" + SPHERE).lights
    p = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])             # below the light, and 90 degrees off axis
    _, r = L[0].illuminate(p)
    assert r[0, 0] > 0.99 and r[1, 0] < 1e-9
    inside, outside = np.array([[0.0, 0.0, 0.5]]), np.array([[0.0, 0.0, 1.0]])  # 26.6 and 45 degrees off
    assert L[1].illuminate(inside)[1][0, 0] > 0 and L[1].illuminate(outside)[1][0, 0] == 0
    rect = np.array([e[1] for e in L[2].emitters()])
    assert len(rect) == 16 and np.allclose(rect[:, 1], 2.0)
    assert np.all(np.abs(rect[:, 0]) <= 1.0) and np.all(np.abs(rect[:, 2]) <= 2.0)
    ball = np.array([e[1] for e in L[3].emitters()])
    assert len(ball) == 8
    np.testing.assert_allclose(np.linalg.norm(ball - [0, 2, 0], axis=1), 0.5)


def test_no_lights_key_gives_default_lights_and_empty_list_gives_none(tmp_path):
    assert load(tmp_path, SPHERE).lights == Scene.default_lights()
    assert load(tmp_path, "lights = []\n" + SPHERE).lights == []


@pytest.mark.parametrize("name,params", [
    ("sphere", {"radius": 0.25, "segments": 6, "rings": 3}),
    ("icosphere", {"radius": 2.0, "subdivisions": 0}),
    ("icosphere", {"subdivisions": 1}),
    ("plane", {"size": 3.0, "divisions": 2}),
    ("cube", {"size": 2.0}),
    ("cylinder", {"radius": 0.2, "height": 3.0, "segments": 5}),
    ("torus", {"major": 0.5, "minor": 0.1, "segments": 6, "rings": 4}),
])
def test_every_primitive_and_its_parameters(tmp_path, name, params):
    body = "".join(f"{k} = {v}\n" for k, v in params.items())
    obj = load(tmp_path, f'[[objects]]\nprimitive = "{name}"\n{body}').objects[0]
    expected = PRIMITIVES[name](**params)
    np.testing.assert_array_equal(obj.mesh.faces, expected.faces)
    np.testing.assert_allclose(obj.mesh.positions, expected.positions)


def test_primitive_defaults(tmp_path):
    obj = load(tmp_path, '[[objects]]\nprimitive = "cube"\n').objects[0]
    assert obj.material == Material()
    assert (obj.translate, obj.rotate, obj.scale, obj.fit) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, False)
    np.testing.assert_array_equal(obj.mesh.bounds(), [[-0.5] * 3, [0.5] * 3])


def test_object_placement_keys(tmp_path):
    obj = load(tmp_path, """
[[objects]]
primitive = "cube"
size = 4
name = "box"
fit = true
scale = [1, 2, 3]
rotate = [0, 90, 0]
translate = [5, 6, 7]
""").objects[0]
    assert obj.name == "box" and obj.fit is True
    assert obj.scale == (1.0, 2.0, 3.0) and obj.rotate == (0.0, 90.0, 0.0) and obj.translate == (5.0, 6.0, 7.0)
    m = obj.world_from_object()
    # fit: the cube of side 4 becomes side 1; then scale, then 90 degrees about Y (x -> -z), then translate
    corner = transforms.transform_points(m, np.array([[2.0, 2.0, 2.0]]))[0]
    np.testing.assert_allclose(corner, [5 + 1.5, 6 + 1.0, 7 - 0.5], atol=1e-12)


def test_scale_may_be_one_number(tmp_path):
    obj = load(tmp_path, '[[objects]]\nprimitive = "cube"\nscale = 2\n').objects[0]
    assert obj.scale == 2.0
    np.testing.assert_allclose(obj.world_from_object()[:3, :3], 2 * np.eye(3))


def test_rotate_order_is_x_then_y_then_z(tmp_path):
    obj = load(tmp_path, '[[objects]]\nprimitive = "cube"\nrotate = [90, 90, 0]\n').objects[0]
    # X by 90: +y -> +z; then Y by 90: +z -> +x
    p = transforms.transform_points(obj.world_from_object(), np.array([[0.0, 1.0, 0.0]]))[0]
    np.testing.assert_allclose(p, [1, 0, 0], atol=1e-12)


def test_material_every_key_and_grey_numbers(tmp_path):
    mat = load(tmp_path, """
[[objects]]
primitive = "cube"
[objects.material]
ambient = 0.2
diffuse = [0.1, 0.2, 0.3]
specular = [0.4, 0.5, 0.6]
emission = [2, 0, 0]
shininess = 7
opacity = 0.5
""").objects[0].material
    assert mat == Material((0.2, 0.2, 0.2), (0.1, 0.2, 0.3), (0.4, 0.5, 0.6), 7.0, (2.0, 0.0, 0.0), 0.5)


def test_mesh_file_relative_to_the_scene_and_its_mtl(tmp_path):
    (tmp_path / "models").mkdir()
    write(tmp_path / "models" / "two.obj", TWO_PART_OBJ)
    write(tmp_path / "models" / "m.mtl", MTL)
    scene = load(tmp_path, """
[[objects]]
mesh = "models/two.obj"
[objects.material]
specular = [0, 0, 0]
""")
    red, blue = scene.objects
    assert red.material.diffuse == [1.0, 0.0, 0.0] and blue.material.diffuse == [0.0, 0.0, 1.0]  # from the MTL
    assert red.material.shininess == 10.0
    assert red.material.specular == blue.material.specular == (0.0, 0.0, 0.0)                 # overridden
    assert red.material.ambient == Material().ambient                                         # default


def test_mesh_file_parts_are_fitted_together(tmp_path):
    write(tmp_path / "two.obj", TWO_PART_OBJ)
    write(tmp_path / "m.mtl", MTL)
    scene = load(tmp_path, '[[objects]]\nmesh = "two.obj"\nfit = true\ntranslate = [0, 0, 1]\n')
    world = np.concatenate([transforms.transform_points(o.world_from_object(), o.mesh.positions)
                            for o in scene.objects])
    np.testing.assert_allclose(world.min(axis=0), [-0.5, -1 / 6, 1.0], atol=1e-12)
    np.testing.assert_allclose(world.max(axis=0), [0.5, 1 / 6, 1.0], atol=1e-12)


def test_absolute_mesh_path_and_shared_file(tmp_path):
    mesh = write(tmp_path / "tri.obj", TRI_OBJ)
    sub = tmp_path / "sub"
    sub.mkdir()
    scene = load(sub, f'[[objects]]\nmesh = "{mesh.as_posix()}"\n[[objects]]\nmesh = "../tri.obj"\nscale = 2\n')
    assert len(scene.objects) == 2 and scene.objects[1].scale == 2.0
    np.testing.assert_array_equal(scene.objects[0].mesh.positions, scene.objects[1].mesh.positions)


def test_json_same_schema_same_scene(tmp_path):
    toml = """
[render]
width = 40
height = 30
encoding = "srgb"
[camera]
projection = "orthographic"
height = 3
[[lights]]
type = "spot"
cutoff = 10
[[objects]]
primitive = "sphere"
segments = 8
rings = 4
translate = [0, 1, 0]
[objects.material]
diffuse = 0.5
"""
    doc = {"render": {"width": 40, "height": 30, "encoding": "srgb"},
           "camera": {"projection": "orthographic", "height": 3},
           "lights": [{"type": "spot", "cutoff": 10}],
           "objects": [{"primitive": "sphere", "segments": 8, "rings": 4, "translate": [0, 1, 0],
                        "material": {"diffuse": 0.5}}]}
    a = load(tmp_path, toml)
    b = load(tmp_path, json.dumps(doc, indent=2), "scene.json")
    assert (a.render, a.camera, a.lights) == (b.render, b.camera, b.lights)
    assert a.objects[0].material == b.objects[0].material and a.objects[0].translate == b.objects[0].translate
    np.testing.assert_array_equal(a.objects[0].mesh.faces, b.objects[0].mesh.faces)


def test_utf8_bom_and_comments_are_fine(tmp_path):
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf# a comment\n[render]\nwidth = 12\n" + SPHERE.encode())
    assert load_scene(tmp_path / "bom.toml").render.width == 12


def test_bare_mesh_file_is_framed_with_default_lights(tmp_path):
    scene = load_scene(write(tmp_path / "tri.obj", TRI_OBJ))
    assert scene.lights == Scene.default_lights()
    assert scene.objects[0].fit
    np.testing.assert_allclose(scene.camera.target, [0, 0, 0], atol=1e-12)
    assert scene.camera.position[2] > 0


# ---------------------------------------------------------------- bad input

BAD = [
    # (scene text, where, words the message must contain)
    ("light = []\n", "light", ["unknown key 'light'", "did you mean 'lights'"]),
    ("[render]\nwidht = 3\n", "render.widht", ["unknown key", "did you mean 'width'"]),
    ("[render]\nzzz = 3\n", "render.zzz", ["unknown key", "valid keys:", "width"]),
    ("[camera]\nfov = 3\n", "camera.fov", ["did you mean 'fov_y'"]),
    ('[[lights]]\ntype = "spot"\ncutof = 3\n', "lights[0].cutof", ["did you mean 'cutoff'"]),
    ('[[lights]]\ntype = "point"\ncutoff = 3\n', "lights[0].cutoff", ["unknown key 'cutoff'"]),
    ('[[objects]]\nprimitive = "sphere"\nsegmnts = 3\n', "objects[0].segmnts", ["did you mean 'segments'"]),
    ('[[objects]]\nprimitive = "cube"\n[objects.material]\ndifuse = 1\n', "objects[0].material.difuse",
     ["did you mean 'diffuse'"]),
    # wrong types
    ('[render]\nwidth = "32"\n', "render.width", ["expected an integer", "the string '32'"]),
    ("[render]\nwidth = 3.5\n", "render.width", ["expected an integer", "3.5"]),
    ("[render]\ntwo_sided = 1\n", "render.two_sided", ["expected true or false", "the number 1"]),
    ("[render]\nshading = 1\n", "render.shading", ["expected a string"]),
    ("[camera]\nposition = [1, 2]\n", "camera.position", ["expected 3 numbers", "an array of 2"]),
    ('[camera]\nposition = [1, 2, "x"]\n', "camera.position[2]", ["expected a number"]),
    ('[camera]\nnear = "a"\n', "camera.near", ["expected a number"]),
    ("render = 3\n", "render", ["expected a table"]),
    ("lights = 3\n", "lights", ["expected an array of tables"]),
    ("lights = [3]\n", "lights[0]", ["expected a table"]),
    ("[[lights]]\ntype = \"point\"\nintensity = true\n", "lights[0].intensity", ["expected a number", "boolean"]),
    ('[[objects]]\nprimitive = "cube"\nscale = "2"\n', "objects[0].scale", ["a number or 3 numbers"]),
    ('[[objects]]\nprimitive = "cube"\nmaterial = 1\n', "objects[0].material", ["expected a table"]),
    ('[[objects]]\nprimitive = 1\n', "objects[0].primitive", ["expected a string"]),
    ('[[objects]]\nprimitive = "sphere"\nsegments = 8.5\n', "objects[0].segments", ["expected an integer"]),
    # values out of range
    ("[render]\nwidth = 0\n", "render.width", ["must be a positive integer", "0"]),
    ("[render]\nheight = -3\n", "render.height", ["must be a positive integer", "-3"]),
    ("[render]\nwidth = 100000\nheight = 100000\n", "render.width", ["too large", "GiB"]),
    ('[render]\nshading = "phongg"\n', "render.shading", ["must be one of", "'phongg'"]),
    ('[render]\nencoding = "gamma"\n', "render.encoding", ["must be one of"]),
    ("[render]\nbackground = [0, -1, 0]\n", "render.background", ["must be >= 0"]),
    ("[render]\nthreads = 0\n", "render.threads", ["must be a positive integer"]),
    ('[camera]\nprojection = "fisheye"\n', "camera.projection", ["'perspective' or 'orthographic'"]),
    ("[camera]\nnear = 0\n", "camera.near", ["must be > 0"]),
    ("[camera]\nnear = -1\n", "camera.near", ["must be > 0"]),
    ("[camera]\nnear = 5\nfar = 5\n", "camera.far", ["greater than near"]),
    ("[camera]\nnear = 5\nfar = 1\n", "camera.far", ["greater than near"]),
    ("[camera]\nfov_y = 0\n", "camera.fov_y", ["(0, 180)"]),
    ("[camera]\nfov_y = 180\n", "camera.fov_y", ["(0, 180)"]),
    ("[camera]\nheight = 0\n", "camera.height", ["must be > 0"]),
    ("[camera]\nup = [0, 0, 0]\n", "camera.up", ["zero vector"]),
    ("[camera]\nup = [0, 0, 2]\n", "camera.up", ["parallel to the view direction"]),
    ("[camera]\ntarget = [0, 0, 2.5]\n", "camera.target", ["same point"]),
    ('[[lights]]\ntype = "spot"\ncutoff = 95\n', "lights[0].cutoff", ["[0, 90]", "95"]),
    ('[[lights]]\ntype = "spot"\ncutoff = -1\n', "lights[0].cutoff", ["[0, 90]"]),
    ('[[lights]]\ntype = "ambient"\n[[lights]]\ntype = "spot"\ncutoff = 91\n', "lights[1].cutoff", ["[0, 90]"]),
    ('[[lights]]\ntype = "spot"\nexponent = -1\n', "lights[0].exponent", [">= 0"]),
    ('[[lights]]\ntype = "spot"\ndirection = [0, 0, 0]\n', "lights[0].direction", ["zero vector"]),
    ('[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]\n', "lights[0].direction", ["zero vector"]),
    ('[[lights]]\ntype = "point"\ndirection = [0, 0, 0]\n', "lights[0].direction", ["zero vector"]),
    ('[[lights]]\ntype = "point"\nexponent = -2\n', "lights[0].exponent", [">= 0"]),
    ('[[lights]]\ntype = "point"\nintensity = -1\n', "lights[0].intensity", [">= 0"]),
    ('[[lights]]\ntype = "point"\ncolor = [1, -1, 1]\n', "lights[0].color", [">= 0"]),
    ('[[lights]]\ntype = "point"\nattenuation = [0, 0, 0]\n', "lights[0].attenuation", ["not all 0"]),
    ('[[lights]]\ntype = "point"\nattenuation = [1, -1, 0]\n', "lights[0].attenuation", [">= 0"]),
    ('[[lights]]\ntype = "area"\nsamples = 0\n', "lights[0].samples", ["[1, 4096]"]),
    ('[[lights]]\ntype = "area"\nradius = 0\n', "lights[0].radius", ["must be > 0"]),
    ('[[lights]]\ntype = "laser"\n', "lights[0].type", ["expected one of", "'laser'"]),
    ('[[lights]]\ntype = "spott"\n', "lights[0].type", ["did you mean 'spot'"]),
    ("[[lights]]\ntype = [1]\n", "lights[0].type", ["expected one of", "an array of 1"]),
    ("[[lights]]\nintensity = 1\n", "lights[0]", ["missing key 'type'"]),
    ('[[objects]]\nprimitive = "cube"\n[objects.material]\ndiffuse = [0.5, -0.1, 0.5]\n',
     "objects[0].material.diffuse", [">= 0"]),
    ('[[objects]]\nprimitive = "cube"\n[objects.material]\nambient = -1\n', "objects[0].material.ambient", [">= 0"]),
    ('[[objects]]\nprimitive = "cube"\n[objects.material]\nshininess = -1\n', "objects[0].material.shininess",
     [">= 0"]),
    ('[[objects]]\nprimitive = "cube"\n[objects.material]\nopacity = 2\n', "objects[0].material.opacity", ["[0, 1]"]),
    ('[[objects]]\nprimitive = "cube"\nscale = 0\n', "objects[0].scale", ["non-zero"]),
    ('[[objects]]\nprimitive = "cube"\nscale = [1, 0, 1]\n', "objects[0].scale", ["non-zero"]),
    ('[[objects]]\nprimitive = "cube"\nsize = 0\n', "objects[0].size", ["must be > 0"]),
    ('[[objects]]\nprimitive = "sphere"\nradius = -1\n', "objects[0].radius", ["must be > 0"]),
    ('[[objects]]\nprimitive = "sphere"\nsegments = 0\n', "objects[0].segments", ["[3, 1024]"]),
    ('[[objects]]\nprimitive = "sphere"\nrings = 100000\n', "objects[0].rings", ["[2, 1024]"]),
    ('[[objects]]\nprimitive = "icosphere"\nsubdivisions = -1\n', "objects[0].subdivisions", ["[0, 7]"]),
    ('[[objects]]\nprimitive = "icosphere"\nsubdivisions = 12\n', "objects[0].subdivisions", ["[0, 7]"]),
    ('[[objects]]\nprimitive = "spher"\nsegments = 8\n', "objects[0].primitive",
     ["unknown primitive 'spher'", "did you mean 'sphere'"]),
    ('[[objects]]\nname = "x"\n', "objects[0]", ["exactly one of 'mesh'", "'primitive'"]),
    ('[[objects]]\nprimitive = "cube"\nmesh = "a.obj"\n', "objects[0]", ["exactly one of"]),
    ('[[objects]]\nmesh = "missing.obj"\n', "objects[0].mesh", ["no such mesh file", "missing.obj"]),
    ('[[objects]]\nmesh = "__import__(\'os\').system(\'true\')"\n', "objects[0].mesh", ["no such mesh file"]),
    # NaN and infinity, and numbers too large for a float
    ("[camera]\nnear = nan\n", "camera.near", ["finite"]),
    ("[camera]\nposition = [0, inf, 1]\n", "camera.position[1]", ["finite"]),
    ('[[objects]]\nprimitive = "cube"\ntranslate = [-inf, 0, 0]\n', "objects[0].translate[0]", ["finite"]),
    ("[camera]\nfar = " + "9" * 400 + "\n", "camera.far", ["too large"]),
]


@pytest.mark.parametrize("text,where,words", BAD, ids=[f"{i}:{b[1]}" for i, b in enumerate(BAD)])
def test_bad_scene_names_file_place_and_problem(tmp_path, text, where, words):
    path, e = error(tmp_path, text)
    assert (e.file, e.where) == (str(path), where)
    for word in words:
        assert word in e.what
    assert str(e) == f"{path}: {where}: {e.what}"
    assert "\n" not in str(e)


def test_error_places_count_objects_as_in_the_file(tmp_path):
    """A mesh file with two materials makes two SceneObjects; the next object is still objects[1]."""
    write(tmp_path / "two.obj", TWO_PART_OBJ)
    write(tmp_path / "m.mtl", MTL)
    _, e = error(tmp_path, '[[objects]]\nmesh = "two.obj"\n[[objects]]\nprimitive = "cube"\nscale = 0\n')
    assert e.where == "objects[1].scale"


def test_same_errors_in_json(tmp_path):
    path, e = error(tmp_path, json.dumps({"lights": [{"type": "ambient"}, {"type": "spot", "cutoff": 120}]}),
                    "scene.json")
    assert (e.file, e.where) == (str(path), "lights[1].cutoff")
    _, e = error(tmp_path, '{"camera": {"near": null}}', "scene.json")
    assert e.where == "camera.near" and "null" in e.what
    _, e = error(tmp_path, '{"camera": {"far": 1e999}}', "scene.json")
    assert e.where == "camera.far" and "finite" in e.what
    _, e = error(tmp_path, '{"camera": {"far": NaN}}', "scene.json")
    assert e.where == "camera.far" and "finite" in e.what
    _, e = error(tmp_path, '{"objectz": []}', "scene.json")
    assert e.where == "objectz" and "did you mean 'objects'" in e.what
    _, e = error(tmp_path, "[1, 2]", "scene.json")
    assert e.where == "" and "top level must be an object" in e.what


@pytest.mark.parametrize("text,where", [
    ("[render]\nwidth = \n", "line 2, column 9"),
    ("[render]\nwidth = 3\nwidth = 4\n", "line 3, column 10"),
    ("[render\n", "line 1, column 8"),
    ("a = [1, 2", "line 1, column 10 (end of file)"),
])
def test_toml_syntax_error_names_line_and_column(tmp_path, text, where):
    path, e = error(tmp_path, text)
    assert e.file == str(path) and e.where == where and e.what.startswith("invalid TOML: ")


def test_json_syntax_error_names_line_and_column(tmp_path):
    path, e = error(tmp_path, '{\n  "render": {"width": 3,}\n}\n', "scene.json")
    assert (e.file, e.where) == (str(path), "line 2, column 25")
    assert e.what.startswith("invalid JSON: ")


def test_files_that_cannot_be_read(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path / "nope.toml")
    assert (info.value.file, info.value.what) == (str(tmp_path / "nope.toml"), "no such file")
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path / "dir.toml")
    (tmp_path / "bin.toml").write_bytes(b"a = 1\n\xff\xfe\n")
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path / "bin.toml")
    assert info.value.where == "line 2" and "UTF-8" in info.value.what
    with pytest.raises(SceneError) as info:
        load_scene(write(tmp_path / "scene.yaml", "a: 1"))
    assert "unknown file type '.yaml'" in info.value.what and ".toml" in info.value.what


@pytest.mark.parametrize("obj,where,words", [
    ("", "", ["empty file"]),
    ("# only a comment\n", "", ["no faces"]),
    ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2", ["non-finite"]),
    ("v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", "line 2", ["non-finite"]),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "line 4", ["out of range"]),
    ("v 0 0 0\nv 1 0 x\n", "line 2", ["bad 'v' line"]),
])
def test_bad_mesh_in_a_scene_names_the_mesh_file(tmp_path, obj, where, words):
    mesh = write(tmp_path / "bad.obj", obj)
    _, e = error(tmp_path, '[[objects]]\nmesh = "bad.obj"\n', kind=MeshError)
    assert (e.file, e.where) == (str(mesh), where)
    assert all(w in e.what for w in words)
    # the same mesh given directly
    with pytest.raises(MeshError) as info:
        load_scene(mesh)
    assert (info.value.file, info.value.where) == (str(mesh), where)


def test_area_light_radius_with_u_v_warns(tmp_path):
    with pytest.warns(UserWarning, match=r"lights\[0\]: 'radius'.*ignored"):
        load_scene(write(tmp_path / "s.toml", '[[lights]]\ntype = "area"\nradius = 1\nu = [1, 0, 0]\n' + SPHERE))


HUGE_OBJ = "v 1e308 0 0\nv -1e308 0 0\nv 0 1 0\nv 0 0 1\n"


def test_coordinates_too_large_to_fit(tmp_path):
    mesh = write(tmp_path / "huge.obj", HUGE_OBJ + "f 1 2 3\n")
    with pytest.raises(MeshError) as info:                       # a bare mesh is always fitted
        load_scene(mesh)
    assert info.value.file == str(mesh) and "too large" in info.value.what
    _, e = error(tmp_path, '[[objects]]\nmesh = "huge.obj"\nfit = true\n')
    assert e.where == "objects[0]" and "too large" in e.what
    _, e = error(tmp_path, '[[objects]]\nmesh = "huge.obj"\n')             # unfitted: beyond the world's range
    assert e.where == "objects[0]" and "world coordinates reach 1e+308: at most 1e+30" in e.what
    two = write(tmp_path / "two.obj", "mtllib m.mtl\n" + HUGE_OBJ + "usemtl red\nf 1 2 3\nusemtl blue\nf 1 2 4\n")
    write(tmp_path / "m.mtl", MTL)
    _, e = error(tmp_path, '[[objects]]\nmesh = "two.obj"\nfit = true\n', kind=MeshError)
    assert e.file == str(two) and "too large" in e.what


@pytest.mark.parametrize("text,where", [
    ("[render]\nwidth = " + "9" * 30 + "\n", "render.width"),
    ('[[lights]]\ntype = "area"\nsamples = ' + "9" * 30 + "\n", "lights[0].samples"),
    ("[camera]\nfov_y = " + "9" * 400 + "\n", "camera.fov_y"),
])
def test_huge_integers(tmp_path, text, where):
    _, e = error(tmp_path, text)
    assert e.where == where and "too large" in e.what and len(str(e)) < 200


@pytest.mark.parametrize("name,text", [
    ("s.json", '{"a": ' + "9" * 5000 + "}"),
    ("s.toml", "a = " + "9" * 5000 + "\n"),
    ("s.json", "[" * 100000),
    ("s.toml", "a = " + "[" * 5000 + "]" * 5000 + "\n"),
])
def test_pathological_documents(tmp_path, name, text):
    path, e = error(tmp_path, text, name)
    assert e.file == str(path) and e.what.startswith("invalid ") and len(str(e)) < 300


# ---------------------------------------------------------------- issue 16: every number a Python number first

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import ombrage  # noqa: E402
from ombrage import primitives  # noqa: E402
from ombrage.lights import LightHalo  # noqa: E402
from ombrage.material import Halo  # noqa: E402
from ombrage.scene import MAX_PIXELS, SceneObject  # noqa: E402

QUICK = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                      HealthCheck.too_slow])
INT_DTYPES = [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
FLOAT_DTYPES = [np.float16, np.float32, np.float64]


def small_scene(**camera) -> Scene:
    glass = Material(diffuse=(0.2, 0.6, 0.9), opacity=0.5)
    return Scene([SceneObject(primitives.sphere(0.5, 10, 5)),
                  SceneObject(primitives.sphere(0.4, 10, 5), glass, translate=(0.3, 0.1, 0.4))],
                 [AmbientLight(intensity=0.2), PointLight(position=(2, 2, 3)),
                  SpotLight(position=(0, 2, 1), direction=(0, -1, -0.5), cutoff=40)],
                 Camera(**camera))


def same_frame(a, b) -> bool:
    return np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)


@pytest.mark.filterwarnings("ignore:.*transparent layers")
@settings(max_examples=30, **QUICK)
@given(dtype=st.sampled_from(INT_DTYPES), width=st.integers(1, 24), height=st.integers(1, 24),
       threads=st.integers(1, 2), layers=st.integers(1, 64), samples=st.sampled_from([1, 4]))
def test_numpy_integers_are_taken_as_python_integers(dtype, width, height, threads, layers, samples):
    """width, height, threads, max_layers, samples: a numpy integer renders what the same
    Python integer does (before: threads and max_layers refused them)."""
    scene = small_scene()
    typed = ombrage.render(scene, width=dtype(width), height=dtype(height), threads=dtype(threads),
                           max_layers=dtype(layers), samples=dtype(samples))
    plain = ombrage.render(scene, width=width, height=height, threads=threads, max_layers=layers, samples=samples)
    assert same_frame(typed, plain)


@settings(max_examples=25, **QUICK)
@given(dtype=st.sampled_from([np.int32, np.int64, np.uint16, np.uint32, np.uint64]), data=st.data())
def test_sizes_are_multiplied_as_python_integers(dtype, data):
    """np.uint16(20000) squared wraps around in uint16 (and np.int32(50000) squared in int32):
    the size check multiplies Python integers, so a size too large is always refused."""
    top = min(int(np.iinfo(dtype).max), 2**40)
    width = data.draw(st.integers(16385, top))
    height = data.draw(st.integers(max(1, MAX_PIXELS // width + 1), top))
    with pytest.raises(SceneError) as info:
        ombrage.render(small_scene(), width=dtype(width), height=dtype(height))
    assert info.value.where == "render.width" and "is too large" in info.value.what


def test_a_uint8_size_renders_and_does_not_crash(tmp_path):
    """np.uint8(200) * np.uint8(200) wrapped to 64 and the render died with SIGSEGV (in a
    subprocess: a crash here would end the test run)."""
    import subprocess
    code = ("import numpy as np, ombrage; from ombrage import primitives\n"
            "s = ombrage.Scene([ombrage.SceneObject(primitives.sphere(0.5, 12, 6))])\n"
            "f = ombrage.render(s, width=np.uint8(200), height=np.uint8(150), samples=np.uint8(4))\n"
            "print(f.color.shape, int((f.color[..., 3] > 0).sum()))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    shape, covered = done.stdout.split(")")
    assert shape == "(150, 200, 4" and int(covered) > 1000


WILD = [None, "red", "", b"x", {"a": 1}, [1, 2], [1, 2, 3, 4], ["a", "b", "c"], (1, "x", 3), np.array(["1", "2", "3"]),
        True, np.bool_(False), float("nan"), float("inf"), -1, -1e300, 10**400, np.float32("nan"), 1 + 2j, object(),
        0, 1e300, np.int8(-5), [float("nan")] * 3, [1e300] * 3, [True, False, True]]
FIELDS = [
    ("render", key) for key in ("width", "height", "threads", "samples", "max_layers", "background", "shading",
                                "reflection", "encoding", "cull_backfaces", "two_sided", "perspective_correct")
] + [("camera", key) for key in ("position", "target", "up", "fov_y", "height", "near", "far", "projection")
     ] + [("point", key) for key in ("color", "intensity", "position", "attenuation", "direction", "exponent")
          ] + [("spot", key) for key in ("direction", "cutoff", "exponent")
               ] + [("area", key) for key in ("samples", "radius", "u", "v")
                    ] + [("directional", "direction"), ("light halo", "radius"), ("light halo", "intensity")
                         ] + [("material", key) for key in ("ambient", "diffuse", "specular", "emission", "shininess",
                                                            "opacity", "alpha_cutoff", "alpha_mode")
                              ] + [("halo", "color"), ("halo", "density")
                                   ] + [("object", key) for key in ("translate", "rotate", "scale", "fit")]


# a bad value may show in the key it is checked against: near > far is far's error
PARTNERS = {"camera.near": ["camera.far"], "camera.position": ["camera.target", "camera.up"],
            "camera.target": ["camera.up"], "render.height": ["render.width"], "render.samples": ["render.width"],
            "lights[1].color": ["lights[1].intensity"], "objects[0].translate": ["objects[0]"],
            "objects[0].scale": ["objects[0]"], "objects[0].rotate": ["objects[0]"]}


def _scene_with(part: str, key: str, value):
    """The small scene with ``value`` as ``key`` of one of its parts; the ``where`` it must have."""
    objects = [SceneObject(primitives.sphere(0.5, 8, 4))]
    lights = [AmbientLight(intensity=0.2)]
    camera, overrides = Camera(), {}
    if part == "render":
        overrides = {key: value}
        where = f"render.{key}"
    elif part == "camera":
        setattr(camera, key, value)
        camera.projection = value if key == "projection" else ("orthographic" if key == "height" else "perspective")
        where = f"camera.{key}"
    elif part in ("point", "spot", "area", "directional"):
        light = {"point": PointLight, "spot": SpotLight, "area": AreaLight, "directional": DirectionalLight}[part]()
        setattr(light, key, value)
        lights.append(light)
        where = f"lights[1].{key}"
    elif part == "light halo":
        halo = LightHalo()
        setattr(halo, key, value)
        lights.append(PointLight(halo=halo))
        where = f"lights[1].halo.{key}"
    elif part in ("material", "halo"):
        material = Material(halo=Halo()) if part == "halo" else Material()
        setattr(material.halo if part == "halo" else material, key, value)
        objects[0].material = material
        where = f"objects[0].material.{'halo.' if part == 'halo' else ''}{key}"
    else:
        setattr(objects[0], key, value)
        where = f"objects[0].{key}"
    return Scene(objects, lights, camera), overrides, where


@settings(max_examples=200, **QUICK)
@given(field=st.sampled_from(FIELDS), value=st.sampled_from(WILD))
def test_every_value_is_checked_as_a_number_and_named(field, value):
    """Any value for any setting of the API (RenderSettings, Camera, lights, materials,
    placement): it renders, or it is a SceneError naming exactly that key; never a
    TypeError, a ValueError, an OverflowError or a NaN image."""
    scene, overrides, where = _scene_with(*field, value)
    try:
        frame = ombrage.render(scene, **{"width": 8, "height": 6, **overrides})
    except SceneError as error:
        allowed = {where, *PARTNERS.get(where, ())}
        assert error.where in allowed or error.where.startswith(where + "["), (error.where, where, error.what)
        assert "\n" not in error.line() and len(error.line()) < 400
    else:
        assert np.all(np.isfinite(frame.color))


@settings(max_examples=30, **QUICK)
@given(dtype=st.sampled_from(INT_DTYPES + FLOAT_DTYPES))
def test_numpy_numbers_in_camera_lights_and_materials_render_as_python_numbers(dtype):
    """np.uint8 near and far used to be subtracted in uint8 (1 - 200 = 57), np.float16 angles
    converted in float16: every value is a Python number before any arithmetic."""
    def build(t):
        material = Material(ambient=(t(0), t(0), t(0)), diffuse=(t(1), t(0), t(1)), shininess=t(16), opacity=t(1))
        return Scene([SceneObject(primitives.sphere(0.5, 12, 6), material, translate=(t(0), t(0), t(0)),
                                  rotate=(t(0), t(30), t(0)), scale=t(1))],
                     [AmbientLight(intensity=t(0)), SpotLight(position=(t(0), t(2), t(2)), direction=(t(0), -1.0, -1.0),
                                                              cutoff=t(30), exponent=t(2), intensity=t(1)),
                      PointLight(position=(t(2), t(2), t(3)), attenuation=(t(1), t(0), t(0)))],
                     Camera(position=(t(0), t(0), t(3)), fov_y=t(45), near=t(1), far=t(100)))
    typed = ombrage.render(build(dtype), width=24, height=18)
    plain = ombrage.render(build(lambda x: float(np.asarray(x, dtype=dtype))), width=24, height=18)
    assert same_frame(typed, plain)
    assert typed.color[..., 3].any()


def test_a_light_value_out_of_range_is_blamed_on_its_own_key():
    """color = [1e38, 1, 1] was blamed on intensity."""
    for color, intensity, where, words in (
            ([1e38, 1, 1], 1.0, "lights[1].color", ["at most 1e30"]),
            ([1, 1, 1], 1e31, "lights[1].intensity", ["at most 1e30"]),
            ([1e20, 1, 1], 1e20, "lights[1].intensity", ["color * intensity must be at most 1e30"]),
            ([1, -1, 1], 1.0, "lights[1].color", [">= 0"])):
        scene = Scene([SceneObject(primitives.sphere(0.5, 8, 4))],
                      [AmbientLight(), PointLight(color=color, intensity=intensity)])
        with pytest.raises(SceneError) as info:
            ombrage.render(scene, width=8, height=8)
        assert info.value.where == where and all(w in info.value.what for w in words), info.value.line()


def test_aovs_given_as_one_string_are_one_aov():
    scene = small_scene()
    assert set(ombrage.render(scene, aovs="normal", width=8, height=8).aovs) == {"normal"}
    assert set(ombrage.render(scene, aovs=("diffuse", "depth"), width=8, height=8).aovs) == {"diffuse"}
    ombrage.render(scene, aovs="depth", width=8, height=8)
    with pytest.raises(SceneError, match="unknown AOV 'dept'"):
        ombrage.render(scene, aovs="dept", width=8, height=8)
    with pytest.raises(SceneError, match="expected AOV names, got"):
        ombrage.render(scene, aovs=3, width=8, height=8)


@pytest.mark.parametrize("make,where,words", [
    (lambda m: Scene([m]), "objects[0]", ["expected a SceneObject, got a Mesh"]),
    (lambda m: Scene(SceneObject(m)), "objects", ["expected a list of SceneObjects"]),
    (lambda m: Scene([SceneObject(m)], [Material()]), "lights[0]", ["expected a light", "got a Material"]),
    (lambda m: Scene([SceneObject(m)], camera="front"), "camera", ["expected a Camera", "the string 'front'"]),
    (lambda m: Scene([SceneObject(m)], render={"width": 8}), "render", ["expected a RenderSettings"]),
    (lambda m: Scene([SceneObject("bunny.obj")]), "objects[0].mesh", ["expected a Mesh"]),
    (lambda m: Scene([SceneObject(m, "red")]), "objects[0].material", ["expected a Material"]),
    (lambda m: Scene([SceneObject(m, Material(texture="wood.png"))]), "objects[0].material.texture",
     ["expected a Texture"]),
    (lambda m: Scene([SceneObject(m)], [PointLight(halo=0.5)]), "lights[0].halo", ["expected a LightHalo"]),
])
def test_a_wrong_object_in_a_scene_is_a_scene_error_naming_the_field(make, where, words):
    with pytest.raises(SceneError) as info:
        ombrage.render(make(primitives.sphere(0.5, 8, 4)), width=8, height=8)
    assert info.value.where == where and all(w in info.value.what for w in words), info.value.line()
    with pytest.raises(SceneError, match="expected a Scene"):
        ombrage.render(primitives.sphere(0.5, 8, 4))


def test_long_values_are_cut_in_messages(tmp_path):
    """An unknown key of 5 MB (or a value, a render setting, an AOV): the message quotes at
    most 80 characters of it, with an ellipsis (before: the whole key, twice)."""
    key = "k" * 5_000_000
    for text, where in ((f'[render]\n{key} = 1\n', "render." + "k" * 79 + "…"),
                        (f'[render]\nshading = "{key}"\n', "render.shading"),
                        (f'[[lights]]\ntype = "{key}"\n', "lights[0].type"),
                        (SPHERE.replace('"sphere"', f'"{key}"'), "objects[0].primitive")):
        _, e = error(tmp_path, text)
        assert e.where == where and len(e.line()) < 600 and "…" in e.line(), e.line()[:700]
    with pytest.raises(SceneError) as info:
        ombrage.render(small_scene(), **{key: 1})
    assert len(info.value.line()) < 400 and "…" in info.value.line()
    with pytest.raises(SceneError) as info:
        ombrage.render(small_scene(), aovs=[key])
    assert len(info.value.line()) < 400 and "…" in info.value.line()


# ---------------------------------------------------------------- issue 16: ranges where float64 cannot be right

def flat_view(**camera):
    """A plane facing +Z and a cube turned 45 degrees in front of it, under a light along
    -Z, Lambert: the narrow view along the cube's vertical edge sees its two side faces,
    each 45 degrees from the light: ambient + diffuse cos 45 = 0.1 + 0.5 / sqrt(2)."""
    plane = SceneObject(primitives.plane(2.0), Material(ambient=(0.1,) * 3, diffuse=(0.5,) * 3, specular=(0, 0, 0)))
    cube = SceneObject(primitives.cube(0.5), Material(ambient=(0.1,) * 3, diffuse=(0.5,) * 3, specular=(0, 0, 0)),
                       translate=(0, 0, 0.25), rotate=(0, 45, 0))     # its edge on the view axis
    return Scene([plane, cube], [AmbientLight(intensity=1.0), DirectionalLight(direction=(0, 0, -1))],
                 Camera(position=(0, 0.0, 2.5), target=(0, 0.0, 0), **camera))


NARROW = [(dict(fov_y=1e-15), "camera.fov_y", "at least 1e-06 degrees"),
          (dict(fov_y=1e-40), "camera.fov_y", "at least 1e-06 degrees"),
          (dict(projection="orthographic", height=1e-300), "camera.height", "at least 1e-09 times the size"),
          (dict(projection="orthographic", height=1e-12), "camera.height", "at least 1e-09 times the size")]
NARROWEST = [dict(fov_y=1e-6), dict(fov_y=1e-3), dict(projection="orthographic", height=3e-9)]


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_views_too_narrow_for_float64_are_errors_and_the_narrowest_accepted_are_right(shading):
    """fov_y = 1e-15 was partly unlit, 1e-40 three-quarters black, an orthographic height of
    1e-300 too: below the documented limits, an error with its reason; at the limits, the
    view on the axis through the cube's edge is lit the same at every pixel (the exact
    Lambert value with flat shading), where narrower views showed the wrong face, unlit."""
    for camera, where, words in NARROW:
        with pytest.raises(SceneError) as info:
            ombrage.render(flat_view(**camera), width=32, height=24, shading=shading)
        assert info.value.where == where and words in info.value.what, info.value.line()
    for camera in NARROWEST:
        frame = ombrage.render(flat_view(**camera), width=64, height=48, shading=shading, reflection="lambert")
        assert frame.color[..., 3].min() == 1.0
        colour = frame.color[..., :3]
        if shading == "flat":
            np.testing.assert_allclose(colour, 0.1 + 0.5 * np.sqrt(0.5), atol=1e-6)
        else:                     # the vertex normals, averaged at the cube's corners, seen at one point
            assert colour.min() > 0.2 and colour.max() - colour.min() < 1e-4


def _sphere_world(k: int) -> Scene:
    """A sphere, its camera and its light, all scaled by 2**k (exact in float64)."""
    s = 2.0 ** k
    m = primitives.sphere(0.5, 16, 8)
    return Scene([SceneObject(ombrage.Mesh(m.positions * s, m.faces))],
                 [AmbientLight(intensity=0.1), PointLight(position=(2 * s, 2 * s, 3 * s))],
                 Camera(position=(0, 0, 2.5 * s), near=0.1 * s, far=100 * s))


@settings(max_examples=20, **QUICK)
@given(k=st.integers(-95, 95), shading=st.sampled_from(["flat", "gouraud", "phong"]))
def test_world_coordinates_in_range_render_the_same_and_beyond_are_refused(k, shading):
    """Inside the documented range (objects 1e-30 across .. coordinates 1e30) a scene scaled
    by a power of two renders bit for bit the same; beyond it, a clear error (before: at 1e77
    unlit, at 1e39 a depth of inf, read as empty)."""
    scaled = ombrage.render(_sphere_world(k), width=24, height=24, shading=shading)
    plain = ombrage.render(_sphere_world(0), width=24, height=24, shading=shading)
    assert np.array_equal(scaled.color, plain.color) and plain.color[..., 3].any()
    assert np.array_equal(np.ldexp(scaled.depth.astype(np.float64), -k).astype(np.float32), plain.depth)
    for far_k, _where, words in ((110, "objects[0]", "world coordinates reach"), (-110, "objects[0]", "across")):
        scene = _sphere_world(far_k)
        with pytest.raises(SceneError) as info:
            ombrage.render(scene, width=8, height=8)
        assert info.value.where.startswith(("objects[0]", "camera", "lights")) and (
            words in info.value.what or "at most 1e30" in info.value.what), info.value.line()
