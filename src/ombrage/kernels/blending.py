"""Per-pixel pieces of compositing (course 4.6), used by kernels/layers.py: the pixel's
ray, the glow of a light halo, and the quantisation of opacities that makes merging past
the layer budget order-independent. (Which side of a face a ray sees is
shading.face_sides, once per face.)"""

from __future__ import annotations

import math

from ..layout import G_POSITION, G_RADIUS
from .jit import inline
from .raster import pixel_ndc

Q_SCALE = 2.0 ** 24        # alpha_q = round(-log2(1 - alpha) * Q_SCALE)


@inline
def pixel_ray(i, j, width, height, eye, ortho, forward, world_from_view, tan_x, tan_y):
    """Pixel (i, j)'s ray in world space: (origin (3), unit direction (3), stretch), stretch =
    ray length per unit of view depth. tan_x, tan_y: tan of the half field of view (or the
    half sizes of an orthographic view)."""
    x_ndc, y_ndc = pixel_ndc(i, j, width, height)
    if ortho:
        ox = x_ndc * tan_x * world_from_view[0, 0] + y_ndc * tan_y * world_from_view[0, 1] + world_from_view[0, 3]
        oy = x_ndc * tan_x * world_from_view[1, 0] + y_ndc * tan_y * world_from_view[1, 1] + world_from_view[1, 3]
        oz = x_ndc * tan_x * world_from_view[2, 0] + y_ndc * tan_y * world_from_view[2, 1] + world_from_view[2, 3]
        return ox, oy, oz, forward[0], forward[1], forward[2], 1.0
    vx, vy = x_ndc * tan_x, y_ndc * tan_y
    stretch = math.sqrt(vx * vx + vy * vy + 1.0)
    dx = (vx * world_from_view[0, 0] + vy * world_from_view[0, 1] - world_from_view[0, 2]) / stretch
    dy = (vx * world_from_view[1, 0] + vy * world_from_view[1, 1] - world_from_view[1, 2]) / stretch
    dz = (vx * world_from_view[2, 0] + vy * world_from_view[2, 1] - world_from_view[2, 2]) / stretch
    return eye[0], eye[1], eye[2], dx, dy, dz, stretch


@inline
def glow(light_halo, n, ox, oy, oz, dx, dy, dz):
    """(1 - r / radius)^2 * intensity, r = distance from the light to the ray (0 beyond radius)."""
    px, py, pz = light_halo[n, G_POSITION] - ox, light_halo[n, G_POSITION + 1] - oy, light_halo[n, G_POSITION + 2] - oz
    s = px * dx + py * dy + pz * dz
    rx, ry, rz = px - s * dx, py - s * dy, pz - s * dz
    r = math.sqrt(rx * rx + ry * ry + rz * rz) / light_halo[n, G_RADIUS]
    return (1.0 - r) ** 2 if r < 1.0 else 0.0
