"""Compositing weights of depth-sorted layers (course 4.6):

    I_final = t * I(P) + (1 - t) * I(behind P)

applied front to back: layer k gets weight T_k * t_k with T_0 = 1, T_{k+1} = T_k (1 - t_k),
and what is behind the last layer (the opaque surface or the background) gets T. Halo
volumes (closed meshes) add color * (1 - exp(-density * thickness)) over each stretch of
the ray they enclose; light halos add a glow at the light's depth.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

Q_SCALE = 2.0 ** 24        # alpha_q = round(-log2(1 - alpha) * Q_SCALE)


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def blend_weights(row0, row1, face, depth, alpha, count, q_total, q_face, opaque_depth, face_material, halo,
                  faces, p_world, eye, ortho, forward, world_from_view, tan_x, tan_y, light_halo,
                  weights, transmit, glow):
    """Per pixel, the weight of every layer, what passes through, and the halo glow.

    face, depth, alpha (K, H, W): the layers (face -1 past the last; alpha = shaded opacity);
    count, q_total (H, W) from rasterize_layers; q_face (F,) int64 each face's alpha_q;
    opaque_depth (H, W) view depth of the opaque surface (+inf: none); halo (M, 4) per
    material r, g, b, density (density 0: not a halo); light_halo (L, 8) rows: position
    (3), radius, glow colour * intensity (3), view depth of the light.
    world_from_view (4, 4), tan_x, tan_y: the pixel rays (tan of the half field of view,
    or the half sizes of an orthographic view). Writes weights (K, H, W), transmit (H, W)
    and glow (H, W, 3).
    """
    n_layers, height, width = face.shape
    n_mat = halo.shape[0]
    for i in range(row0, row1):
        inside = np.full(n_mat, -1.0)                   # depth where the ray entered volume m
        for j in range(width):
            x_ndc, y_ndc = (j + 0.5) * 2.0 / width - 1.0, 1.0 - (i + 0.5) * 2.0 / height
            # the pixel's ray in world space; ``stretch`` = ray length per unit of view depth
            if ortho:
                ox = x_ndc * tan_x * world_from_view[0, 0] + y_ndc * tan_y * world_from_view[0, 1] + world_from_view[0, 3]
                oy = x_ndc * tan_x * world_from_view[1, 0] + y_ndc * tan_y * world_from_view[1, 1] + world_from_view[1, 3]
                oz = x_ndc * tan_x * world_from_view[2, 0] + y_ndc * tan_y * world_from_view[2, 1] + world_from_view[2, 3]
                dx, dy, dz = forward[0], forward[1], forward[2]
                stretch = 1.0
            else:
                ox, oy, oz = eye[0], eye[1], eye[2]
                vx, vy = x_ndc * tan_x, y_ndc * tan_y
                stretch = math.sqrt(vx * vx + vy * vy + 1.0)
                dx = (vx * world_from_view[0, 0] + vy * world_from_view[0, 1] - world_from_view[0, 2]) / stretch
                dy = (vx * world_from_view[1, 0] + vy * world_from_view[1, 1] - world_from_view[1, 2]) / stretch
                dz = (vx * world_from_view[2, 0] + vy * world_from_view[2, 1] - world_from_view[2, 2]) / stretch
            used = min(count[i, j], n_layers)
            end = opaque_depth[i, j]
            for m in range(n_mat):
                inside[m] = -1.0
            # a halo volume whose first fragment is an exit contains the camera
            for m in range(n_mat):
                if halo[m, 3] > 0.0:
                    for k in range(used):
                        f = face[k, i, j]
                        if face_material[f] == m:
                            if not _front(f, faces, p_world, dx, dy, dz):
                                inside[m] = 0.0
                            break
            t = 1.0
            gr = gg = gb = 0.0
            q_exact = np.int64(0)
            for k in range(used + 1):
                d = end if k == used else depth[k, i, j]
                if k < used and d > end:
                    d = end
                d_vol = d
                if k == used and not d < np.inf:
                    # nothing opaque behind: a volume still open here lost its exit to the
                    # layer budget; it ends at the last fragment kept, not at infinity
                    d_vol = depth[used - 1, i, j] if used > 0 else 0.0
                # the glowing volumes we are inside, up to d
                for m in range(n_mat):
                    if inside[m] >= 0.0 and d_vol > inside[m]:
                        a = 1.0 - math.exp(-halo[m, 3] * (d_vol - inside[m]) * stretch)
                        gr += t * a * halo[m, 0]
                        gg += t * a * halo[m, 1]
                        gb += t * a * halo[m, 2]
                        t *= 1.0 - a
                        inside[m] = d_vol
                for n in range(light_halo.shape[0]):            # light glows in this stretch
                    ld = light_halo[n, 7]
                    before = depth[k - 1, i, j] if k > 0 else 0.0
                    if before <= ld < d:
                        g = _glow(light_halo, n, ox, oy, oz, dx, dy, dz)
                        gr += t * g * light_halo[n, 4]
                        gg += t * g * light_halo[n, 5]
                        gb += t * g * light_halo[n, 6]
                if k == used:
                    break
                weights[k, i, j] = 0.0
                f = face[k, i, j]
                m = face_material[f]
                if halo[m, 3] > 0.0:                            # a halo mesh's surface: enter or leave
                    inside[m] = depth[k, i, j] if _front(f, faces, p_world, dx, dy, dz) else -1.0
                    continue
                if k == n_layers - 1 and count[i, j] > n_layers:
                    # the last slot stands for every fragment past the K - 1 nearest
                    a = 1.0 - 2.0 ** (-(q_total[i, j] - q_exact) / Q_SCALE)
                else:
                    a = alpha[k, i, j]
                    q_exact += q_face[f]
                weights[k, i, j] = t * a
                t *= 1.0 - a
            for k in range(used, n_layers):
                weights[k, i, j] = 0.0
            transmit[i, j] = t
            glow[i, j, 0], glow[i, j, 1], glow[i, j, 2] = gr, gg, gb


@njit(cache=True, error_model="numpy", inline="always")
def _front(f, faces, p_world, dx, dy, dz):
    """Does face f face the ray (its counter-clockwise normal against the ray direction)?"""
    a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
    e1x, e1y, e1z = p_world[b, 0] - p_world[a, 0], p_world[b, 1] - p_world[a, 1], p_world[b, 2] - p_world[a, 2]
    e2x, e2y, e2z = p_world[c, 0] - p_world[a, 0], p_world[c, 1] - p_world[a, 1], p_world[c, 2] - p_world[a, 2]
    gx, gy, gz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
    return gx * dx + gy * dy + gz * dz < 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _glow(light_halo, n, ox, oy, oz, dx, dy, dz):
    """(1 - r / radius)^2 * intensity, r = distance from the light to the ray (0 beyond radius)."""
    px, py, pz = light_halo[n, 0] - ox, light_halo[n, 1] - oy, light_halo[n, 2] - oz
    s = px * dx + py * dy + pz * dz
    rx, ry, rz = px - s * dx, py - s * dy, pz - s * dz
    r = math.sqrt(rx * rx + ry * ry + rz * rz) / light_halo[n, 3]
    return (1.0 - r) ** 2 if r < 1.0 else 0.0
