"""The camera: where the eye is, where it looks, and how it projects."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import transforms
from .errors import SceneError
from .values import WORLD_LIMIT, choice, number, vec3

__all__ = ["Camera", "MIN_FOV_Y", "MAX_ORTHO_RATIO"]

# The narrowest field of view, in degrees. Below about 1e-11 degrees (at 640x480; the
# limit grows with the image's height) a triangle much larger than the view no longer
# keeps its place in float64 clip space: pixels on the view axis show the wrong face,
# unlit (measured on the primitives, the axis through a vertex). 1e-6 keeps 5 orders of
# magnitude of margin, and is a telescope's field of view 1000 times over.
MIN_FOV_Y = 1e-6
# An orthographic view must be at least 1e-9 times as tall as the scene is wide around
# the camera (its objects' farthest corner from it): at 1e-12 (640x480) the same loss of
# place shows; and 2 / height must not overflow (height = 1e-300).
MAX_ORTHO_RATIO = 1e9
# The largest far / near of a perspective view. The z-buffer holds z_ndc in float32: at
# view distance w it resolves depths that differ by about 2^-25 * w / near of w (z_ndc is
# 1 - 2 near / w there, and float32 steps by 2^-24 below 1). At 1e5 that is 0.3 % of the
# distance at the far plane and finer nearer; near = 1e-7, far = 1000 (1e10) let back
# faces show through, and 1e-9 drew mostly the wrong surfaces (issue 16). An orthographic
# view has no such limit: its z_ndc is linear in depth, one resolution everywhere.
MAX_DEPTH_RATIO = 1e5


@dataclass
class Camera:
    """A pinhole (``"perspective"``) or parallel (``"orthographic"``) camera.

    ``fov_y`` is the vertical field of view in degrees (perspective); ``height`` the
    world units visible vertically (orthographic). Mutate freely between renders.
    """

    position: tuple = (0.0, 0.0, 2.5)
    target: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    projection: str = "perspective"
    fov_y: float = 45.0
    height: float = 2.0
    near: float = 0.1
    far: float = 100.0

    def view_from_world(self) -> np.ndarray:
        """(4, 4) float64 world -> view (eye at the origin, looking down -Z)."""
        return transforms.look_at(self.position, self.target, self.up)

    def clip_from_view(self, aspect: float) -> np.ndarray:
        """(4, 4) float64 view -> clip for an image ``aspect`` = width / height."""
        if self.projection == "orthographic":
            return transforms.orthographic(self.height, aspect, self.near, self.far)
        return transforms.perspective(self.fov_y, aspect, self.near, self.far)

    def forward(self) -> np.ndarray:
        """(3,) unit vector the camera looks along, in world space."""
        return transforms.normalize(np.subtract(self.target, self.position, dtype=np.float64))

    @property
    def is_orthographic(self) -> bool:
        return self.projection == "orthographic"

    def validated(self, where: str = "camera") -> "Camera":
        """A copy with every value checked and converted to Python numbers (SceneError,
        naming the key, at the first bad one)."""
        projection = choice(self.projection, f"{where}.projection", ("perspective", "orthographic"), either=True)
        position, target = (vec3(getattr(self, key), f"{where}.{key}", hi=WORLD_LIMIT)
                            for key in ("position", "target"))
        up = vec3(self.up, f"{where}.up")
        forward = np.subtract(target, position, dtype=np.float64)
        if not np.any(forward):
            raise SceneError("position and target are the same point", where=f"{where}.target")
        length = np.linalg.norm(forward)             # look_at normalizes it: neither overflow nor underflow
        if not (np.isfinite(length) and length > 0):
            raise SceneError(f"position and target are too {'far apart' if length else 'close'} to give a view "
                             "direction in float64", where=f"{where}.target")
        up_length = np.linalg.norm(up)
        if not np.any(up):
            raise SceneError("must not be the zero vector", where=f"{where}.up")
        if not 1e-100 <= up_length <= 1e100:
            raise SceneError(f"must have a length between 1e-100 and 1e100, got {list(up)}", where=f"{where}.up")
        if np.linalg.norm(np.cross(forward / length, up)) <= 1e-9 * up_length:
            raise SceneError("is parallel to the view direction (target - position)", where=f"{where}.up")
        fov_y = number(self.fov_y, f"{where}.fov_y", 0.0, 180.0, open_lo=True, open_hi=True, unit="degrees")
        if fov_y < MIN_FOV_Y:
            raise SceneError(f"must be at least {MIN_FOV_Y:g} degrees, got {fov_y!r} (narrower views lose the "
                             "place of triangles in float64)", where=f"{where}.fov_y")
        height = number(self.height, f"{where}.height", 0.0, open_lo=True)
        near = number(self.near, f"{where}.near", 0.0, open_lo=True)
        far = number(self.far, f"{where}.far")
        if not far > near:
            raise SceneError(f"must be greater than near ({near}), got {far!r}", where=f"{where}.far")
        if projection == "perspective" and far > near * MAX_DEPTH_RATIO:
            _depth_range_error(near, far, where)
        return dataclasses.replace(self, position=position, target=target, up=up, projection=projection,
                                   fov_y=fov_y, height=height, near=near, far=far)

    def check_view_of(self, extent: float, where: str = "camera") -> None:
        """SceneError if an orthographic view is too small for a scene that reaches
        ``extent`` world units from the camera (see ``MAX_ORTHO_RATIO``)."""
        if self.projection == "orthographic" and extent > self.height * MAX_ORTHO_RATIO:
            raise SceneError(f"must be at least {1 / MAX_ORTHO_RATIO:g} times the size of the scene around the "
                             f"camera ({extent:.3g}), got {self.height!r} (smaller views lose the place of "
                             "triangles in float64)", where=f"{where}.height")


def _depth_range_error(near: float, far: float, where: str) -> None:
    """The SceneError of a perspective far / near above MAX_DEPTH_RATIO, naming the one of
    the two that is farther from its default (by ratio): a tiny near, or a huge far."""
    reason = "the z-buffer cannot order surfaces over a larger far / near (raise near or lower far)"
    defaults = Camera()
    if far / defaults.far > defaults.near / near:
        raise SceneError(f"must be at most {MAX_DEPTH_RATIO:g} times near = {near * MAX_DEPTH_RATIO:g} (near = "
                         f"{near:g}) in a perspective view, got {far!r}: {reason}", where=f"{where}.far")
    raise SceneError(f"must be at least far / {MAX_DEPTH_RATIO:g} = {far / MAX_DEPTH_RATIO:g} (far = {far:g}) in a "
                     f"perspective view, got {near!r}: {reason}", where=f"{where}.near")
