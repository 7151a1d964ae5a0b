"""Scene -> scene file -> Scene: the same scene, the same image bit for bit."""

import json
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ombrage
from ombrage.gallery.build import figures_folder
from ombrage.io.scene_writer import scene_dict, scene_toml, toml_text, write_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted(figures_folder().glob("*.toml")) + sorted((ROOT / "examples").glob("*.toml"))


def load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(path)


def render(scene, **size):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.render(scene, **size)


def assert_same_scene(a, b):
    """The same document (absolute paths) and the same meshes and texels."""
    assert scene_dict(a) == scene_dict(b)
    assert len(a.objects) == len(b.objects)
    for oa, ob in zip(a.objects, b.objects):
        for key in ("positions", "faces", "normals", "uvs", "colors"):
            x, y = getattr(oa.mesh, key), getattr(ob.mesh, key)
            assert (x is None) == (y is None) and (x is None or np.array_equal(x, y)), key
        for ta, tb in zip(oa.material.maps(), ob.material.maps()):
            assert (ta is None) == (tb is None) and (ta is None or np.array_equal(ta.data, tb.data))


def assert_same_image(a, b, **size):
    fa, fb = render(a, **size), render(b, **size)
    assert np.array_equal(fa.color, fb.color) and np.array_equal(fa.depth, fb.depth)


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_example_scene_round_trips(path, tmp_path):
    scene = load(path)
    written = write_scene(scene, tmp_path / path.name)
    again = load(written)
    assert_same_scene(scene, again)
    assert scene_dict(again, tmp_path) == tomllib.loads(written.read_text())      # what it says it wrote
    assert_same_image(scene, again, width=48, height=36, samples=1)


@pytest.mark.parametrize("name", ["fig02_shaded_textured", "fig10_components", "transparency_t_0.50", "halo_light",
                                  "spot_cutoff_20", "fig14_coarse_vertex"])
def test_gallery_scenes_at_their_own_size_bit_for_bit(name, tmp_path):
    scene = load(figures_folder() / f"{name}.toml")
    assert_same_image(scene, load(write_scene(scene, tmp_path / "scene.toml")))


def test_a_bare_mesh_and_json(tmp_path):
    scene = load(ROOT / "examples" / "meshes" / "spot.obj")               # framed, default lights
    again = load(write_scene(scene, tmp_path / "spot.json"))
    assert_same_scene(scene, again)
    assert_same_image(scene, again, width=64, height=48)
    assert json.loads((tmp_path / "spot.json").read_text())["objects"][0]["fit"] is True


def test_paths_relative_to_the_written_file_or_absolute(tmp_path):
    scene = load(ROOT / "examples" / "spot.toml")
    relative = scene_dict(scene, tmp_path)
    absolute = scene_dict(scene)
    assert not Path(relative["objects"][0]["mesh"]).is_absolute()
    assert (tmp_path / relative["objects"][0]["mesh"]).resolve() == ROOT / "examples" / "meshes" / "spot.obj"
    assert Path(absolute["objects"][0]["material"]["texture"]) == ROOT / "examples" / "meshes" / "spot_texture.png"
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    (folder / "abs.toml").write_text(scene_toml(scene))
    assert_same_image(scene, load(folder / "abs.toml"), width=32, height=24)


def test_a_mesh_file_of_several_parts_with_its_own_materials(tmp_path):
    (tmp_path / "two.mtl").write_text("newmtl red\nKd 0.8 0.1 0.1\nNs 12\nnewmtl blue\nKd 0.1 0.2 0.9\n")
    (tmp_path / "two.obj").write_text("mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                                      "usemtl red\nf 1 2 3\nf 1 3 4\nusemtl blue\nf 2 5 6\nf 2 6 3\n")
    (tmp_path / "scene.toml").write_text('[[objects]]\nmesh = "two.obj"\nfit = true\n'
                                         '[objects.material]\nspecular = 0.2\n')
    scene = load(tmp_path / "scene.toml")
    assert len(scene.objects) == 2
    (tmp_path / "out").mkdir()
    written = write_scene(scene, tmp_path / "out" / "again.toml")
    table = tomllib.loads(written.read_text())
    assert len(table["objects"]) == 1 and "diffuse" not in table["objects"][0]["material"]   # each part's own
    again = load(written)
    assert_same_scene(scene, again)
    assert_same_image(scene, again, width=40, height=30)


def test_what_a_scene_file_cannot_say_is_a_scene_error(tmp_path):
    scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.sphere())])
    with pytest.raises(ombrage.SceneError, match=r"objects\[0\].*made in Python"):
        scene_toml(scene)
    scene.objects[0].origin = {"primitive": "sphere"}
    assert tomllib.loads(scene_toml(scene))["objects"][0]["primitive"] == "sphere"
    scene.objects[0].material.texture = ombrage.Texture(np.ones((2, 2, 3)))
    with pytest.raises(ombrage.SceneError, match=r"objects\[0\].material.texture.*array"):
        scene_toml(scene)
    scene.objects[0].material.texture = ombrage.checker(4)
    assert tomllib.loads(scene_toml(scene))["objects"][0]["material"]["texture"] == {
        "checker": 4, "colors": [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]}
    target = tmp_path / "keep.toml"
    target.write_text("kept")
    scene.objects[0].origin = None
    with pytest.raises(ombrage.SceneError):
        write_scene(scene, target)
    assert target.read_text() == "kept"                       # never half-written


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=30))
def test_any_string_is_written_as_valid_toml(text):
    document = {"objects": [{"primitive": "cube", "name": text, "material": {}}]}
    assert tomllib.loads(toml_text(document))["objects"][0]["name"] == text


# --- generated scenes ---------------------------------------------------------------

unit = st.floats(0.0, 1.0)
coord = st.floats(-3.0, 3.0)
vec = st.lists(coord, min_size=3, max_size=3)
colour = st.lists(unit, min_size=3, max_size=3)
nonzero = vec.filter(lambda v: max(map(abs, v)) > 0.1)

light = st.one_of(
    st.fixed_dictionaries({"type": st.just("ambient"), "intensity": unit, "color": colour}),
    st.fixed_dictionaries({"type": st.just("point"), "position": vec, "intensity": unit,
                           "attenuation": st.lists(unit, min_size=3, max_size=3).filter(any)},
                          optional={"direction": nonzero, "exponent": st.floats(0, 20),
                                    "halo": st.fixed_dictionaries({"radius": st.floats(0.1, 1),
                                                                   "intensity": st.floats(0.1, 1)})}),
    st.fixed_dictionaries({"type": st.just("directional"), "direction": nonzero, "color": colour}),
    st.fixed_dictionaries({"type": st.just("spot"), "position": vec, "direction": nonzero,
                           "cutoff": st.floats(0, 90), "exponent": st.floats(0, 50)}),
    st.fixed_dictionaries({"type": st.just("area"), "position": vec, "samples": st.integers(1, 9)},
                          optional={"radius": st.floats(0.05, 1), "u": vec, "v": vec}),
)
texture = st.one_of(st.fixed_dictionaries({"checker": st.integers(1, 16)}, optional={"colors": st.lists(colour, min_size=2, max_size=2)}),
                    st.fixed_dictionaries({"uv_grid": st.integers(1, 8)}),
                    st.just("meshes/spot_texture.png"))
material = st.fixed_dictionaries({}, optional={
    "ambient": colour, "diffuse": colour, "specular": colour, "emission": colour, "shininess": st.floats(0, 200),
    "opacity": unit, "texture": texture, "emission_map": texture, "texture_filter": st.sampled_from(["nearest", "bilinear", "trilinear"]),
    "texture_wrap": st.sampled_from(["repeat", "clamp", "mirror"]), "alpha_mode": st.sampled_from(["blend", "opaque", "mask"]),
    "halo": st.fixed_dictionaries({"color": colour, "density": st.floats(0.1, 5)})})
primitive = st.one_of(
    st.fixed_dictionaries({"primitive": st.just("sphere")}, optional={"segments": st.integers(3, 24), "rings": st.integers(2, 12),
                                                                      "radius": st.floats(0.1, 1)}),
    st.fixed_dictionaries({"primitive": st.just("cube")}, optional={"size": st.floats(0.1, 2)}),
    st.fixed_dictionaries({"primitive": st.just("plane")}, optional={"divisions": st.integers(1, 4)}),
    st.fixed_dictionaries({"primitive": st.just("torus")}, optional={"segments": st.integers(3, 16), "rings": st.integers(3, 8)}),
    st.fixed_dictionaries({"mesh": st.just("meshes/spot.obj")}, optional={"fit": st.booleans()}),
)
obj = st.tuples(primitive, st.fixed_dictionaries({}, optional={
    "translate": vec, "rotate": st.lists(st.floats(-180, 180), min_size=3, max_size=3),
    "scale": st.one_of(st.floats(0.2, 2), st.lists(st.floats(0.2, 2), min_size=3, max_size=3)),
    "name": st.text(max_size=8), "material": material})).map(lambda t: {**t[0], **t[1]})
document = st.fixed_dictionaries({
    "render": st.fixed_dictionaries({}, optional={
        "shading": st.sampled_from(["flat", "gouraud", "phong"]), "reflection": st.sampled_from(["lambert", "phong", "blinn-phong"]),
        "encoding": st.sampled_from(["linear", "srgb"]), "two_sided": st.booleans(), "cull_backfaces": st.booleans(),
        "perspective_correct": st.booleans(), "background": colour, "max_layers": st.integers(1, 8)}),
    "camera": st.fixed_dictionaries({}, optional={"position": st.just([0.3, 0.8, 3.0]), "fov_y": st.floats(20, 90),
                                                  "projection": st.sampled_from(["perspective", "orthographic"])}),
    "lights": st.lists(light, max_size=3),
    "objects": st.lists(obj, min_size=1, max_size=3)})


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow])
@given(document)
def test_generated_scenes_round_trip_bit_for_bit(tmp_path, doc):
    folder = tmp_path / "gen"
    folder.mkdir(exist_ok=True)
    (folder / "meshes").mkdir(exist_ok=True)
    for name in ("spot.obj", "spot_texture.png"):
        target = folder / "meshes" / name
        if not target.exists():
            target.symlink_to(ROOT / "examples" / "meshes" / name)
    source = folder / "source.json"
    source.write_text(json.dumps(doc))
    scene = load(source)
    scene.render.width, scene.render.height = 24, 18
    again = load(write_scene(scene, folder / "written.toml"))
    assert_same_scene(scene, again)
    assert_same_image(scene, again)
