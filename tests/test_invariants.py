"""Invariants: what must not change the image, bit for bit."""

import numpy as np
import pytest

import ombrage
from ombrage import primitives


def scene_of(mesh, **render):
    material = ombrage.Material(diffuse=(0.7, 0.5, 0.3), specular=(0.5, 0.5, 0.5), shininess=24)
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(2, 2, 2)),
              ombrage.SpotLight(position=(-1, 2, 1), direction=(1, -2, -1), cutoff=40)]
    return ombrage.Scene([ombrage.SceneObject(mesh, material, rotate=(10, 20, 0))], lights,
                         render=ombrage.RenderSettings(width=96, height=72, **render))


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_shuffling_triangle_order_changes_nothing(shading):
    mesh = primitives.torus(0.35, 0.15, 48, 24)
    before = ombrage.render(scene_of(mesh, shading=shading))
    order = np.random.default_rng(1).permutation(len(mesh.faces))
    shuffled = ombrage.Mesh(mesh.positions, mesh.faces[order], mesh.normals)
    after = ombrage.render(scene_of(shuffled, shading=shading))
    assert np.array_equal(before.color, after.color)
    assert np.array_equal(before.depth, after.depth)


def test_rotating_the_vertices_of_each_face_changes_nothing_but_rounding():
    mesh = primitives.icosphere(0.5, 3)
    before = ombrage.render(scene_of(mesh))
    rolled = ombrage.Mesh(mesh.positions, np.roll(mesh.faces, 1, axis=1), mesh.normals)
    after = ombrage.render(scene_of(rolled))
    assert np.array_equal(before.color[..., 3], after.color[..., 3])
    assert np.abs(before.color - after.color).max() < 1e-5


def test_the_same_scene_twice_and_on_any_thread_count_is_bit_identical():
    scene = scene_of(primitives.sphere(0.5, 64, 32))
    first = ombrage.render(scene, threads=1)
    assert np.array_equal(first.color, ombrage.render(scene, threads=1).color)
    assert np.array_equal(first.color, ombrage.render(scene, threads=2).color)
    assert np.array_equal(first.depth, ombrage.render(scene, threads=2).depth)


@pytest.mark.parametrize("perspective_correct", [True, False])
def test_splitting_a_triangle_changes_nothing_but_rounding(perspective_correct):
    # Phong shading of a planar triangle: position (and so the lighting) is interpolated
    # across the face; splitting it at an edge midpoint must give the same pixels.
    a, b, c = np.array([[-0.6, -0.5, -0.4], [0.6, -0.5, 0.3], [0, 0.6, 0]])
    n = np.cross(b - a, c - a)
    tri = ombrage.Mesh([a, b, c], [[0, 1, 2]], normals=[n, n, n])
    m = (a + b) / 2
    split = ombrage.Mesh([a, b, c, m], [[0, 3, 2], [3, 1, 2]], normals=[n, n, n, n])
    one = ombrage.render(scene_of(tri, perspective_correct=perspective_correct))
    two = ombrage.render(scene_of(split, perspective_correct=perspective_correct))
    assert np.array_equal(one.color[..., 3], two.color[..., 3])
    assert (one.color[..., 3] == 1).sum() > 500
    if perspective_correct:      # screen-space interpolation is not invariant: that is its flaw
        assert np.abs(one.color - two.color).max() < 1e-4     # float32 barycentrics
    else:
        assert np.abs(one.color - two.color).max() > 1e-3


def test_a_mutated_scene_renders_the_change():
    scene = scene_of(primitives.sphere(0.5, 32, 16))
    before = ombrage.render(scene).color.copy()
    scene.lights[1].position = (-2, 2, 2)
    scene.objects[0].material.diffuse = (0.1, 0.8, 0.1)
    after = ombrage.render(scene).color
    assert not np.array_equal(before, after)
    scene.lights[1].position = (2, 2, 2)
    scene.objects[0].material.diffuse = (0.7, 0.5, 0.3)
    assert np.array_equal(before, ombrage.render(scene).color)


def test_an_empty_scene_is_the_background():
    scene = ombrage.Scene(render=ombrage.RenderSettings(width=8, height=4, background=(0.2, 0.3, 0.4)))
    frame = ombrage.render(scene)
    assert np.allclose(frame.color[..., :3], [0.2, 0.3, 0.4]) and np.all(frame.color[..., 3] == 0)
    assert np.all(frame.depth == np.inf)
