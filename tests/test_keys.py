"""Key paths: set_value(scene, key, value) is the same as editing that key in the scene
file and loading it again: the same scene, or the same error at the same place."""

import copy
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ombrage
from ombrage import keys
from ombrage.gallery.build import figures_folder
from ombrage.io.scene_writer import scene_dict

ROOT = Path(__file__).resolve().parents[1]
BASE = {
    "render": {"width": 24, "height": 18},
    "camera": {"position": [0.4, 0.7, 3.0]},
    "lights": [{"type": "ambient", "intensity": 0.2},
               {"type": "point", "position": [1, 2, 2], "halo": {"radius": 0.3, "intensity": 0.4}},
               {"type": "spot", "position": [0, 2, 1], "direction": [0, -1, -0.3], "cutoff": 40},
               {"type": "directional", "direction": [1, -1, -1]},
               {"type": "area", "position": [0, 2, 0], "samples": 4}],
    "objects": [{"primitive": "sphere", "segments": 16, "rings": 8,
                 "material": {"texture": "meshes/spot_texture.png", "shininess": 12}},
                {"primitive": "plane", "rotate": [-90, 0, 0], "translate": [0, -0.5, 0],
                 "material": {"texture": {"checker": 4}, "opacity": 0.6}},
                {"mesh": "meshes/spot.obj", "fit": True, "translate": [0.5, 0, 0],
                 "material": {"halo": {"color": [1, 0.5, 0], "density": 2}}}],
}


def load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(path)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("keys")
    (folder / "meshes").mkdir()
    for name in ("spot.obj", "spot_texture.png"):
        (folder / "meshes" / name).symlink_to(ROOT / "examples" / "meshes" / name)
    (folder / "base.json").write_text(json.dumps(BASE))
    return folder


def image(scene):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.render(scene).color


# --- parsing --------------------------------------------------------------------------

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,6}", fullmatch=True)


@given(st.tuples(names, st.lists(st.one_of(names, st.integers(0, 99)), max_size=5)))
def test_parse_and_format_are_inverse(parts):
    parts = (parts[0], *parts[1])
    assert keys.parse(keys.format_path(parts)) == parts


@pytest.mark.parametrize("path", ["", "lights..x", ".render", "render.", "lights[x]", "[0]", "a[0", "a b", 3])
def test_a_malformed_path_is_a_scene_error(path):
    with pytest.raises(ombrage.SceneError, match="not a key path"):
        keys.parse(path)


# --- reading ------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["spot.toml", "FIG/fig04_spot.toml", "FIG/halo_light.toml",
                                  "FIG/fig02_shaded_textured.toml", "FIG/transparency_t_0.50.toml"])
def test_every_key_set_to_its_own_value_changes_nothing(name):
    scene = load(figures_folder() / name[4:] if name.startswith("FIG/") else ROOT / "examples" / name)
    before = scene_dict(scene)
    described = keys.describe(scene)
    assert {k.path.split(".")[0].split("[")[0] for k in described} == {"render", "camera", "lights", "objects"}
    for key in described:
        assert keys.get_value(scene, key.path) == key.value
        if key.value is not None:
            keys.set_value(scene, key.path, key.value)
    assert scene_dict(scene) == before


def test_values_are_read_as_the_file_holds_them(folder):
    scene = load(folder / "base.json")
    assert keys.get_value(scene, "render.shading") == "phong"
    assert keys.get_value(scene, "lights[2].cutoff") == 40.0
    assert keys.get_value(scene, "lights[1].position[2]") == 2.0
    assert keys.get_value(scene, "lights[1].halo.radius") == 0.3
    assert keys.get_value(scene, "lights[1].direction") is None
    assert keys.get_value(scene, "objects[0].segments") == 16
    assert keys.get_value(scene, "objects[1].divisions") == 1                # the primitive's default
    assert keys.get_value(scene, "objects[1].material.texture") == {"checker": 4, "colors": [[1.0] * 3, [0.0] * 3]}
    assert keys.get_value(scene, "objects[0].material.texture") == str((folder / "meshes" / "spot_texture.png").resolve())
    assert keys.get_value(scene, "objects[2].mesh") == str((folder / "meshes" / "spot.obj").resolve())
    assert keys.get_value(scene, "objects[2].material.halo") == {"color": [1.0, 0.5, 0.0], "density": 2.0}


# --- writing = editing the file -------------------------------------------------------

def edit(document: dict, path: str, value) -> dict:
    """The document with the key at ``path`` set, as a person would edit the file."""
    doc = copy.deepcopy(document)
    parts = keys.parse(path)
    holder = doc
    for part in parts[:-1]:
        nxt = holder[part] if isinstance(part, int) or part in holder else None
        if nxt is None:                                 # a table not there yet (a halo)
            nxt = holder[part] = {}
        holder = nxt
    if value is None:
        holder.pop(parts[-1], None)
    else:
        holder[parts[-1]] = value
    return doc


def value_for(key):
    """A strategy of values for one key: mostly valid, some out of range or of the wrong type."""
    if key.kind == "choice":
        valid = st.sampled_from(list(key.choices))
    elif key.kind == "bool":
        valid = st.booleans()
    elif key.kind == "integer":
        lo, hi = key.low if key.low is not None else 0, key.high if key.high is not None else 40
        valid = st.integers(int(lo), int(min(hi, lo + 40)))
    elif key.kind == "number":
        lo, hi = key.low if key.low is not None else -3.0, key.high if key.high is not None else 3.0
        valid = st.floats(lo, hi)
    elif key.kind in ("vec3", "color"):
        valid = st.lists(st.floats(0 if key.kind == "color" else -3, 3), min_size=3, max_size=3)
    elif key.kind == "scale":
        valid = st.one_of(st.floats(0.2, 2), st.lists(st.floats(0.2, 2), min_size=3, max_size=3))
    elif key.kind == "texture":
        valid = st.one_of(st.builds(lambda n: {"checker": n}, st.integers(1, 8)), st.just("meshes/spot_texture.png"))
    elif key.kind == "table":
        valid = st.just({})
    else:
        valid = st.text(max_size=5)
    bad = st.one_of(st.just(-1), st.just(120.0), st.just("x"), st.just([1, 2]), st.just(True), st.just(1e400))
    return st.one_of(valid, valid, valid, bad)


SKIP = (".type", ".primitive", ".mesh", ".name")    # keys drops what the new type has not; a file keeps it


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_setting_a_key_is_editing_the_file(folder, data):
    scene = load(folder / "base.json")
    described = [k for k in keys.describe(scene) if not k.path.endswith(SKIP)]
    key = data.draw(st.sampled_from(described))
    value = data.draw(value_for(key))
    component = key.kind in ("vec3", "color") and data.draw(st.booleans()) and isinstance(key.value, list)
    path = f"{key.path}[{data.draw(st.integers(0, 2))}]" if component else key.path
    if component:
        value = data.draw(st.floats(-3, 3))
    document = scene_dict(scene, folder)
    edited = folder / "edited.json"
    edited.write_text(json.dumps(edit(document, path, value)))
    try:
        from_file = load(edited)
    except ombrage.SceneError as error:
        from_file = error
    before = scene_dict(scene)
    try:
        keys.set_value(scene, path, value)
    except ombrage.SceneError as error:
        assert isinstance(from_file, ombrage.SceneError), (path, value, error)
        assert (error.where, error.what) == (from_file.where, from_file.what)
        assert scene_dict(scene) == before                       # nothing changed
        return
    assert not isinstance(from_file, ombrage.SceneError), (path, value, from_file)
    assert scene_dict(scene) == scene_dict(from_file)
    assert np.array_equal(image(scene), image(from_file))


def test_set_value_replaces_what_it_changes_so_a_snapshot_stays_as_it_was(folder):
    scene = load(folder / "base.json")
    snap = keys.snapshot(scene)
    before = scene_dict(snap)
    for path, value in [("lights[1].position[0]", 3.0), ("objects[0].material.shininess", 50), ("camera.fov_y", 30),
                        ("render.shading", "flat"), ("objects[1].translate", [1, 0, 0]), ("objects[0].segments", 8),
                        ("objects[1].material.texture_filter", "nearest"), ("render.encoding", "srgb")]:
        keys.set_value(scene, path, value)
        assert scene_dict(snap) == before, path
    assert keys.get_value(scene, "objects[1].material.texture_filter") == "nearest"


@pytest.mark.parametrize("path, value, where, what", [
    ("objects[0].material.shininess", -1, "objects[0].material.shininess", "must be >= 0, got -1"),
    ("lights[2].cutoff", 120, "lights[2].cutoff", "must be in [0, 90] degrees"),
    ("lights[1].cutoff", 10, "lights[1].cutoff", "unknown key 'cutoff'"),
    ("camera.fov_y", "wide", "camera.fov_y", "expected a number"),
    ("render.shadng", "flat", "render.shadng", "did you mean 'shading'"),
    ("lights[9].color", [1, 1, 1], "lights[9].color", "no such light: the scene has 5"),
    ("lights[1].position[3]", 1.0, "lights[1].position[3]", "no component [3]"),
    ("lights[1].color", None, "lights[1].color", "must have a value"),
    ("objects[0].material.texture", "meshes/missing.png", "objects[0].material.texture", "no such texture file"),
    ("objects[0].segments", 2, "objects[0].segments", "must be an integer in [3, 1024]"),
    ("render.samples", 3, "render.samples", "must be 1, 4, 9 or 16"),
])
def test_bad_values_name_their_key_and_change_nothing(folder, path, value, where, what):
    scene = load(folder / "base.json")
    before = scene_dict(scene)
    with pytest.raises(ombrage.SceneError) as caught:
        keys.set_value(scene, path, value)
    assert caught.value.where == where and what in caught.value.what
    assert caught.value.file == str(folder / "base.json")
    assert scene_dict(scene) == before


def test_check_path_is_asked_before_a_file_is_read(folder):
    scene = load(folder / "base.json")
    asked = []

    def refuse(path, where):
        asked.append((path, where))
        raise ombrage.SceneError("refused", where=where)

    with pytest.raises(ombrage.SceneError, match="refused"):
        keys.set_value(scene, "objects[0].material.texture", "../../etc/passwd", check_path=refuse)
    assert asked == [(folder / "../../etc/passwd", "objects[0].material.texture")]


def test_optional_keys_are_added_and_removed(folder):
    scene = load(folder / "base.json")
    keys.set_value(scene, "lights[1].halo", None)
    assert scene.lights[1].halo is None
    keys.set_value(scene, "lights[1].halo.radius", 0.7)               # a halo again, with that radius
    assert (scene.lights[1].halo.radius, scene.lights[1].halo.intensity) == (0.7, 0.5)
    keys.set_value(scene, "lights[1].direction", [0, 0, -1])
    assert keys.get_value(scene, "lights[1].direction") == [0.0, 0.0, -1.0]
    keys.set_value(scene, "objects[0].material.texture", None)
    assert scene.objects[0].material.texture is None
    keys.set_value(scene, "lights[1].type", "spot")                   # a spot where the point was
    assert isinstance(scene.lights[1], ombrage.SpotLight) and scene.lights[1].position == (1.0, 2.0, 2.0)
    keys.set_value(scene, "objects[1].primitive", "torus")
    assert scene.objects[1].origin == {"primitive": "torus"} and keys.get_value(scene, "objects[1].segments") == 64


def test_lights_are_added_and_removed(folder):
    scene = load(folder / "base.json")
    assert keys.add_light(scene, {"type": "point", "position": [0, 3, 0]}) == 5
    assert keys.add_light(scene, "directional", index=0) == 0
    assert isinstance(scene.lights[0], ombrage.DirectionalLight) and scene.lights[6].position == (0.0, 3.0, 0.0)
    keys.remove_light(scene, 0)
    assert len(scene.lights) == 6 and isinstance(scene.lights[0], ombrage.AmbientLight)
    with pytest.raises(ombrage.SceneError, match="lights\\[1\\].cutoff"):
        keys.add_light(scene, {"type": "spot", "cutoff": 95}, index=1)
    with pytest.raises(ombrage.SceneError, match="no such light"):
        keys.remove_light(scene, 6)
    assert len(scene.lights) == 6


@pytest.mark.parametrize("encoding", ["srgb", "linear"])
def test_the_encoding_decodes_image_textures_again_as_loading_does(folder, encoding):
    other = {"srgb": "linear", "linear": "srgb"}[encoding]
    (folder / "enc.json").write_text(json.dumps(edit(BASE, "render.encoding", other)))
    scene = load(folder / "enc.json")
    keys.set_value(scene, "render.encoding", encoding)
    (folder / "enc2.json").write_text(json.dumps(edit(BASE, "render.encoding", encoding)))
    from_file = load(folder / "enc2.json")
    assert np.array_equal(scene.objects[0].material.texture.data, from_file.objects[0].material.texture.data)
    assert np.array_equal(image(scene), image(from_file))
