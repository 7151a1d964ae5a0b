"""The vertex stage: object -> world -> clip, one pass per object, no temporaries."""

from __future__ import annotations

import math

from .jit import helper, kernel


@kernel
def transform_vertices(lo, hi, positions, normals, transform, offset, out):
    """Transforms vertices lo..hi-1 of one object into rows offset + lo.. of ``out``
    (VertexBuffers): positions, normals (N, 3) float64 in object space; transform an
    ObjectTransform. Normals go through the normal matrix and are renormalised.
    """
    m, c, g = transform.world_from_object, transform.clip_from_world, transform.normal_matrix
    eye_forward = transform.eye_forward
    p_world, n_world, clip, view_depth = out.p_world, out.n_world, out.clip, out.view_depth
    for i in range(lo, hi):
        o = offset + i
        x, y, z = positions[i, 0], positions[i, 1], positions[i, 2]
        for r in range(3):
            p_world[o, r] = m[r, 0] * x + m[r, 1] * y + m[r, 2] * z + m[r, 3]
        wx, wy, wz = p_world[o, 0], p_world[o, 1], p_world[o, 2]
        for r in range(4):
            clip[o, r] = c[r, 0] * wx + c[r, 1] * wy + c[r, 2] * wz + c[r, 3]
        view_depth[o] = ((wx - eye_forward[0, 0]) * eye_forward[1, 0] + (wy - eye_forward[0, 1]) * eye_forward[1, 1]
                         + (wz - eye_forward[0, 2]) * eye_forward[1, 2])
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        ax = g[0, 0] * nx + g[0, 1] * ny + g[0, 2] * nz
        ay = g[1, 0] * nx + g[1, 1] * ny + g[1, 2] * nz
        az = g[2, 0] * nx + g[2, 1] * ny + g[2, 2] * nz
        length = math.sqrt(ax * ax + ay * ay + az * az)
        if length > 0.0:
            ax, ay, az = ax / length, ay / length, az / length
        n_world[o, 0], n_world[o, 1], n_world[o, 2] = ax, ay, az


@helper
def used_bounds(positions, faces, out):
    """out (2, 3): min and max corner of the vertices that faces (F, 3) use.
    Returns the number of faces (0: out untouched)."""
    for f in range(faces.shape[0]):
        for k in range(3):
            v = faces[f, k]
            for r in range(3):
                x = positions[v, r]
                if f == 0 and k == 0:
                    out[0, r] = out[1, r] = x
                elif x < out[0, r]:
                    out[0, r] = x
                elif x > out[1, r]:
                    out[1, r] = x
    return faces.shape[0]
