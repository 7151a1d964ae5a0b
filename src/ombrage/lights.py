"""Light sources of the course (section 3): what reaches a surface point from each.

Each light answers ``illuminate(p)``: the unit direction ``l`` from the points to the
light and the radiance arriving there (colour * intensity * F_a(d) * S), in plain numpy.
The renderer's kernels use the same quantities, packed by ``pack_lights``.
Lights know nothing of materials; reflection.py knows nothing of lights.
"""

from __future__ import annotations

import dataclasses
from dataclasses import KW_ONLY, dataclass
from typing import ClassVar

import numpy as np

from .errors import SceneError
from .layout import LIGHT_COLUMNS, NO_RANGE
from .mesh import unit_vectors
from .values import WORLD_LIMIT, boolean, integer, number, vec3

__all__ = ["LightHalo", "AmbientLight", "PointLight", "DirectionalLight", "SpotLight", "AreaLight",
           "LightArrays", "pack_lights", "emitter_lights", "LIGHT_TYPES", "SHADOW_FIELDS"]

POSITIONAL, DIRECTIONAL = 0, 1
NO_CONE = -2.0          # cos_cutoff that no cosine is below


def normalize(v) -> np.ndarray:
    """Unit vectors along the last axis of ``v`` ((3,) or (N, 3)), robust at any finite
    size ((1e300, 0, 0) too); zero vectors stay zero."""
    v = np.asarray(v, dtype=np.float64)
    return unit_vectors(v).reshape(v.shape)


MAX_RADIANCE = 1e30       # colour, intensity and their product: sums and products of them stay finite


class _Checked:
    """``validated()``: a copy whose fields are checked and converted to Python numbers
    (``POSITIONS``: world points, ``VECTORS``: 3 numbers, ``NUMBERS``: one number,
    ``INTEGERS``; None stays None where ``OPTIONAL`` says so), then ``_check_ranges``."""

    POSITIONS: ClassVar[tuple] = ()
    VECTORS: ClassVar[tuple] = ()
    NUMBERS: ClassVar[tuple] = ()
    INTEGERS: ClassVar[tuple] = ()
    OPTIONAL: ClassVar[tuple] = ()

    def validated(self, where: str = "light"):
        values = {}
        for key in self.POSITIONS + self.VECTORS + self.NUMBERS + self.INTEGERS:
            value = getattr(self, key)
            if value is None and key in self.OPTIONAL:
                continue
            values[key] = (vec3(value, f"{where}.{key}", hi=WORLD_LIMIT) if key in self.POSITIONS else
                           vec3(value, f"{where}.{key}") if key in self.VECTORS else
                           number(value, f"{where}.{key}") if key in self.NUMBERS else
                           integer(value, f"{where}.{key}"))
        copy = dataclasses.replace(self, **values)
        copy._check_ranges(where)
        return copy

    def check(self, where: str = "light") -> None:
        """Raise SceneError naming the first value out of range."""
        self.validated(where)

    def _check_ranges(self, where: str) -> None:
        pass


@dataclass
class LightHalo(_Checked):
    """A glow around a point or spot light in the image (course 4.6): at distance r from
    the light (measured across the pixel's ray) it adds colour * intensity * (1 - r/radius)^2,
    at the light's depth: hidden by opaque surfaces in front of the light."""

    radius: float = 0.3
    intensity: float = 0.5
    NUMBERS: ClassVar[tuple] = ("radius", "intensity")

    def _check_ranges(self, where: str) -> None:
        for key in ("radius", "intensity"):
            number(getattr(self, key), f"{where}.{key}", 0.0, open_lo=True)


@dataclass
class _Light(_Checked):
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    VECTORS: ClassVar[tuple] = ("color",)
    NUMBERS: ClassVar[tuple] = ("intensity",)

    def radiance(self) -> np.ndarray:
        """(3,) float64: I = color * intensity."""
        return np.asarray(self.color, dtype=np.float64) * self.intensity

    def _check_ranges(self, where: str) -> None:
        vec3(self.color, f"{where}.color", lo=0.0, hi=MAX_RADIANCE)       # each names its own key
        number(self.intensity, f"{where}.intensity", 0.0)
        number(self.intensity, f"{where}.intensity", hi=MAX_RADIANCE)
        if np.any(self.radiance() > MAX_RADIANCE):  # sums and products of it stay finite (no NaN pixels)
            raise SceneError(f"color * intensity must be at most 1e30, got {self.radiance().max():g}",
                             where=f"{where}.intensity")


@dataclass
class AmbientLight(_Light):
    """I_a: uniform light from everywhere (course 4.2); several add up."""

    intensity: float = 0.1


SHADOW_FIELDS = ("shadows", "shadow_map_size", "shadow_bias", "shadow_filter")
MAX_SHADOW_MAP = 8192               # texels per side: a map of 8192 x 8192 float32 is 256 MiB
MAX_SHADOW_TEXELS = 1 << 28         # all the maps of an area light's samples together (1 GiB)


@dataclass
class _Shadowed(_Light):
    """A light that may cast shadows (docs/shadows.md). The fields are keyword-only, so
    that they come after every other field and positional arguments keep their meaning.

    shadows: whether other surfaces (and other parts of the same mesh) stop its light
    (default False: the local model, the course's); shadow_map_size: texels per side of
    each of its depth maps (None: from the frame's size, pipeline.shadows.default_sizes:
    1440 at 1920 x 1080, half per face of a point light's cube and per sample of an area
    light); shadow_bias: how far behind the surface (in texels
    of its map) an occluder must be to cast a shadow; shadow_filter: the PCF radius in
    texels (0: the 2 x 2 texels around the point, bilinear; 1: 3 x 3, ...)."""

    _: KW_ONLY
    shadows: bool = False
    shadow_map_size: int | None = None
    shadow_bias: float = 1.0
    shadow_filter: int = 1

    def validated(self, where: str = "light"):
        copy = super().validated(where)
        copy.shadows = boolean(self.shadows, f"{where}.shadows")
        if self.shadow_map_size is not None:
            copy.shadow_map_size = integer(self.shadow_map_size, f"{where}.shadow_map_size", 16, MAX_SHADOW_MAP)
        copy.shadow_bias = number(self.shadow_bias, f"{where}.shadow_bias", 0.0, 64.0)
        copy.shadow_filter = integer(self.shadow_filter, f"{where}.shadow_filter", 0, 8)
        return copy


@dataclass
class _Positional(_Shadowed):
    position: tuple = (0.0, 0.0, 0.0)
    attenuation: tuple = (1.0, 0.0, 0.0)   # F_a(d) = 1 / (c + l d + q d^2)
    POSITIONS: ClassVar[tuple] = ("position",)
    VECTORS: ClassVar[tuple] = ("color", "attenuation")

    def _check_ranges(self, where: str) -> None:
        super()._check_ranges(where)
        a = np.asarray(self.attenuation)
        if np.any(a < 0) or not np.any(a):
            raise SceneError(f"coefficients must be >= 0 and not all 0, got {a.tolist()}",
                             where=f"{where}.attenuation")

    def _cone(self):
        return np.zeros(3), NO_CONE, 0.0, NO_CONE     # axis, cos_cutoff, exponent, cos_inner

    def emitters(self):
        """[(kind, position, axis, radiance, attenuation, cos_cutoff, exponent, cos_inner, range)]:
        what each row of the kernels' light table holds (``pack_lights``)."""
        axis, cos_cut, exponent, cos_inner = self._cone()
        reach = getattr(self, "range", None)
        return [(POSITIONAL, self.position, axis, self.radiance(), self.attenuation, cos_cut, exponent, cos_inner,
                 NO_RANGE if reach is None else float(reach))]

    def illuminate(self, p: np.ndarray):
        """p: (N, 3) points -> l (N, 3) unit, radiance (N, 3), as the kernels compute them."""
        from .lighting import incidence

        out_l, out_r = np.zeros_like(p), np.zeros_like(p)
        for emitter in self.emitters():
            inc = incidence(emitter, np.asarray(p, np.float64))
            weight = np.where(inc.lit, inc.falloff * inc.spot, 0.0)[:, None]
            out_l, out_r = normalize(np.asarray(emitter[1]) - p), out_r + inc.radiance * weight
        return out_l, out_r


def _check_range(reach, where: str) -> None:
    if reach is not None:
        number(reach, f"{where}.range", 0.0, open_lo=True)


def _check_halo(halo, where: str):
    """The halo validated (None stays None)."""
    if halo is None:
        return None
    if not isinstance(halo, LightHalo):
        from .values import kind_of
        raise SceneError(f"expected a LightHalo, got {kind_of(halo)}", where=f"{where}.halo")
    return halo.validated(f"{where}.halo")


@dataclass
class PointLight(_Positional):
    """Point source (course 3). Isotropic; with ``direction`` and ``exponent`` anisotropic:
    emission scales with max(0, cos(angle to the axis))^exponent."""

    direction: tuple | None = None
    exponent: float = 0.0
    halo: LightHalo | None = None
    range: float | None = None            # glTF's: no light beyond, a smooth window before (docs/gltf.md)
    VECTORS: ClassVar[tuple] = ("color", "attenuation", "direction")
    NUMBERS: ClassVar[tuple] = ("intensity", "exponent", "range")
    OPTIONAL: ClassVar[tuple] = ("direction", "range")

    def validated(self, where: str = "light"):
        copy = super().validated(where)
        copy.halo = _check_halo(self.halo, where)
        return copy

    def _check_ranges(self, where: str) -> None:
        super()._check_ranges(where)
        if self.direction is not None:
            vec3(self.direction, f"{where}.direction", nonzero=True)
        number(self.exponent, f"{where}.exponent", 0.0)
        _check_range(self.range, where)

    def _cone(self):
        if self.direction is None:
            return np.zeros(3), NO_CONE, 0.0, NO_CONE
        return normalize(np.asarray(self.direction, dtype=np.float64)), NO_CONE, float(self.exponent), NO_CONE


@dataclass
class SpotLight(_Positional):
    """Projector: a cone of half-angle ``cutoff`` degrees around ``direction``;
    inside, S = max(0, -L.D)^exponent; outside, 0. With ``inner_cutoff`` (degrees, at most
    ``cutoff``), glTF's smooth edge (KHR_lights_punctual): S is also multiplied by t^2,
    t = (cos a - cos cutoff) / (cos inner_cutoff - cos cutoff) clamped to [0, 1], a being
    the angle to the axis: full inside inner_cutoff, 0 at cutoff. None: a hard edge."""

    position: tuple = (0.0, 2.0, 0.0)
    direction: tuple = (0.0, -1.0, 0.0)
    cutoff: float = 30.0
    exponent: float = 8.0
    halo: LightHalo | None = None
    inner_cutoff: float | None = None
    range: float | None = None            # glTF's: no light beyond, a smooth window before (docs/gltf.md)
    VECTORS: ClassVar[tuple] = ("color", "attenuation", "direction")
    NUMBERS: ClassVar[tuple] = ("intensity", "cutoff", "exponent", "inner_cutoff", "range")
    OPTIONAL: ClassVar[tuple] = ("inner_cutoff", "range")

    def validated(self, where: str = "light"):
        copy = super().validated(where)
        copy.halo = _check_halo(self.halo, where)
        return copy

    def _check_ranges(self, where: str) -> None:
        super()._check_ranges(where)
        vec3(self.direction, f"{where}.direction", nonzero=True)
        number(self.cutoff, f"{where}.cutoff", 0.0, 90.0, unit="degrees")
        number(self.exponent, f"{where}.exponent", 0.0)
        if self.inner_cutoff is not None:
            number(self.inner_cutoff, f"{where}.inner_cutoff", 0.0, float(self.cutoff),
                   unit=f"degrees (0 to the cutoff, {float(self.cutoff):g})")
        _check_range(self.range, where)

    def _cone(self):
        axis = normalize(np.asarray(self.direction, dtype=np.float64))
        cos_cut = float(np.cos(np.radians(self.cutoff)))
        # without inner_cutoff the column equals cos_cut: the kernels' arithmetic is unchanged
        cos_inner = cos_cut if self.inner_cutoff is None else float(np.cos(np.radians(self.inner_cutoff)))
        return axis, cos_cut, float(self.exponent), max(cos_inner, cos_cut)


@dataclass
class AreaLight(_Positional):
    """Extended source: a rectangle ``position + s*u + t*v`` (s, t in [-1/2, 1/2]), or a
    sphere of ``radius``, sampled by ``samples`` stratified isotropic point lights that
    share the intensity. Deterministic (the same points every render)."""

    position: tuple = (0.0, 2.0, 0.0)
    u: tuple = (0.5, 0.0, 0.0)
    v: tuple = (0.0, 0.0, 0.5)
    radius: float | None = None
    samples: int = 16
    POSITIONS: ClassVar[tuple] = ("position", "u", "v")
    VECTORS: ClassVar[tuple] = ("color", "attenuation")
    NUMBERS: ClassVar[tuple] = ("intensity", "radius")
    INTEGERS: ClassVar[tuple] = ("samples",)
    OPTIONAL: ClassVar[tuple] = ("radius",)

    def _check_ranges(self, where: str) -> None:
        super()._check_ranges(where)
        integer(self.samples, f"{where}.samples", 1, 4096)
        if self.radius is not None:
            number(self.radius, f"{where}.radius", 0.0, open_lo=True)
            number(self.radius, f"{where}.radius", hi=WORLD_LIMIT)

    def validated(self, where: str = "light"):
        copy = super().validated(where)
        size = copy.shadow_map_size or 2048          # the default at 4096 x 4096 pixels and more
        if copy.shadows and copy.samples * size * size > MAX_SHADOW_TEXELS:
            raise SceneError(f"{copy.samples} samples with shadow maps of {size} x {size} texels would need "
                             f"{copy.samples * size * size * 4 / 2**30:.1f} GiB (at most 1 GiB): use fewer samples "
                             "or a smaller shadow_map_size", where=f"{where}.shadow_map_size")
        return copy

    def sample_points(self) -> np.ndarray:
        """(samples, 3) float64 sample positions (stratified grid cells, fixed jitter)."""
        n = self.samples
        centre = np.asarray(self.position, dtype=np.float64)
        if self.radius is not None:                        # Fibonacci sphere: even spread
            k = np.arange(n) + 0.5
            z = 1.0 - 2.0 * k / n
            phi = np.pi * (3.0 - 5.0 ** 0.5) * k
            r = np.sqrt(1.0 - z * z)
            return centre + self.radius * np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
        cols = int(np.ceil(np.sqrt(n)))
        rows = int(np.ceil(n / cols))
        jitter = np.random.default_rng(12345).random((n, 2))
        k = np.arange(n)
        s = ((k % cols) + jitter[:, 0]) / cols - 0.5
        t = ((k // cols) + jitter[:, 1]) / rows - 0.5
        return centre + s[:, None] * np.asarray(self.u) + t[:, None] * np.asarray(self.v)

    def emitters(self):
        rad = self.radiance() / self.samples
        return [(POSITIONAL, p, np.zeros(3), rad, self.attenuation, NO_CONE, 0.0, NO_CONE, NO_RANGE)
                for p in self.sample_points()]

    def illuminate(self, p: np.ndarray):
        raise NotImplementedError("an area light gives several directions: use its emitters")


@dataclass
class DirectionalLight(_Shadowed):
    """Parallel rays travelling along ``direction`` (the sun); no position, no falloff."""

    direction: tuple = (-1.0, -1.0, -1.0)
    VECTORS: ClassVar[tuple] = ("color", "direction")

    def _check_ranges(self, where: str) -> None:
        super()._check_ranges(where)
        vec3(self.direction, f"{where}.direction", nonzero=True)

    def emitters(self):
        d = normalize(np.asarray(self.direction, dtype=np.float64))
        return [(DIRECTIONAL, np.zeros(3), d, self.radiance(), (1.0, 0.0, 0.0), NO_CONE, 0.0, NO_CONE, NO_RANGE)]

    def illuminate(self, p: np.ndarray):
        l = np.broadcast_to(-normalize(np.asarray(self.direction, dtype=np.float64)), p.shape)
        return l.copy(), np.broadcast_to(self.radiance(), p.shape).copy()


LIGHT_TYPES = {"ambient": AmbientLight, "point": PointLight, "directional": DirectionalLight,
               "spot": SpotLight, "area": AreaLight}


# columns of LightArrays.table (ombrage.layout names them all)
L_KIND, L_POSITION, L_AXIS, L_RADIANCE, L_ATTENUATION, L_COS_CUTOFF, L_EXPONENT = 0, 1, 4, 7, 10, 13, 14


@dataclass(frozen=True)
class LightArrays:
    """Lights packed for the kernels (L emitters; area lights expanded into their samples).

    table (L, LIGHT_COLUMNS) float64, one row per emitter: kind (0 positional, 1
    directional), position (3), axis (3), radiance (3), attenuation (3), cos_cutoff,
    exponent, cos_inner, range (columns L_KIND, L_POSITION, ... of ombrage.layout); ambient (3,)
    float64. ``axis`` is the spot/anisotropic axis (or a directional light's travel
    direction), 0 if none.
    """

    table: np.ndarray
    ambient: np.ndarray


def emitter_lights(lights) -> list:
    """For each row of ``pack_lights(lights).table`` (each emitter), the index in ``lights``
    of the light it belongs to (an area light has one row per sample)."""
    return [index for index, light in enumerate(lights) if not isinstance(light, AmbientLight)
            for _ in light.emitters()]


def pack_lights(lights) -> LightArrays:
    """Pack a list of light objects into LightArrays."""
    ambient = np.zeros(3)
    rows = []
    for light in lights:
        if isinstance(light, AmbientLight):
            ambient += light.radiance()
        else:
            for kind, position, axis, radiance, attenuation, cos_cutoff, exponent, cos_inner, reach \
                    in light.emitters():
                rows.append([kind, *position, *axis, *radiance, *attenuation, cos_cutoff, exponent, cos_inner, reach])
    return LightArrays(np.array(rows, dtype=np.float64).reshape(-1, LIGHT_COLUMNS), ambient)
