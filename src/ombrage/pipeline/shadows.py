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
    BLOCK_COLUMNS,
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
    SF_NEARER,
    SF_OFFSET,
    SF_ORTHO,
    SF_SIZE,
    SF_STEP,
    SF_TEXEL,
    SF_U,
    SF_V,
    SF_VIEW,
    SHADOW_BLOCK,
)
from ..lights import AreaLight, emitter_lights, pack_lights
from ..transforms import look_at
from .clipping import RasterInput, clip_faces, clip_planes
from .parallel import parallel_for
from .raster import KEPT_BYTES, _buffer
from .raster import prepare as raster_prepare
from .vertex import View

__all__ = ["Casters", "LightMap", "casters", "key_of_z", "light_maps", "prepare", "visibility", "shadow_points",
           "shadow_aov",
           "default_sizes", "WIDEST"]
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
    used: np.ndarray            # (V,) bool: the vertices of lit surfaces (the maps are fitted around them)


@dataclass(frozen=True)
class LightMap:
    """One depth map: the emitter (row of the packed lights), the View from the light (its
    width = height = the map's size), the near and far distances of its depths."""

    emitter: int
    view: View          # tan_x, tan_y: the half sizes of its window (perspective: in x / depth)
    near: float
    far: float
    cube: bool = False          # the first of six cube faces
    shift: tuple = (0.0, 0.0)   # the window's centre: x_ndc = x_view / tan_x + shift[0] (perspective: x / depth)
    clipped: bool = False       # some faces may cross its planes (a cube face, a spot's cone)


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
    lit = np.ascontiguousarray(~halo[geo.vertex_material] if len(geo.vertex_material) else np.zeros(0, bool))
    e = _extents(geo, lit, [np.eye(4)], True)[0]             # x, y and depth = -z: the box (numpy's min
    bounds = (np.array([[e[0], e[2], -e[5]], [e[1], e[3], -e[4]]])    # along axis 0 took 1.4 ms)
              if e[0] <= e[1] and len(geo.faces) else None)
    layer = material_layer[fm]
    per_face = q[fm] if len(fm) and material_layer.any() else np.zeros((len(fm) if material_layer.any() else 0, 3),
                                                                         np.int64)     # read only with layers
    return Casters(material_opaque[fm], layer, per_face, bounds, lit)


def _up(forward: np.ndarray) -> np.ndarray:
    """An up vector not along ``forward``."""
    return np.array([0.0, 1.0, 0.0]) if abs(forward[1]) < 0.9 else np.array([1.0, 0.0, 0.0])


def _corners(bounds: np.ndarray) -> np.ndarray:
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _extents(geo, used: np.ndarray, views: list, ortho: bool) -> np.ndarray:
    """(K, 6): for each of the views (view_from_world (4, 4)), the least and greatest x, y
    (perspective: x / depth, y / depth) and depth of the used vertices
    (kernels.shadows.view_extents: the views side by side on the threads)."""
    out = np.tile(np.array([np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf]), (len(views), 1))
    parallel_for(k.view_extents, len(views), geo.p_world, np.array(views), ortho, used, out)
    return out


def _window(lo: float, hi: float, size: int, r: int, floor: float) -> tuple:
    """(scale, shift) mapping [lo, hi] widened by the filter's texels (and to at least
    ``floor`` across) onto [-1, 1]: ndc = value * scale + shift."""
    centre, half = (lo + hi) / 2, max((hi - lo) / 2, floor) * (1.0 + 2.0 * (r + 2) / size)
    return 1.0 / half, -centre / half


def _projection(ortho: bool, sx: float, ox: float, sy: float, oy: float, near: float, far: float) -> np.ndarray:
    """clip_from_view of an off-centre frustum or box: x_ndc = x * sx + ox (perspective:
    x / depth * sx + ox), y likewise; z_ndc from near to far in [-1, 1] (transforms.py's)."""
    m = np.zeros((4, 4))
    if ortho:
        m[0, 0], m[0, 3], m[1, 1], m[1, 3] = sx, ox, sy, oy
        m[2, 2], m[2, 3], m[3, 3] = -2.0 / (far - near), -(far + near) / (far - near), 1.0
    else:
        m[0, 0], m[0, 2], m[1, 1], m[1, 2] = sx, -ox, sy, -oy
        m[2, 2], m[2, 3], m[3, 2] = (far + near) / (near - far), 2.0 * far * near / (near - far), -1.0
    return m


def _map(k_row: int, eye, forward, view_from_world, ortho: bool, window: tuple, near: float, far: float, size: int,
         cube: bool = False, clipped: bool = False) -> LightMap:
    sx, ox, sy, oy = window
    cfv = _projection(ortho, sx, ox, sy, oy, near, far)
    view = View(size, size, np.asarray(eye, np.float64), np.asarray(forward, np.float64), ortho, view_from_world,
                cfv @ view_from_world, 1.0 / sx, 1.0 / sy)
    return LightMap(k_row, view, near, far, cube, (ox, oy), clipped)


def _directional(k_row: int, axis: np.ndarray, geo, cast: Casters, size: int, r: int) -> LightMap:
    """An orthographic map along ``axis`` (the light's travel) around what is lit."""
    centre, radius = cast.bounds.mean(axis=0), max(float(np.linalg.norm(cast.bounds[1] - cast.bounds[0])) / 2, 1e-9)
    eye = centre - axis * 2.0 * radius
    vfw = look_at(eye, centre, _up(axis))
    e = _extents(geo, cast.used, [vfw], True)[0]
    window = (*_window(e[0], e[1], size, r, 1e-6 * radius), *_window(e[2], e[3], size, r, 1e-6 * radius))
    pad = 1e-3 * radius
    return _map(k_row, eye, axis, vfw, True, window, max(e[4] - pad, 1e-6 * radius), e[5] + pad, size)


AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float64)


def _positional(k_row: int, row: np.ndarray, geo, cast: Casters, sizes: tuple, r: int) -> list:
    """The maps of a point light, a spot or an area light's sample: one off-centre frustum
    around what is lit (the axis among the six and the one to the box's centre that needs
    the smallest window, every vertex within 60 degrees of it; a spot's cone if narrower),
    else six cube faces."""
    eye, size = row[L_POSITION:L_POSITION + 3].copy(), sizes[0]
    to_centre = cast.bounds.mean(axis=0) - eye
    axes = list(AXES) + ([to_centre / np.linalg.norm(to_centre)] if np.linalg.norm(to_centre) > 0 else [])
    cos_cut, axis = row[L_COS_CUTOFF], row[L_AXIS:L_AXIS + 3]
    cone = cos_cut >= 0.5 and np.any(axis)                  # a spot's cone of at most 60 degrees
    views = [look_at(eye, eye + forward, _up(forward)) for forward in axes + ([axis] if cone else [])]
    extents = _extents(geo, cast.used, views, False)        # all candidates in one pass
    best = None
    for forward, vfw, e in zip(axes, views, extents):
        if not (e[5] > 0.0 and e[4] > 1e-6 * e[5]) or not max(-e[0], e[1], -e[2], e[3]) <= WIDEST:
            continue                                            # a vertex behind the light, or beyond 60 degrees
        area = (e[1] - e[0]) * (e[3] - e[2])
        if best is None or area < best[0]:
            best = (area, forward, vfw, e, False)
    if cone:
        tan_c = max(math.tan(math.acos(min(cos_cut, 1.0))), 1e-6)
        vfw, e = views[-1], extents[-1]
        if e[5] > 0:                                          # something in front of the spot
            window = np.array([max(e[0], -tan_c), min(e[1], tan_c), max(e[2], -tan_c), min(e[3], tan_c)])
            near = e[4] if e[4] > e[5] * 1e-6 else e[5] * 1e-6
            area = (window[1] - window[0]) * (window[3] - window[2])
            if window[1] > window[0] and window[3] > window[2] and (best is None or area < best[0]):
                best = (area, axis, vfw, np.array([*window, near, e[5]]), True)      # the cone cuts faces
    if best is not None:
        _, forward, vfw, e, clipped = best
        floor = 1e-6
        window = (*_window(e[0], e[1], size, r, floor), *_window(e[2], e[3], size, r, floor))
        return [_map(k_row, eye, forward, vfw, False, window, e[4] * 0.999, e[5] * 1.001, size, clipped=clipped)]
    size = sizes[1]
    far = float(np.linalg.norm(_corners(cast.bounds) - eye, axis=1).max()) * 1.001
    tan = 1.0 + 2.0 * (r + 2) / size
    maps = []
    for face, (forward, up) in enumerate(CUBE_FACES):
        forward = np.asarray(forward, np.float64)
        vfw = look_at(eye, eye + forward, np.asarray(up, np.float64))
        maps.append(_map(k_row, eye, forward, vfw, False, (1.0 / tan, 0.0, 1.0 / tan, 0.0), far * 1e-6, far, size,
                         cube=face == 0, clipped=True))
    return maps


def default_sizes(width: int, height: int, area: bool) -> tuple:
    """(one map, a cube face): the texels per side of a light's maps when it does not say
    (shadow_map_size): three quarters of the frame's larger side, rounded up to 16, from 512
    to 4096 (1440 for 1920 x 1080: a texel about the size of a pixel on what the map and the
    camera both see whole), half of that per cube face (a face spans 90 degrees), and half
    again for each sample of an area light (their penumbra averages them)."""
    one = min(max(-(-3 * max(width, height) // 64) * 16, 512), 4096)
    sizes = (one, max(one // 2, 256))
    return (max(sizes[0] // 2, 256), max(sizes[1] // 2, 128)) if area else sizes


def light_maps(lights, geo, cast: Casters, width: int, height: int) -> list:
    """The LightMaps of every emitter of the lights that cast shadows, around what is lit,
    for a frame of width x height pixels (the default map sizes)."""
    table = pack_lights(lights).table
    out = []
    for row, owner in enumerate(emitter_lights(lights)):
        light = lights[owner]
        if not getattr(light, "shadows", False):
            continue
        area = isinstance(light, AreaLight)
        r = int(light.shadow_filter)
        sizes = (light.shadow_map_size,) * 2 if light.shadow_map_size else default_sizes(width, height, area)
        if table[row, L_KIND] == DIRECTIONAL:
            out.append(_directional(row, table[row, L_AXIS:L_AXIS + 3], geo, cast, sizes[0], r))
        else:
            out += _positional(row, table[row], geo, cast, sizes, r)
    return out


def _empty(m: LightMap, bounds: np.ndarray) -> bool:
    """Whether no point of the box can be in a cube face's frustum (all its corners beyond
    one of the frustum's side planes or behind the light)."""
    c = _corners(bounds) @ m.view.view_from_world[:3, :3].T + m.view.view_from_world[:3, 3]
    depth = -c[:, 2]
    if np.all(depth <= 0):
        return True
    tx, ty = m.view.tan_x, m.view.tan_y
    return bool(np.all(c[:, 0] > tx * depth) or np.all(c[:, 0] < -tx * depth)
                or np.all(c[:, 1] > ty * depth) or np.all(c[:, 1] < -ty * depth))


def prepare(lights, geo, width: int, height: int, kept: bool = False) -> Shadows | None:
    """The Shadows bundle of a frame of width x height pixels (lights: the scene's light
    objects; geo: its Geometry), or None when no light casts shadows (or nothing is lit).
    kept: the maps are views of the calling thread's kept arrays (pipeline.raster._buffer:
    no fresh memory to page-fault each frame), valid until its next frame; the renderer's
    choice, not a tool's."""
    owners = emitter_lights(lights)
    if not any(getattr(lights[o], "shadows", False) for o in owners):
        return None
    cast = casters(geo)
    if cast.bounds is None:
        return None
    maps = light_maps(lights, geo, cast, width, height)
    sizes = [0 if m.clipped and m.shift == (0.0, 0.0) and _empty(m, cast.bounds) else m.view.width
             for m in maps]
    texels = np.cumsum([0] + [s * s for s in sizes])
    blocks = np.cumsum([0] + [(-(-s // SHADOW_BLOCK)) ** 2 for s in sizes])
    any_layers = bool(cast.layer.any())

    def buffer(name, shape, dtype):
        return _buffer(f"shadow.{name}" if kept else None, shape, dtype, limit=2 * KEPT_BYTES)

    depth = buffer("depth", (max(int(texels[-1]), 1),), np.float32)
    summary = buffer("blocks", (max(int(blocks[-1]), 1), BLOCK_COLUMNS), np.float64)
    n_layer = len(depth) if any_layers else 1
    first, last = buffer("first", (n_layer,), np.float32), buffer("last", (n_layer,), np.float32)
    passed = buffer("passed", (n_layer, 6), np.float32)
    frames = np.zeros((len(maps), FRAME_COLUMNS))
    emitter_frame = np.full(len(owners), -1, np.int64)
    for index, (m, size) in enumerate(zip(maps, sizes)):
        if emitter_frame[m.emitter] < 0:
            emitter_frame[m.emitter] = index
        frames[index] = _frame_row(m, size, int(texels[index]), int(blocks[index]), lights[owners[m.emitter]])
        if size:
            t0, t1 = texels[index], texels[index + 1]
            layer_out = ((first[t0:t1].reshape(size, size), last[t0:t1].reshape(size, size),
                          passed[t0:t1].reshape(size, size, 6)) if any_layers else None)
            _render_map(geo, cast, m, depth[t0:t1].reshape(size, size), summary, int(blocks[index]), layer_out)
    curved = buffer("curved", (len(geo.faces),), np.uint8)
    parallel_for(k.curved_faces, len(geo.faces), geo.faces, geo.p_world, geo.n_world, curved, grain=20_000)
    return Shadows(emitter_frame=emitter_frame, frames=frames, depth=depth, blocks=summary, any_layers=any_layers,
                   first=first, last=last, passed=passed, curved=curved)


def _frame_row(m: LightMap, size: int, offset: int, block_offset: int, light) -> np.ndarray:
    """The map's row of Shadows.frames (layout.SF_*)."""
    row = np.zeros(FRAME_COLUMNS)
    v = m.view
    row[SF_VIEW:SF_VIEW + 12] = v.view_from_world[:3].reshape(-1)
    row[SF_ORTHO] = float(v.ortho)
    half = 0.5 * size
    row[SF_U], row[SF_U + 1] = half / v.tan_x, (m.shift[0] + 1.0) * half - 0.5        # ndc = x / tan_x + shift
    row[SF_V], row[SF_V + 1] = -half / v.tan_y, (1.0 - m.shift[1]) * half - 0.5       # rows from the top
    row[SF_SIZE], row[SF_OFFSET] = size, offset
    if size:
        row[SF_STEP], row[SF_STEP + 1] = 2.0 * v.tan_x / size, 2.0 * v.tan_y / size
        row[SF_TEXEL] = max(row[SF_STEP], row[SF_STEP + 1])
    row[SF_BIAS], row[SF_FILTER] = light.shadow_bias, light.shadow_filter
    nearer = light.shadow_bias * row[SF_TEXEL]
    row[SF_NEARER] = nearer if v.ortho else (1.0 / (1.0 - nearer) if nearer < 1.0 else np.inf)
    row[SF_BLOCKS], row[SF_BLOCK_OFFSET] = -(-size // SHADOW_BLOCK), block_offset
    row[SF_CUBE] = float(m.cube)
    row[SF_EYE:SF_EYE + 3] = v.eye
    return row


def key_of_z(near: float, far: float, ortho: bool) -> tuple:
    """(k0, k1): a map stores key = k0 + k1 * z_ndc, a quantity that grows with the distance
    d from the light and that a plane makes linear across the map: d itself for an
    orthographic map, -1 / d for a perspective one (z_ndc is affine in 1 / d; transforms.py's
    matrices). So a texel costs one multiply-add, and a receiver's plane is exact."""
    if ortho:
        return 0.5 * (far + near), 0.5 * (far - near)
    return -(far + near) / (2.0 * far * near), (far - near) / (2.0 * far * near)


def _render_map(geo, cast: Casters, m: LightMap, out: np.ndarray, summary: np.ndarray, first_block: int,
                layer_out) -> None:
    """Rasterizes the casters seen from the light into out (S, S) float32 (keys that grow
    with the distance to the light, key_of_z; +inf where none) and its block summaries
    (from row first_block of summary), and, if
    layer_out = (first, last, passed), the transparent layers. A map fitted around every
    lit vertex needs no clipping: its faces are all inside (only the cube faces and a
    spot's cone cut some)."""
    size, n_v = m.view.width, len(geo.p_world)
    clip, w = np.empty((n_v, 4)), np.empty(n_v)
    parallel_for(k.light_clip, n_v, geo.p_world, m.view.clip_from_world, clip, w, grain=20_000)
    if m.clipped:
        ri = clip_faces(clip, w, geo.faces, clip_planes(size, size))
    else:
        ri = RasterInput(clip, 1.0 / w, w, geo.faces, np.zeros(len(geo.faces), bool), np.empty(0, np.int32),
                         np.empty((0, 3)), len(geo.faces), n_v)
    face_of = ri.face_of_triangles()
    k0, k1 = key_of_z(m.near, m.far, m.view.ortho)
    raster = raster_prepare(ri, size, size, False, cast.opaque[face_of], kept="shadow")
    parallel_for(k.depth_tiles, len(raster.bins.start) - 1, raster, k0, k1, out, summary, first_block)
    if layer_out is not None:
        raster = raster_prepare(ri, size, size, False, cast.layer[face_of], kept="shadow")
        q = np.ascontiguousarray(cast.q[face_of])
        parallel_for(k.layer_tiles, len(raster.bins.start) - 1, raster, q, k0, k1, out,
                     (*layer_out, summary, first_block))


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


def shadow_aov(face, bary, look, lights) -> np.ndarray:
    """(H, W, 3) float32: the ``shadow`` AOV of a frame (kernels.shadows.shadow_aov) from its
    fragments (face (H, W), -1 where empty; bary (H, W, 3)): the product of the lights' V at
    each covered pixel, 1 everywhere without shadows, 0 where the pixel is empty."""
    height, width = face.shape
    out = np.empty((height, width, 3), np.float32)
    if look.shadows is None:
        out[...] = (face >= 0)[..., None]
        return out
    owner = np.asarray(emitter_lights(lights), np.int64)
    parallel_for(k.shadow_aov, height, face, bary, look.surface, look.lighting, look.shadows, owner, out)
    return out
