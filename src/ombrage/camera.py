"""The camera: where the eye is, where it looks, and how it projects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import transforms

__all__ = ["Camera"]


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
