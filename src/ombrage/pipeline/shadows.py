"""Shadow stage: the depth maps of the lights that cast shadows (docs/shadows.md).

For each emitter of a light with ``shadows = true`` (an area light: each of its samples),
the frame's geometry is seen from the light with the renderer's own stages: a View from
the light, the vertices into its clip space, clipping (pipeline/clipping.py), triangle
set-up and binning (pipeline/raster.py), then a depth-only tile pass (kernels/shadows.py).

- a directional light: one orthographic map fitted to the scene's bounding box;
- a point light (or a sample of an area light) outside the box: one perspective map
  fitted to the box when it fits in a cone of half-angle 60 degrees, else a cube of six
  90-degree faces (all directions);
- a spot: the narrower of its cone (if the cutoff is at most 60 degrees) and the fit.

Halo volumes cast no shadow (nor receive any: they are not lit); transparent surfaces
let through their share of the light (``casters``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kernels import shadows as k
from ..kernels.bundles import Shadows
from ..layout import (
    ALPHA_BLEND,
    DIRECTIONAL,
    FRAME_COLUMNS,
    H_DENSITY,
    L_AXIS,
    L_COS_CUTOFF,
    L_KIND,
    L_POSITION,
    M_ALPHA_MODE,
    M_DIFFUSE,
    M_OPACITY,
    SF_BIAS,
    SF_BLOCK_OFFSET,
    SF_BLOCKS,
    SF_CUBE,
    SF_EYE,
    SF_FILTER,
    SF_OFFSET,
    SF_ORTHO,
    SF_SCALE,
    SF_SIZE,
    SF_TEXEL,
    SF_VIEW,
    SHADOW_BLOCK,
)
from ..lights import AreaLight, emitter_lights, pack_lights
from ..transforms import look_at, orthographic
from .clipping import clip_faces, clip_planes
from .parallel import parallel_for
from .raster import prepare as raster_prepare
from .vertex import View

__all__ = ["Casters", "LightMap", "casters", "light_maps", "prepare", "visibility", "shadow_points", "shadow_aov",
           "MAP_SIZE", "CUBE_SIZE", "WIDEST"]

MAP_SIZE = 2048         # texels per side of a light's one map (an area light's sample: half)
CUBE_SIZE = 1024        # per face of a cube (an area light's sample: half)
WIDEST = math.tan(math.radians(60.0))   # a point light's one map covers at most 120 degrees
CUBE_FACES = (((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, -1)),
              ((0, -1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0)))   # (forward, up)


@dataclass(frozen=True)
class Casters:
    """What each face casts: opaque (F,) bool; layer (F,) bool (transparent: it lets some
    light through); q (F, 3) int64, a layer's quantised optical depth per channel,
    round(-log2(T) * Q_SCALE); bounds (2, 3) float64, the box around every surface that is
    lit (all but halo volumes), None if there is none."""

    opaque: np.ndarray
    layer: np.ndarray
    q: np.ndarray
    bounds: np.ndarray | None


@dataclass(frozen=True)
class LightMap:
    """One depth map: the emitter (row of the packed lights), the View from the light (its
    width = height = the map's size), the near and far distances of its depths."""

    emitter: int
    view: View
    near: float
    far: float
    cube: bool          # the first of six cube faces


def casters(geo) -> Casters:
    """The casters of the frame's Geometry. A material's opacity t (1 for alpha_mode
    "opaque" and "mask"; texture alpha and opacity maps are not read) makes it opaque
    (t = 1), a transparent caster (0 < t < 1) or no caster (t = 0, halo volumes). A
    transparent one lets through (1 - t)^(1 / h) per channel, h = p_d / max(p_d) its
    colour's hue: (1 - t) for grey glass, the issue's prod(1 - t), and coloured light
    through coloured glass (the channels it does not reflect are absorbed faster)."""
    mats = geo.materials
    halo = geo.halo[:, H_DENSITY] > 0 if len(mats) else np.zeros(0, bool)
    t = np.where(mats[:, M_ALPHA_MODE] == ALPHA_BLEND, mats[:, M_OPACITY], 1.0) if len(mats) else np.zeros(0)
    t = np.where(halo, 0.0, t)
    diffuse = mats[:, M_DIFFUSE:M_DIFFUSE + 3] if len(mats) else np.zeros((0, 3))
    top = diffuse.max(axis=1, keepdims=True) if len(mats) else np.zeros((0, 1))
    hue = np.where(top > 0, diffuse / np.where(top > 0, top, 1.0), 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = -np.log2(np.maximum(1.0 - t, 0.0))[:, None] / hue          # optical depth, in bits
    q = np.where(np.isfinite(depth), np.minimum(np.round(depth * k.Q_SCALE), 2.0 ** 40), 2.0 ** 40)
    q = np.where((t > 0)[:, None], q, 0).astype(np.int64)
    material_opaque, material_layer = t >= 1.0, (t > 0.0) & (t < 1.0)
    fm = geo.face_material
    lit = ~halo[geo.vertex_material] if len(geo.vertex_material) else np.zeros(0, bool)
    p = geo.p_world[lit]
    bounds = np.array([p.min(axis=0), p.max(axis=0)]) if len(p) and len(geo.faces) else None
    return Casters(material_opaque[fm], material_layer[fm], q[fm] if len(fm) else np.zeros((0, 3), np.int64),
                   bounds)


def _up(forward: np.ndarray) -> np.ndarray:
    """An up vector not along ``forward``."""
    return np.array([0.0, 1.0, 0.0]) if abs(forward[1]) < 0.9 else np.array([1.0, 0.0, 0.0])


def _corners(bounds: np.ndarray) -> np.ndarray:
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _perspective(tan_x: float, tan_y: float, near: float, far: float) -> np.ndarray:
    """clip_from_view of a frustum with these half-angle tangents (transforms.perspective's form)."""
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = 1.0 / tan_x, 1.0 / tan_y
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def _view(eye, forward, view_from_world, clip_from_view, ortho, half_x, half_y, size) -> View:
    return View(size, size, np.asarray(eye, np.float64), np.asarray(forward, np.float64), ortho, view_from_world,
                clip_from_view @ view_from_world, float(half_x), float(half_y))


def _margin(size: int, r: int) -> float:
    """The factor that widens a map so that the filter's texels around the box stay inside it."""
    return 1.0 + 2.0 * (r + 2) / size


def _directional(k_row: int, axis: np.ndarray, bounds: np.ndarray, size: int, r: int) -> LightMap:
    """An orthographic map along ``axis`` (the light's travel) around the box."""
    centre, radius = bounds.mean(axis=0), max(float(np.linalg.norm(bounds[1] - bounds[0])) / 2, 1e-9)
    eye = centre - axis * 2.0 * radius
    vfw = look_at(eye, centre, _up(axis))
    corners = _corners(bounds) @ vfw[:3, :3].T + vfw[:3, 3]
    half_x = max(float(np.abs(corners[:, 0]).max()), 1e-6 * radius) * _margin(size, r)
    half_y = max(float(np.abs(corners[:, 1]).max()), 1e-6 * radius) * _margin(size, r)
    near, far = float(-corners[:, 2].max()) - 1e-3 * radius, float(-corners[:, 2].min()) + 1e-3 * radius
    cfv = orthographic(2.0 * half_y, half_x / half_y, near, far)
    return LightMap(k_row, _view(eye, axis, vfw, cfv, True, half_x, half_y, size), near, far, False)


def _fit(eye: np.ndarray, forward: np.ndarray, bounds: np.ndarray):
    """(tan_x, tan_y, near, far) of the frustum from eye along forward around the box, or
    None if a corner is not in front of the eye."""
    vfw = look_at(eye, eye + forward, _up(forward))
    corners = _corners(bounds) @ vfw[:3, :3].T + vfw[:3, 3]
    depth = -corners[:, 2]
    far = float(depth.max())
    if not far > 0.0:
        return None
    if depth.min() <= 1e-6 * far:
        return None
    return (float(np.abs(corners[:, 0] / depth).max()), float(np.abs(corners[:, 1] / depth).max()),
            float(depth.min()) * 0.999, far * 1.001)


def _positional(k_row: int, row: np.ndarray, bounds: np.ndarray, sizes: tuple, r: int) -> list:
    """The maps of a point light, a spot or an area light's sample: one frustum, or six cube faces."""
    eye = row[L_POSITION:L_POSITION + 3].copy()
    options = []
    centre = bounds.mean(axis=0)
    to_centre = centre - eye
    if np.linalg.norm(to_centre) > 0:
        fit = _fit(eye, to_centre / np.linalg.norm(to_centre), bounds)
        if fit is not None and max(fit[0], fit[1]) <= WIDEST:
            options.append((fit[0] * fit[1], to_centre / np.linalg.norm(to_centre), fit))
    cos_cut, axis = row[L_COS_CUTOFF], row[L_AXIS:L_AXIS + 3]
    if cos_cut >= 0.5 and np.any(axis):                       # a cone of at most 60 degrees
        tan_c = math.tan(math.acos(min(cos_cut, 1.0)))
        depth = (_corners(bounds) - eye) @ axis
        far = float(depth.max()) * 1.001
        if far > 0:
            near = max(float(depth.min()) * 0.999, far * 1e-6)
            tan_c = max(tan_c, 1e-6)
            options.append((tan_c * tan_c, axis, (tan_c, tan_c, near, far)))
    if options:
        _, forward, (tan_x, tan_y, near, far) = min(options, key=lambda o: o[0])
        size = sizes[0]
        tan_x, tan_y = tan_x * _margin(size, r), tan_y * _margin(size, r)
        vfw = look_at(eye, eye + forward, _up(forward))
        return [LightMap(k_row, _view(eye, forward, vfw, _perspective(tan_x, tan_y, near, far), False,
                                      tan_x, tan_y, size), near, far, False)]
    size = sizes[1]
    far = float(np.linalg.norm(_corners(bounds) - eye, axis=1).max()) * 1.001
    near, tan = far * 1e-6, _margin(size, r)
    maps = []
    for face, (forward, up) in enumerate(CUBE_FACES):
        forward = np.asarray(forward, np.float64)
        vfw = look_at(eye, eye + forward, np.asarray(up, np.float64))
        maps.append(LightMap(k_row, _view(eye, forward, vfw, _perspective(tan, tan, near, far), False, tan, tan,
                                          size), near, far, face == 0))
    return maps


def light_maps(lights, bounds: np.ndarray) -> list:
    """The LightMaps of every emitter of the lights that cast shadows, around the box."""
    table = pack_lights(lights).table
    out = []
    for row, owner in enumerate(emitter_lights(lights)):
        light = lights[owner]
        if not getattr(light, "shadows", False):
            continue
        area = isinstance(light, AreaLight)
        r = int(light.shadow_filter)
        if table[row, L_KIND] == DIRECTIONAL:
            size = light.shadow_map_size or MAP_SIZE
            out.append(_directional(row, table[row, L_AXIS:L_AXIS + 3], bounds, size, r))
        else:
            sizes = (light.shadow_map_size or MAP_SIZE // (2 if area else 1),
                     light.shadow_map_size or CUBE_SIZE // (2 if area else 1))
            out += _positional(row, table[row], bounds, sizes, r)
    return out


def _empty(m: LightMap, bounds: np.ndarray) -> bool:
    """Whether no point of the box can be in the map's frustum (all its corners beyond one
    of the frustum's side planes or behind the light)."""
    c = _corners(bounds) @ m.view.view_from_world[:3, :3].T + m.view.view_from_world[:3, 3]
    depth = -c[:, 2]
    if np.all(depth <= 0):
        return True
    tx, ty = m.view.tan_x, m.view.tan_y
    return bool(np.all(c[:, 0] > tx * depth) or np.all(c[:, 0] < -tx * depth)
                or np.all(c[:, 1] > ty * depth) or np.all(c[:, 1] < -ty * depth))


def prepare(lights, geo) -> Shadows | None:
    """The Shadows bundle of a frame (lights: the scene's light objects; geo: its Geometry),
    or None when no light casts shadows (or nothing is lit)."""
    owners = emitter_lights(lights)
    if not any(getattr(lights[o], "shadows", False) for o in owners):
        return None
    cast = casters(geo)
    if cast.bounds is None:
        return None
    maps = light_maps(lights, cast.bounds)
    sizes = [0 if (not m.view.ortho and _empty(m, cast.bounds)) else m.view.width for m in maps]
    texels = np.cumsum([0] + [s * s for s in sizes])
    blocks = np.cumsum([0] + [(-(-s // SHADOW_BLOCK)) ** 2 for s in sizes])
    any_layers = bool(cast.layer.any())
    depth = np.empty(max(int(texels[-1]), 1), np.float32)
    block_min, block_max = np.empty(max(int(blocks[-1]), 1), np.float32), np.empty(max(int(blocks[-1]), 1), np.float32)
    layer_min = np.empty(len(block_min) if any_layers else 1, np.float32)
    first = np.empty(len(depth) if any_layers else 1, np.float32)
    last = np.empty(len(depth) if any_layers else 1, np.float32)
    passed = np.empty((len(depth) if any_layers else 1, 6), np.float32)
    frames = np.zeros((len(maps), FRAME_COLUMNS))
    emitter_frame = np.full(len(owners), -1, np.int64)
    for index, (m, size) in enumerate(zip(maps, sizes)):
        if emitter_frame[m.emitter] < 0:
            emitter_frame[m.emitter] = index
        light = lights[owners[m.emitter]]
        frames[index] = _frame_row(m, size, int(texels[index]), int(blocks[index]), light)
        if size == 0:
            continue
        t0, t1, b0, b1 = texels[index], texels[index + 1], blocks[index], blocks[index + 1]
        layer_out = ((first[t0:t1].reshape(size, size), last[t0:t1].reshape(size, size),
                      passed[t0:t1].reshape(size, size, 6)) if any_layers else None)
        _render_map(geo, cast, m, depth[t0:t1].reshape(size, size), layer_out)
        nb = -(-size // SHADOW_BLOCK)
        parallel_for(k.summarize, nb, depth[t0:t1].reshape(size, size),
                     layer_out[0] if any_layers else depth[t0:t1].reshape(size, size), any_layers,
                     int(light.shadow_filter), block_min[b0:b1].reshape(nb, nb), block_max[b0:b1].reshape(nb, nb),
                     layer_min[b0:b1].reshape(nb, nb) if any_layers else block_min[b0:b1].reshape(nb, nb))
    return Shadows(emitter_frame=emitter_frame, frames=frames, depth=depth, block_min=block_min, block_max=block_max,
                   any_layers=any_layers, layer_min=layer_min, first=first, last=last, passed=passed)


def _frame_row(m: LightMap, size: int, offset: int, block_offset: int, light) -> np.ndarray:
    """The map's row of Shadows.frames (layout.SF_*)."""
    row = np.zeros(FRAME_COLUMNS)
    v = m.view
    row[SF_VIEW:SF_VIEW + 12] = v.view_from_world[:3].reshape(-1)
    row[SF_ORTHO] = float(v.ortho)
    row[SF_SCALE], row[SF_SCALE + 1] = 1.0 / v.tan_x, 1.0 / v.tan_y
    row[SF_SIZE], row[SF_OFFSET] = size, offset
    if size:
        row[SF_TEXEL] = 2.0 * max(v.tan_x, v.tan_y) / size
    row[SF_BIAS], row[SF_FILTER] = light.shadow_bias, light.shadow_filter
    row[SF_BLOCKS], row[SF_BLOCK_OFFSET] = -(-size // SHADOW_BLOCK), block_offset
    row[SF_CUBE] = float(m.cube)
    row[SF_EYE:SF_EYE + 3] = v.eye
    return row


def _render_map(geo, cast: Casters, m: LightMap, out: np.ndarray, layer_out) -> None:
    """Rasterizes the casters seen from the light into out (S, S) float32 (linear depths,
    +inf where none) and, if layer_out = (first, last, passed), the transparent layers."""
    size, n_v = m.view.width, len(geo.p_world)
    clip, w = np.empty((n_v, 4)), np.empty(n_v)
    parallel_for(k.light_clip, n_v, geo.p_world, m.view.clip_from_world, clip, w, grain=20_000)
    ri = clip_faces(clip, w, geo.faces, clip_planes(size, size))
    face_of = ri.face_of_triangles()
    raster = raster_prepare(ri, size, size, False, cast.opaque[face_of], kept="shadow")
    parallel_for(k.depth_tiles, len(raster.bins.start) - 1, raster, m.near, m.far, m.view.ortho, out)
    if layer_out is not None:
        raster = raster_prepare(ri, size, size, False, cast.layer[face_of], kept="shadow")
        q = np.ascontiguousarray(cast.q[face_of])
        parallel_for(k.layer_tiles, len(raster.bins.start) - 1, raster, q, m.near, m.far, m.view.ortho, out,
                     layer_out)


def visibility(shadows: Shadows, emitters, q, n) -> np.ndarray:
    """(N, 3) float64: V of emitters[i] (rows of the packed lights) at points q (N, 3) with
    unit normals n (N, 3), as the shading kernels read it (the tool entry point)."""
    q, n = np.ascontiguousarray(q, np.float64).reshape(-1, 3), np.ascontiguousarray(n, np.float64).reshape(-1, 3)
    emitters = np.broadcast_to(np.asarray(emitters, np.int64), (len(q),)).copy()
    out = np.ones((len(q), 3))
    parallel_for(k.visibility_points, len(q), shadows, emitters, q, n, out, grain=4_000)
    return out


def shadow_points(geo, face, bary, back=None) -> np.ndarray:
    """(N, 3) float64: where fragments (face (N,), bary (N, 3)) look up their shadows with
    Phong shading (kernels.shadows.shadow_point); back (N,) bool: lit on their back side."""
    face = np.ascontiguousarray(face, np.int64).reshape(-1)
    bary = np.ascontiguousarray(bary, np.float64).reshape(-1, 3)
    sign = np.where(np.zeros(len(face), bool) if back is None else np.asarray(back, bool), -1.0, 1.0)
    out = np.empty((len(face), 3))
    parallel_for(k.shadow_points, len(face), geo.p_world, geo.n_world, geo.faces, face, bary, sign, out)
    return out


def shadow_aov(frags, look, lights) -> np.ndarray:
    """(H, W, 3) float32: the ``shadow`` AOV of a frame (kernels.shadows.shadow_aov): the
    product of the lights' V at each covered pixel, 1 everywhere without shadows, 0 where
    the pixel is empty."""
    height, width = frags.face.shape
    out = np.empty((height, width, 3), np.float32)
    if look.shadows is None or frags.blank:
        out[...] = (frags.face >= 0)[..., None]
        return out
    owner = np.asarray(emitter_lights(lights), np.int64)
    parallel_for(k.shadow_aov, height, frags.buffers(), look.surface, look.lighting, look.shadows, owner, out)
    return out
