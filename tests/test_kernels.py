"""The remaining kernels against their pure-Python twins (tests/reference.py) or numpy."""

import numpy as np
import pytest
import reference as ref

import ombrage
from ombrage import lighting as equation
from ombrage.kernels import resolve, shading, vertex
from ombrage.kernels.bundles import Lighting, ObjectTransform, VertexBuffers
from ombrage.layout import PHONG_SHADING, REFLECTION_MODELS
from ombrage.lights import pack_lights
from ombrage.material import Material


def test_transform_vertices_matches_the_twin():
    rng = np.random.default_rng(4)
    positions, normals = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    obj = ombrage.SceneObject(ombrage.Mesh(positions, np.zeros((0, 3))), translate=(1, 2, 3), rotate=(10, 20, 30),
                              scale=(1.0, 2.0, 0.5))
    m = obj.world_from_object()
    cam = ombrage.Camera(position=(1, 2, 5), target=(0, 0, 0))
    clip_from_world = cam.clip_from_view(1.5) @ cam.view_from_world()
    eye, forward = np.asarray(cam.position, float), cam.forward()
    out = VertexBuffers(p_world=np.empty((50, 3)), n_world=np.empty((50, 3)), clip=np.empty((50, 4)),
                        view_depth=np.empty(50))
    transform = ObjectTransform(world_from_object=m, normal_matrix=np.linalg.inv(m[:3, :3]).T.copy(),
                                clip_from_world=clip_from_world, eye_forward=np.array([eye, forward]))
    vertex.transform_vertices(0, 50, positions, normals, transform, 0, out)
    for got, want in zip(out, ref.transform_vertices(positions, normals, m, clip_from_world, eye, forward)):
        assert np.allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("reflection", ["lambert", "phong", "blinn-phong"])
@pytest.mark.parametrize("shininess", [(17.0,), (32.0,), (12.5,), (17.0, 8.0, 12.5)])
def test_light_sums_match_the_readable_form_for_every_light_type(reflection, shininess):
    # one whole exponent shared by the batch (its powers squared over all the columns at
    # once, odd and even), one that is not whole, and several materials (per column)
    rng = np.random.default_rng(9)
    lights = [ombrage.AmbientLight(), ombrage.PointLight(position=(1, 2, 1), attenuation=(1, 0.3, 0.2)),
              ombrage.PointLight(position=(-1, 1, 2), direction=(1, -1, -1), exponent=3.0),
              ombrage.DirectionalLight(direction=(0.3, -1, -0.2), color=(0.2, 0.5, 1.0)),
              ombrage.SpotLight(position=(0, 2, 0), cutoff=50, exponent=4),
              ombrage.SpotLight(position=(0.5, 2, 0.5), cutoff=70, exponent=2.5),
              ombrage.AreaLight(position=(0, 1.5, 1), samples=4),
              ombrage.SpotLight(position=(0, 1, 0.5), cutoff=45, inner_cutoff=20, exponent=1),   # glTF's
              ombrage.PointLight(position=(0.3, -1, 0.2), attenuation=(0, 0, 1), range=1.6)]
    p = rng.uniform(-0.5, 0.5, (600, 3))
    n = rng.normal(size=(600, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    eye = np.array([0.2, 0.3, 3.0])
    v = (eye - p) / np.linalg.norm(eye - p, axis=1, keepdims=True)
    materials = [Material(diffuse=(1, 1, 1), specular=(1, 1, 1), shininess=s) for s in shininess]
    material_id = (np.arange(600) % len(materials)).astype(np.int32)
    packed = pack_lights(lights)
    out = np.empty((600, 6))
    lighting = Lighting(lights=packed.table, ambient=packed.ambient, shading=PHONG_SHADING,
                        reflection=REFLECTION_MODELS[reflection], two_sided=False, eye=eye, ortho=False,
                        forward=np.zeros(3))
    shading.light_points(0, 600, np.arange(600), p, n, material_id, np.array([m.packed() for m in materials]), lighting, None,
                         out, 0)
    for m, material in enumerate(materials):
        at = material_id == m
        diffuse, specular = equation.light_sums(p[at], n[at], v[at], lights, reflection, material.shininess)
        assert np.allclose(out[at, :3], diffuse, atol=1e-12)        # the readable form
        assert np.allclose(out[at, 3:], specular, atol=1e-12)
        assert diffuse.max() > 0.1 and (reflection == "lambert" or specular.max() > 0.01)


def test_supersampling_filters_match_numpy():
    rng = np.random.default_rng(1)
    fine = rng.random((12, 18, 4)).astype(np.float32)
    out = np.empty((4, 6, 4), np.float32)
    resolve.box_filter(0, 4, fine, 3, out)
    assert np.allclose(out, fine.reshape(4, 3, 6, 3, 4).mean(axis=(1, 3)), atol=1e-6)
    depth = np.empty((4, 6), np.float32)
    resolve.min_filter(0, 4, fine[..., 0].copy(), 3, depth)
    assert np.array_equal(depth, fine[..., 0].reshape(4, 3, 6, 3).min(axis=(1, 3)))
