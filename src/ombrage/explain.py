"""Explain a pixel: the lighting equation there, term by term, as the renderer computed it.

``explain(scene, x, y)`` (x the column, y the row) finds what the pixel centre sees with
a small numpy twin of the rasterizer (the pixel probe: vertices snapped to 1/256 pixel,
exact integer edge functions, the top-left rule, the depth test with its tie rule, the
clipped pieces of faces that cross a plane), then evaluates the course's equation

    I = emission + p_a I_a + sum_i V_i F_a(d_i) S_i I_i (p_d max(0, N.L_i) + p_s spec_i)

with the readable numpy forms of lights.py and reflection.py (V_i, the visibility of a light
that casts shadows, read from the frame's own shadow maps), where the shading model
evaluates it: at the pixel (Phong), at the three vertices blended by the barycentrics
(Gouraud), at the facet's centroid with its geometric normal (flat). Transparent layers
are composited front to back as blending does (course 4.6), each with its weight.

The record's ``color`` is the rendered pixel's, read from the frame; its components add
up to ``total``, the unclamped value of the components AOVs; ``unclamped`` is the value
whose clamp is the colour (they differ where layers or the background mix in).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from . import lighting as equation
from . import reflection
from .errors import SceneError
from .lights import AmbientLight, AreaLight

__all__ = ["Glow", "Layer", "LightTerm", "LightingPoint", "PixelExplanation", "SurfaceTerms", "explain"]

SUBPIXEL, HALF = 256, 128             # the rasterizer's fixed point (kernels/raster.py)
Q_SCALE = 2.0 ** 24                   # quantised opacities (kernels/blending.py)
COMPONENTS = ("emission", "ambient", "diffuse", "specular")
F32 = np.float32


def _vec(a) -> list:
    return [float(x) for x in np.asarray(a, dtype=np.float64).reshape(-1)]


# --- the record ---------------------------------------------------------------------

@dataclass
class LightTerm:
    """One light (one sample of an area light) at one point. ``diffuse`` = p_d V F_a S I
    max(0, N.L), ``specular`` = p_s V F_a S I spec (p_d, p_s the material's, before maps);
    ``visibility`` V (rgb) where the light casts shadows, else None (V = 1)."""

    light: int                          # index in scene.lights
    type: str
    sample: int | None                  # an area light's sample point
    l: list                             # L, unit, towards the light
    distance: float | None              # None: directional
    attenuation: float                  # F_a(d) = 1 / (c + l d + q d^2)
    spot: float                         # S (1 without a cone or an axis)
    n_dot_l: float
    specular_cos: float | None          # R.V (phong) or N.H (blinn-phong); None for lambert
    specular_factor: float              # max(0, cos)^n, 0 where N.L <= 0
    radiance: list                      # I = color * intensity (an area light's share)
    diffuse: list
    specular: list
    visibility: list | None = None      # V (rgb): the share of the light that reaches the point


@dataclass
class LightingPoint:
    """Where the equation was evaluated: the pixel's point (Phong), a vertex (Gouraud) or
    the facet's centroid (flat); p, n, v world-space, n and v unit."""

    at: str
    p: list
    n: list
    v: list
    lights: list                        # of LightTerm
    diffuse: list                       # p_d * sum of the lights' diffuse sums
    specular: list


@dataclass
class SurfaceTerms:
    """One fragment: the face, where on it, the material, the lighting and its sum."""

    object: int
    object_name: str
    face: int                           # in the object's mesh
    vertices: list                      # the face's vertex indices in the object's mesh
    barycentrics: list                  # as the rasterizer interpolates (perspective-correct unless not)
    depth: float                        # view depth
    back: bool                          # lit on its back side (two-sided; the normal flipped)
    shading: str
    reflection: str
    points: list                        # of LightingPoint: 1 (phong, flat) or 3 (gouraud)
    weights: list | None                # gouraud: the barycentric weights of the 3 vertices
    material: dict                      # p_a, p_d, p_s, n, emission, opacity
    ambient_light: list                 # I_a, the sum of the ambient lights
    maps: dict | None                   # texture and vertex-colour factors at this point
    emission: list
    ambient: list
    diffuse: list
    specular: list
    total: list                         # emission + ambient + diffuse + specular (unclamped)
    color: list                         # clamp(total) to [0, 1]
    alpha: float


@dataclass
class Layer:
    """A transparent layer, front to back: its weight T_k t_k in the pixel (T_k what
    passes the layers in front); a halo volume's boundary has no surface and weight 0."""

    kind: str                           # "surface", "merged" (stands for the layers past max_layers),
    weight: float                       # "halo entry", "halo exit"
    transmittance: float                # T_k
    alpha: float
    surface: SurfaceTerms | None


@dataclass
class Glow:
    """Light added along the pixel's ray by a halo volume or a light's halo (emission)."""

    kind: str                           # "halo volume" or "light halo"
    source: int                         # the object or the light
    value: list


@dataclass
class PixelExplanation:
    x: int
    y: int
    width: int
    height: int
    color: list                         # the rendered pixel's RGB, read from the frame
    alpha: float
    background: list
    surface: SurfaceTerms | None        # the opaque surface (None: the background)
    layers: list = field(default_factory=list)
    glows: list = field(default_factory=list)
    behind: float = 1.0                 # T: the weight of what is behind the layers
    emission: list = field(default_factory=lambda: [0.0] * 3)
    ambient: list = field(default_factory=lambda: [0.0] * 3)
    diffuse: list = field(default_factory=lambda: [0.0] * 3)
    specular: list = field(default_factory=lambda: [0.0] * 3)
    total: list = field(default_factory=lambda: [0.0] * 3)      # the components' sum (the AOVs')
    unclamped: list = field(default_factory=lambda: [0.0] * 3)  # what is clamped to give color
    samples: list = field(default_factory=list)                  # supersampling: each sample's record

    def to_dict(self) -> dict:
        """Plain dicts, lists, numbers and strings (JSON)."""
        return dataclasses.asdict(self)

    def lines(self) -> list:
        """The equation as text, one step a line."""
        return _lines(self)


# --- lighting: the one place that calls the canonical numpy forms --------------------

def _lighting(lights, p, n, v, shininess: float, model: str, p_d, p_s, at: str, shadow=None) -> LightingPoint:
    """The light sums at one point, light by light, with lights.py's emitters and
    reflection.py's models (what kernels/shading.py's light_sums computes, readably).
    shadow: None (no light casts shadows) or shadow(row, n) -> V (3,) of the emitter of that
    row of the packed lights at this point, None for a light without shadows."""
    p, n, v = (np.asarray(a, dtype=np.float64) for a in (p, n, v))
    terms, d_sum, s_sum = [], np.zeros(3), np.zeros(3)
    row = -1
    for index, light in enumerate(lights):
        if isinstance(light, AmbientLight):
            continue
        for sample, emitter in enumerate(light.emitters()):
            row += 1
            term = _emitter(index, _type_name(light), sample if isinstance(light, AreaLight) else None,
                            p, n, v, emitter, shininess, model)
            if term is None:
                continue
            if shadow is not None and getattr(light, "shadows", False):
                _shadowed(term, shadow(row, n))
            d_sum += np.asarray(term.diffuse)
            s_sum += np.asarray(term.specular)
            term.diffuse = _vec(np.asarray(p_d) * term.diffuse)
            term.specular = _vec(np.asarray(p_s) * term.specular)
            terms.append(term)
    return LightingPoint(at, _vec(p), _vec(n), _vec(v), terms, _vec(np.asarray(p_d) * d_sum),
                         _vec(np.asarray(p_s) * s_sum))


def _shadowed(term: LightTerm, visibility) -> None:
    """The term times its light's visibility V (where the light reaches the point at all:
    the kernels look V up only there)."""
    if term.n_dot_l > 0.0:
        term.visibility = _vec(visibility)
        term.diffuse = _vec(np.asarray(visibility) * term.diffuse)
        term.specular = _vec(np.asarray(visibility) * term.specular)


def _emitter(index, type_name, sample, p, n, v, emitter, shininess, model) -> LightTerm | None:
    """One emitter's term (diffuse and specular without p_d, p_s yet), from the readable
    lighting equation (ombrage.lighting); None if the light is on the point itself (no
    direction)."""
    inc = equation.incidence(emitter, p[None])
    if inc.distance[0] == 0.0:
        return None
    l, f, s = inc.l[0], float(inc.falloff[0]), float(inc.spot[0])
    distance = None if np.isinf(inc.distance[0]) else float(inc.distance[0])
    ndotl = float(n @ l)
    spec_cos = None
    if model == "phong":
        spec_cos = float((2.0 * ndotl * n - l) @ v)
    elif model == "blinn-phong":
        h = l + v
        spec_cos = float(n @ h) / max(float(np.linalg.norm(h)), 1e-300)
    factor = float(reflection.specular(model, n[None], l[None], v[None], shininess)[0])
    lit = ndotl > 0.0
    rad = inc.radiance
    diffuse = f * s * rad * reflection.lambert(n[None], l[None])[0] if lit else np.zeros(3)
    specular = f * s * rad * factor if lit else np.zeros(3)
    return LightTerm(index, type_name, sample, _vec(l), distance, f, s, ndotl, spec_cos, factor if lit else 0.0,
                     _vec(rad), _vec(diffuse), _vec(specular))


def _type_name(light) -> str:
    from .lights import LIGHT_TYPES

    return next((name for name, cls in LIGHT_TYPES.items() if type(light) is cls), type(light).__name__)


# --- the frame's geometry, as the renderer prepares it --------------------------------

@dataclass
class _Context:
    scene: object
    width: int
    height: int
    settings: object
    geo: object
    ri: object
    layered_tri: np.ndarray     # (T,) bool
    eye: np.ndarray
    forward: np.ndarray
    ortho: bool
    ambient: np.ndarray
    shadows: object             # the frame's Shadows bundle (pipeline/shadows.py), or None
    halos: np.ndarray           # light_halos rows
    world_from_view: np.ndarray
    tan_x: float
    tan_y: float
    blend: bool
    object_of_vertex0: list     # first global vertex and face of each object
    object_of_face0: list


def _context(scene, settings) -> _Context:
    from .pipeline import shadows
    from .pipeline.blending import light_glows
    from .pipeline.clipping import clip
    from .pipeline.vertex import View, gather

    view = View.of(scene.camera, settings.width, settings.height)
    geo = gather(scene.objects, view)
    ri = clip(geo, view)
    ambient = np.zeros(3)
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            ambient += light.radiance()
    halos = light_glows(scene.lights, view)
    v0 = np.cumsum([0] + [len(o.mesh.positions) for o in scene.objects]).tolist()
    f0 = np.cumsum([0] + [len(o.mesh.faces) for o in scene.objects]).tolist()
    maps = shadows.prepare(scene.lights, geo, view.width, view.height)     # the frame's own shadow maps
    return _Context(scene, view.width, view.height, settings, geo, ri, ri.layered, view.eye, view.forward, view.ortho,
                    ambient, maps, halos, view.world_from_view, view.tan_x, view.tan_y,
                    bool(ri.layered.any() or len(halos)), v0, f0)


# --- the pixel probe ------------------------------------------------------------------

@dataclass
class _Fragment:
    triangle: int
    face: int
    bary: np.ndarray            # (3,) float32
    depth: np.float32
    z: np.float32               # z_ndc, the z-buffer's value


def _probe(ctx: _Context, i: int, j: int):
    """Every triangle covering pixel (i, j)'s centre, as the rasterizer decides it.
    Returns (the opaque fragment or None, the layered fragments sorted front to back
    (all of them: the caller keeps max_layers), the opaque z_ndc)."""
    ri, w, h = ctx.ri, ctx.width, ctx.height
    tris = np.flatnonzero(~ri.skip)
    corners = ri.tris[tris]                                             # (T, 3)
    clip = ri.clip[corners]                                             # (T, 3, 4)
    with np.errstate(all="ignore"):
        inv_w = 1.0 / clip[..., 3]
        x = np.floor((clip[..., 0] * inv_w + 1.0) * 0.5 * w * SUBPIXEL + 0.5).astype(np.int64)
        y = np.floor((1.0 - clip[..., 1] * inv_w) * 0.5 * h * SUBPIXEL + 0.5).astype(np.int64)
        z_ndc = clip[..., 2] / clip[..., 3]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    sign = np.where(area > 0, 1, -1)
    # edge k runs from vertex k+1 to vertex k+2: a X + b Y + c, > 0 inside
    a = np.stack([(y[:, (k + 1) % 3] - y[:, (k + 2) % 3]) * sign for k in range(3)], axis=1)
    b = np.stack([(x[:, (k + 2) % 3] - x[:, (k + 1) % 3]) * sign for k in range(3)], axis=1)
    c = np.stack([(x[:, (k + 1) % 3] * y[:, (k + 2) % 3] - x[:, (k + 2) % 3] * y[:, (k + 1) % 3]) * sign
                  for k in range(3)], axis=1)
    bias = np.where((a > 0) | ((a == 0) & (b > 0)), 0, -1)
    px, py = j * SUBPIXEL + HALF, i * SUBPIXEL + HALF
    e = a * px + b * py + c                                             # (T, 3) exact int64
    covered = np.all(e + bias >= 0, axis=1) & (area != 0)
    with np.errstate(all="ignore"):
        inv_area = 1.0 / (area * sign)
        za = (0.0 + a[:, 0] * z_ndc[:, 0] + a[:, 1] * z_ndc[:, 1] + a[:, 2] * z_ndc[:, 2]) * inv_area
        zb = (0.0 + b[:, 0] * z_ndc[:, 0] + b[:, 1] * z_ndc[:, 1] + b[:, 2] * z_ndc[:, 2]) * inv_area
        zc = (0.0 + c[:, 0] * z_ndc[:, 0] + c[:, 1] * z_ndc[:, 1] + c[:, 2] * z_ndc[:, 2]) * inv_area
        z = (za * np.float64(px) + (zb * py + zc)).astype(F32)
    layered = ctx.layered_tri[tris]
    opaque = covered & ~layered & ~(ctx.settings.cull_backfaces & (area > 0))
    best, opaque_z = None, F32(np.inf)
    for k in np.flatnonzero(opaque):                                    # increasing t: a tie keeps the lower
        if z[k] < opaque_z:
            best, opaque_z = k, z[k]
    resolve = lambda k: _resolve(ctx, int(tris[k]), e[k], inv_area[k], z[k])      # noqa: E731
    front = resolve(best) if best is not None else None
    under = np.flatnonzero(covered & layered & (z < opaque_z))
    bits = z[under].view(np.int32).astype(np.int64)
    keys = (np.where(bits < 0, bits ^ 0x7FFFFFFF, bits) << 32) | tris[under]       # kernels/layers.py's order
    layers = [resolve(k) for k in under[np.argsort(keys, kind="stable")]]
    return front, layers, opaque_z


def _resolve(ctx: _Context, t: int, e, inv_area: float, z) -> _Fragment:
    """The fragment of triangle t: its face, barycentrics and depth (resolve_fragment)."""
    ri = ctx.ri
    v = ri.tris[t]
    l0, l1 = float(e[0]) * inv_area, float(e[1]) * inv_area
    l2 = 1.0 - l0 - l1
    if ctx.settings.perspective_correct:
        q0, q1, q2 = l0 * ri.inv_w[v[0]], l1 * ri.inv_w[v[1]], l2 * ri.inv_w[v[2]]
        s = 1.0 / (q0 + q1 + q2)
        l0, l1, l2 = q0 * s, q1 * s, q2 * s
    depth = l0 * ri.view_depth[v[0]] + l1 * ri.view_depth[v[1]] + l2 * ri.view_depth[v[2]]
    if t < ri.n_faces:
        face, bary = t, (l0, l1, l2)
    else:
        pb = ri.piece_bary[v - ri.n_vertices]                            # (3, 3)
        face = int(ri.parent[t - ri.n_faces])
        bary = tuple(l0 * pb[0, k] + l1 * pb[1, k] + l2 * pb[2, k] for k in range(3))
    return _Fragment(t, face, np.array(bary, dtype=F32), F32(depth), z)


# --- shading one fragment -------------------------------------------------------------

def _shows_back(ctx: _Context, f: int) -> bool:
    """Whether face f shows its back to the camera (kernels/shading.py's face_sides)."""
    a, b, c = ctx.geo.faces[f]
    p = ctx.geo.p_world
    g = np.cross(p[b] - p[a], p[c] - p[a])
    view = -ctx.forward if ctx.ortho else ctx.eye - p[a]
    return float(g @ view) < 0.0


def _view(ctx: _Context, p) -> np.ndarray:
    if ctx.ortho:
        return -ctx.forward
    d = ctx.eye - p
    n = np.linalg.norm(d)
    return d / n if n > 0 else np.zeros(3)


def _unit(v) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.zeros(3)


def _shade(ctx: _Context, frag: _Fragment, two_sided: bool, i: int, j: int) -> SurfaceTerms:
    geo, s = ctx.geo, ctx.settings
    f = frag.face
    m = int(geo.face_material[f])
    obj = ctx.scene.objects[m]
    mat = obj.material
    a, b, c = (int(k) for k in geo.faces[f])
    w = frag.bary.astype(np.float64)
    back = two_sided and _shows_back(ctx, f)
    flip = -1.0 if back else 1.0
    light = lambda p, n, at, q=None: _lighting(ctx.scene.lights, p, n, _view(ctx, p), mat.shininess,  # noqa: E731
                                               s.reflection, mat.diffuse, mat.specular, at,
                                               _shadow(ctx, p if q is None else q))
    weights = None
    if s.shading == "phong":
        p = w[0] * geo.p_world[a] + w[1] * geo.p_world[b] + w[2] * geo.p_world[c]
        n = _unit(w[0] * geo.n_world[a] + w[1] * geo.n_world[b] + w[2] * geo.n_world[c]) * flip
        q = None
        if ctx.shadows is not None:                 # where the kernels look the shadows up
            from .pipeline.shadows import shadow_points
            q = shadow_points(geo, [f], [w], [back])[0]
        points = [light(p, n, "pixel", q)]
        diffuse, specular = np.array(points[0].diffuse), np.array(points[0].specular)
    elif s.shading == "gouraud":
        points = [light(geo.p_world[v], geo.n_world[v] * flip, f"vertex {v - ctx.object_of_vertex0[m]}")
                  for v in (a, b, c)]
        weights = _vec(w)
        diffuse = sum(w[k] * np.array(points[k].diffuse) for k in range(3))
        specular = sum(w[k] * np.array(points[k].specular) for k in range(3))
    else:
        centre = (geo.p_world[a] + geo.p_world[b] + geo.p_world[c]) / 3.0
        n = _unit(np.cross(geo.p_world[b] - geo.p_world[a], geo.p_world[c] - geo.p_world[a])) * flip
        points = [light(centre, n, "facet centre")]
        diffuse, specular = np.array(points[0].diffuse), np.array(points[0].specular)
    maps = _maps(ctx, obj, m, f, (a, b, c), w, i, j)
    k_ad, k_s, k_e = (np.array(maps[key]) if maps else np.ones(3) for key in ("k_ad", "k_s", "k_e"))
    emission = np.asarray(mat.emission) * k_e
    ambient = np.asarray(mat.ambient) * ctx.ambient * k_ad
    diffuse, specular = diffuse * k_ad, specular * k_s
    total = emission + ambient + diffuse + specular
    alpha = min(max(mat.opacity * (maps["k_opacity"] if maps else 1.0), 0.0), 1.0)
    if mat.alpha_mode == "opaque":
        alpha = 1.0
    elif mat.alpha_mode == "mask":
        alpha = 1.0 if alpha >= mat.alpha_cutoff else 0.0
    return SurfaceTerms(m, obj.name or obj.mesh.name, f - ctx.object_of_face0[m],
                        [v - ctx.object_of_vertex0[m] for v in (a, b, c)], _vec(w), float(frag.depth), bool(back),
                        s.shading, s.reflection, points, weights,
                        {"ambient": _vec(mat.ambient), "diffuse": _vec(mat.diffuse), "specular": _vec(mat.specular),
                         "shininess": float(mat.shininess), "emission": _vec(mat.emission),
                         "opacity": float(mat.opacity)},
                        _vec(ctx.ambient), maps, _vec(emission), _vec(ambient), _vec(diffuse), _vec(specular),
                        _vec(total), _vec(np.clip(np.nan_to_num(total), 0.0, 1.0)), float(alpha))


def _shadow(ctx: _Context, q):
    """shadow(row, n) -> V at point q for _lighting, or None without shadow maps."""
    if ctx.shadows is None:
        return None
    from .pipeline.shadows import visibility

    return lambda row, n: visibility(ctx.shadows, [row], [q], [n])[0]


def _maps(ctx: _Context, obj, m: int, f: int, corners, w, i: int, j: int) -> dict | None:
    """The texture and vertex-colour factors at the fragment (None without either):
    k_ad multiplies p_a and p_d, k_s p_s, k_e the emission, k_opacity the opacity.
    Textures are sampled by the renderer's own sampler (its tool entry points), at the
    footprint the renderer computes."""
    from .kernels.texture import sample_many, uv_footprint
    from .texture import pack_textures

    geo = ctx.geo
    textures = obj.material.maps()
    has_colors = obj.mesh.colors is not None
    if not has_colors and all(t is None for t in textures):
        return None
    a, b, c = corners
    uv = w[0] * geo.uv[a] + w[1] * geo.uv[b] + w[2] * geo.uv[c]
    k = {"k_ad": np.ones(3), "k_s": np.ones(3), "k_e": np.ones(3), "k_opacity": 1.0}
    out = {"u": float(uv[0]), "v": float(uv[1]), "samples": {}}
    if has_colors:
        k["k_ad"] = w[0] * geo.vcolor[a] + w[1] * geo.vcolor[b] + w[2] * geo.vcolor[c]
        out["vertex_color"] = _vec(k["k_ad"])
    x_ndc, y_ndc = (j + 0.5) * (2.0 / ctx.width) - 1.0, 1.0 - (i + 0.5) * (2.0 / ctx.height)
    for slot, tex in zip(obj.material.MAPS, textures):
        if tex is None:
            continue
        pack = pack_textures([tex])
        rho = 0.0
        if tex.filter == "trilinear":
            rho = uv_footprint(geo.clip, geo.uv, a, b, c, x_ndc, y_ndc, ctx.width, ctx.height,
                               int(pack.levels[0, 2]), int(pack.levels[0, 1]))
        rgba = np.zeros((1, 4))
        sample_many(pack, 0, uv[None].astype(np.float64), np.array([rho]), rgba)
        rgba = rgba[0]
        out["samples"][slot] = _vec(rgba)
        if slot == "texture":
            k["k_ad"], k["k_opacity"] = k["k_ad"] * rgba[:3], k["k_opacity"] * rgba[3]
        elif slot == "specular_map":
            k["k_s"] = rgba[:3]
        elif slot == "emission_map":
            k["k_e"] = rgba[:3]
        else:
            k["k_opacity"] *= rgba[0]
    return {**out, "k_ad": _vec(k["k_ad"]), "k_s": _vec(k["k_s"]), "k_e": _vec(k["k_e"]),
            "k_opacity": float(k["k_opacity"])}


# --- compositing (kernels/layers.py's loop, for one pixel) ----------------------------

def _f32(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).astype(F32).astype(np.float64)


def _composite(ctx: _Context, px: PixelExplanation, layers: list, i: int, j: int) -> None:
    """Composites the sorted layered fragments over the opaque colour in ``px``
    (course 4.6: front to back, T_{k+1} = T_k (1 - t_k)), with halo volumes and the
    glows of light halos; float32 where the kernel keeps float32."""
    geo, s = ctx.geo, ctx.settings
    count, kept = len(layers), layers[:s.max_layers]
    q_all = sum(int(geo.alpha_q[geo.face_material[fr.face]]) for fr in layers)
    halo = geo.halo
    ray = _pixel_ray(ctx, i, j)
    inside = {}
    for fr in kept:                                 # a volume whose first fragment is an exit holds the camera
        m = int(geo.face_material[fr.face])
        if halo[m, 3] > 0 and m not in inside:
            inside[m] = 0.0 if _shows_back(ctx, fr.face) else -1.0
    inside = {m: d for m, d in inside.items() if d >= 0}
    end = float(px.surface.depth) if px.surface else math.inf
    tr, rgb, glow = 1.0, np.zeros(3), np.zeros(3)
    parts = np.zeros((4, 3))
    q_exact = 0
    for k in range(len(kept) + 1):
        d = min(float(kept[k].depth), end) if k < len(kept) else end
        d_vol = d if (k < len(kept) or d < math.inf) else (float(kept[-1].depth) if kept else 0.0)
        for m in sorted(inside):                    # in material order, as the kernel
            if d_vol > inside[m]:
                h = 1.0 - math.exp(-halo[m, 3] * (d_vol - inside[m]) * ray[6])
                px.glows.append(Glow("halo volume", m, _vec(tr * h * halo[m, :3])))
                glow += tr * h * halo[m, :3]
                tr *= 1.0 - h
                inside[m] = d_vol
        before = float(kept[k - 1].depth) if k > 0 else 0.0
        for n, row in enumerate(ctx.halos):
            if before <= row[7] < d:
                g = _glow(row, ray)
                if g > 0:
                    px.glows.append(Glow("light halo", _halo_light(ctx, n), _vec(tr * g * row[4:7])))
                glow += tr * g * row[4:7]
        if k == len(kept) or tr == 0.0:
            break
        fr = kept[k]
        m = int(geo.face_material[fr.face])
        if halo[m, 3] > 0:                          # a halo volume's surface: enter or leave
            leaving = _shows_back(ctx, fr.face)
            inside.pop(m, None)
            if not leaving:
                inside[m] = float(fr.depth)
            px.layers.append(Layer("halo exit" if leaving else "halo entry", 0.0, tr, 0.0, None))
            continue
        terms = _shade(ctx, fr, True, i, j)
        if k == s.max_layers - 1 and count > s.max_layers:
            alpha, kind = 1.0 - 2.0 ** (-(q_all - q_exact) / Q_SCALE), "merged"
        else:
            alpha, kind = float(F32(terms.alpha)), "surface"
            if count > s.max_layers:
                q_exact += int(geo.alpha_q[m])
        weight = tr * alpha
        px.layers.append(Layer(kind, weight, tr, alpha, terms))
        rgb += weight * _f32(terms.color)
        parts += weight * _f32([terms.emission, terms.ambient, terms.diffuse, terms.specular])
        tr *= 1.0 - alpha
    if not px.layers and not px.glows:              # nothing in front: the pixel stays as it is
        return
    behind_color = _f32(px.unclamped if px.surface else px.background)
    behind_color = np.clip(behind_color, 0.0, 1.0) if px.surface else behind_color
    px.behind = tr
    px.unclamped = _vec(tr * behind_color + rgb + glow)
    parts[0] += glow
    opaque = _f32([px.emission, px.ambient, px.diffuse, px.specular])
    for index, name in enumerate(COMPONENTS):
        setattr(px, name, _vec(_f32(tr * opaque[index] + parts[index])))


def _pixel_ray(ctx: _Context, i: int, j: int) -> tuple:
    """(origin (3), unit direction (3), stretch): kernels/blending.py's pixel_ray."""
    x_ndc, y_ndc = (j + 0.5) * (2.0 / ctx.width) - 1.0, 1.0 - (i + 0.5) * (2.0 / ctx.height)
    m = ctx.world_from_view
    if ctx.ortho:
        origin = x_ndc * ctx.tan_x * m[:3, 0] + y_ndc * ctx.tan_y * m[:3, 1] + m[:3, 3]
        return (*origin, *ctx.forward, 1.0)
    vx, vy = x_ndc * ctx.tan_x, y_ndc * ctx.tan_y
    stretch = math.sqrt(vx * vx + vy * vy + 1.0)
    direction = (vx * m[:3, 0] + vy * m[:3, 1] - m[:3, 2]) / stretch
    return (*ctx.eye, *direction, stretch)


def _glow(row, ray) -> float:
    """A light halo's glow on the ray: (1 - r / radius)^2, r the light's distance to it."""
    p = row[:3] - np.asarray(ray[:3])
    d = np.asarray(ray[3:6])
    r = float(np.linalg.norm(p - (p @ d) * d)) / row[3]
    return (1.0 - r) ** 2 if r < 1.0 else 0.0


def _halo_light(ctx: _Context, n: int) -> int:
    with_halo = [k for k, light in enumerate(ctx.scene.lights) if getattr(light, "halo", None) is not None]
    return with_halo[n]


# --- the pixel ------------------------------------------------------------------------

def _explain_sample(ctx: _Context, i: int, j: int) -> PixelExplanation:
    s = ctx.settings
    opaque, layers, _ = _probe(ctx, i, j)
    bg = _vec(s.background)
    px = PixelExplanation(j, i, ctx.width, ctx.height, [], 0.0, bg, None)
    if opaque is not None:
        px.surface = _shade(ctx, opaque, s.two_sided, i, j)
        for name in COMPONENTS:
            setattr(px, name, _vec(_f32(getattr(px.surface, name))))
        px.unclamped = px.surface.total
    else:
        px.unclamped = bg
    if ctx.blend:
        _composite(ctx, px, layers, i, j)
    px.total = _vec(np.sum([getattr(px, name) for name in COMPONENTS], axis=0))
    px.alpha = 1.0 - px.behind * (0.0 if px.surface else 1.0)     # coverage: 1 - T (1 - opaque alpha)
    return px


def explain(scene, x: int, y: int, frame=None) -> PixelExplanation:
    """The lighting equation at pixel (column x, row y) of ``scene``'s image, term by term.

    ``frame``: the scene's rendered Frame, if the caller has it (else it is rendered);
    the record's ``color`` is read from it. With supersampling (``samples`` > 1) each of
    the pixel's samples is explained in ``samples`` and the pixel's sums are their means."""
    from .renderer import render

    s = scene.render
    for name, value, size in (("x", x, s.width), ("y", y, s.height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < size:
            raise SceneError(f"must be a pixel {'column' if name == 'x' else 'row'} in [0, {size}), got {value!r}",
                             scene.source, name)
    x, y = int(x), int(y)
    if frame is None:
        frame = render(scene)
    n = round(s.samples ** 0.5)
    fine = dataclasses.replace(s, width=s.width * n, height=s.height * n, samples=1)
    ctx = _context(scene, fine)
    samples = [_explain_sample(ctx, y * n + a, x * n + b) for a in range(n) for b in range(n)]
    for sample in samples:                          # a sample's colour, as the renderer computed it
        sample.color = _vec(np.clip(_f32(sample.unclamped), 0.0, 1.0))
    if n == 1:
        px = samples[0]
    else:
        px = PixelExplanation(x, y, s.width, s.height, [], 0.0, _vec(s.background), None, samples=samples)
        for name in (*COMPONENTS, "unclamped"):
            setattr(px, name, _vec(np.mean([getattr(p, name) for p in samples], axis=0)))
        px.total = _vec(np.sum([getattr(px, name) for name in COMPONENTS], axis=0))
    px.x, px.y, px.width, px.height = x, y, s.width, s.height
    px.color = _vec(frame.color[y, x, :3])
    px.alpha = float(frame.color[y, x, 3])
    return px


# --- as text --------------------------------------------------------------------------

def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
    return f"{v:.4g}"


def _point_lines(point: LightingPoint, indent: str) -> list:
    out = [f"{indent}at the {point.at}: P = {_fmt(point.p)}, N = {_fmt(point.n)}, V = {_fmt(point.v)}"]
    for t in point.lights:
        sample = f" sample {t.sample}" if t.sample is not None else ""
        where = f"d = {_fmt(t.distance)}, F_a(d) = {_fmt(t.attenuation)}, " if t.distance is not None else ""
        spec = f", spec cos = {_fmt(t.specular_cos)}, cos^n = {_fmt(t.specular_factor)}" if t.specular_cos is not None \
            else ""
        seen = f", visibility V_i = {_fmt(t.visibility)}" if t.visibility is not None else ""
        out.append(f"{indent}  light {t.light} ({t.type}{sample}): L = {_fmt(t.l)}, {where}S = {_fmt(t.spot)}, "
                   f"N.L = {_fmt(t.n_dot_l)}{spec}{seen} -> diffuse {_fmt(t.diffuse)}, specular {_fmt(t.specular)}")
    out.append(f"{indent}  sum: diffuse {_fmt(point.diffuse)}, specular {_fmt(point.specular)}")
    return out


def _surface_lines(s: SurfaceTerms, indent: str = "") -> list:
    back = ", back side lit" if s.back else ""
    out = [f"{indent}{s.object_name or 'object'} (objects[{s.object}]) face {s.face}, vertices {s.vertices}, "
           f"barycentrics {_fmt(s.barycentrics)}, depth {_fmt(s.depth)}{back}",
           f"{indent}{s.shading} shading, {s.reflection} reflection; p_a {_fmt(s.material['ambient'])}, "
           f"p_d {_fmt(s.material['diffuse'])}, p_s {_fmt(s.material['specular'])}, "
           f"n = {_fmt(s.material['shininess'])}"]
    for point in s.points:
        out += _point_lines(point, indent + "  ")
    if s.weights is not None:
        out.append(f"{indent}  Gouraud: the vertex values blended with weights {_fmt(s.weights)}")
    if s.maps:
        out.append(f"{indent}  maps at uv {_fmt([s.maps['u'], s.maps['v']])}: k_ad {_fmt(s.maps['k_ad'])}, "
                   f"k_s {_fmt(s.maps['k_s'])}, k_e {_fmt(s.maps['k_e'])}, opacity x {_fmt(s.maps['k_opacity'])}")
    out.append(f"{indent}emission {_fmt(s.emission)} + ambient p_a I_a {_fmt(s.ambient)} + diffuse {_fmt(s.diffuse)} "
               f"+ specular {_fmt(s.specular)} = {_fmt(s.total)} -> clamped {_fmt(s.color)}, opacity {_fmt(s.alpha)}")
    return out


def _lines(px: PixelExplanation) -> list:
    out = [f"pixel (x {px.x}, y {px.y}) of {px.width}x{px.height}: colour {_fmt(px.color)}"]
    if px.samples:
        out.append(f"{len(px.samples)} samples, averaged:")
        for k, sample in enumerate(px.samples):
            out += [f"  sample {k}: " + line if i == 0 else "  " + line for i, line in enumerate(_lines(sample))]
        return out
    out += _surface_lines(px.surface) if px.surface else [f"no surface: the background {_fmt(px.background)}"]
    for k, layer in enumerate(px.layers):
        out.append(f"layer {k} ({layer.kind}): T = {_fmt(layer.transmittance)}, t = {_fmt(layer.alpha)}, "
                   f"weight T t = {_fmt(layer.weight)}")
        if layer.surface:
            out += _surface_lines(layer.surface, "  ")
    for glow in px.glows:
        out.append(f"{glow.kind} of {'objects' if glow.kind == 'halo volume' else 'lights'}[{glow.source}]: "
                   f"+ {_fmt(glow.value)}")
    if px.layers:
        out.append(f"behind the layers (weight T = {_fmt(px.behind)}): "
                   + ("the surface above" if px.surface else "the background"))
    if px.layers or px.glows:                       # else the surface's sum above is the pixel's
        out.append(f"emission {_fmt(px.emission)} + ambient {_fmt(px.ambient)} + diffuse {_fmt(px.diffuse)} + "
                   f"specular {_fmt(px.specular)} = {_fmt(px.total)}")
    out.append(f"clamp({_fmt(px.unclamped)}) = {_fmt(px.color)}")
    return out
