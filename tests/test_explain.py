"""explain(scene, x, y): the lighting equation at a pixel, checked against the rendered pixels.

Its components must equal the components AOVs (which the kernels compute), its colour the
frame's, and its terms must add up, for every shading and reflection model, light type,
transparent layers, halos, textures and supersampling.
"""

import dataclasses
import warnings

import numpy as np
import pytest

import ombrage
from ombrage import primitives
from ombrage.explain import explain
from ombrage.gallery.build import figures_folder
from ombrage.lights import LightHalo
from ombrage.material import Halo

COMPONENTS = ("emission", "ambient", "diffuse", "specular")
LIGHTS = [ombrage.AmbientLight(intensity=0.15),
          ombrage.PointLight(position=(1.5, 1.2, 2.0), intensity=0.8, attenuation=(1.0, 0.1, 0.05)),
          ombrage.SpotLight(position=(-0.5, 1.5, 1.5), direction=(0.3, -1.0, -1.0), cutoff=35, exponent=6,
                            color=(1.0, 0.8, 0.6)),
          ombrage.DirectionalLight(direction=(0.5, -0.3, -1.0), intensity=0.4, color=(0.6, 0.7, 1.0)),
          ombrage.AreaLight(position=(0.0, 2.0, 0.5), samples=4, intensity=0.5),
          ombrage.PointLight(position=(-1.5, 0.2, 1.0), direction=(1, 0, -0.5), exponent=3, intensity=0.5)]


def scene_of(objects, lights=LIGHTS, camera=None, **settings):
    settings = {"width": 40, "height": 30, **settings}
    return ombrage.Scene(objects, list(lights), camera or ombrage.Camera(position=(0.3, 0.4, 2.6)),
                         ombrage.RenderSettings(**settings))


def sphere_and_floor(**material):
    ball = ombrage.SceneObject(primitives.sphere(0.6, 24, 12),
                               ombrage.Material(diffuse=(0.8, 0.5, 0.3), specular=(0.6, 0.6, 0.6), shininess=20,
                                                emission=(0.02, 0.0, 0.05), **material))
    floor = ombrage.SceneObject(primitives.plane(4.0, 3), ombrage.Material(diffuse=(0.5, 0.6, 0.5), shininess=7.5),
                                rotate=(-90, 0, 0), translate=(0, -0.6, 0))
    return [ball, floor]


def check_scene(scene, stride=1):
    """Every stride-th pixel explained: components == AOVs (bit for bit, float32), colour ==
    the frame's, the colour recomputed from the terms == the frame's, the terms add up."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frame = ombrage.render(scene, aovs=COMPONENTS)
    aov = np.stack([frame.aovs[name] for name in COMPONENTS])
    records = []
    for y in range(0, scene.render.height, stride):
        for x in range(0, scene.render.width, stride):
            e = explain(scene, x, y, frame=frame)
            got = np.array([getattr(e, name) for name in COMPONENTS], dtype=np.float32)
            assert np.array_equal(got, aov[:, y, x]), (x, y, got, aov[:, y, x])
            assert e.color == [float(c) for c in frame.color[y, x, :3]]
            recomputed = np.clip(np.float32(e.unclamped), 0, 1)
            assert np.abs(recomputed - frame.color[y, x, :3]).max() <= 1e-7, (x, y)
            assert np.allclose(e.total, np.sum([getattr(e, n) for n in COMPONENTS], axis=0), rtol=0, atol=1e-12)
            assert e.alpha == pytest.approx(float(frame.color[y, x, 3]), abs=1e-6)
            for s in [e.surface] + [layer.surface for layer in e.layers if layer.surface]:
                if s is not None:
                    check_surface(s)
            records.append(e)
    return frame, records


def check_surface(s):
    """A fragment's terms add up: the point sums are the lights' sums, the total the sum of
    the four components, Gouraud's blend the weights times the vertex values."""
    parts = np.array([s.emission, s.ambient, s.diffuse, s.specular])
    assert np.allclose(parts.sum(axis=0), s.total, rtol=0, atol=1e-12)
    for point in s.points:
        lights_d = np.sum([t.diffuse for t in point.lights], axis=0) if point.lights else np.zeros(3)
        lights_s = np.sum([t.specular for t in point.lights], axis=0) if point.lights else np.zeros(3)
        assert np.allclose(lights_d, point.diffuse, rtol=1e-12, atol=1e-15)
        assert np.allclose(lights_s, point.specular, rtol=1e-12, atol=1e-15)
    k = np.array(s.maps["k_ad"]) if s.maps else np.ones(3)
    if s.shading == "gouraud":
        assert s.weights == s.barycentrics
        blend = sum(w * np.array(p.diffuse) for w, p in zip(s.weights, s.points))
        assert np.allclose(blend * k, s.diffuse, rtol=1e-12, atol=1e-15)
    else:
        assert s.weights is None and len(s.points) == 1
        assert np.allclose(np.array(s.points[0].diffuse) * k, s.diffuse, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("reflection", ["lambert", "phong", "blinn-phong"])
def test_explain_matches_the_rendered_pixels_for_every_shading_and_reflection_model(shading, reflection):
    _, records = check_scene(scene_of(sphere_and_floor(), shading=shading, reflection=reflection), stride=2)
    lit = [r for r in records if r.surface is not None]
    assert len(lit) > 100 and any(r.surface is None for r in records)
    assert {r.surface.shading for r in lit} == {shading}
    types = {t.type for r in lit for p in r.surface.points for t in p.lights}
    assert types == {"point", "spot", "directional", "area"}           # every light type took part
    assert any(np.any(np.array(r.specular) > 1e-3) for r in lit) == (reflection != "lambert")


def test_each_light_type_alone_gives_its_own_terms():
    for light in LIGHTS[1:]:
        _, records = check_scene(scene_of(sphere_and_floor(), lights=[light]), stride=3)
        terms = [t for r in records if r.surface for t in r.surface.points[0].lights]
        assert terms and all(t.light == 0 for t in terms)
        if isinstance(light, ombrage.DirectionalLight):
            assert all(t.distance is None and t.attenuation == 1.0 for t in terms)
        if isinstance(light, ombrage.SpotLight):
            assert {t.spot == 0.0 for t in terms} == {True, False}        # inside and outside the cone
        if isinstance(light, ombrage.AreaLight):
            assert {t.sample for t in terms} == set(range(light.samples))


def test_flat_shading_lights_the_facet_centroid_with_its_geometric_normal():
    scene = scene_of(sphere_and_floor(), shading="flat")
    e = explain(scene, 20, 14)
    s = e.surface
    mesh = scene.objects[s.object].mesh
    corners = mesh.positions[s.vertices]                # the sphere is not moved: object = world
    assert s.points[0].at == "facet centre"
    assert np.allclose(s.points[0].p, corners.mean(axis=0), atol=1e-12)
    n = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    assert np.allclose(s.points[0].n, n / np.linalg.norm(n), atol=1e-12)


def test_gouraud_lights_the_three_vertices():
    scene = scene_of(sphere_and_floor(), shading="gouraud")
    s = explain(scene, 20, 14).surface
    mesh = scene.objects[s.object].mesh
    assert [p.at for p in s.points] == [f"vertex {v}" for v in s.vertices]
    assert np.allclose([p.p for p in s.points], mesh.positions[s.vertices], atol=1e-12)
    assert np.allclose([p.n for p in s.points], mesh.vertex_normals[s.vertices], atol=1e-12)


def test_phong_interpolates_the_point_and_the_normal():
    scene = scene_of(sphere_and_floor(), shading="phong")
    s = explain(scene, 20, 14).surface
    mesh = scene.objects[s.object].mesh
    w = np.array(s.barycentrics)
    assert np.allclose(s.points[0].p, w @ mesh.positions[s.vertices], atol=1e-12)
    n = w @ mesh.vertex_normals[s.vertices]
    assert np.allclose(s.points[0].n, n / np.linalg.norm(n), atol=1e-12)


def glass_scene(max_layers=8, **settings):
    panes = [ombrage.SceneObject(primitives.plane(1.4, 2), ombrage.Material(diffuse=c, opacity=t, emission=(0.05, 0, 0)),
                                 translate=(0.1 * k, 0, 0.3 * k - 0.2), rotate=(0, 15 * k, 0))
             for k, (c, t) in enumerate([((0.9, 0.2, 0.2), 0.5), ((0.2, 0.9, 0.2), 0.35), ((0.2, 0.2, 0.9), 0.6),
                                         ((0.9, 0.9, 0.2), 0.25)])]
    return scene_of(sphere_and_floor() + panes, max_layers=max_layers, background=(0.1, 0.15, 0.2), **settings)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_transparent_layers_each_with_its_weight(shading):
    _, records = check_scene(glass_scene(shading=shading), stride=2)
    layered = [r for r in records if r.layers]
    assert any(len(r.layers) == 4 for r in layered)
    for r in layered:
        t = 1.0
        for layer in r.layers:                          # T_{k+1} = T_k (1 - t_k), weight T_k t_k
            assert layer.transmittance == pytest.approx(t, abs=1e-12)
            assert layer.weight == pytest.approx(t * layer.alpha, abs=1e-12)
            assert layer.surface.back in (True, False)
            t *= 1.0 - layer.alpha
        assert r.behind == pytest.approx(t, abs=1e-12)


def test_layers_past_max_layers_are_merged_as_the_renderer_merges_them():
    _, records = check_scene(glass_scene(max_layers=2), stride=2)
    merged = [r for r in records if any(layer.kind == "merged" for layer in r.layers)]
    assert merged and all(len(r.layers) == 2 and r.layers[1].kind == "merged" for r in merged)


def test_halo_volumes_and_light_halos_add_their_glow():
    cloud = ombrage.SceneObject(primitives.icosphere(0.4, 2), ombrage.Material(halo=Halo((1.0, 0.6, 0.2), 3.0)),
                                translate=(0.5, 0.3, 0.6))
    lights = LIGHTS[:2] + [ombrage.PointLight(position=(-0.6, 0.5, 0.8), halo=LightHalo(0.5, 0.8))]
    _, records = check_scene(scene_of(sphere_and_floor() + [cloud], lights=lights), stride=1)
    kinds = {g.kind for r in records for g in r.glows}
    assert kinds == {"halo volume", "light halo"}
    assert any(layer.kind == "halo entry" for r in records for layer in r.layers)


def test_textures_vertex_colours_and_maps():
    ball, floor = sphere_and_floor(texture=ombrage.checker(4, filter="bilinear"),
                                   specular_map=ombrage.uv_grid(4, filter="nearest"))
    floor.material = dataclasses.replace(floor.material, texture=ombrage.checker(8),
                                         emission_map=ombrage.uv_grid(2), emission=(0.2, 0.2, 0.2))
    tri = primitives.plane(0.8, 2)
    tri.colors = np.random.default_rng(1).random((len(tri.positions), 3))
    coloured = ombrage.SceneObject(tri, ombrage.Material(opacity_map=ombrage.checker(2)), translate=(0.5, 0.2, 0.7))
    _, records = check_scene(scene_of([ball, floor, coloured]), stride=1)
    maps = [s.maps for r in records for s in [r.surface] + [layer.surface for layer in r.layers] if s and s.maps]
    assert {slot for m in maps for slot in m["samples"]} == {"texture", "specular_map", "emission_map", "opacity_map"}
    assert any("vertex_color" in m for m in maps)


def test_back_faces_two_sided_orthographic_affine_and_clipped():
    half = ombrage.SceneObject(primitives.cylinder(0.5, 1.2, 16), ombrage.Material(diffuse=(0.7, 0.7, 0.2)),
                               rotate=(60, 0, 0))
    check_scene(scene_of([half], two_sided=True), stride=1)
    ortho = ombrage.Camera(projection="orthographic", height=2.5, position=(0.3, 0.4, 2.6))
    check_scene(scene_of(sphere_and_floor(), camera=ortho, two_sided=True), stride=2)
    check_scene(scene_of(sphere_and_floor(), perspective_correct=False, shading="gouraud"), stride=2)
    near = ombrage.Camera(position=(0.0, -0.3, 1.5), target=(0, -0.6, 0), near=0.9)    # the floor crosses near
    _, records = check_scene(scene_of(sphere_and_floor(), camera=near, cull_backfaces=True), stride=2)
    assert any(r.surface is not None for r in records)


def test_supersampled_pixels_explain_each_sample():
    scene = scene_of(sphere_and_floor(), samples=4, width=20, height=15)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frame = ombrage.render(scene, aovs=COMPONENTS)
    for y, x in [(7, 10), (3, 4), (12, 18), (0, 0)]:
        e = explain(scene, x, y, frame=frame)
        assert len(e.samples) == 4 and [s.width for s in e.samples] == [40] * 4
        for name in COMPONENTS:                          # the box filter of the samples' values
            assert np.allclose(getattr(e, name), frame.aovs[name][y, x], rtol=0, atol=2e-7)
        assert e.color == [float(c) for c in frame.color[y, x, :3]]


def test_a_scene_file_and_the_text():
    scene = ombrage.load_scene(figures_folder() / "fig08_n_020.toml")
    e = explain(scene, scene.render.width // 2, scene.render.height // 2)
    text = "\n".join(e.lines())
    for word in ("N.L", "F_a(d)", "specular", "clamp"):
        assert word in text
    assert e.to_dict()["surface"]["points"][0]["lights"]


@pytest.mark.parametrize("x, y", [(-1, 0), (0, 30), (40, 0), (1.5, 2), (True, 0)])
def test_a_pixel_outside_the_image_is_a_scene_error(x, y):
    with pytest.raises(ombrage.SceneError, match="must be a pixel"):
        explain(scene_of(sphere_and_floor()), x, y)


def test_pixel_centres_on_shared_edges_and_depth_ties_follow_the_rasterizer():
    """Edges through pixel centres (the top-left rule decides) and two coplanar planes (the
    lower triangle wins a depth tie): the probe must choose as the rasterizer does."""
    ortho = ombrage.Camera(projection="orthographic", height=2.0, position=(0.0625, 0.0625, 3))   # 8 px per unit
    rng = np.random.default_rng(3)
    grid = primitives.plane(1.0, 4)                      # vertices every 2 pixels, through pixel centres
    faces = [ombrage.SceneObject(ombrage.Mesh(grid.positions, grid.faces[k:k + 1], grid.normals),
                                 ombrage.Material(emission=tuple(rng.random(3)), diffuse=(0, 0, 0), ambient=(0, 0, 0),
                                                  specular=(0, 0, 0)))
             for k in range(len(grid.faces))]
    twin = ombrage.SceneObject(primitives.plane(1.0, 4), ombrage.Material(emission=(1, 1, 1)))   # under them, same z
    scene = scene_of(faces + [twin], lights=[], camera=ortho, width=16, height=16)
    _, records = check_scene(scene)
    assert {r.surface.object for r in records if r.surface} == set(range(len(faces)))     # never the twin
