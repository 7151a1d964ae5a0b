"""Shading stage: the lighting of every visible fragment (course section 5).

flat: lighting once per facet, at its centre, with its geometric normal (5.1); gouraud:
lighting per vertex, colours interpolated (5.2); phong: normals and positions
interpolated, lighting per pixel (5.3). ``prepare`` gathers once per frame what the
kernels read: the Shading record, which pipeline/opaque.py (the opaque surfaces, tile by
tile) and pipeline/blending.py (the layers) light their fragments with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import shading as k
from ..kernels.bundles import Lighting, Shadows, Surface, Textures
from ..kernels.texture import uv_forms
from ..layout import (
    FLAT,
    GOURAUD,
    LIT_BACK,
    LIT_COLUMNS,
    MAP_VERTEX_COLORS,
    MATERIAL_COLUMNS,
    REFLECTION_MODELS,
    SHADING_MODELS,
)
from ..lights import pack_lights
from ..texture import pack_textures
from .parallel import parallel_for
from .vertex import Geometry, View

__all__ = ["Shading", "prepare", "face_sides", "unsigned"]


@dataclass(frozen=True)
class Shading:
    """What the shading kernels read for one frame: the bundles of kernels/bundles.py."""

    surface: Surface
    lighting: Lighting
    textures: Textures | None       # None: no material has a map or vertex colours (a smaller kernel)
    shadows: Shadows | None = None  # None: no light casts shadows (kernels without shadow code)


def prepare(geo: Geometry, lights, settings, view: View, layers: bool, shadows: Shadows | None = None,
            drawn: np.ndarray | None = None) -> Shading:
    """The Shading record of a frame. lights: the scene's light objects; settings: its
    RenderSettings; layers: whether transparent layers will be composited (they are lit on
    both sides, so the flat and Gouraud tables then hold both); shadows: the frame's shadow
    maps (pipeline/shadows.py), None if no light casts shadows; drawn (F,) bool: the only
    faces the frame draws (opaque.drawn), whose facets or vertices alone flat and Gouraud
    shading then light (the other rows of their tables are not written); None: all."""
    packed = pack_lights(lights)
    lighting = Lighting(lights=packed.table, ambient=packed.ambient,
                        shading=SHADING_MODELS[settings.shading], reflection=REFLECTION_MODELS[settings.reflection],
                        two_sided=bool(settings.two_sided), eye=view.eye, ortho=view.ortho, forward=view.forward)
    both_sides = settings.two_sided or layers
    face_light, vertex_light = _lit_tables(geo, lighting, both_sides, shadows, drawn)
    back_of = face_sides(geo, view) if both_sides else np.zeros(1, np.uint8)
    materials = geo.materials if len(geo.materials) else np.zeros((1, MATERIAL_COLUMNS))   # the kernels index it
    surface = Surface(faces=unsigned(geo.faces), p_world=geo.p_world, n_world=geo.n_world,
                      face_material=geo.face_material, materials=materials, back_of=back_of,
                      face_light=face_light, vertex_light=vertex_light)
    return Shading(surface=surface, lighting=lighting, textures=_textures(geo), shadows=shadows)


def _lit_tables(geo: Geometry, lighting: Lighting, both_sides: bool, shadows, drawn) -> tuple:
    """(face_light, vertex_light) (N, LIT_COLUMNS): the light flat shading reads per face (at
    its centre, with its geometric normal) and Gouraud per vertex, p_d * d and p_s * s for
    the front and, if both_sides, the back (see ``_lit_points``); (1, LIT_COLUMNS) zeros for
    the one not read.
    Shadows are looked up where the light is computed: at the facet's centre, the vertex.
    drawn: as for ``prepare`` (a frame seldom draws more than half its faces: the others
    face away or lie outside the view)."""
    face_light = vertex_light = np.zeros((1, LIT_COLUMNS))
    if lighting.shading == FLAT and len(geo.faces):
        centre, n = np.empty((len(geo.faces), 3)), np.empty((len(geo.faces), 3))
        parallel_for(k.face_frames, len(geo.faces), geo.p_world, geo.faces, centre, n, grain=8_000)
        rows = np.arange(len(geo.faces)) if drawn is None else np.flatnonzero(drawn)
        face_light = _lit_points(centre, n, geo.face_material, rows, geo, lighting, both_sides, shadows)
    elif lighting.shading == GOURAUD and len(geo.p_world):
        rows = np.arange(len(geo.p_world)) if drawn is None else np.flatnonzero(_corners(geo, drawn))
        vertex_light = _lit_points(geo.p_world, geo.n_world, geo.vertex_material, rows, geo, lighting, both_sides,
                                   shadows)
    return face_light, vertex_light


def _corners(geo: Geometry, drawn: np.ndarray) -> np.ndarray:
    """(V,) bool: the vertices of the faces drawn (F,) bool."""
    used = np.zeros(len(geo.p_world), bool)
    k.mark_corners(0, len(geo.faces), geo.faces, drawn, used)     # 0.1 ms; numpy's gather and scatter took 1.1
    return used


def _lit_points(p, n, material_id, rows, geo: Geometry, lighting: Lighting, both_sides: bool, shadows) -> np.ndarray:
    """(N, LIT_COLUMNS) float64: at rows (int64 indices), p_d*d and p_s*s for normal n, then the
    same for -n if both_sides; the other rows, and without both_sides the back columns, are
    not written: no fragment reads them (a fragment reads the back columns only when
    lighting is two-sided, or in a layer; zeroing them was 0.6 ms of a flat frame)."""
    out = np.empty((len(p), LIT_COLUMNS))
    parallel_for(k.light_points, len(rows), rows, p, n, material_id, geo.materials, lighting, shadows, out, 0,
                 grain=4_000)
    if both_sides:
        parallel_for(k.light_points, len(rows), rows, p, np.ascontiguousarray(-n), material_id, geo.materials,
                     lighting, shadows, out, LIT_BACK, grain=4_000)
    return out


def _textures(geo: Geometry) -> Textures | None:
    """The Textures bundle, or None when no material has a map or vertex colours."""
    if not geo.textures and not np.any(geo.maps[:, MAP_VERTEX_COLORS] > 0):
        return None
    pack = pack_textures(geo.textures)
    forms = np.zeros((1, 9))
    if len(geo.faces) and any(t.filter == "trilinear" for t in geo.textures):
        forms = np.empty((len(geo.faces), 9))
        parallel_for(uv_forms, len(geo.faces), geo.faces, geo.clip, geo.uv, forms, grain=50_000)
    return Textures(maps=geo.maps, uv=geo.uv, vcolor=geo.vcolor, forms=forms, pack=pack)


def face_sides(geo: Geometry, view: View) -> np.ndarray:
    """(F,) uint8: 1 for the faces that show their back to the camera (two-sided lighting
    flips their normals; the layers light each face on the side it shows), once per face."""
    out = np.zeros(max(len(geo.faces), 1), np.uint8)
    if len(geo.faces):
        parallel_for(k.face_sides, len(geo.faces), geo.faces, geo.p_world, view.eye, view.ortho, view.forward, out,
                     grain=50_000)
    return out


def unsigned(index: np.ndarray) -> np.ndarray:
    """int32 indices (never negative) seen as uint32, without a copy, for the shading
    kernels: numba reads an array at an unsigned index without first testing for a
    negative (wrap-around) one. Other integer arrays are converted to int32 first (a view
    of int64 as uint32 would read each index as two)."""
    return np.ascontiguousarray(index, dtype=np.int32).view(np.uint32)
