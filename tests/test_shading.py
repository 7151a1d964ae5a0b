"""Analytic checks: tiny scenes whose every pixel is given by the course's formulas."""

import numpy as np
import pytest
from analytic import camera_rays, hit_plane, hit_sphere, interior, lighting

import ombrage
from ombrage import primitives
from ombrage.layout import LIT_BACK

TOL = 2.0 / 255.0


def one(mesh, material, lights, camera=None, **settings):
    scene = ombrage.Scene([ombrage.SceneObject(mesh, material)], lights, camera or ombrage.Camera())
    return scene, ombrage.render(scene, **settings)


def test_camera_facing_quad_under_headon_directional_light_is_pd_times_I():
    material = ombrage.Material(ambient=(0, 0, 0), diffuse=(0.5, 0.6, 0.7), specular=(0, 0, 0))
    light = ombrage.DirectionalLight(direction=(0, 0, -1), color=(1.0, 0.8, 0.5), intensity=0.9)
    for shading in ("flat", "gouraud", "phong"):
        _, frame = one(primitives.plane(1.0, 4), material, [light], width=64, height=48,
                       shading=shading, reflection="lambert")
        covered = frame.color[..., 3] == 1
        assert covered.sum() > 500
        expected = np.array([0.5 * 0.9, 0.6 * 0.72, 0.7 * 0.45], np.float32)
        assert np.allclose(frame.color[covered][:, :3], expected, atol=1e-6), shading


@pytest.mark.parametrize("reflection", ["phong", "blinn-phong", "lambert"])
def test_phong_shaded_fine_sphere_matches_the_exact_sphere(reflection):
    material = ombrage.Material(ambient=(0.1, 0.1, 0.2), diffuse=(0.7, 0.5, 0.3), specular=(0.6, 0.6, 0.6),
                                shininess=40.0)
    lights = [ombrage.AmbientLight(intensity=0.3),
              ombrage.PointLight(position=(1.5, 1.0, 2.0), color=(1.0, 0.9, 0.8), attenuation=(1.0, 0.1, 0.0)),
              ombrage.DirectionalLight(direction=(1, -0.5, -1), color=(0.2, 0.3, 0.6))]
    cam = ombrage.Camera(position=(0.3, 0.2, 2.0), fov_y=40)
    w, h = 160, 120
    _, frame = one(primitives.sphere(0.5, 256, 128), material, lights, cam, width=w, height=h,
                   shading="phong", reflection=reflection)
    origins, dirs = camera_rays(cam, w, h)
    hit, p, n = hit_sphere(origins, dirs, np.zeros(3), 0.5)
    inside = interior(hit, 2)
    expected = lighting(p[inside], n[inside], cam.position, material, lights, reflection)
    err = np.abs(frame.color[inside][:, :3] - expected)
    assert inside.sum() > 3000
    assert err.max() < TOL, err.max()
    assert np.array_equal(frame.color[..., 3] == 1, frame.depth < np.inf)


def test_orthographic_sphere_uses_the_view_direction():
    material = ombrage.Material(specular=(0.5, 0.5, 0.5), shininess=20)
    lights = [ombrage.PointLight(position=(1, 1, 2))]
    cam = ombrage.Camera(projection="orthographic", height=1.5, position=(0, 0, 3))
    _, frame = one(primitives.sphere(0.5, 256, 128), material, lights, cam, width=96, height=96)
    origins, dirs = camera_rays(cam, 96, 96)
    hit, p, n = hit_sphere(origins, dirs, np.zeros(3), 0.5)
    inside = interior(hit, 2)
    expected = lighting(p[inside], n[inside], cam.position, material, lights, "blinn-phong",
                        ortho_forward=cam.forward())
    assert np.abs(frame.color[inside][:, :3] - expected).max() < TOL
    depth = np.einsum("...k,k", p - np.asarray(cam.position), cam.forward())
    assert np.abs(frame.depth[inside] - depth[inside]).max() < 1e-3


def _sphere_error(segments, shading):
    material = ombrage.Material(ambient=(0, 0, 0), diffuse=(0.6, 0.6, 0.6), specular=(0.4, 0.4, 0.4), shininess=30)
    lights = [ombrage.PointLight(position=(1, 1.5, 2))]
    cam = ombrage.Camera(position=(0, 0, 2.2), fov_y=40)
    _, frame = one(primitives.sphere(0.5, segments, segments // 2), material, lights, cam,
                   width=120, height=120, shading=shading)
    origins, dirs = camera_rays(cam, 120, 120)
    hit, p, n = hit_sphere(origins, dirs, np.zeros(3), 0.5)
    inside = interior(hit & (frame.color[..., 3] == 1), 2)
    expected = lighting(p[inside], n[inside], cam.position, material, lights, "blinn-phong")
    return np.abs(frame.color[inside][:, :3] - expected).mean()


def test_gouraud_error_shrinks_as_tessellation_grows():
    errors = [_sphere_error(s, "gouraud") for s in (8, 16, 32, 64, 128)]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < errors[0] / 8
    assert _sphere_error(16, "phong") < errors[1]          # Phong shading beats Gouraud on the same mesh


def _plane_scene(light, material=None, w=64, h=64, **settings):
    """A 4x4 floor (y = 0) seen from above at an angle, and its exact answer."""
    material = material or ombrage.Material(ambient=(0, 0, 0), diffuse=(0.8, 0.8, 0.8), specular=(0, 0, 0))
    floor = ombrage.SceneObject(primitives.plane(4.0, 16), material, rotate=(-90, 0, 0))
    cam = ombrage.Camera(position=(0, 3, 2.5), target=(0, 0, 0), fov_y=50)
    scene = ombrage.Scene([floor], [light], cam)
    frame = ombrage.render(scene, width=w, height=h, reflection=settings.pop("reflection", "lambert"), **settings)
    origins, dirs = camera_rays(cam, w, h)
    t, p = hit_plane(origins, dirs, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    on = np.isfinite(t) & (np.abs(p[..., 0]) < 2) & (np.abs(p[..., 2]) < 2)
    inside = interior(on, 1)
    n = np.broadcast_to([0.0, 1.0, 0.0], p.shape)
    return frame, inside, p, n, material, cam


def test_point_light_with_quadratic_attenuation_falls_off_as_inverse_square():
    light = ombrage.PointLight(position=(0.0, 0.5, 0.0), intensity=0.2, attenuation=(0.0, 0.0, 1.0))
    frame, inside, p, n, material, cam = _plane_scene(light)
    expected = lighting(p[inside], n[inside], cam.position, material, [light], "lambert")
    assert np.abs(frame.color[inside][:, :3] - expected).max() < 1e-4
    # and directly: I * cos / d^2 with cos = 0.5 / d
    d = np.linalg.norm(p[inside] - np.array([0, 0.5, 0]), axis=1)
    assert np.allclose(frame.color[inside][:, 0], np.minimum(0.8 * 0.2 * (0.5 / d) / d ** 2, 1), atol=1e-4)


def test_spot_light_is_zero_outside_its_cone_and_follows_the_formula_inside():
    light = ombrage.SpotLight(position=(0, 2, 0), direction=(0, -1, 0), cutoff=25.0, exponent=4.0)
    frame, inside, p, n, material, cam = _plane_scene(light, w=96, h=96)
    expected = lighting(p[inside], n[inside], cam.position, material, [light], "lambert")
    assert np.abs(frame.color[inside][:, :3] - expected).max() < 1e-4
    cos_a = 2.0 / np.linalg.norm(p[inside] - np.array([0, 2, 0]), axis=1)
    outside_cone = cos_a < np.cos(np.radians(25.0)) - 1e-3
    assert outside_cone.sum() > 100 and (~outside_cone).sum() > 100
    assert np.all(frame.color[inside][outside_cone][:, :3] == 0)


def test_anisotropic_point_light_and_area_light_follow_the_formula():
    aniso = ombrage.PointLight(position=(0, 1, 1), direction=(0, -1, -1), exponent=3.0)
    area = ombrage.AreaLight(position=(0.5, 1.5, 0), u=(1, 0, 0), v=(0, 0, 1), samples=9)
    sphere = ombrage.AreaLight(position=(-0.5, 1.0, 0), radius=0.3, samples=12, attenuation=(1, 0.5, 0.5))
    for light in (aniso, area, sphere):
        frame, inside, p, n, material, cam = _plane_scene(light)
        expected = lighting(p[inside], n[inside], cam.position, material, [light], "lambert")
        assert np.abs(frame.color[inside][:, :3] - expected).max() < 1e-4, light


def test_several_coloured_lights_add_up_per_channel():
    lights = [ombrage.PointLight(position=(1, 1, 1), color=(1, 0, 0)),
              ombrage.PointLight(position=(-1, 1, 1), color=(0, 1, 0)),
              ombrage.DirectionalLight(direction=(0, -1, 0), color=(0, 0, 1))]
    material = ombrage.Material(ambient=(0, 0, 0), diffuse=(0.4, 0.4, 0.4), specular=(0.2, 0.2, 0.2))
    alone = [_plane_scene(light, material, reflection="phong")[0].color for light in lights]
    floor = ombrage.SceneObject(primitives.plane(4.0, 16), material, rotate=(-90, 0, 0))
    cam = ombrage.Camera(position=(0, 3, 2.5), target=(0, 0, 0), fov_y=50)
    together = ombrage.render(ombrage.Scene([floor], lights, cam), width=64, height=64, reflection="phong").color
    assert np.allclose(together[..., :3], np.clip(sum(f[..., :3] for f in alone), 0, 1), atol=1e-6)
    assert together[..., 0].max() > 0.1 and together[..., 1].max() > 0.1 and together[..., 2].max() > 0.1


def test_flat_shading_is_constant_per_facet_at_its_centre():
    mesh = primitives.icosphere(0.5, 1)
    material = ombrage.Material(specular=(0.5, 0.5, 0.5), shininess=10)
    lights = [ombrage.AmbientLight(), ombrage.PointLight(position=(1, 2, 2))]
    scene, frame = one(mesh, material, lights, width=100, height=100, shading="flat", aovs=())
    frags_face = _faces_of(scene, 100, 100)
    a, b, c = (mesh.positions[mesh.faces[:, k]] for k in range(3))
    centre = (a + b + c) / 3
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    expected = lighting(centre, normal, scene.camera.position, material, lights, "blinn-phong")
    covered = frags_face >= 0
    assert np.abs(frame.color[covered][:, :3] - expected[frags_face[covered]]).max() < 1e-5


def _faces_of(scene, w, h):
    from ombrage.pipeline.clipping import clip_faces, clip_planes
    from ombrage.pipeline.raster import rasterize
    from ombrage.pipeline.vertex import View, gather
    cam = scene.camera
    geo = gather(scene.objects, View.of(cam, w, h))
    return rasterize(clip_faces(geo.clip, geo.view_depth, geo.faces, clip_planes(w, h)), w, h, False, True).face


def test_two_sided_lights_back_faces_with_the_flipped_normal():
    material = ombrage.Material(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0))
    light = ombrage.DirectionalLight(direction=(0, 0, 1))           # shines on the back (-Z) side
    cam = ombrage.Camera(position=(0, 0, -2))                       # the camera sees the back
    _, one_sided = one(primitives.plane(), material, [light], cam, width=32, height=32)
    _, two_sided = one(primitives.plane(), material, [light], cam, width=32, height=32, two_sided=True)
    covered = one_sided.color[..., 3] == 1
    assert covered.sum() > 100
    assert np.all(one_sided.color[covered][:, :3] == 0)
    assert np.allclose(two_sided.color[covered][:, :3], 1.0)
    _, culled = one(primitives.plane(), material, [light], cam, width=32, height=32, cull_backfaces=True)
    assert np.all(culled.color[..., 3] == 0)


@pytest.mark.parametrize("ortho", [False, True])
def test_the_side_a_face_shows_is_the_side_every_point_of_it_shows(ortho):
    # face_sides decides once per face; the sign of G.(eye - P) is the same at every point P
    # of the face's plane, so it equals the per-point test at random points of each face
    from ombrage.kernels.shading import face_sides
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, (300, 3))
    faces = rng.integers(0, 300, (400, 3)).astype(np.int32)
    eye, forward = np.array([0.3, -0.2, 4.0]), np.array([0.1, 0.2, -1.0]) / np.linalg.norm([0.1, 0.2, -1.0])
    out = np.empty(400, np.uint8)
    face_sides(0, 400, faces, p, eye, ortho, forward, out)
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    g = np.cross(b - a, c - a)
    w = rng.dirichlet((1, 1, 1), 400)
    point = w[:, :1] * a + w[:, 1:2] * b + w[:, 2:] * c
    v = np.broadcast_to(-forward, point.shape) if ortho else eye - point
    dot = np.einsum("fk,fk->f", g, v)
    clear = np.abs(dot) > 1e-9 * np.linalg.norm(g, axis=1) * np.linalg.norm(v, axis=1)
    assert clear.sum() > 390 and 100 < out.sum() < 300
    assert np.array_equal(out[clear], (dot[clear] < 0).astype(np.uint8))


def test_emission_and_ambient_aovs_sum_to_the_colour():
    material = ombrage.Material(emission=(0.05, 0.0, 0.1), specular=(0.5, 0.5, 0.5))
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(1, 1, 2))]
    for shading in ("flat", "gouraud", "phong"):
        _, frame = one(primitives.sphere(0.5, 32, 16), material, lights, width=64, height=64, shading=shading,
                       aovs=("emission", "ambient", "diffuse", "specular", "normal", "depth"))
        total = sum(frame.aovs[k] for k in ("emission", "ambient", "diffuse", "specular"))
        assert np.allclose(np.clip(total, 0, 1), frame.color[..., :3], atol=1e-6)
        covered = frame.color[..., 3] == 1
        assert np.allclose(np.linalg.norm(frame.aovs["normal"][covered], axis=1), 1, atol=1e-5)


def test_light_on_the_surface_and_zero_normals_give_no_nan():
    mesh = primitives.plane(1.0, 2)
    mesh.normals[:] = 0.0
    lights = [ombrage.PointLight(position=(0, 0, 0), attenuation=(0, 0, 1)), ombrage.AmbientLight()]
    _, frame = one(mesh, ombrage.Material(shininess=0.0), lights, width=32, height=32)
    assert np.all(np.isfinite(frame.color))


def test_unsigned_face_indices_are_the_same_numbers_without_a_copy():
    from ombrage.pipeline.shading import unsigned
    faces = np.array([[0, 1, 2], [2, 1, 70000]], dtype=np.int32)
    view = unsigned(faces)
    assert view.dtype == np.uint32 and np.shares_memory(view, faces)
    np.testing.assert_array_equal(view, faces)
    wide = unsigned(faces.astype(np.int64))             # converted, not read as pairs of halves
    assert wide.shape == (2, 3)
    np.testing.assert_array_equal(wide, faces)


@pytest.mark.parametrize("shading", ["flat", "gouraud"])
def test_the_faces_lit_for_flat_and_gouraud_are_every_face_a_pixel_shows(shading):
    # flat and Gouraud light only the faces the set-up kept (opaque.drawn) and their
    # vertices: every face at a pixel must be among them, clipped pieces' faces included
    # (a floor crossing the near plane), while culled and unseen faces are left out
    from ombrage.pipeline import opaque
    from ombrage.pipeline import shading as stage
    from ombrage.pipeline.clipping import clip
    from ombrage.pipeline.raster import rasterize
    from ombrage.pipeline.vertex import View, gather

    floor = ombrage.SceneObject(primitives.plane(8.0, 24), ombrage.Material(diffuse=(0.8, 0.8, 0.8)),
                                rotate=(-90.0, 0.0, 0.0), translate=(0.0, -0.5, 0.0))
    ball = ombrage.SceneObject(primitives.sphere(0.5, 24, 12), ombrage.Material(diffuse=(0.9, 0.4, 0.2)),
                               translate=(1.2, 0.0, -1.0))
    lights = [ombrage.PointLight(position=(1, 2, 1), intensity=1.5)]
    camera = ombrage.Camera(position=(0.0, -0.3, 2.0), target=(0.3, -0.5, 1.0), near=0.3)
    settings = ombrage.RenderSettings(width=160, height=120, shading=shading)
    scene = ombrage.Scene([floor, ball], lights, camera, settings)
    view = View.of(scene.camera, 160, 120)
    geo = gather(scene.objects, view)
    tris = clip(geo, view)
    assert len(tris.parent) > 0                              # the near plane cuts the floor
    drawn = opaque.drawn(opaque.setup(tris, settings), tris)
    face = rasterize(tris, 160, 120, True, True).face
    shown = np.unique(face[face >= 0])
    assert drawn[shown].all()
    assert np.isin(tris.parent, shown).any() and not drawn.all()
    all_lit, lit = (stage.prepare(geo, lights, settings, view, False, None, d).surface for d in (None, drawn))
    front = slice(0, LIT_BACK)          # one-sided lighting: the only columns a fragment reads
    if shading == "flat":
        assert np.array_equal(lit.face_light[shown, front], all_lit.face_light[shown, front])
    else:
        corners = np.unique(geo.faces[shown])
        assert np.array_equal(lit.vertex_light[corners, front], all_lit.vertex_light[corners, front])


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_each_object_keeps_its_own_material_beside_another(shading):
    # a batch of fragments of one material takes that material's values once
    # (kernels/shading._shared_material): the second object's must be its own, in the
    # batches it fills alone as in those it shares with the first
    left = ombrage.Material(ambient=(0.3, 0.1, 0.1), diffuse=(0.8, 0.2, 0.1), specular=(0.3, 0.3, 0.3),
                            shininess=16.0, emission=(0.1, 0.0, 0.0))
    right = ombrage.Material(ambient=(0.1, 0.2, 0.3), diffuse=(0.1, 0.5, 0.9), specular=(0.9, 0.9, 0.9),
                             shininess=64.0, emission=(0.0, 0.05, 0.1))
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(0.0, 1.0, 3.0))]
    camera = ombrage.Camera(position=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0))
    objects = [ombrage.SceneObject(primitives.sphere(0.5, 32, 16), left, translate=(-0.7, 0.0, 0.0)),
               ombrage.SceneObject(primitives.sphere(0.5, 32, 16), right, translate=(0.7, 0.0, 0.0))]
    both = ombrage.render(ombrage.Scene(objects, lights, camera), width=256, height=128, shading=shading)
    for obj in objects:
        alone = ombrage.render(ombrage.Scene([obj], lights, camera), width=256, height=128, shading=shading)
        covered = alone.color[..., 3] > 0
        assert covered.sum() > 800
        assert np.array_equal(both.color[covered], alone.color[covered])
