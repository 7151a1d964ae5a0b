"""Recycled output buffers (pipeline/recycle.py): a frame drawn into the colour, depth and
8-bit image of a frame that is gone is the frame drawn into fresh memory, and buffers come
back only when no view of any of them is left, and nobody can have written to them."""

import dataclasses
import gc

import numpy as np
import pytest

import ombrage
from ombrage import primitives
from ombrage.pipeline import opaque, recycle


def _scene(x: float, radius: float, background=(0.0, 0.0, 0.0)) -> ombrage.Scene:
    """A sphere at (x, 0, 0) of the given radius, 200 x 150 (4 x 3 tiles of 64)."""
    ball = ombrage.SceneObject(primitives.sphere(radius, 32, 17), ombrage.Material(diffuse=(0.9, 0.5, 0.2)),
                               translate=(x, 0.0, 0.0))
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(2, 2, 2), intensity=1.5)]
    camera = ombrage.Camera(position=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0))
    return ombrage.Scene([ball], lights, camera,
                         ombrage.RenderSettings(width=200, height=150, background=background))


# a ball crossing the frame and shrinking: tiles it covered are left empty, or part covered
PATH = [(-1.2, 0.9), (-0.4, 0.7), (0.6, 0.5), (1.3, 0.3), (0.0, 0.15), (0.0, 0.6)]


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def test_frames_in_recycled_buffers_are_the_frames_in_fresh_ones(monkeypatch):
    recycled, addresses = [], set()
    for x, r in PATH:
        frame = ombrage.render(_scene(x, r))
        addresses.add(_address(frame.color))
        recycled.append((frame.color.copy(), frame.image().copy(), frame.depth.copy()))
        del frame
        gc.collect()
    assert len(addresses) < len(PATH)                   # buffers were taken back and drawn into again

    monkeypatch.setattr(opaque, "take", recycle._fresh)       # fresh memory every frame
    for (x, r), (color, image, depth) in zip(PATH, recycled):
        fresh = ombrage.render(_scene(x, r))
        assert np.array_equal(fresh.color, color)
        assert np.array_equal(fresh.image(), image)
        assert np.array_equal(fresh.depth, depth)


@pytest.mark.parametrize("kept", ["color", "depth", "image8"])
def test_buffers_come_back_only_when_no_view_of_any_is_left(kept):
    frame = ombrage.render(_scene(0.0, 0.6))
    assert frame.image8 is not None and all(recycle.lent(a) for a in (frame.color, frame.depth, frame.image8))
    held = getattr(frame, kept)[40:100, 50:150]
    before, address = held.copy(), _address(frame.color)
    del frame
    gc.collect()
    for x, r in PATH:                                   # none of them may draw into ``held``
        other = ombrage.render(_scene(x, r))
        assert _address(other.color) != address
        del other
    assert np.array_equal(held, before)
    del held
    gc.collect()
    assert any(_address(ombrage.render(_scene(0.0, 0.3)).color) == address for _ in range(2))


@pytest.mark.parametrize("name", ["color", "depth", "image8"])
def test_lent_buffers_cannot_be_made_writable(name):
    a = getattr(ombrage.render(_scene(0.0, 0.6)), name)
    for array in (a, a[1:, ::2], a.view(), a.reshape(-1)):
        with pytest.raises(ValueError):
            array.flags.writeable = True
        with pytest.raises(ValueError):
            array[0] = 1
    # np.copy and arithmetic give arrays of their own, which may be written
    mine = a.copy()
    mine[0] = 1


@pytest.mark.parametrize("background", [(0.25, 0.5, 0.75), (0.0, 0.0, 1e-30)])
def test_a_frame_over_another_background_is_not_drawn_into_a_recycled_buffer(background):
    # only a black background is zero memory: any other is written in every pixel, fresh
    frame = ombrage.render(_scene(0.0, 0.6))
    del frame
    gc.collect()
    frame = ombrage.render(_scene(0.0, 0.6, background))
    assert not any(recycle.lent(a) for a in (frame.color, frame.depth, frame.image8))
    empty = frame.color[..., 3] == 0
    assert np.array_equal(frame.color[empty][:, :3], np.broadcast_to(np.float32(background), (empty.sum(), 3)))


def test_frames_of_two_sizes_in_turn_each_find_their_buffer(monkeypatch):
    # a view and its thumbnail rendered in turn: after the first of each, every frame must
    # be drawn into a buffer handed back, none into a fresh one
    small = dataclasses.replace(_scene(0.0, 0.6), render=ombrage.RenderSettings(width=80, height=60))
    for scene in (_scene(0.0, 0.6), small):
        ombrage.render(scene)
    gc.collect()
    fresh, make = [], recycle._fresh
    monkeypatch.setattr(recycle, "_fresh", lambda shape, tiles: fresh.append(shape) or make(shape, tiles))
    for _ in range(3):
        for scene in (_scene(0.0, 0.6), small):
            ombrage.render(scene)
            gc.collect()
    assert fresh == []
