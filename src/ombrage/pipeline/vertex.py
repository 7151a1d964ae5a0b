"""Vertex stage: every object of a scene into one world-space vertex and face buffer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..kernels.vertex import transform_vertices

__all__ = ["Geometry", "gather"]


@dataclass
class Geometry:
    """All objects of a frame, concatenated (V vertices, F faces, M materials).

    p_world, n_world: (V, 3) float64; clip: (V, 4) float64; view_depth: (V,) float64
    (-z_view); faces: (F, 3) int32 global indices; face_material: (F,) int32;
    vertex_material: (V,) int32; materials: (M, 14) float64 (Material.packed rows).
    """

    p_world: np.ndarray
    n_world: np.ndarray
    clip: np.ndarray
    view_depth: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray
    vertex_material: np.ndarray
    materials: np.ndarray


def gather(objects, clip_from_world: np.ndarray, eye: np.ndarray, forward: np.ndarray) -> Geometry:
    """Transforms every object (a sequence of SceneObject) into world and clip space."""
    counts = [(len(o.mesh.positions), len(o.mesh.faces)) for o in objects]
    n_v, n_f = sum(c[0] for c in counts), sum(c[1] for c in counts)
    p_world, n_world = np.empty((n_v, 3)), np.empty((n_v, 3))
    clip, view_depth = np.empty((n_v, 4)), np.empty(n_v)
    faces = np.empty((n_f, 3), dtype=np.int32)
    face_material = np.empty(n_f, dtype=np.int32)
    vertex_material = np.empty(n_v, dtype=np.int32)
    eye_forward = np.ascontiguousarray([eye, forward], dtype=np.float64)
    v0 = f0 = 0
    for index, (obj, (nv, nf)) in enumerate(zip(objects, counts)):
        mesh = obj.mesh
        if nv and not np.all(np.isfinite(mesh.positions)):
            bad = int(np.argmax(~np.all(np.isfinite(mesh.positions), axis=1)))
            raise SceneError(f"vertex {bad} has a NaN or infinite coordinate", where=f"objects[{index}]")
        if nf and (mesh.faces.min() < 0 or mesh.faces.max() >= nv):
            bad = int(np.argmax(np.any((mesh.faces < 0) | (mesh.faces >= nv), axis=1)))
            raise SceneError(f"face {bad} refers to a vertex out of range [0, {nv})", where=f"objects[{index}]")
        m = obj.world_from_object()
        normal_matrix = np.ascontiguousarray(np.linalg.inv(m[:3, :3]).T)
        transform_vertices(mesh.positions, np.ascontiguousarray(mesh.vertex_normals), m, normal_matrix,
                           clip_from_world, eye_forward, v0, p_world, n_world, clip, view_depth)
        faces[f0:f0 + nf] = mesh.faces + v0
        face_material[f0:f0 + nf] = index
        vertex_material[v0:v0 + nv] = index
        v0, f0 = v0 + nv, f0 + nf
    materials = np.array([o.material.packed() for o in objects]).reshape(-1, 14)
    return Geometry(p_world, n_world, clip, view_depth, faces, face_material, vertex_material, materials)
