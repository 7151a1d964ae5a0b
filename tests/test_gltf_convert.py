"""``ombrage convert``: any scene -> glTF -> the same image (io/gltf_writer.py).

"The same" is exact: ombrage renders the written file to the very bits of the scene's
image, for every figure of the gallery (the course's values glTF cannot say travel in the
extras). Without the extras, what another viewer reads (the glTF core) renders close to
the scene where glTF can express it, and ``convert`` says, one note each, what it cannot.
"""

import json
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import ombrage
from ombrage.cli import main
from ombrage.gallery.build import figures_folder
from ombrage.io.gltf_writer import gltf_bytes, limits

FIGURES = sorted(Path(figures_folder()).glob("*.toml"))


def _quiet_load(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(path, **kw)


def _small(scene, width=32):
    height = max(1, round(scene.render.height * width / scene.render.width))
    return ombrage.render(scene, width=width, height=height).color


@pytest.mark.parametrize("figure", FIGURES, ids=[p.stem for p in FIGURES])
def test_every_gallery_scene_renders_the_same_after_a_round_trip_through_glb(tmp_path, figure):
    scene = _quiet_load(figure)
    out = tmp_path / "f.glb"
    out.write_bytes(gltf_bytes(scene))
    again = _quiet_load(out)
    assert np.array_equal(_small(scene), _small(again))


def test_convert_command_notes_what_other_viewers_miss(tmp_path, capsys):
    scene = FIGURES[0].parent / "halo_object_1.toml"
    out = tmp_path / "h.glb"
    assert main(["convert", str(scene), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "halo" in err and "ombrage renders it as the scene all the same" in err
    assert all(line.startswith("note: ") for line in err.splitlines())
    assert out.read_bytes()[:4] == b"glTF"
    assert main(["convert", str(scene), "-o", str(tmp_path / "h.gltf")]) == 0       # one self-contained file
    capsys.readouterr()
    doc = json.loads((tmp_path / "h.gltf").read_text())
    assert doc["buffers"][0]["uri"].startswith("data:") and "KHR_lights_punctual" in doc["extensionsUsed"]
    assert np.array_equal(_small(_quiet_load(tmp_path / "h.gltf")), _small(_quiet_load(scene)))


def test_convert_refuses_bad_outputs_and_overwriting_an_input(tmp_path, capsys):
    source = tmp_path / "s.toml"
    source.write_text('[[objects]]\nprimitive = "sphere"\n')
    for out, words in [(tmp_path / "s.png", "expected .glb or .gltf"), (tmp_path / "no" / "s.glb", "does not exist")]:
        assert main(["convert", str(source), "-o", str(out)]) == 2
        assert words in capsys.readouterr().err
    glb = tmp_path / "a.glb"
    assert main(["convert", str(source), "-o", str(glb)]) == 0
    before = glb.read_bytes()
    assert main(["convert", str(glb), "-o", str(glb)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err and glb.read_bytes() == before


def _strip_extras(data: bytes) -> bytes:
    """A GLB without any "extras": what a viewer other than ombrage reads."""
    (length,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + length])

    def strip(item):
        if isinstance(item, dict):
            item.pop("extras", None)
            for value in item.values():
                strip(value)
        elif isinstance(item, list):
            for value in item:
                strip(value)
    strip(doc)
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    rest = data[20 + length:]
    return b"glTF" + struct.pack("<II", 2, 20 + len(text) + len(rest)) + struct.pack("<I", len(text)) + b"JSON" \
        + text + rest


def _hand_scene():
    objects = [ombrage.SceneObject(ombrage.primitives.sphere(0.6, segments=48, rings=24),
                                   ombrage.Material(ambient=(0.8, 0.3, 0.2), diffuse=(0.8, 0.3, 0.2),
                                                    specular=(0.2, 0.2, 0.2), shininess=40.0),
                                   translate=(0.3, 0.1, 0.0), rotate=(10, 20, 30)),
               ombrage.SceneObject(ombrage.primitives.plane(4.0, divisions=4),
                                   ombrage.Material(ambient=(0.5, 0.5, 0.5), diffuse=(0.5, 0.5, 0.5),
                                                    specular=(0.0, 0.0, 0.0), shininess=1.0),
                                   rotate=(-90, 0, 0), translate=(0, -0.6, 0))]
    lights = [ombrage.PointLight(position=(1.5, 2.0, 2.0), intensity=6.0, attenuation=(0, 0, 1)),
              ombrage.SpotLight(position=(-1, 2, 0.5), direction=(0.4, -1, -0.2), cutoff=35, inner_cutoff=20,
                                exponent=0, attenuation=(0, 0, 1), intensity=3.0),
              ombrage.DirectionalLight(direction=(-0.3, -1, -0.5), intensity=0.3)]
    return ombrage.Scene(objects, lights, ombrage.Camera(position=(0.5, 1.2, 3.5), target=(0, -0.1, 0)),
                         ombrage.RenderSettings(width=120, height=90))


# the gallery's scenes that glTF can express (convert has no note for them), and one more
EXPRESSIBLE = [p for p in FIGURES if not limits(_quiet_load(p))]


@pytest.mark.parametrize("source", EXPRESSIBLE + [None], ids=[p.stem for p in EXPRESSIBLE] + ["hand-built"])
def test_the_gltf_core_alone_renders_close_to_the_scene(tmp_path, source):
    """A scene that glTF can express (no note): read without ombrage's extras, as another
    viewer reads it, it renders within a few 8-bit steps of the scene's image."""
    scene = _hand_scene() if source is None else _quiet_load(source)
    assert limits(scene) == []
    core = tmp_path / "core.glb"
    core.write_bytes(_strip_extras(gltf_bytes(scene)))
    read = _quiet_load(core)
    if source is None:
        assert read.objects[0].material.shininess == pytest.approx(40.0)
        assert read.objects[0].material.specular == pytest.approx([0.2] * 3)
    a = ombrage.render(scene).image().astype(int)
    b = ombrage.render(read, width=scene.render.width, height=scene.render.height).image().astype(int)
    diff = np.abs(a - b).max(axis=2)
    assert a.max() > 100 and np.mean(diff) < 0.5 and np.mean(diff > 2) < 0.01


def test_a_background_is_noted():
    """glTF has no background: a scene with one is not expressible (the core alone renders
    the gallery's fig04 exactly on its objects, 8 to 10 steps off on its background)."""
    scene = _quiet_load(FIGURES[0].parent / "fig04_directional.toml")
    assert [line.split(":")[0] for line in limits(scene)] == ["background = [0.03, 0.03, 0.04]"]


def test_other_readers_read_the_written_file(tmp_path):
    """trimesh, another glTF reader, finds every object where the scene puts it."""
    import trimesh

    scene = _quiet_load(Path(__file__).parent.parent / "examples" / "lights.toml")
    out = tmp_path / "l.glb"
    out.write_bytes(gltf_bytes(scene))
    loaded = trimesh.load(out)
    meshes = loaded.dump(concatenate=False) if hasattr(loaded, "dump") else [loaded]
    boxes = sorted(np.round(m.bounds, 3).tolist() for m in meshes)
    from ombrage.transforms import transform_points

    placed = [transform_points(o.world_from_object(), o.mesh.positions) for o in scene.objects]
    assert boxes == sorted(np.round([p.min(axis=0), p.max(axis=0)], 3).tolist() for p in placed)
