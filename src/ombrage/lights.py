"""Light sources of the course (section 3): what reaches a surface point from each.

Each light answers ``illuminate(p)``: the unit direction ``l`` from the points to the
light and the radiance arriving there (colour * intensity * F_a(d) * S), in plain numpy.
The renderer's kernels use the same quantities, packed by ``pack_lights``.
Lights know nothing of materials; reflection.py knows nothing of lights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .transforms import normalize

__all__ = ["LightHalo", "AmbientLight", "PointLight", "DirectionalLight", "SpotLight", "AreaLight",
           "LightArrays", "pack_lights", "LIGHT_TYPES"]

POSITIONAL, DIRECTIONAL = 0, 1
NO_CONE = -2.0          # cos_cutoff that no cosine is below


def _vec3(value, where: str, nonzero: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise SceneError(f"expected 3 finite numbers, got {value!r}", where=where)
    if nonzero and not np.any(v):
        raise SceneError("must not be the zero vector", where=where)
    return v


@dataclass
class LightHalo:
    """A glow around a point or spot light in the image (course 4.6): at distance r from
    the light (measured across the pixel's ray) it adds colour * intensity * (1 - r/radius)^2,
    at the light's depth: hidden by opaque surfaces in front of the light."""

    radius: float = 0.3
    intensity: float = 0.5

    def check(self, where: str) -> None:
        for key in ("radius", "intensity"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise SceneError(f"must be a finite number > 0, got {value!r}", where=f"{where}.{key}")


@dataclass
class _Light:
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def radiance(self) -> np.ndarray:
        """(3,) float64: I = color * intensity."""
        return np.asarray(self.color, dtype=np.float64) * self.intensity

    def check(self, where: str) -> None:
        c = _vec3(self.color, f"{where}.color")
        if np.any(c < 0):
            raise SceneError(f"must be >= 0, got {c.tolist()}", where=f"{where}.color")
        if not (np.isfinite(self.intensity) and self.intensity >= 0):
            raise SceneError(f"must be a finite number >= 0, got {self.intensity!r}", where=f"{where}.intensity")
        if np.any(self.radiance() > 1e30):          # sums and products of it stay finite (no NaN pixels)
            raise SceneError(f"color * intensity must be at most 1e30, got {self.radiance().max():g}",
                             where=f"{where}.intensity")


@dataclass
class AmbientLight(_Light):
    """I_a: uniform light from everywhere (course 4.2); several add up."""

    intensity: float = 0.1


@dataclass
class _Positional(_Light):
    position: tuple = (0.0, 0.0, 0.0)
    attenuation: tuple = (1.0, 0.0, 0.0)   # F_a(d) = 1 / (c + l d + q d^2)

    def check(self, where: str) -> None:
        super().check(where)
        _vec3(self.position, f"{where}.position")
        a = _vec3(self.attenuation, f"{where}.attenuation")
        if np.any(a < 0) or not np.any(a):
            raise SceneError(f"coefficients must be >= 0 and not all 0, got {a.tolist()}",
                             where=f"{where}.attenuation")

    def _cone(self):
        return np.zeros(3), NO_CONE, 0.0          # axis, cos_cutoff, exponent

    def emitters(self):
        axis, cos_cut, exponent = self._cone()
        return [(POSITIONAL, self.position, axis, self.radiance(), self.attenuation, cos_cut, exponent)]

    def illuminate(self, p: np.ndarray):
        """p: (N, 3) points -> l (N, 3) unit, radiance (N, 3), as the kernels compute them."""
        out_l, out_r = np.zeros_like(p), np.zeros_like(p)
        for _, pos, axis, rad, att, cos_cut, exponent in self.emitters():
            to_light = np.asarray(pos) - p
            d = np.linalg.norm(to_light, axis=1, keepdims=True)
            l = normalize(to_light)
            c, lin, q = att
            falloff = 1.0 / np.maximum(c + lin * d + q * d * d, 1e-30)
            s = np.ones_like(d)
            if np.any(axis):
                cos_a = -(l @ np.asarray(axis))[:, None]
                s = np.where(cos_a >= cos_cut, np.maximum(cos_a, 0.0) ** exponent, 0.0)
            out_l, out_r = l, out_r + rad * falloff * s * (d > 0)
        return out_l, out_r


def _check_halo(halo, where: str) -> None:
    if halo is not None:
        if not isinstance(halo, LightHalo):
            raise SceneError(f"expected a LightHalo, got {type(halo).__name__}", where=f"{where}.halo")
        halo.check(f"{where}.halo")


@dataclass
class PointLight(_Positional):
    """Point source (course 3). Isotropic; with ``direction`` and ``exponent`` anisotropic:
    emission scales with max(0, cos(angle to the axis))^exponent."""

    direction: tuple | None = None
    exponent: float = 0.0
    halo: LightHalo | None = None

    def check(self, where: str) -> None:
        super().check(where)
        _check_halo(self.halo, where)
        if self.direction is not None:
            _vec3(self.direction, f"{where}.direction", nonzero=True)
        if not (np.isfinite(self.exponent) and self.exponent >= 0):
            raise SceneError(f"must be >= 0, got {self.exponent!r}", where=f"{where}.exponent")

    def _cone(self):
        if self.direction is None:
            return np.zeros(3), NO_CONE, 0.0
        return normalize(np.asarray(self.direction, dtype=np.float64)), NO_CONE, float(self.exponent)


@dataclass
class SpotLight(_Positional):
    """Projector: a cone of half-angle ``cutoff`` degrees around ``direction``;
    inside, S = max(0, -L.D)^exponent; outside, 0."""

    position: tuple = (0.0, 2.0, 0.0)
    direction: tuple = (0.0, -1.0, 0.0)
    cutoff: float = 30.0
    exponent: float = 8.0
    halo: LightHalo | None = None

    def check(self, where: str) -> None:
        super().check(where)
        _check_halo(self.halo, where)
        _vec3(self.direction, f"{where}.direction", nonzero=True)
        if not (0.0 <= self.cutoff <= 90.0):
            raise SceneError(f"must be in [0, 90] degrees, got {self.cutoff!r}", where=f"{where}.cutoff")
        if not (np.isfinite(self.exponent) and self.exponent >= 0):
            raise SceneError(f"must be >= 0, got {self.exponent!r}", where=f"{where}.exponent")

    def _cone(self):
        axis = normalize(np.asarray(self.direction, dtype=np.float64))
        return axis, float(np.cos(np.radians(self.cutoff))), float(self.exponent)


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

    def check(self, where: str) -> None:
        super().check(where)
        if not (isinstance(self.samples, int) and 1 <= self.samples <= 4096):
            raise SceneError(f"must be an integer in [1, 4096], got {self.samples!r}", where=f"{where}.samples")
        if self.radius is not None:
            if not (np.isfinite(self.radius) and self.radius > 0):
                raise SceneError(f"must be > 0, got {self.radius!r}", where=f"{where}.radius")
        else:
            _vec3(self.u, f"{where}.u")
            _vec3(self.v, f"{where}.v")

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
        return [(POSITIONAL, p, np.zeros(3), rad, self.attenuation, NO_CONE, 0.0)
                for p in self.sample_points()]

    def illuminate(self, p: np.ndarray):
        raise NotImplementedError("an area light gives several directions: use its emitters")


@dataclass
class DirectionalLight(_Light):
    """Parallel rays travelling along ``direction`` (the sun); no position, no falloff."""

    direction: tuple = (-1.0, -1.0, -1.0)

    def check(self, where: str) -> None:
        super().check(where)
        _vec3(self.direction, f"{where}.direction", nonzero=True)

    def emitters(self):
        d = normalize(np.asarray(self.direction, dtype=np.float64))
        return [(DIRECTIONAL, np.zeros(3), d, self.radiance(), (1.0, 0.0, 0.0), NO_CONE, 0.0)]

    def illuminate(self, p: np.ndarray):
        l = np.broadcast_to(-normalize(np.asarray(self.direction, dtype=np.float64)), p.shape)
        return l.copy(), np.broadcast_to(self.radiance(), p.shape).copy()


LIGHT_TYPES = {"ambient": AmbientLight, "point": PointLight, "directional": DirectionalLight,
               "spot": SpotLight, "area": AreaLight}


# columns of LightArrays.table
L_KIND, L_POSITION, L_AXIS, L_RADIANCE, L_ATTENUATION, L_COS_CUTOFF, L_EXPONENT = 0, 1, 4, 7, 10, 13, 14


@dataclass(frozen=True)
class LightArrays:
    """Lights packed for the kernels (L emitters; area lights expanded into their samples).

    table (L, 15) float64, one row per emitter: kind (0 positional, 1 directional),
    position (3), axis (3), radiance (3), attenuation (3), cos_cutoff, exponent (columns
    L_KIND, L_POSITION, ...); ambient (3,) float64. ``axis`` is the spot/anisotropic
    axis (or a directional light's travel direction), 0 if none.
    """

    table: np.ndarray
    ambient: np.ndarray


def pack_lights(lights) -> LightArrays:
    """Pack a list of light objects into LightArrays."""
    ambient = np.zeros(3)
    rows = []
    for light in lights:
        if isinstance(light, AmbientLight):
            ambient += light.radiance()
        else:
            for kind, position, axis, radiance, attenuation, cos_cutoff, exponent in light.emitters():
                rows.append([kind, *position, *axis, *radiance, *attenuation, cos_cutoff, exponent])
    return LightArrays(np.array(rows, dtype=np.float64).reshape(-1, 15), ambient)
