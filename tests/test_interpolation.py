"""The interpolation API of the course (section 6) on the course's own examples."""

import numpy as np
import pytest

import ombrage
from ombrage import interpolation as interp


def test_lerp_and_its_basis_functions():
    assert interp.lerp(2.0, 6.0, 0.25) == 3.0
    t = np.linspace(0, 1, 5)
    a, b = interp.basis(t)
    assert np.allclose(a + b, 1) and a[0] == 1 and b[-1] == 1
    assert np.allclose(interp.lerp(np.array([0.0, 10.0]), np.array([1.0, 20.0]), 0.5), [0.5, 15.0])


def test_barycentric_weights_are_area_ratios_and_reproduce_the_point():
    pi, pj, pk = np.array([0.0, 0.0]), np.array([4.0, 0.0]), np.array([0.0, 2.0])
    w = interp.barycentric([1.0, 0.5], pi, pj, pk)
    assert np.allclose(w, [0.5, 0.25, 0.25])
    assert np.allclose(interp.interpolate(w, pi, pj, pk), [1.0, 0.5])
    assert np.allclose(interp.barycentric(pj, pi, pj, pk), [0, 1, 0])
    outside = interp.barycentric([5.0, 5.0], pi, pj, pk)
    assert outside.min() < 0 and np.isclose(outside.sum(), 1)
    with pytest.raises(ValueError):
        interp.barycentric([0, 0], pi, pi, pk)


def test_perspective_correct_weights_recover_the_3d_midpoint():
    # an edge from z = 1 to z = 3 (view depths): its 3D midpoint (z = 2) projects at screen
    # weight t where 1/z interpolates linearly: 1/2 = (1 - t) / 1 + t / 3 -> t = 3/4
    w_screen = np.array([0.25, 0.75, 0.0])
    w = interp.perspective_correct(w_screen, [1.0, 3.0, 5.0])
    assert np.allclose(w, [0.5, 0.5, 0.0])
    assert np.allclose(interp.perspective_correct([1 / 3, 1 / 3, 1 / 3], [2.0, 2.0, 2.0]), 1 / 3)


def test_the_renderer_uses_the_same_perspective_formula():
    # the Fragments' barycentrics of a receding triangle equal perspective_correct applied to
    # the screen-space barycentrics of the pixel centre
    from ombrage.pipeline.clipping import clip_faces, clip_planes
    from ombrage.pipeline.raster import rasterize
    from ombrage.pipeline.vertex import View, gather
    mesh = ombrage.Mesh([[-1, -0.5, -1], [1, -0.5, -1], [0, -0.5, -6]], [[0, 1, 2]])
    cam = ombrage.Camera(position=(0, 0.5, 1), target=(0, 0, -3))
    w, h = 40, 30
    geo = gather([ombrage.SceneObject(mesh)], View.of(cam, w, h))
    frags = rasterize(clip_faces(geo.clip, geo.view_depth, geo.faces, clip_planes(w, h)), w, h, False, True)
    xy = (geo.clip[:, :2] / geo.clip[:, 3:]) * [w / 2, -h / 2] + [w / 2, h / 2]
    i, j = np.argwhere(frags.face == 0)[len(np.argwhere(frags.face == 0)) // 2]
    screen = interp.barycentric([j + 0.5, i + 0.5], *xy)
    assert np.allclose(frags.bary[i, j], interp.perspective_correct(screen, geo.view_depth), atol=1e-4)
