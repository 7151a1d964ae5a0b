"""Vertex stage: the frame's view, and every object of the scene into one world- and
clip-space vertex and face buffer (the Geometry the later stages read)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..kernels.blending import Q_SCALE
from ..kernels.bundles import ObjectTransform, VertexBuffers
from ..kernels.vertex import transform_vertices
from ..layout import (
    ALPHA_MASK,
    H_DENSITY,
    HALO_COLUMNS,
    M_ALPHA_MODE,
    M_OPACITY,
    MAP_COLUMNS,
    MAP_VERTEX_COLORS,
    MATERIAL_COLUMNS,
)
from .parallel import parallel_for

__all__ = ["View", "Geometry", "gather"]


@dataclass(frozen=True)
class View:
    """The camera of one frame of width x height pixels: eye (3,) and unit forward (3,)
    float64 in world space, whether it is orthographic, the (4, 4) float64 matrices, and
    tan_x, tan_y, the tangents of the half fields of view (orthographic: the half sizes)."""

    width: int
    height: int
    eye: np.ndarray
    forward: np.ndarray
    ortho: bool
    view_from_world: np.ndarray
    clip_from_world: np.ndarray
    tan_x: float
    tan_y: float

    @classmethod
    def of(cls, camera, width: int, height: int) -> "View":
        view_from_world = camera.view_from_world()
        ortho = camera.is_orthographic
        tan_y = camera.height / 2 if ortho else float(np.tan(np.radians(camera.fov_y) / 2))
        return cls(width, height, np.asarray(camera.position, dtype=np.float64), camera.forward(), ortho,
                   view_from_world, camera.clip_from_view(width / height) @ view_from_world,
                   tan_y * width / height, tan_y)

    @property
    def world_from_view(self) -> np.ndarray:
        return np.linalg.inv(self.view_from_world)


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


def gather(objects, view: View) -> Geometry:
    """Transforms every object (a sequence of SceneObject) into world and clip space."""
    counts = [(len(o.mesh.positions), len(o.mesh.faces)) for o in objects]
    n_v, n_f = sum(c[0] for c in counts), sum(c[1] for c in counts)
    p_world, n_world = np.empty((n_v, 3)), np.empty((n_v, 3))
    clip, view_depth = np.empty((n_v, 4)), np.empty(n_v)
    faces = np.empty((n_f, 3), dtype=np.int32)
    face_material = np.empty(n_f, dtype=np.int32)
    vertex_material = np.empty(n_v, dtype=np.int32)
    uv, vcolor = np.zeros((n_v, 2)), np.ones((n_v, 3))
    eye_forward = np.ascontiguousarray([view.eye, view.forward], dtype=np.float64)
    out = VertexBuffers(p_world=p_world, n_world=n_world, clip=clip, view_depth=view_depth)
    v0 = f0 = 0
    for index, (obj, (nv, nf)) in enumerate(zip(objects, counts)):
        mesh = obj.mesh
        _check_mesh(mesh, f"objects[{index}]")
        m = obj.world_from_object()
        normal_matrix = _scaled(np.linalg.inv(m[:3, :3]).T)
        transform = ObjectTransform(world_from_object=m, normal_matrix=normal_matrix,
                                    clip_from_world=view.clip_from_world, eye_forward=eye_forward)
        parallel_for(transform_vertices, nv, mesh.positions, np.ascontiguousarray(mesh.vertex_normals), transform, v0,
                     out, grain=8_000)
        np.add(mesh.faces, v0, out=faces[f0:f0 + nf])
        face_material[f0:f0 + nf] = index
        vertex_material[v0:v0 + nv] = index
        if mesh.uvs is not None:
            uv[v0:v0 + nv] = mesh.uvs
        if mesh.colors is not None:
            vcolor[v0:v0 + nv] = mesh.colors
        v0, f0 = v0 + nv, f0 + nf
    maps, textures = _texture_maps(objects)
    materials = np.array([o.material.packed() for o in objects]).reshape(-1, MATERIAL_COLUMNS)
    halo = np.array([[*o.material.halo.color, o.material.halo.density] if o.material.halo else [0.0] * HALO_COLUMNS
                     for o in objects], dtype=np.float64).reshape(-1, HALO_COLUMNS)
    layered = np.array([o.material.transparent or o.material.halo is not None for o in objects], dtype=bool)
    opacity = np.where(materials[:, M_ALPHA_MODE] == ALPHA_MASK, 1.0, materials[:, M_OPACITY])
    return Geometry(p_world, n_world, clip, view_depth, faces, face_material, vertex_material, materials,
                    uv, vcolor, maps, textures, layered, halo, alpha_q(opacity, halo[:, H_DENSITY] > 0))


def _scaled(matrix: np.ndarray) -> np.ndarray:
    """matrix times the power of two that brings its largest entry into [0.5, 1): exact, and
    the kernel renormalises the normals it transforms, so only overflow changes (a mesh fitted
    from 2**515 has a normal matrix of 2**515, whose products would square to inf)."""
    largest = np.abs(matrix).max()
    if not np.isfinite(largest) or largest == 0:
        return np.ascontiguousarray(matrix)
    return np.ascontiguousarray(np.ldexp(matrix, -np.frexp(largest)[1]))


def _check_mesh(mesh, where: str) -> None:
    """SceneError for a vertex that is not finite or a face out of range (the kernels trust both)."""
    nv, nf = len(mesh.positions), len(mesh.faces)
    if nv and not np.all(np.isfinite(mesh.positions)):
        bad = int(np.argmax(~np.all(np.isfinite(mesh.positions), axis=1)))
        raise SceneError(f"vertex {bad} has a NaN or infinite coordinate", where=where)
    if nf and (mesh.faces.min() < 0 or mesh.faces.max() >= nv):
        bad = int(np.argmax(np.any((mesh.faces < 0) | (mesh.faces >= nv), axis=1)))
        raise SceneError(f"face {bad} refers to a vertex out of range [0, {nv})", where=where)


def _texture_maps(objects) -> tuple:
    """(maps (M, MAP_COLUMNS) int64, textures): per object, the ids of its maps in the list of
    the frame's distinct textures (-1: none), and whether its vertex colours are used."""
    maps = np.full((len(objects), MAP_COLUMNS), -1, dtype=np.int64)
    textures, ids = [], {}
    for index, obj in enumerate(objects):
        maps[index, MAP_VERTEX_COLORS] = obj.mesh.colors is not None
        for slot, tex in enumerate(obj.material.maps()):
            if tex is not None:
                if id(tex) not in ids:
                    ids[id(tex)] = len(textures)
                    textures.append(tex)
                maps[index, slot] = ids[id(tex)]
    return maps, textures


def alpha_q(opacity: np.ndarray, is_halo: np.ndarray) -> np.ndarray:
    """(M,) int64: round(-log2(1 - t) * Q_SCALE), an integer so that sums of it do not depend
    on their order; opaque (t = 1) is capped at 2**40 (transmittance 2**-65536); halos: 0."""
    with np.errstate(divide="ignore"):
        q = -np.log2(np.maximum(1.0 - opacity, 0.0)) * Q_SCALE
    return np.where(is_halo, 0, np.minimum(np.round(q), 2.0 ** 40)).astype(np.int64)
