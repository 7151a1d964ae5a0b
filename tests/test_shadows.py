"""Cast shadows (issue 19, docs/shadows.md): shadow maps against exact answers.

A sphere above (or on) a floor under a point light, a directional light and a spot: the
floor's shadow is where the segment from the floor's point to the light meets the sphere
(ray-sphere intersection per pixel); an area light's penumbra is the fraction of its
surface that a point sees (dense sampling of the rectangle); transparent casters let
through prod(1 - t); nothing changes when no light casts shadows.
"""

import json
import warnings

import numpy as np
import pytest
from analytic import camera_rays, hit_plane, hit_sphere, interior

import ombrage
from ombrage import lighting as equation
from ombrage import primitives
from ombrage.errors import SceneError
from ombrage.explain import explain
from ombrage.io.scene_writer import scene_dict, write_scene
from ombrage.keys import describe, get_value, set_value
from ombrage.material import Halo
from ombrage.pipeline import shadows as stage
from ombrage.pipeline.vertex import View, gather

R = 0.5
ABOVE, RESTING = np.array([0.0, 0.7, 0.0]), np.array([0.0, R, 0.0])
FLOOR = ombrage.Material(ambient=(0.2,) * 3, diffuse=(0.8,) * 3, specular=(0.0,) * 3)
BALL = ombrage.Material(ambient=(0.2,) * 3, diffuse=(0.7,) * 3, specular=(0.3,) * 3, shininess=20.0)
CAMERA = ombrage.Camera(position=(0.3, 2.2, 3.2), target=(0.0, 0.2, 0.0), fov_y=50.0)
AMBIENT = 0.2
LIT = 2 / 255 + 1e-6                    # the tolerance, and float32 rounding


def scene(lights, centre=ABOVE, ball=BALL, shading="phong", width=200, height=150, extra=()):
    """A 4 x 4 floor (y = 0) and a sphere of radius R (128 x 64) at ``centre``, an ambient light."""
    floor = ombrage.SceneObject(primitives.plane(4.0), FLOOR, rotate=(-90.0, 0.0, 0.0), name="floor")
    sphere = ombrage.SceneObject(primitives.sphere(R, 128, 64), ball, translate=tuple(centre), name="ball")
    return ombrage.Scene([floor, sphere, *extra], [ombrage.AmbientLight(intensity=AMBIENT), *lights], CAMERA,
                         ombrage.RenderSettings(width=width, height=height, shading=shading))


def render(sc, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.render(sc, **kw)


def without_shadows(sc):
    """The same scene, every light's shadows off (its image: the local model)."""
    import dataclasses

    return ombrage.Scene(sc.objects, [dataclasses.replace(light, shadows=False) if hasattr(light, "shadows") else light
                                      for light in sc.lights], sc.camera, sc.render)


def sees(p, target, centres):
    """(H, W) bool: the segments from points p (H, W, 3) to target (a point, or a direction
    (the light's travel) for a directional light: ``target`` = ("dir", d)) miss every sphere."""
    if isinstance(target, tuple) and target[0] == "dir":
        d = -np.asarray(target[1], float) / np.linalg.norm(target[1])
        d, far = np.broadcast_to(d, p.shape), np.full(p.shape[:-1], np.inf)
    else:
        d = np.asarray(target, float) - p
        far = np.linalg.norm(d, axis=-1)
        d = d / far[..., None]
    clear = np.ones(p.shape[:-1], bool)
    for c in centres:
        oc = p - c
        b = np.einsum("...k,...k", oc, d)
        disc = b * b - (np.einsum("...k,...k", oc, oc) - R * R)
        root = np.sqrt(np.maximum(disc, 0.0))
        clear &= ~((disc > 0) & (-b + root > 0) & (-b - root < far))
    return clear


def target_of(light):
    return ("dir", light.direction) if isinstance(light, ombrage.DirectionalLight) else light.position


def floor_pixels(sc, centres):
    """(mask, points): the pixels whose centre sees the floor (not a sphere), one pixel in
    from its edges and from the spheres' outlines, and the floor's points there."""
    o, d = camera_rays(sc.camera, sc.render.width, sc.render.height)
    t, p = hit_plane(o, d, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    on = np.isfinite(t) & (np.abs(p[..., 0]) < 2.0) & (np.abs(p[..., 2]) < 2.0)
    for c in centres:
        on &= ~hit_sphere(o, d, c, R)[0]
    return interior(on, 1), p


def agreement(frame, local, lit, mask):
    """(share, count, in shadow): the share of the count pixels of mask, away from a
    1-pixel band along the boundary of ``lit`` (the exact answer), whose colour is the
    local model's where lit and the ambient term alone where not, within 2/255; and that
    share among the pixels in shadow alone (the issue asks 99 % of the floor's pixels; the
    shadow is a small part of them)."""
    band = ~(interior(lit, 1) | interior(~lit, 1))
    region = mask & ~band
    shadowed = FLOOR.ambient[0] * AMBIENT
    expect = np.where(lit[..., None], local.color[..., :3], shadowed)
    ok = np.all(np.abs(frame.color[..., :3] - expect) <= LIT, axis=2)
    return ok[region].mean(), region.sum(), ok[region & ~lit].mean()


def lit_side_error(frame, local, sc, centre, light):
    """The largest colour difference to the local model over the sphere's pixels that face
    the light (nothing else is in between: the lit side), one pixel in from its outline."""
    o, d = camera_rays(sc.camera, sc.render.width, sc.render.height)
    hit, p, n = hit_sphere(o, d, centre, R)
    if isinstance(light, ombrage.DirectionalLight):
        facing = n @ (-np.asarray(light.direction) / np.linalg.norm(light.direction)) > 0
    else:
        facing = np.einsum("...k,...k", n, np.asarray(light.position) - p) > 0
    region = interior(hit, 1) & facing
    assert region.sum() > 500
    return np.abs(frame.color[..., :3] - local.color[..., :3]).max(axis=2)[region].max()


POINT = ombrage.PointLight(position=(1.0, 2.6, 0.8), shadows=True)
LOW_POINT = ombrage.PointLight(position=(0.9, 1.0, 0.6), shadows=True)          # inside the scene's box: a cube
SUN = ombrage.DirectionalLight(direction=(-0.5, -1.0, -0.3), shadows=True)
SPOT = ombrage.SpotLight(position=(-0.8, 2.5, 0.9), direction=(0.3, -1.0, -0.35), cutoff=45.0, exponent=2.0,
                         shadows=True)
ANALYTIC = {"point": POINT, "point-cube": LOW_POINT, "directional": SUN, "spot": SPOT}


def maps_of(sc):
    view = View.of(sc.camera, sc.render.width, sc.render.height)
    geo = gather(sc.objects, view)
    return stage.light_maps(sc.lights, geo, stage.casters(geo), sc.render.width, sc.render.height)


@pytest.mark.parametrize("name", list(ANALYTIC))
@pytest.mark.parametrize("centre", [ABOVE, RESTING], ids=["above", "resting"])
def test_the_shadow_on_the_floor_is_the_exact_one_and_the_lit_side_has_no_acne(name, centre):
    light = ANALYTIC[name]
    sc = scene([light], centre)
    frame, local = render(sc), render(without_shadows(sc))
    mask, p = floor_pixels(sc, [centre])
    lit = sees(p, target_of(light), [centre])
    share, count, dark = agreement(frame, local, lit, mask)
    assert count > 10_000 and (~lit & mask).sum() > 300
    assert share >= 0.99 and dark >= 0.99, (share, dark)
    assert lit_side_error(frame, local, sc, centre, light) <= LIT
    kinds = [(m.view.ortho, m.cube) for m in maps_of(sc)]
    assert kinds == {"point": [(False, False)], "point-cube": [(False, True)] + [(False, False)] * 5,
                     "directional": [(True, False)], "spot": [(False, False)]}[name]


@pytest.mark.parametrize("name", ["point", "directional"])
def test_a_coarse_sphere_shows_no_terminator_acne(name):
    """A 16 x 8 sphere: near the terminator its flat facets would shadow their neighbours
    (the lit side more than 2/255 off the local model at 150 to 220 pixels without the
    lift of kernels/shadows.shadow_point); every pixel the local model lights is the same."""
    light = ANALYTIC[name]
    sc = scene([light])
    sc.objects[1] = ombrage.SceneObject(primitives.sphere(R, 16, 8), BALL, translate=tuple(ABOVE), name="ball")
    frame, local = render(sc), render(without_shadows(sc), aovs="diffuse")
    alone = render(ombrage.Scene(sc.objects[1:], sc.lights, sc.camera, sc.render))
    region = interior((alone.depth < np.inf) & (local.aovs["diffuse"][..., 0] > 0), 1)
    assert region.sum() > 1000
    assert np.abs(frame.color[..., :3] - local.color[..., :3]).max(axis=2)[region].max() <= LIT


def test_the_check_fails_for_a_shadow_in_the_wrong_place():
    """The agreement above can fail: the exact shadow of a light 20 cm away (3 pixels) disagrees."""
    sc = scene([POINT])
    frame, local = render(sc), render(without_shadows(sc))
    mask, p = floor_pixels(sc, [ABOVE])
    wrong = sees(p, np.asarray(POINT.position) + (0.2, 0.0, 0.0), [ABOVE])
    share, _, dark = agreement(frame, local, wrong, mask)
    assert share > 0.99 and dark < 0.95                        # the floor as a whole hardly notices


@pytest.mark.parametrize("kw, what", [({"shadow_bias": 0.0}, "acne"), ({"shadow_map_size": 96}, "blur")])
def test_the_check_fails_without_a_bias_or_with_a_coarse_map(kw, what):
    import dataclasses

    light = dataclasses.replace(POINT, **kw)
    sc = scene([light])
    frame, local = render(sc), render(without_shadows(sc))
    mask, p = floor_pixels(sc, [ABOVE])
    share, _, dark = agreement(frame, local, sees(p, light.position, [ABOVE]), mask)
    assert min(share, dark) < 0.99, what


def test_a_point_light_casts_shadows_in_every_direction():
    """A light among four spheres at the floor's level: shadows in four directions through
    four faces of its cube."""
    centres = [np.array(c) for c in ((1.0, 0.55, 0.0), (-1.0, 0.55, 0.0), (0.0, 0.55, 1.0), (0.0, 0.55, -1.0))]
    balls = [ombrage.SceneObject(primitives.sphere(R, 96, 48), BALL, translate=tuple(c)) for c in centres[1:]]
    light = ombrage.PointLight(position=(0.0, 0.75, 0.0), shadows=True)
    sc = scene([light], centres[0], extra=balls)
    sc.camera = ombrage.Camera(position=(0.0, 4.5, 0.01), target=(0.0, 0.0, 0.0), fov_y=50.0)
    frame, local = render(sc), render(without_shadows(sc))
    mask, p = floor_pixels(sc, centres)
    lit = sees(p, light.position, centres)
    share, _, dark = agreement(frame, local, lit, mask)
    assert share >= 0.99 and dark >= 0.99, (share, dark)
    for c in centres:                               # a shadow behind each sphere, away from the light
        behind = p[..., [0, 2]] @ c[[0, 2]] > 1.6
        assert (~lit & mask & behind).sum() > 100
    assert sum(m.view.width > 0 for m in maps_of(sc)) == 6


def test_halo_volumes_cast_no_shadow_and_a_plane_alone_none_either():
    """Nothing to cast: the image is the local model's bit for bit (V is exactly 1)."""
    haze = ombrage.SceneObject(primitives.sphere(0.4, 24, 12), ombrage.Material(halo=Halo((1.0, 0.8, 0.5), 2.0)),
                               translate=(0.0, 1.5, 0.0))
    floor = ombrage.SceneObject(primitives.plane(4.0), FLOOR, rotate=(-90.0, 0.0, 0.0))
    for objects in ([floor, haze], [floor]):
        for light in (POINT, SUN, SPOT, LOW_POINT):
            sc = ombrage.Scene(objects, [ombrage.AmbientLight(intensity=AMBIENT), light], CAMERA,
                               ombrage.RenderSettings(width=120, height=90))
            frame = render(sc, aovs="shadow")
            assert np.array_equal(frame.color, render(without_shadows(sc)).color)
            covered = frame.depth < np.inf
            assert np.all(frame.aovs["shadow"][covered] == 1.0) and np.all(frame.aovs["shadow"][~covered] == 0.0)


# --- an extended source ---------------------------------------------------------------

def seen_fraction(p, points, centres):
    return np.mean([sees(p, s, centres) for s in points], axis=0)


def area(samples):
    return ombrage.AreaLight(position=(0.6, 2.4, 0.5), u=(0.8, 0.0, 0.0), v=(0.0, 0.0, 0.8), samples=samples,
                             shadows=True)


def test_an_area_light_s_penumbra_is_the_share_of_its_surface_a_point_sees():
    light = area(64)
    sc = scene([light])
    frame = render(sc, aovs="shadow")
    v = frame.aovs["shadow"][..., 0]
    mask, p = floor_pixels(sc, [ABOVE])
    g = (np.arange(32) + 0.5) / 32 - 0.5                        # the rectangle, densely
    dense = [np.add(light.position, a * np.asarray(light.u) + b * np.asarray(light.v)) for a in g for b in g]
    exact = seen_fraction(p, dense, [ABOVE])
    penumbra = mask & (exact > 0.02) & (exact < 0.98)
    assert penumbra.sum() > 1000
    error = np.abs(v - exact)
    assert error[mask].max() <= 0.06 and error[penumbra].mean() <= 0.02, (error[mask].max(), error[penumbra].mean())
    hard = seen_fraction(p, [light.position], [ABOVE])           # a point light's hard shadow is far from it
    assert np.abs(hard - exact)[penumbra].mean() > 0.15


def test_an_area_light_s_samples_each_see_or_not_and_light_the_floor_by_the_equation():
    """V of each sample multiplies its terms (ombrage.lighting's visibility argument): the
    floor lit by 16 samples, each seen or not exactly, is the image, away from each
    sample's 1-pixel band."""
    light = area(16)
    sc = scene([light])
    frame = render(sc, aovs=["shadow", "diffuse"])
    mask, p = floor_pixels(sc, [ABOVE])
    points = light.sample_points()
    each = [sees(p, s, [ABOVE]) for s in points]
    assert np.abs(frame.aovs["shadow"][..., 0] - np.mean(each, axis=0))[mask].max() <= 1.5 / 16
    clear = mask & np.logical_and.reduce([interior(e, 1) | interior(~e, 1) for e in each])
    eye = np.asarray(sc.camera.position)
    pts = p[clear]
    v = (eye - pts) / np.linalg.norm(eye - pts, axis=1, keepdims=True)
    n = np.tile([0.0, 1.0, 0.0], (len(pts), 1))
    terms = equation.lighting(pts, n, v, FLOOR, sc.lights, "blinn-phong", visibility=[e[clear] for e in each])
    error = np.abs(frame.aovs["diffuse"][clear] - terms.diffuse).max(axis=1)
    assert error.max() <= LIT and np.mean(error <= 1e-4) >= 0.99    # PCF's reach is a few texels, not a pixel
    share = np.mean(each, axis=0)[clear]
    assert clear.sum() > 10_000 and ((share > 0) & (share < 1)).sum() > 50      # the penumbra is tested too


# --- transparent casters ----------------------------------------------------------------

@pytest.mark.parametrize("diffuse, passed", [((0.7, 0.7, 0.7), (0.25, 0.25, 0.25)),
                                             ((0.8, 0.4, 0.2), (0.25, 0.25 ** 2, 0.25 ** 4))])
def test_a_transparent_sphere_lets_through_prod_1_minus_t(diffuse, passed):
    """Light through both of the sphere's surfaces (t = 0.5): (1 - t)^2, coloured glass
    (1 - t)^(2 / hue): its hue p_d / max(p_d) absorbs the other channels faster."""
    glass = ombrage.Material(ambient=(0.1,) * 3, diffuse=diffuse, specular=(0.0,) * 3, opacity=0.5)
    sc = scene([SUN], ball=glass)
    frame, local = render(sc, aovs="shadow"), render(without_shadows(sc))
    mask, p = floor_pixels(sc, [ABOVE])
    lit = sees(p, target_of(SUN), [ABOVE])
    inside = interior(~lit, 2) & mask
    assert inside.sum() > 300
    assert np.allclose(frame.aovs["shadow"][inside], passed, atol=1e-6)
    shadowed = FLOOR.ambient[0] * AMBIENT + np.asarray(passed) * (local.color[..., :3] - FLOOR.ambient[0] * AMBIENT)
    assert np.abs(frame.color[..., :3] - shadowed)[inside].max() <= LIT
    outside = interior(lit, 2) & mask
    assert np.array_equal(frame.color[outside], local.color[outside])


# --- flat and Gouraud shading: V where the light is computed ----------------------------

def test_flat_shading_looks_shadows_up_at_facet_centres():
    """Flat shading computes the light once per facet, at its centre: V too. A floor of
    32 x 32 quads: each facet is lit or not as its centre is."""
    floor = ombrage.SceneObject(primitives.plane(4.0, 32), FLOOR, rotate=(-90.0, 0.0, 0.0))
    sphere = ombrage.SceneObject(primitives.sphere(R, 64, 32), BALL, translate=tuple(ABOVE))
    sc = ombrage.Scene([floor, sphere], [ombrage.AmbientLight(intensity=AMBIENT), SUN], CAMERA,
                       ombrage.RenderSettings(width=200, height=150, shading="flat"))
    frame, local = render(sc), render(without_shadows(sc))
    mask, p = floor_pixels(sc, [ABOVE])
    cell = 4.0 / 32
    i, j = np.floor((p[..., 0] + 2.0) / cell), np.floor((p[..., 2] + 2.0) / cell)
    fx, fz = (p[..., 0] + 2.0) / cell - i, (p[..., 2] + 2.0) / cell - j
    lower = fx < fz                                              # which triangle of the quad (the diagonal)
    cx = np.where(lower, i + 1 / 3, i + 2 / 3) * cell - 2.0
    cz = np.where(lower, j + 2 / 3, j + 1 / 3) * cell - 2.0
    centre = np.stack([cx, np.zeros_like(cx), cz], axis=-1)
    lit = sees(centre, target_of(SUN), [ABOVE])
    decided = np.abs(fx - fz) > 0.05                             # off the diagonal, and the centre's V not
    for step in ((0.03, 0, 0), (-0.03, 0, 0), (0, 0, 0.03), (0, 0, -0.03)):   # within PCF's reach of the edge
        decided &= sees(centre + step, target_of(SUN), [ABOVE]) == lit
    share, _, dark = agreement(frame, local, lit, mask & decided)
    assert share >= 0.99 and dark >= 0.99, (share, dark)
    assert (mask & decided & ~lit).sum() > 200


def test_gouraud_shading_looks_shadows_up_at_vertices():
    """Gouraud computes the light at the vertices, V too: on a floor of two triangles no
    vertex is in the sphere's shadow, so neither is the floor (the local model's image)."""
    sc = scene([SUN], shading="gouraud")
    frame, local = render(sc), render(without_shadows(sc))
    mask, _ = floor_pixels(sc, [ABOVE])
    assert np.array_equal(frame.color[mask], local.color[mask])
    e = explain(sc, 100, 120, frame=frame)                      # a floor pixel: its three vertices' V
    assert e.surface.shading == "gouraud" and all(t.visibility == [1.0, 1.0, 1.0]
                                                  for pt in e.surface.points for t in pt.lights)


# --- invariants -------------------------------------------------------------------------

def busy_scene():
    glass = ombrage.Material(diffuse=(0.3, 0.6, 0.9), opacity=0.4)
    extra = [ombrage.SceneObject(primitives.torus(0.3, 0.1, 32, 16), glass, translate=(0.9, 0.4, 0.4)),
             ombrage.SceneObject(primitives.cube(0.4), BALL, translate=(-0.9, 0.2, 0.3), rotate=(0, 30, 0))]
    return scene([POINT, SUN, area(4), LOW_POINT], extra=extra, width=96, height=72)


def test_threads_and_the_order_of_objects_and_triangles_change_nothing():
    sc = busy_scene()
    base = render(sc, aovs="shadow")
    seen = base.aovs["shadow"][base.depth < np.inf]
    assert seen.min() == 0.0 and np.any((seen > 0.05) & (seen < 0.95))           # shadows, soft and hard
    assert np.array_equal(render(sc, threads=1).color, base.color)
    reordered = ombrage.Scene(sc.objects[::-1], sc.lights, sc.camera, sc.render)
    assert np.array_equal(render(reordered).color, base.color)
    rng = np.random.default_rng(3)
    shuffled = []
    for obj in sc.objects:
        mesh = obj.mesh
        order = rng.permutation(len(mesh.faces))
        import dataclasses

        shuffled.append(dataclasses.replace(obj, mesh=ombrage.Mesh(mesh.positions, mesh.faces[order], mesh.normals,
                                                                    mesh.uvs, mesh.colors, mesh.name)))
    again = render(ombrage.Scene(shuffled, sc.lights, sc.camera, sc.render), aovs="shadow")
    assert np.array_equal(again.color, base.color) and np.array_equal(again.aovs["shadow"], base.aovs["shadow"])


def test_shadows_off_compiles_no_shadow_code_and_gives_the_local_model():
    """No light with shadows: the frame's Shadows bundle is None (the kernels compiled
    without shadow code); supersampling and layers follow the same path."""
    sc = busy_scene()
    off = without_shadows(sc)
    view = View.of(off.camera, 96, 72)
    assert stage.prepare(off.lights, gather(off.objects, view), 96, 72) is None
    assert stage.prepare(sc.lights, gather(sc.objects, view), 96, 72) is not None
    frame = render(off, aovs="shadow", samples=4)               # the mean of the samples: 0 where empty
    assert np.all(frame.aovs["shadow"][interior(frame.depth < np.inf, 1)] == 1.0)


def test_the_shadow_aov_is_the_product_of_the_lights_v():
    both = scene([POINT, SUN])
    frame = render(both, aovs="shadow")
    one, other = render(scene([POINT]), aovs="shadow"), render(scene([SUN]), aovs="shadow")
    assert np.allclose(frame.aovs["shadow"], one.aovs["shadow"] * other.aovs["shadow"], atol=1e-6)
    assert frame.aovs["shadow"].min() == 0.0


def test_the_shadow_aov_counts_only_the_lights_that_reach_the_point():
    """A point light with a glTF range: beyond it the light gives nothing, so its shadow is
    not counted there (the AOV is 1 where no light that casts shadows lights the point),
    while the ball's shadow within the range still is."""
    reach = 2.3                         # the middle of the ball's shadow on the floor
    sc = scene([ombrage.PointLight(position=(0.6, 1.3, 0.0), range=reach, shadows=True)])
    frame = render(sc, aovs="shadow")
    mask, p = floor_pixels(sc, [ABOVE])
    d = np.linalg.norm(p - np.array([0.6, 1.3, 0.0]), axis=-1)
    lit = sees(p, (0.6, 1.3, 0.0), [ABOVE])
    aov = frame.aovs["shadow"][..., 0]
    beyond, within = interior(mask & (d > reach * 1.01), 1), interior(mask & (d < reach * 0.99) & ~lit, 2)
    assert within.sum() > 50 and (beyond & ~lit).sum() > 50      # the ball's shadow on both sides of the range
    assert np.all(aov[beyond] == 1.0)
    assert np.mean(aov[within] == 0.0) > 0.95


# --- the readable equation and explain --------------------------------------------------

def test_the_kernels_apply_v_as_the_readable_equation_does():
    """Every pixel's diffuse and specular terms = ombrage.lighting at the pixel's point (as
    the rasterizer finds it) with each light's V read from the frame's own maps."""
    from ombrage.pipeline.clipping import clip
    from ombrage.pipeline.raster import rasterize

    sc = scene([POINT, SPOT])
    frame = render(sc, aovs=["diffuse", "specular"])
    view = View.of(sc.camera, 200, 150)
    geo = gather(sc.objects, view)
    frags = rasterize(clip(geo, view), 200, 150, False, True)
    maps = stage.prepare(sc.lights, geo, 200, 150)
    for index, material in enumerate((FLOOR, BALL)):
        covered = (frags.face >= 0) & (geo.face_material[np.maximum(frags.face, 0)] == index)
        face, bary = frags.face[covered], frags.bary[covered].astype(np.float64)
        corners = geo.faces[face]
        pts = np.einsum("pk,pkc->pc", bary, geo.p_world[corners])
        n = np.einsum("pk,pkc->pc", bary, geo.n_world[corners])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        q = stage.shadow_points(geo, face, bary)
        vis = [stage.visibility(maps, row, q, n) for row in range(2)]
        eye = np.asarray(sc.camera.position)
        v = (eye - pts) / np.linalg.norm(eye - pts, axis=1, keepdims=True)
        terms = equation.lighting(pts, n, v, material, sc.lights, "blinn-phong", visibility=vis)
        assert np.abs(frame.aovs["diffuse"][covered] - terms.diffuse).max() <= 1e-6
        assert np.abs(frame.aovs["specular"][covered] - terms.specular).max() <= 1e-6
        assert min(x.min() for x in vis) == 0.0 and max(x.max() for x in vis) == 1.0


def test_explain_shows_each_light_s_visibility():
    sc = scene([POINT, SUN])
    frame = render(sc, aovs=["diffuse", "shadow"])
    mask, p = floor_pixels(sc, [ABOVE])
    lit = sees(p, POINT.position, [ABOVE])
    ys, xs = np.nonzero(interior(~lit, 2) & mask)
    e = explain(sc, int(xs[0]), int(ys[0]), frame=frame)
    terms = {t.light: t for t in e.surface.points[0].lights}
    assert terms[1].visibility == [0.0, 0.0, 0.0] and terms[1].diffuse == [0.0, 0.0, 0.0]
    assert np.allclose(e.diffuse, frame.aovs["diffuse"][ys[0], xs[0]], atol=1e-6)
    assert any("visibility V_i = (0, 0, 0)" in line for line in e.lines())
    e = explain(sc, 100, 140, frame=frame)
    assert all(t.visibility == [1.0, 1.0, 1.0] for t in e.surface.points[0].lights)


def test_the_readable_equation_takes_v_per_emitter():
    p = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    n = np.tile([0.0, 1.0, 0.0], (2, 1))
    v = np.tile([0.0, 1.0, 0.0], (2, 1))
    lights = [ombrage.PointLight(position=(0.0, 2.0, 0.0)), area(4)]
    full = equation.light_sums(p, n, v, lights, "phong", 10.0)
    half = equation.light_sums(p, n, v, lights, "phong", 10.0, visibility=[0.5, 0.0, 0.0, 0.0, 0.0])
    assert np.allclose(half[0] * 2, equation.light_sums(p, n, v, lights[:1], "phong", 10.0)[0])
    coloured = equation.light_sums(p, n, v, lights, "phong", 10.0,
                                   visibility=[np.array([[1, 0, 0]] * 2), *([np.ones(2)] * 4)])
    assert np.allclose(coloured[0][:, 0], full[0][:, 0]) and np.all(coloured[0][:, 1] < full[0][:, 1])


# --- the scene file, the API, the keys --------------------------------------------------

SCENE_FILE = """
[render]
width = 64
height = 48

[camera]
position = [0.3, 2.2, 3.2]
target = [0.0, 0.2, 0.0]

[[lights]]
type = "point"
position = [1.0, 2.6, 0.8]
shadows = true

[[lights]]
type = "area"
position = [0.6, 2.4, 0.5]
samples = 4
shadows = true
shadow_map_size = 256
shadow_bias = 1.5
shadow_filter = 2

[[lights]]
type = "directional"
direction = [-0.5, -1.0, -0.3]
shadows = false

[[lights]]
type = "spot"
position = [-0.8, 2.5, 0.9]
direction = [0.3, -1.0, -0.35]
shadows = true
shadow_filter = 0

[[objects]]
primitive = "plane"
size = 4.0
rotate = [-90.0, 0.0, 0.0]

[[objects]]
primitive = "sphere"
translate = [0.0, 0.7, 0.0]
"""


def test_the_scene_file_keys_round_trip_bit_for_bit(tmp_path):
    path = tmp_path / "shadows.toml"
    path.write_text(SCENE_FILE)
    sc = ombrage.load_scene(path)
    assert [getattr(light, "shadows", None) for light in sc.lights] == [True, True, False, True]
    assert sc.lights[1].shadow_map_size == 256 and sc.lights[1].shadow_bias == 1.5 and sc.lights[1].shadow_filter == 2
    assert sc.lights[0].shadow_map_size is None and sc.lights[0].shadow_bias == 1.0 and sc.lights[0].shadow_filter == 1
    for suffix in (".toml", ".json"):
        again = ombrage.load_scene(write_scene(sc, tmp_path / f"again{suffix}"))
        assert scene_dict(again) == scene_dict(sc)
        assert np.array_equal(render(again).color, render(sc).color)
    table = scene_dict(sc)["lights"][1]
    assert {k: table[k] for k in ("shadows", "shadow_map_size", "shadow_bias", "shadow_filter")} == \
        {"shadows": True, "shadow_map_size": 256, "shadow_bias": 1.5, "shadow_filter": 2}
    assert "shadow_map_size" not in scene_dict(sc)["lights"][0]        # the default: not written
    assert json.loads(json.dumps(scene_dict(sc))) == scene_dict(sc)


def test_the_keys_know_the_shadow_fields(tmp_path):
    path = tmp_path / "shadows.toml"
    path.write_text(SCENE_FILE)
    sc = ombrage.load_scene(path)
    assert get_value(sc, "lights[2].shadows") is False
    set_value(sc, "lights[2].shadows", True)
    set_value(sc, "lights[0].shadow_map_size", 512)
    assert sc.lights[2].shadows is True and sc.lights[0].shadow_map_size == 512
    set_value(sc, "lights[0].shadow_map_size", None)
    assert sc.lights[0].shadow_map_size is None
    paths = {k.path: k for k in describe(sc)}
    assert paths["lights[0].shadows"].kind == "bool"
    assert (paths["lights[1].shadow_filter"].low, paths["lights[1].shadow_filter"].high) == (0, 8)
    from ombrage.keys import add_light

    index = add_light(sc, "ambient")
    assert not any(k.path.startswith(f"lights[{index}].shadow") for k in describe(sc))


@pytest.mark.parametrize("line, where, what", [
    ("shadows = 1", "lights[0].shadows", "expected true or false"),
    ("shadows = \"yes\"", "lights[0].shadows", "expected true or false"),
    ("shadow_map_size = 8", "lights[0].shadow_map_size", "[16, 8192]"),
    ("shadow_map_size = 2.5", "lights[0].shadow_map_size", "expected an integer"),
    ("shadow_bias = -1.0", "lights[0].shadow_bias", "[0, 64]"),
    ("shadow_filter = 9", "lights[0].shadow_filter", "[0, 8]"),
    ("shadow = true", "lights[0].shadow", "did you mean 'shadows'"),
])
def test_bad_shadow_keys_name_their_place(tmp_path, line, where, what):
    path = tmp_path / "bad.toml"
    path.write_text(f"[[lights]]\ntype = \"point\"\n{line}\n\n[[objects]]\nprimitive = \"sphere\"\n")
    with pytest.raises(SceneError) as caught:
        ombrage.load_scene(path)
    assert caught.value.where == where and what in caught.value.what and caught.value.file == str(path)


def test_ambient_lights_have_no_shadows_and_area_maps_have_a_memory_bound(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[[lights]]\ntype = \"ambient\"\nshadows = true\n")
    with pytest.raises(SceneError, match="unknown key 'shadows'"):
        ombrage.load_scene(path)
    with pytest.raises(SceneError, match="GiB") as caught:
        ombrage.AreaLight(samples=4096, shadows=True, shadow_map_size=2048).check("lights[0]")
    assert caught.value.where == "lights[0].shadow_map_size"
    ombrage.AreaLight(samples=4096, shadow_map_size=2048).check()        # without shadows, no maps


def test_every_light_class_has_the_fields_keyword_only():
    for cls in (ombrage.PointLight, ombrage.SpotLight, ombrage.DirectionalLight, ombrage.AreaLight):
        light = cls(shadows=True, shadow_map_size=64, shadow_bias=2.0, shadow_filter=0)
        assert light.validated().shadows is True
        assert not cls().shadows
    assert ombrage.PointLight((1, 0, 0), 2.0, (0, 1, 0)).position == (0, 1, 0)     # positional order kept
    assert not hasattr(ombrage.AmbientLight(), "shadows")
