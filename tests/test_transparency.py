"""Transparency and halos (course 4.6), exact whatever the drawing order."""

import dataclasses
import warnings

import numpy as np
import pytest
from analytic import camera_rays, hit_sphere, interior

import ombrage
from ombrage import primitives
from ombrage.kernels.raster import TILE
from ombrage.lights import LightHalo
from ombrage.material import Halo
from ombrage.texture import Texture

ORTHO = ombrage.Camera(projection="orthographic", height=2.0, position=(0, 0, 5), near=0.1, far=20)


def glass(color, opacity, **kw):
    """A surface of exactly this colour (emission only, no lighting) and opacity."""
    return ombrage.Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0), emission=color,
                            opacity=opacity, **kw)


def quad(z, material, size=1.2, offset=(0, 0)):
    return ombrage.SceneObject(primitives.plane(size, 2), material, translate=(*offset, z))


def render(objects, w=40, h=40, camera=ORTHO, **settings):
    scene = ombrage.Scene(objects, [], camera, ombrage.RenderSettings(width=w, height=h, background=(0.1, 0.2, 0.3),
                                                                       **settings))
    return ombrage.render(scene)


@pytest.mark.parametrize("swap", [False, True])
def test_two_overlapping_quads_follow_the_course_formula_in_either_order(swap):
    front = quad(0.5, glass((1.0, 0.0, 0.0), 0.6), offset=(-0.2, 0))
    back = quad(0.0, glass((0.0, 0.0, 1.0), 0.3), offset=(0.2, 0))
    frame = render([back, front] if swap else [front, back])
    bg = np.array([0.1, 0.2, 0.3])
    red, blue = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    behind_blue = 0.3 * blue + 0.7 * bg
    overlap = 0.6 * red + 0.4 * behind_blue                     # I = t I(P) + (1 - t) I(behind P)
    c = frame.color
    assert np.allclose(c[20, 20, :3], overlap, atol=1e-6)         # the centre: both quads
    assert np.allclose(c[20, 4, :3], 0.6 * red + 0.4 * bg, atol=1e-6)   # the red quad alone
    assert np.allclose(c[20, 35, :3], behind_blue, atol=1e-6)     # the blue quad alone
    assert np.allclose(c[20, 20, 3], 1 - 0.4 * 0.7) and np.allclose(c[1, 20, 3], 0)


def test_shuffled_objects_and_triangles_give_a_bit_identical_image():
    rng = np.random.default_rng(0)
    spheres = []
    for k in range(5):
        mesh = primitives.icosphere(0.3, 2)
        material = ombrage.Material(diffuse=tuple(rng.random(3)), opacity=float(0.2 + 0.15 * k), specular=(0.5,) * 3)
        spheres.append(ombrage.SceneObject(mesh, material, translate=tuple(rng.uniform(-0.4, 0.4, 3))))
    lights = [ombrage.AmbientLight(), ombrage.PointLight(position=(1, 2, 3))]
    cam = ombrage.Camera(position=(0, 0, 3))

    def frame(objs):
        return ombrage.render(ombrage.Scene(objs, lights, cam), width=64, height=64).color

    before = frame(spheres)
    shuffled = []
    for obj in reversed(spheres):
        order = rng.permutation(len(obj.mesh.faces))
        mesh = ombrage.Mesh(obj.mesh.positions, obj.mesh.faces[order], obj.mesh.normals)
        shuffled.append(ombrage.SceneObject(mesh, obj.material, translate=obj.translate))
    assert np.array_equal(before, frame(shuffled))
    assert np.array_equal(before, ombrage.render(ombrage.Scene(spheres, lights, cam), width=64, height=64,
                                                 threads=1).color)


def test_interpenetrating_quads_are_composited_in_depth_order_on_each_side():
    # two quads crossing along the line x = 0: A tilted one way, B the other
    a = ombrage.SceneObject(primitives.plane(1.5, 8), glass((1.0, 0, 0), 0.5), rotate=(0, 30, 0))
    b = ombrage.SceneObject(primitives.plane(1.5, 8), glass((0, 1.0, 0), 0.5), rotate=(0, -30, 0))
    frame = render([a, b], w=48, h=48)
    bg = np.array([0.1, 0.2, 0.3])
    red, green = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    red_in_front = 0.5 * red + 0.5 * (0.5 * green + 0.5 * bg)
    green_in_front = 0.5 * green + 0.5 * (0.5 * red + 0.5 * bg)
    # rotating +30 about Y brings A's -x side towards the camera (+z)
    assert np.allclose(frame.color[24, 12, :3], red_in_front, atol=1e-6)
    assert np.allclose(frame.color[24, 36, :3], green_in_front, atol=1e-6)


def test_opacity_one_through_the_layers_equals_the_opaque_path():
    mesh = primitives.torus()
    lights = [ombrage.AmbientLight(), ombrage.PointLight(position=(1, 2, 3))]
    opaque = ombrage.Material(diffuse=(0.6, 0.4, 0.2), specular=(0.4,) * 3)
    layered = ombrage.Material(diffuse=(0.6, 0.4, 0.2), specular=(0.4,) * 3,
                               opacity_map=Texture(np.ones((2, 2, 1)), filter="nearest"))
    assert layered.transparent and not opaque.transparent
    for shading in ("flat", "gouraud", "phong"):
        one = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh, opaque, rotate=(40, 0, 0))], lights),
                             width=64, height=48, shading=shading)
        two = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh, layered, rotate=(40, 0, 0))], lights),
                             width=64, height=48, shading=shading, two_sided=True)
        assert np.array_equal(one.color, two.color), shading


def test_a_glass_sphere_shows_its_front_and_its_back_lit_with_their_own_normals():
    material = ombrage.Material(diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0), ambient=(0, 0, 0), opacity=0.5)
    light = ombrage.DirectionalLight(direction=(0, 0, -1))         # lights faces turned to the camera
    scene = ombrage.Scene([ombrage.SceneObject(primitives.sphere(0.5, 64, 32), material)], [light], ORTHO)
    frame = ombrage.render(scene, width=40, height=40, aovs=("diffuse",))
    # at the centre: front (N.L = 1) at weight 0.5, back: its flipped normal also faces the
    # camera (two-sided), N.L = 1, weight 0.25
    assert np.allclose(frame.color[20, 20, :3], 0.5 * 0.5 + 0.25 * 0.5, atol=2e-3)
    assert np.allclose(frame.color[20, 20, 3], 0.75, atol=1e-6)


@pytest.mark.parametrize("max_layers", [3, 16])
def test_layers_kernel_equals_its_pure_python_twin(max_layers):
    import reference

    from ombrage.pipeline.clipping import clip_faces, clip_planes
    from ombrage.pipeline.vertex import View, gather
    rng = np.random.default_rng(11)
    objects, alpha, color = [], [], []
    for _ in range(14):                          # random glass triangles, crossing each other
        corners = np.column_stack([rng.uniform(-1, 1, (3, 2)), rng.uniform(-0.5, 0.5, 3)])
        alpha.append(rng.uniform(0.1, 0.9))
        color.append(rng.uniform(0, 1, 3))
        objects.append(ombrage.SceneObject(ombrage.Mesh(corners, [[0, 1, 2]]), glass(tuple(color[-1]), alpha[-1])))
    w, h = TILE + 30, TILE + 24                       # 2 x 2 tiles (kernels/layers.py works per tile)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        frame = render(objects, w, h, max_layers=max_layers)
    assert any("max_layers" in str(c.message) for c in caught) == (max_layers == 3)     # merged or not
    cam = ORTHO
    geo = gather(objects, View.of(cam, w, h))
    ri = clip_faces(geo.clip, geo.view_depth, geo.faces, clip_planes(w, h))
    assert len(ri.tris) == len(objects)           # nothing clipped: triangle t is object t
    behind = np.zeros((h, w, 4))
    behind[..., :3] = (0.1, 0.2, 0.3)
    want = reference.composite_layers(ri.clip, ri.tris, w, h, alpha, color, max_layers, behind,
                                      np.full((h, w), np.inf))
    assert np.abs(frame.color - want).max() < 1e-5


def test_lighting_aovs_of_layers_add_up_to_the_composite():
    # a lit transparent quad over a lit opaque one, and a light halo: every term is
    # composited with the same weights, the glow counts as emission
    front = ombrage.Material(ambient=(0.1, 0.05, 0.0), diffuse=(0.3, 0.2, 0.1), specular=(0.2, 0.2, 0.2),
                             emission=(0.05, 0.0, 0.1), shininess=8.0, opacity=0.4)
    back = ombrage.Material(ambient=(0.0, 0.1, 0.1), diffuse=(0.1, 0.3, 0.2), specular=(0.1, 0.1, 0.1))
    lights = [ombrage.AmbientLight(intensity=0.5),
              ombrage.PointLight(position=(0.3, 0.2, 2.0), intensity=0.6, halo=LightHalo(radius=0.5, intensity=0.3))]
    scene = ombrage.Scene([quad(0.5, front), quad(0.0, back, size=1.6)], lights, ORTHO,
                          ombrage.RenderSettings(width=40, height=40))
    names = ("emission", "ambient", "diffuse", "specular")
    frame = ombrage.render(scene, aovs=names)
    total = sum(frame.aovs[n] for n in names)
    assert frame.color[..., :3].max() < 1.0                          # nothing clamped
    assert np.allclose(total, frame.color[..., :3], atol=1e-6)
    # at the centre: the front's diffuse at weight 0.4 over the back's at 0.6
    lit = lights[:1] + [ombrage.PointLight(position=(0.3, 0.2, 2.0), intensity=0.6)]     # no halo

    def alone(obj):
        return ombrage.render(ombrage.Scene([obj], lit, ORTHO, ombrage.RenderSettings(width=40, height=40)),
                              aovs=("diffuse",)).aovs["diffuse"][20, 20]

    alone = [alone(quad(0.5, dataclasses.replace(front, opacity=1.0))), alone(quad(0.0, back, size=1.6))]
    assert np.allclose(frame.aovs["diffuse"][20, 20], 0.4 * alone[0] + 0.6 * alone[1], atol=1e-6)
    assert frame.aovs["emission"][20, 20].sum() > 0.4 * 0.15           # the material's and the glow


@pytest.mark.parametrize("max_layers", [3, 8])
def test_surfaces_only_compositing_equals_the_general_loop(max_layers):
    # without halos, glows or components the compositor runs a copy of its kernel compiled
    # without their code (general=None): the same image, bit for bit, as the general copy
    # (taken when the lighting components are asked), with and without a merged slot
    rng = np.random.default_rng(5)
    lights = [ombrage.AmbientLight(intensity=0.3), ombrage.PointLight(position=(0.5, 0.8, 3.0))]
    objects = [ombrage.SceneObject(primitives.sphere(0.45, 24, 12),
                                   ombrage.Material(diffuse=tuple(rng.uniform(0.2, 0.9, 3)), opacity=o),
                                   translate=(x, y, z))
               for x, y, z, o in zip(rng.uniform(-0.4, 0.4, 6), rng.uniform(-0.4, 0.4, 6),
                                     rng.uniform(-0.3, 0.3, 6), (0.3, 0.5, 0.7, 0.2, 1.0, 0.6))]
    scene = ombrage.Scene(objects, lights, ombrage.Camera(position=(0, 0, 3)),
                          ombrage.RenderSettings(width=48, height=40, max_layers=max_layers))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plain = ombrage.render(scene)
        general = ombrage.render(scene, aovs=("diffuse",))
    assert (plain.color[..., 3] > 0).mean() > 0.2
    assert any("max_layers" in str(c.message) for c in caught) == (max_layers == 3)     # a merged slot or not
    np.testing.assert_array_equal(plain.color, general.color)


def test_an_all_transparent_frame_draws_nothing_in_the_opaque_pass(monkeypatch):
    # nothing opaque: the opaque pass bins no triangle (every tile is only filled with the
    # background), and the layers alone make the frame; an opaque object out of view, which
    # the opaque pass sets up and bins nowhere either, changes nothing
    from ombrage.pipeline import opaque
    lights = [ombrage.AmbientLight(intensity=0.3), ombrage.PointLight(position=(0.5, 0.5, 2.0),
                                                                    halo=LightHalo(radius=0.4, intensity=0.5))]
    shiny = ombrage.Material(diffuse=(0.6, 0.3, 0.2), specular=(0.3, 0.3, 0.3), opacity=0.5)
    objects = [ombrage.SceneObject(primitives.sphere(0.6, 24, 13), shiny),
               quad(0.3, glass((0.0, 0.4, 0.8), 0.3), offset=(0.3, 0.1)),
               ombrage.SceneObject(primitives.sphere(0.3, 16, 9), ombrage.Material(halo=Halo(density=2.0)),
                                   translate=(-0.4, 0.3, 0.5))]
    settings = ombrage.RenderSettings(width=40, height=36, background=(0.1, 0.2, 0.3))
    aovs = ("depth", "normal", "emission", "ambient", "diffuse", "specular")
    binned = []
    prepare = opaque.prepare

    def counted(*args, **kwargs):
        raster = prepare(*args, **kwargs)
        binned.append(len(raster.bins.items))
        return raster

    monkeypatch.setattr(opaque, "prepare", counted)
    fast = ombrage.render(ombrage.Scene(objects, lights, ORTHO, settings), aovs=aovs)
    assert binned == [0]
    away = ombrage.SceneObject(primitives.sphere(0.2, 8, 5), ombrage.Material(), translate=(50.0, 0.0, 0.0))
    full = ombrage.render(ombrage.Scene(objects + [away], lights, ORTHO, settings), aovs=aovs)
    assert binned == [0, 0]
    assert np.array_equal(fast.color, full.color) and np.array_equal(fast.depth, full.depth)
    for name in aovs[1:]:
        assert np.array_equal(fast.aovs[name], full.aovs[name]), name
    assert fast.color[..., 3].min() == 0.0 and fast.color[..., 3].max() > 0.5


def halo_scene(occluder=False, density=3.0, r=0.5):
    material = ombrage.Material(halo=Halo(color=(1.0, 1.0, 1.0), density=density))
    objs = [ombrage.SceneObject(primitives.sphere(r, 128, 64), material)]
    if occluder:
        objs.append(ombrage.SceneObject(primitives.plane(3.0), ombrage.Material(ambient=(0,) * 3, diffuse=(0,) * 3,
                                                                               specular=(0,) * 3), translate=(0, 0, 1)))
    scene = ombrage.Scene(objs, [], ORTHO, ombrage.RenderSettings(width=64, height=64))
    return ombrage.render(scene)


def test_halo_of_a_sphere_is_one_minus_exp_of_density_times_thickness():
    density, r = 3.0, 0.5
    frame = halo_scene(density=density, r=r)
    origins, dirs = camera_rays(ORTHO, 64, 64)
    hit, p, n = hit_sphere(origins, dirs, np.zeros(3), r)
    inside = interior(hit, 2)
    thickness = 2 * np.sqrt(np.maximum(r * r - (origins[..., 0] ** 2 + origins[..., 1] ** 2), 0))
    expected = 1 - np.exp(-density * thickness)
    # the tessellated sphere is slightly smaller than the exact one: allow its chord error
    assert np.abs(frame.color[inside][:, 0] - expected[inside]).max() < 0.02
    assert np.isclose(frame.color[32, 32, 0], 1 - np.exp(-density * 2 * r), atol=2e-3)
    profile = frame.color[32, 32:, 0]                              # from the centre to the rim
    assert np.all(np.diff(profile) <= 1e-6) and profile[-1] == 0
    last = np.flatnonzero(profile > 0)[-1]
    assert profile[last] < 0.6 * profile[0]                       # falling towards 0 at the rim
    assert np.all(frame.color[~hit][:, 0] == 0)
    assert np.all(halo_scene(occluder=True).color[..., :3] == 0)   # hidden behind an opaque quad


def test_halo_with_the_camera_inside_the_volume():
    material = ombrage.Material(halo=Halo(color=(1, 1, 1), density=1.0))
    cam = ombrage.Camera(position=(0, 0, 0), target=(0, 0, -1), near=0.01, far=10)
    frame = ombrage.render(ombrage.Scene([ombrage.SceneObject(primitives.sphere(1.0, 128, 64), material)], [], cam),
                           width=32, height=32)
    assert np.isclose(frame.color[16, 16, 0], 1 - np.exp(-1.0), atol=5e-3)   # one radius of glow


def test_light_halo_glows_around_the_light_unless_an_opaque_surface_hides_it():
    light = ombrage.PointLight(position=(0, 0, 0), color=(1, 0.5, 0), halo=LightHalo(radius=0.5, intensity=0.8))
    frame = ombrage.render(ombrage.Scene([], [light], ORTHO), width=41, height=41)
    assert np.allclose(frame.color[20, 20, :3], [0.8, 0.4, 0.0], atol=1e-3)
    r = 10 * 2.0 / 41 / 0.5                                       # 10 pixels, over the radius
    assert np.allclose(frame.color[20, 30, :3], np.array([0.8, 0.4, 0.0]) * (1 - r) ** 2, atol=1e-6)
    assert np.all(frame.color[20, 31:, :3] == 0)                  # beyond the radius
    assert 0 < frame.color[20, 25, 0] < 0.8
    wall = ombrage.SceneObject(primitives.plane(3.0), ombrage.Material(ambient=(0,) * 3, diffuse=(0,) * 3, specular=(0,) * 3),
                               translate=(0, 0, 1))
    hidden = ombrage.render(ombrage.Scene([wall], [light], ORTHO), width=41, height=41)
    assert np.all(hidden.color[..., :3] == 0)
    behind = ombrage.SceneObject(primitives.plane(3.0), glass((0, 0, 0), 1.0), translate=(0, 0, -1))
    shown = ombrage.render(ombrage.Scene([behind], [light], ORTHO), width=41, height=41)
    assert np.allclose(shown.color[20, 20, :3], [0.8, 0.4, 0.0], atol=1e-3)


@pytest.mark.parametrize("position", [(0.9, 0.5, -1.0), (-1.6, -0.7, -2.5), (0.0, 0.0, 2.8), (5.0, 0.0, 0.0)])
def test_light_halo_glow_equals_its_formula_at_every_pixel(position):
    # perspective, the light near a border, far away, close to the camera, off screen: the
    # tiles skipped as out of the glow's reach must be exactly those where it is 0
    camera = ombrage.Camera(position=(0, 0, 3), target=(0, 0, 0), fov_y=50)
    radius, w, h = 0.6, 150, 100
    light = ombrage.PointLight(position=position, color=(1, 0.6, 0.2), halo=LightHalo(radius=radius, intensity=0.7))
    frame = ombrage.render(ombrage.Scene([], [light], camera), width=w, height=h)
    origin, direction = camera_rays(camera, w, h)
    to_light = np.asarray(position) - origin
    along = np.einsum("hwc,hwc->hw", to_light, direction)
    r = np.linalg.norm(to_light - along[..., None] * direction, axis=-1) / radius
    glow = np.where((r < 1) & (along > 0), (1 - r) ** 2, 0.0)[..., None] * 0.7 * np.array([1, 0.6, 0.2])
    assert np.abs(frame.color[..., :3] - glow).max() < 1e-5
    assert (glow.max() > 0) == (position != (5.0, 0.0, 0.0))


def test_overflowing_the_layer_budget_warns_and_stays_order_independent():
    quads = [quad(0.1 * k, glass((k / 10, 0.5, 1 - k / 10), 0.3)) for k in range(10)]
    with pytest.warns(UserWarning, match="more than max_layers = 4"):
        few = render(quads, max_layers=4).color
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = render(quads[::-1], max_layers=4).color
    assert np.array_equal(few, again)
    full = render(quads, max_layers=16).color
    # the merged tail still attenuates exactly: the alpha is that of all ten layers
    assert np.allclose(few[20, 20, 3], full[20, 20, 3], atol=1e-6)
    assert np.allclose(few[20, 20, 3], 1 - 0.7 ** 10, atol=1e-6)
    # the tail takes the colour of its nearest layer (k = 6): the error is at most the
    # tail's weight times the spread of the tail's colours (red and blue from 0 to 0.6)
    bound = 0.7 ** 3 * (1 - 0.7 ** 7) * 0.6
    assert 0 < np.abs(few[20, 20, :3] - full[20, 20, :3]).max() <= bound
    assert few[20, 20, 1] == pytest.approx(full[20, 20, 1], abs=1e-6)     # all layers share green


def test_alpha_output_composites_back_to_the_image():
    frame = render([quad(0.0, glass((1.0, 0.5, 0.0), 0.4))])
    rgba = frame.rgba()
    bg = np.array([0.1, 0.2, 0.3])
    over = rgba[..., :3] * rgba[..., 3:] + (1 - rgba[..., 3:]) * bg
    assert np.allclose(over, frame.color[..., :3], atol=1e-6)
    assert np.allclose(rgba[20, 20], [1.0, 0.5, 0.0, 0.4], atol=1e-6)


def test_gltf_alpha_modes_opaque_mask_and_blend():
    # a texture whose alpha is 1 on the left half and 0.3 on the right half
    alpha = np.ones((2, 2, 4))
    alpha[:, 1, 3] = 0.3
    results = {}
    for mode in ("blend", "opaque", "mask"):
        material = glass((1.0, 1.0, 1.0), 1.0, texture=Texture(alpha, filter="nearest"), alpha_mode=mode,
                         alpha_cutoff=0.5)
        frame = render([quad(0.0, material, size=2.0)], w=20, h=20)
        results[mode] = frame.color
    bg = np.array([0.1, 0.2, 0.3])
    assert np.allclose(results["blend"][10, 15, :3], 0.3 + 0.7 * bg, atol=1e-6)
    assert np.allclose(results["opaque"][10, 15, :3], 1.0)                 # alpha ignored
    assert np.allclose(results["mask"][10, 15, :3], bg)                    # below the cutoff: absent
    assert np.allclose(results["mask"][10, 4, :3], 1.0)                    # above: opaque


def test_a_halo_past_the_layer_budget_does_not_glow_to_infinity():
    # nine transparent quads in front of a glowing sphere: with 4 layers its exit is dropped
    quads = [quad(1.0 + 0.05 * k, glass((0.5, 0.5, 0.5), 0.1)) for k in range(9)]
    sphere = ombrage.SceneObject(primitives.sphere(0.5, 64, 32), ombrage.Material(halo=Halo((1, 1, 1), 1.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        few = render(quads + [sphere], max_layers=4).color
    full = render(quads + [sphere], max_layers=16).color
    assert np.all(np.isfinite(few)) and few[20, 20, 0] <= full[20, 20, 0] + 1e-6
