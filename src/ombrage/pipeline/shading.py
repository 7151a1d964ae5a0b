"""Shading stage: Fragments + geometry + lights -> linear colour (and its components).

flat: lighting once per facet, at its centre, with its geometric normal (course 5.1);
gouraud: lighting per vertex, colours interpolated (5.2); phong: normals and positions
interpolated, lighting per pixel (5.3).
"""

from __future__ import annotations

import numpy as np

from ..kernels import shading as k
from ..lights import LightArrays
from ..texture import pack_textures
from .parallel import parallel_for
from .raster import Fragments
from .vertex import Geometry

__all__ = ["shade", "face_sides", "light_tables", "surface_arrays", "materials_of", "unsigned", "SHADINGS", "REFLECTIONS"]

SHADINGS = {"flat": k.FLAT, "gouraud": k.GOURAUD, "phong": k.PHONG_SHADING}
REFLECTIONS = {"lambert": k.LAMBERT, "phong": k.PHONG, "blinn-phong": k.BLINN_PHONG}


def _light_at(p, n, material_id, geo, lights, reflection, eye, ortho, forward, two_sided):
    """(N, 12) float64: p_d*d and p_s*s (6) for normal n, then the same for -n if two-sided."""
    out = np.zeros((len(p), 12))
    args = (geo.materials, reflection, eye, ortho, forward, lights.table)
    front = np.empty((len(p), 6))
    k.shade_points(p, n, material_id, *args, front)
    out[:, :6] = front
    if two_sided:
        k.shade_points(p, np.ascontiguousarray(-n), material_id, *args, front)
        out[:, 6:] = front
    return out


def light_tables(geo: Geometry, lights: LightArrays, mode: int, reflection: int, eye, forward, ortho: bool,
                 two_sided: bool):
    """(face_light, vertex_light): what FLAT reads per face (lit at its centre with its
    geometric normal) and GOURAUD per vertex, (N, 12): p_d*d, p_s*s for the front, then
    for the back if two-sided; (1, 12) zeros for the mode that does not read it."""
    face_light = vertex_light = np.zeros((1, 12))
    if mode == k.FLAT and len(geo.faces):
        centre, n = np.empty((len(geo.faces), 3)), np.empty((len(geo.faces), 3))
        k.face_frames(geo.p_world, geo.faces, centre, n)
        face_light = _light_at(centre, n, geo.face_material, geo, lights, reflection, eye, ortho, forward, two_sided)
    elif mode == k.GOURAUD and len(geo.p_world):
        vertex_light = _light_at(geo.p_world, geo.n_world, geo.vertex_material, geo, lights, reflection,
                                 eye, ortho, forward, two_sided)
    return face_light, vertex_light


def surface_arrays(geo: Geometry) -> tuple:
    """(maps, uv, vcolor, forms, texels, levels, info): what the kernels read for textures
    and vertex colours (texels None when the frame has neither: a smaller kernel)."""
    pack = pack_textures(geo.textures)
    maps = geo.maps if len(geo.maps) else np.full((1, 5), -1, np.int64)
    forms = np.zeros((1, 9))
    if len(geo.faces) and any(t.filter == "trilinear" for t in geo.textures):
        forms = np.empty((len(geo.faces), 9))
        parallel_for(k.uv_forms, len(geo.faces), geo.faces, geo.clip, geo.uv, forms, grain=50_000)
    texels = pack.texels if geo.textures or np.any(maps[:, 4] > 0) else None
    return maps, geo.uv, geo.vcolor, forms, texels, pack.levels, pack.info


def face_sides(geo: Geometry, eye, forward, ortho: bool) -> np.ndarray:
    """(F,) uint8: 1 for the faces that show their back to the camera (two-sided lighting
    flips their normals), once per face and frame."""
    out = np.zeros(max(len(geo.faces), 1), np.uint8)
    if len(geo.faces):
        parallel_for(k.face_sides, len(geo.faces), geo.faces, geo.p_world, np.asarray(eye, np.float64), ortho,
                     np.asarray(forward, np.float64), out, grain=50_000)
    return out


def shade(frags: Fragments, geo: Geometry, lights: LightArrays, shading: str, reflection: str,
          two_sided: bool, eye, forward, ortho: bool, background, want_components: bool = False,
          color: np.ndarray | None = None, surface: tuple | None = None, back_of: np.ndarray | None = None):
    """Returns (color (H, W, 4) float32, components (4, H, W, 3) float32 or None).
    surface: ``surface_arrays(geo)`` if the caller has it (the blending stage reads it too);
    back_of: ``face_sides`` likewise (read if two_sided)."""
    height, width = frags.face.shape
    mode, refl = SHADINGS[shading], REFLECTIONS[reflection]
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(forward, dtype=np.float64)
    if color is None:
        color = np.empty((height, width, 4), np.float32)
    if frags.blank:                                     # nothing to shade: the background, alpha 0
        color[0] = np.array([*np.asarray(background, np.float32)[:3], 0.0], np.float32)
        color[1:] = color[0]                            # whole rows at a time: a fast copy
        return color, (np.zeros((4, height, width, 3), np.float32) if want_components else None)
    face_light, vertex_light = light_tables(geo, lights, mode, refl, eye, forward, ortho, two_sided)
    components = np.empty((4, height, width, 3) if want_components else (4, 1, 1, 3), np.float32)
    if back_of is None:
        back_of = face_sides(geo, eye, forward, ortho) if two_sided else np.zeros(1, np.uint8)
    parallel_for(k.shade_pixels, height, frags.face, frags.bary, unsigned(geo.faces), geo.p_world, geo.n_world, geo.face_material,
                 materials_of(geo), lights.ambient, mode, refl, two_sided, back_of, eye, ortho, forward,
                 face_light, vertex_light, lights.table, *(surface or surface_arrays(geo)),
                 np.asarray(background, np.float64), color, components, want_components)
    return color, (components if want_components else None)


def materials_of(geo: Geometry) -> np.ndarray:
    """The packed materials, (1, 16) zeros when there are none (the kernels index them)."""
    return geo.materials if len(geo.materials) else np.zeros((1, 16))


def unsigned(index: np.ndarray) -> np.ndarray:
    """int32 indices (never negative) seen as uint32, without a copy, for the shading
    kernels: numba reads an array at an unsigned index without first testing for a
    negative (wrap-around) one, a few instructions less per read (the ten-sphere frames'
    shading about -3 %). Other integer arrays are converted to int32 first (a view of
    int64 as uint32 would read each index as two)."""
    return np.ascontiguousarray(index, dtype=np.int32).view(np.uint32)
