"""Vertex stage: every object of a scene into one world-space vertex and face buffer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..kernels.vertex import transform_vertices
from .parallel import parallel_for

__all__ = ["Geometry", "gather"]


@dataclass
class Geometry:
    """All objects of a frame, concatenated (V vertices, F faces, M materials).

    p_world, n_world: (V, 3) float64; clip: (V, 4) float64; view_depth: (V,) float64
    (-z_view); faces: (F, 3) int32 global indices; face_material: (F,) int32;
    vertex_material: (V,) int32; materials: (M, 16) float64 (Material.packed rows);
    uv (V, 2), vcolor (V, 3) float64 (zeros where a mesh has none); maps (M, 5) int64:
    per material the ids in ``textures`` of its four maps (-1: none) and whether its
    mesh's vertex colours modulate p_a and p_d; textures: list of Texture;
    layered (M,) bool: drawn as layers (transparent or halo); halo (M, 4) float64 colour and
    density (0: none); alpha_q (M,) int64: the opacity quantised for order-independent merging.
    """

    p_world: np.ndarray
    n_world: np.ndarray
    clip: np.ndarray
    view_depth: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray
    vertex_material: np.ndarray
    materials: np.ndarray
    uv: np.ndarray
    vcolor: np.ndarray
    maps: np.ndarray
    textures: list
    layered: np.ndarray
    halo: np.ndarray
    alpha_q: np.ndarray


def gather(objects, clip_from_world: np.ndarray, eye: np.ndarray, forward: np.ndarray) -> Geometry:
    """Transforms every object (a sequence of SceneObject) into world and clip space."""
    counts = [(len(o.mesh.positions), len(o.mesh.faces)) for o in objects]
    n_v, n_f = sum(c[0] for c in counts), sum(c[1] for c in counts)
    p_world, n_world = np.empty((n_v, 3)), np.empty((n_v, 3))
    clip, view_depth = np.empty((n_v, 4)), np.empty(n_v)
    faces = np.empty((n_f, 3), dtype=np.int32)
    face_material = np.empty(n_f, dtype=np.int32)
    vertex_material = np.empty(n_v, dtype=np.int32)
    uv, vcolor = np.zeros((n_v, 2)), np.ones((n_v, 3))
    maps = np.full((len(objects), 5), -1, dtype=np.int64)
    textures, ids = [], {}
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
        parallel_for(transform_vertices, nv, mesh.positions, np.ascontiguousarray(mesh.vertex_normals), m, normal_matrix,
                           clip_from_world, eye_forward, v0, p_world, n_world, clip, view_depth, grain=20_000)
        faces[f0:f0 + nf] = mesh.faces + v0
        face_material[f0:f0 + nf] = index
        vertex_material[v0:v0 + nv] = index
        if mesh.uvs is not None:
            uv[v0:v0 + nv] = mesh.uvs
        maps[index, 4] = mesh.colors is not None
        if mesh.colors is not None:
            vcolor[v0:v0 + nv] = mesh.colors
        for slot, tex in enumerate(obj.material.maps()):
            if tex is not None:
                if id(tex) not in ids:
                    ids[id(tex)] = len(textures)
                    textures.append(tex)
                maps[index, slot] = ids[id(tex)]
        v0, f0 = v0 + nv, f0 + nf
    materials = np.array([o.material.packed() for o in objects]).reshape(-1, 16)
    halo = np.array([[*o.material.halo.color, o.material.halo.density] if o.material.halo else [0.0] * 4
                     for o in objects], dtype=np.float64).reshape(-1, 4)
    layered = np.array([o.material.transparent or o.material.halo is not None for o in objects], dtype=bool)
    return Geometry(p_world, n_world, clip, view_depth, faces, face_material, vertex_material, materials,
                    uv, vcolor, maps, textures, layered, halo, alpha_q(np.where(materials[:, 14] == 2, 1.0, materials[:, 13]), halo[:, 3] > 0))


def alpha_q(opacity: np.ndarray, is_halo: np.ndarray) -> np.ndarray:
    """(M,) int64: round(-log2(1 - t) * 2**24), an integer so that sums of it do not depend
    on their order; opaque (t = 1) is capped at 2**40 (transmittance 2**-65536); halos: 0."""
    with np.errstate(divide="ignore"):
        q = -np.log2(np.maximum(1.0 - opacity, 0.0)) * 2.0 ** 24
    return np.where(is_halo, 0, np.minimum(np.round(q), 2.0 ** 40)).astype(np.int64)
