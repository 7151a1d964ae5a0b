"""A spot's inner_cutoff (glTF's smooth edge, KHR_lights_punctual): the kernels against the
readable lighting equation, the formula itself, and that a spot without it is unchanged."""

import numpy as np
import pytest

import ombrage
from ombrage import lighting as equation
from ombrage.explain import explain
from ombrage.io.scene_writer import scene_toml
from ombrage.kernels import shading
from ombrage.kernels.bundles import Lighting
from ombrage.layout import L_COS_CUTOFF, L_COS_INNER, PHONG_SHADING, REFLECTION_MODELS
from ombrage.lights import pack_lights
from ombrage.material import Material


def _kernel_sums(lights, p, n, eye, reflection, shininess=17.0):
    packed = pack_lights(lights)
    out = np.empty((len(p), 6))
    lighting = Lighting(lights=packed.table, ambient=packed.ambient, shading=PHONG_SHADING,
                        reflection=REFLECTION_MODELS[reflection], two_sided=False, eye=eye, ortho=False,
                        forward=np.zeros(3))
    material = Material(diffuse=(1, 1, 1), specular=(1, 1, 1), shininess=shininess)
    shading.light_points(0, len(p), np.arange(len(p)), p, n, np.zeros(len(p), np.int32), material.packed()[None], lighting, None,
                         out, 0)
    return out


@pytest.mark.parametrize("reflection", ["lambert", "phong", "blinn-phong"])
def test_inner_cutoff_kernel_matches_the_readable_equation(reflection):
    rng = np.random.default_rng(3)
    lights = [ombrage.SpotLight(position=(0, 2, 0), cutoff=40, inner_cutoff=15, exponent=2),
              ombrage.SpotLight(position=(0.5, 2, 0.3), direction=(0.1, -1, 0), cutoff=25, inner_cutoff=0,
                                exponent=0),
              ombrage.PointLight(position=(-1, 1, 0), attenuation=(0, 0, 1), range=2.2),
              ombrage.SpotLight(position=(1, 1.5, -1), cutoff=60, inner_cutoff=30, range=2.5, exponent=1)]
    p = np.column_stack([rng.uniform(-2, 2, 400), np.zeros(400), rng.uniform(-2, 2, 400)])
    n = np.tile([0.0, 1.0, 0.0], (400, 1))
    eye = np.array([0.2, 3.0, 1.0])
    v = (eye - p) / np.linalg.norm(eye - p, axis=1, keepdims=True)
    out = _kernel_sums(lights, p, n, eye, reflection)
    diffuse, specular = equation.light_sums(p, n, v, lights, reflection, 17.0)
    assert np.allclose(out[:, :3], diffuse, atol=1e-12) and np.allclose(out[:, 3:], specular, atol=1e-12)
    cos_a = 2 / np.linalg.norm(p - [0, 2, 0], axis=1)             # first spot: angle to its axis
    edge = (cos_a < np.cos(np.radians(15))) & (cos_a > np.cos(np.radians(40)))
    assert edge.sum() > 20 and (diffuse[edge, 0] > 0).all()       # the smooth edge is sampled


def test_inner_cutoff_is_gltf_smooth_falloff():
    """S = max(0, cos a)^exponent * t^2, t = (cos a - cos outer) / (cos inner - cos outer) in [0, 1]."""
    spot = ombrage.SpotLight(position=(0, 0, 0), direction=(0, 0, -1), cutoff=30, inner_cutoff=10, exponent=0,
                             attenuation=(1, 0, 0))
    angles = np.radians([0, 5, 10, 15, 20, 25, 29.9, 30.1, 60])
    p = np.column_stack([np.sin(angles), np.zeros_like(angles), -np.cos(angles)])
    _, radiance = spot.illuminate(p)
    t = np.clip((np.cos(angles) - np.cos(np.radians(30))) / (np.cos(np.radians(10)) - np.cos(np.radians(30))), 0, 1)
    assert np.allclose(radiance[:, 0], t * t, atol=1e-12)
    assert radiance[0, 0] == radiance[2, 0] == 1.0 and radiance[-2:, 0].tolist() == [0.0, 0.0]
    assert 0 < radiance[4, 0] < 1


def test_range_is_gltf_window():
    """glTF's range (KHR_lights_punctual): F_a(d) (1 - (d/range)^4)^2, nothing at d >= range."""
    light = ombrage.PointLight(position=(0, 0, 0), attenuation=(0, 0, 1), range=2.0)
    d = np.array([0.5, 1.0, 1.5, 1.99, 2.0, 3.0])
    _, radiance = light.illuminate(np.column_stack([d, np.zeros(6), np.zeros(6)]))
    assert np.allclose(radiance[:, 0], np.clip(1 - (d / 2) ** 4, 0, 1) ** 2 / d ** 2, atol=1e-12)
    assert radiance[-2:, 0].tolist() == [0.0, 0.0] and radiance[3, 0] > 0
    with pytest.raises(ombrage.SceneError) as err:
        ombrage.PointLight(range=0.0).check("lights[0]")
    assert err.value.where == "lights[0].range"


def test_without_inner_cutoff_the_table_and_image_are_unchanged():
    """The default leaves the arithmetic as it was: the new column equals cos_cutoff, and
    inner_cutoff = cutoff (a hard edge) renders the very same bits as no inner_cutoff."""
    hard = ombrage.SpotLight(position=(0, 1.5, 0.5), cutoff=20, exponent=4)
    table = pack_lights([hard]).table
    assert table[0, L_COS_INNER] == table[0, L_COS_CUTOFF] == np.cos(np.radians(20))
    assert pack_lights([ombrage.PointLight()]).table[0, L_COS_INNER] == -2.0
    floor = ombrage.SceneObject(ombrage.primitives.plane(4.0, divisions=8), Material(diffuse=(0.8, 0.8, 0.8)),
                                  rotate=(-90, 0, 0))
    frames = []
    for light in (hard, ombrage.SpotLight(position=(0, 1.5, 0.5), cutoff=20, exponent=4, inner_cutoff=20)):
        scene = ombrage.Scene([floor], [light], ombrage.Camera(position=(0, 3, 3), target=(0, 0, 0)))
        frames.append(ombrage.render(scene, width=64, height=48).color)
    assert np.array_equal(frames[0], frames[1]) and frames[0][..., :3].max() > 0.1
    soft = ombrage.Scene([floor], [ombrage.SpotLight(position=(0, 1.5, 0.5), cutoff=20, exponent=4, inner_cutoff=5)],
                         ombrage.Camera(position=(0, 3, 3), target=(0, 0, 0)))
    assert not np.array_equal(ombrage.render(soft, width=64, height=48).color, frames[0])


def test_inner_cutoff_in_the_scene_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[[lights]]\ntype = "spot"\ncutoff = 30.0\ninner_cutoff = 12.5\n'
                    '[[objects]]\nprimitive = "sphere"\n')
    scene = ombrage.load_scene(path)
    assert scene.lights[0].inner_cutoff == 12.5
    written = tmp_path / "w.toml"
    written.write_text(scene_toml(scene, tmp_path))
    assert "inner_cutoff = 12.5" in written.read_text() and ombrage.load_scene(written).lights == scene.lights
    path.write_text('[[lights]]\ntype = "spot"\ncutoff = 30.0\ninner_cutoff = 31.0\n')
    with pytest.raises(ombrage.SceneError) as err:
        ombrage.load_scene(path)
    assert err.value.where == "lights[0].inner_cutoff" and "to the cutoff, 30" in err.value.what
    from ombrage.keys import get_value, set_value
    scene = ombrage.load_scene(tmp_path / "w.toml")
    set_value(scene, "lights[0].inner_cutoff", 20.0)
    assert get_value(scene, "lights[0].inner_cutoff") == 20.0
    set_value(scene, "lights[0].inner_cutoff", None)
    assert scene.lights[0].inner_cutoff is None


def test_explain_shows_the_smooth_edge():
    floor = ombrage.SceneObject(ombrage.primitives.plane(4.0, divisions=2), Material(), rotate=(-90, 0, 0))
    spot = ombrage.SpotLight(position=(0, 1, 0), cutoff=40, inner_cutoff=10, exponent=0, attenuation=(1, 0, 0))
    scene = ombrage.Scene([floor], [spot], ombrage.Camera(position=(0, 3, 0.01), target=(0, 0, 0)),
                          ombrage.RenderSettings(width=41, height=41))
    frame = ombrage.render(scene)
    point = explain(scene, 20, 31)                  # off the axis, inside the cone
    term = point.surface.points[0].lights[0]
    p = np.asarray(point.surface.points[0].p)
    cos_a = 1 / np.linalg.norm(p - [0, 1, 0])
    t = (cos_a - np.cos(np.radians(40))) / (np.cos(np.radians(10)) - np.cos(np.radians(40)))
    assert 0 < t < 1 and term.spot == pytest.approx(t * t, abs=1e-9)
    assert frame.color[31, 20, 0] > 0
