"""Triangle meshes and their normals (course 5.2)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Mesh", "face_normals", "vertex_normals", "unit_vectors"]


def face_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) float64 area vectors: cross(b - a, c - a), length = twice the face's area.

    Counter-clockwise faces (seen from outside) point outwards. Degenerate faces give 0.
    """
    a, b, c = (positions[faces[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def unit_vectors(v: np.ndarray) -> np.ndarray:
    """(N, 3) float64: each row of ``v`` made unit length; zero rows stay zero (never NaN).

    Robust at every scale: each row is first divided by a power of two near its largest
    component (exact: the bits of the result do not change), so neither ``1e308`` (whose
    square overflows) nor ``1e-200`` (whose square underflows) loses its direction.
    """
    v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    with np.errstate(all="ignore"):
        big = np.max(np.abs(v), axis=1, keepdims=True)
        exponent = np.frexp(np.where(np.isfinite(big) & (big > 0), big, 1.0))[1]
        scaled = np.ldexp(v, -exponent)                       # largest component in [0.5, 1)
        length = np.linalg.norm(scaled, axis=1, keepdims=True)   # as transforms.normalize: the same bits
        out = np.divide(scaled, length, out=np.zeros_like(v), where=length > 0)
    return np.where(np.isfinite(out), out, 0.0)


def vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) float64 unit vertex normals: the area-weighted sum of incident face normals.

    Vertices that share a position share the normal (so unwelded seams stay smooth).
    A vertex with no face, or whose faces cancel out, gets a zero normal. Coordinates of
    any finite size work: they are scaled by a power of two (exactly) so that the largest
    is near 1 before the cross products, which would overflow beyond 1e154 (and whose
    squares underflow below 1e-77).
    """
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    group = _position_groups(positions)
    big = float(np.max(np.abs(positions), initial=0.0))
    if big > 0 and np.isfinite(big):
        positions = np.ldexp(positions, -np.frexp(big)[1])
    area_vectors = face_normals(positions, faces)
    acc = np.zeros((group.max(initial=-1) + 1, 3))
    for k in range(3):
        np.add.at(acc, group[faces[:, k]], area_vectors)
    return unit_vectors(acc[group])


def _position_groups(positions: np.ndarray) -> np.ndarray:
    """(V,) int64: one id per distinct position (as np.unique(axis=0)'s inverse, ~5x faster)."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    order = np.lexsort((positions[:, 2], positions[:, 1], positions[:, 0]))
    rows = positions[order]
    new = np.ones(len(rows), dtype=bool)
    np.any(rows[1:] != rows[:-1], axis=1, out=new[1:])
    group = np.empty(len(rows), dtype=np.int64)
    group[order] = np.cumsum(new) - 1
    return group


@dataclass
class Mesh:
    """An indexed triangle mesh in object space.

    positions: (V, 3) float64; faces: (F, 3) int32 (counter-clockwise = front);
    normals: (V, 3) float64 unit, or None to compute area-weighted ones;
    uvs: (V, 2) float64 or None; colors: (V, 3) float64 in [0, 1] or None.
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    name: str = ""
    _normals_cache: np.ndarray | None = field(default=None, repr=False, compare=False)
    _bounds_cache: tuple | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_trimesh(cls, mesh, transform=None) -> "Mesh":
        """The Mesh of a ``trimesh.Trimesh``: its vertices and faces as they are (nothing
        merged), the normals it was given (not those trimesh would compute), its UVs
        (trimesh's convention is ombrage's: v = 0 at the bottom) and vertex colours.
        ``transform`` (4, 4): placed by it (normals by its inverse transpose)."""
        positions = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
        normals = np.asarray(mesh.vertex_normals, np.float64) if "vertex_normals" in mesh._cache.cache else None
        visual = getattr(mesh, "visual", None)
        uvs = getattr(visual, "uv", None)
        uvs = None if uvs is None or len(uvs) != len(positions) else np.asarray(uvs, np.float64)
        colors = None
        if getattr(visual, "kind", None) == "vertex":
            colors = np.asarray(visual.vertex_colors, np.float64)[:, :3] / 255.0
        if transform is not None:
            m = np.asarray(transform, np.float64)
            positions = positions @ m[:3, :3].T + m[:3, 3]
            if normals is not None:
                normals = normals @ np.linalg.inv(m[:3, :3])
            if np.linalg.det(m[:3, :3]) < 0:
                faces = faces[:, [0, 2, 1]]
        return cls(positions, faces, normals, uvs, colors, name=str(getattr(mesh, "metadata", {}).get("name", "")))

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int32).reshape(-1, 3)
        if self.normals is not None:
            self.normals = unit_vectors(self.normals)

    @property
    def vertex_normals(self) -> np.ndarray:
        """(V, 3) float64: the given normals, else area-weighted ones (computed once)."""
        if self.normals is not None:
            return self.normals
        if self._normals_cache is None or len(self._normals_cache) != len(self.positions):
            self._normals_cache = vertex_normals(self.positions, self.faces)
        return self._normals_cache

    def bounds(self) -> np.ndarray:
        """(2, 3) float64: min and max corner of the vertices used by faces. Computed once
        for the arrays it has (like the normals: make new arrays rather than edit them)."""
        cached = self._bounds_cache
        if cached is not None and cached[0] is self.positions and cached[1] is self.faces:
            return cached[2].copy()
        out = self._bounds()
        self._bounds_cache = (self.positions, self.faces, out.copy())
        return out

    def _bounds(self) -> np.ndarray:
        from .kernels.vertex import used_bounds  # numba loads when first needed

        out = np.zeros((2, 3))
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= len(self.positions)):
            return out                                      # invalid faces: reported when rendered
        if used_bounds(self.positions, self.faces, out) == 0 and len(self.positions):
            out[:] = self.positions.min(axis=0), self.positions.max(axis=0)
        return out
