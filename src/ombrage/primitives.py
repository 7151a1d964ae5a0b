"""Procedural meshes with exact normals, for tests, demos and the course figures.

Every primitive is centred on the origin and has counter-clockwise (outward) faces.
"""

from __future__ import annotations

import numpy as np

from .mesh import Mesh
from .transforms import normalize

__all__ = ["sphere", "icosphere", "plane", "cube", "cylinder", "torus", "PRIMITIVES"]


def _grid_faces(rows: int, cols: int, wrap: bool) -> np.ndarray:
    """(2*rows*cols, 3) faces of a (rows+1) x (cols+wrap?0:1) vertex grid, row-major."""
    width = cols if wrap else cols + 1
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = i * width + j
    b = i * width + (j + 1) % width if wrap else a + 1
    c, d = a + width, b + width
    quads = np.stack([a, c, d, b], axis=-1).reshape(-1, 4)
    return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).astype(np.int32)


def sphere(radius: float = 0.5, segments: int = 64, rings: int = 32) -> Mesh:
    """UV sphere: ``segments`` around Y, ``rings`` from pole to pole; normals exact."""
    theta = np.linspace(0.0, np.pi, rings + 1)               # from +Y down to -Y
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)         # seam column doubled for uvs
    t, p = np.meshgrid(theta, phi, indexing="ij")
    sin_t = np.where((t == 0) | (t == np.pi), 0.0, np.sin(t))
    n = np.stack([sin_t * np.sin(p), np.cos(t), sin_t * np.cos(p)], axis=-1).reshape(-1, 3)
    uv = np.stack([p / (2 * np.pi), 1.0 - t / np.pi], axis=-1).reshape(-1, 2)
    faces = _grid_faces(rings, segments, wrap=False)
    a, b, c = (n[faces[:, k]] for k in range(3))
    keep = np.linalg.norm(np.cross(b - a, c - a), axis=1) > 0     # drop the pole slivers
    return Mesh(n * radius, faces[keep], normals=n, uvs=uv, name="sphere")


def icosphere(radius: float = 0.5, subdivisions: int = 3) -> Mesh:
    """Subdivided icosahedron: 20 * 4**subdivisions faces, vertices on the exact sphere."""
    g = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g),
         (0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts, faces = normalize(np.array(v, dtype=np.float64)), np.array(f, dtype=np.int64)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mids = len(verts) + inverse.reshape(3, -1)                 # midpoint index per face edge
        verts = np.concatenate([verts, normalize(verts[unique[:, 0]] + verts[unique[:, 1]])])
        a, b, c = faces.T
        ab, bc, ca = mids
        faces = np.concatenate([np.stack(t, axis=1) for t in
                                ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    return Mesh(verts * radius, faces, normals=verts, name="icosphere")


def plane(size: float = 1.0, divisions: int = 1) -> Mesh:
    """Square in the XY plane facing +Z, side ``size``, ``divisions``^2 quads; uv in [0, 1]^2."""
    s = np.linspace(-0.5, 0.5, divisions + 1) * size
    y, x = np.meshgrid(s[::-1], s, indexing="ij")                 # row 0 at the top (+Y)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3)
    uv = p[:, :2] / size + 0.5
    n = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    return Mesh(p, _grid_faces(divisions, divisions, wrap=False), normals=n, uvs=uv, name="plane")


def cube(size: float = 1.0) -> Mesh:
    """Axis-aligned cube of side ``size``; 24 vertices so each face has its own normal."""
    p, n = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            t1, t2 = np.roll(normal, 1), np.roll(normal, 2)          # two tangents
            for s1, s2 in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p.append((normal + s1 * t1 + s2 * t2) * size / 2)
                n.append(normal)
    quads = np.arange(24).reshape(6, 4)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    mesh = Mesh(np.array(p), faces, normals=np.array(n), name="cube")
    _orient_outward(mesh)
    return mesh


def _orient_outward(mesh: Mesh) -> None:
    """Flip faces whose winding disagrees with their vertex normals (in place)."""
    a, b, c = (mesh.positions[mesh.faces[:, k]] for k in range(3))
    wrong = np.einsum("ij,ij->i", np.cross(b - a, c - a), mesh.normals[mesh.faces[:, 0]]) < 0
    mesh.faces[wrong] = mesh.faces[wrong][:, ::-1]


def cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 64) -> Mesh:
    """Open tube along Y (no caps), smooth outward normals."""
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=-1)
    p = np.concatenate([ring * radius + [0, height / 2, 0], ring * radius - [0, height / 2, 0]])
    mesh = Mesh(p, _grid_faces(1, segments, wrap=True), normals=np.concatenate([ring, ring]),
                name="cylinder")
    _orient_outward(mesh)
    return mesh


def torus(major: float = 0.35, minor: float = 0.15, segments: int = 64, rings: int = 32) -> Mesh:
    """Torus around Y: ``segments`` around the big circle, ``rings`` around the tube."""
    u = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    v = np.linspace(0.0, 2.0 * np.pi, rings, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    centre = np.stack([np.sin(uu), np.zeros_like(uu), np.cos(uu)], axis=-1) * major
    n = np.stack([np.sin(uu) * np.cos(vv), np.sin(vv), np.cos(uu) * np.cos(vv)], axis=-1)
    p = (centre + minor * n).reshape(-1, 3)
    faces = _grid_faces(segments, rings, wrap=True)
    faces = faces % (segments * rings)                           # wrap the last ring onto the first
    mesh = Mesh(p, faces, normals=n.reshape(-1, 3), name="torus")
    _orient_outward(mesh)
    return mesh


PRIMITIVES = {"sphere": sphere, "icosphere": icosphere, "plane": plane, "cube": cube,
              "cylinder": cylinder, "torus": torus}
