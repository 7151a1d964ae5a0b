"""The lighting equation of the course (section 4), in its readable form.

This module is the reference: the numba kernels (kernels/shading.py, the fast path) are
tested against it, and ``ombrage.explain`` shows its terms. Per RGB channel, at a surface
point P with unit vectors pointing away from it (N the normal, L_i towards light i, V
towards the eye):

    I = emission + p_a * I_a
      + sum over lights i of  V_i * F_a(d_i) * S_i * (p_d * I_i * max(0, N.L_i) + p_s * I_i * spec_i)

    spec_i = max(0, R.V)^n  with R = 2(N.L)N - L       reflection "phong"
           = max(0, N.H)^n  with H = normalize(L + V)   reflection "blinn-phong"
           = 0                                          reflection "lambert"
    spec_i = 0 where N.L_i <= 0

I_i = colour * intensity; F_a(d) = 1 / (c + l d + q d^2) (1 for a directional light);
S_i = max(0, -L.D)^exponent inside a spot's cone, 0 outside (and for an anisotropic point
light, without a cone), else 1; a spot with an inner_cutoff also multiplies S_i by t^2,
t = (-L.D - cos cutoff) / (cos inner_cutoff - cos cutoff) clamped to [0, 1] (glTF's
smooth edge); a light with a range (glTF's) gives nothing at d >= range and multiplies
F_a(d) by (1 - (d/range)^4)^2 before. A point light exactly on the surface (d = 0) gives
nothing; 0^0 = 1. V_i is the visibility of light i at P (docs/shadows.md): 1 in the course's
local model (the default: no light casts shadows); with cast shadows, 0 where another
surface is in between, the light it lets through if that surface is transparent (per
channel), and for an area light each sample's own V (so the light's is the fraction of its
samples that see P).

Inputs are arrays of N points, shape (N, 3). The lights are read through their
``emitters()`` (an area light is one emitter per sample), the reflection models are
reflection.py's, and a material gives its coefficients: this module is where they meet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import DIRECTIONAL
from .reflection import _dot, specular

__all__ = ["Incidence", "incidence", "light_sums", "lighting", "Terms"]


@dataclass
class Incidence:
    """One emitter seen from N points: ``l`` (N, 3) unit vectors to it, ``distance`` (N,)
    (inf for a directional light), ``falloff`` F_a(d) (N,), ``spot`` S (N,), ``radiance``
    I (3,), and ``lit`` (N,) bool: where it gives light at all (not on the surface, inside
    its cone)."""

    l: np.ndarray
    distance: np.ndarray
    falloff: np.ndarray
    spot: np.ndarray
    radiance: np.ndarray
    lit: np.ndarray


def incidence(emitter: tuple, p: np.ndarray) -> Incidence:
    """The light arriving at points p (N, 3) from one emitter, a tuple of a light's
    ``emitters()``: (kind, position, axis, radiance, attenuation, cos_cutoff, exponent,
    cos_inner, range)."""
    kind, position, axis, radiance, attenuation, cos_cutoff, exponent, cos_inner, reach = emitter
    axis, n = np.asarray(axis, np.float64), len(p)
    if kind == DIRECTIONAL:
        l = np.broadcast_to(-axis, p.shape).copy()
        return Incidence(l, np.full(n, np.inf), np.ones(n), np.ones(n), np.asarray(radiance, np.float64),
                         np.ones(n, bool))
    to_light = np.asarray(position, np.float64) - p
    d = np.linalg.norm(to_light, axis=1)
    l = np.divide(to_light, d[:, None], out=np.zeros_like(to_light), where=d[:, None] > 0)
    c, lin, q = attenuation
    falloff = 1.0 / np.maximum(c + lin * d + q * d * d, 1e-30)
    spot, lit = np.ones(n), (d > 0) & (d < reach)
    if reach != float("inf"):                       # glTF's range: (1 - (d / range)^4)^2, nothing beyond
        falloff = falloff * np.clip(1.0 - (d / reach) ** 4, 0.0, 1.0) ** 2
    if np.any(axis):                                # a spot, or an anisotropic point light
        cos_a = -(l @ axis)
        lit &= cos_a >= cos_cutoff
        spot = np.where(lit, np.maximum(cos_a, 0.0) ** exponent, 0.0)
        if cos_inner > cos_cutoff:                  # the smooth edge of inner_cutoff
            t = np.clip((cos_a - cos_cutoff) / (cos_inner - cos_cutoff), 0.0, 1.0)
            spot = spot * t * t
    return Incidence(l, d, falloff, spot, np.asarray(radiance, np.float64), lit)


def light_sums(p, n, v, lights, reflection: str, shininess: float, visibility=None) -> tuple:
    """(diffuse (N, 3), specular (N, 3)): sum over the emitters of V F S I max(0, N.L) and of
    V F S I spec, the two light sums that p_d and p_s multiply. lights: light objects (the
    ambient ones are not emitters and are skipped). visibility: None (V = 1, the local
    model) or one entry per emitter, in the order of ``lights``' emitters (the rows of
    pack_lights): a number, an (N,) array or an (N, 3) array (per channel)."""
    diffuse, spec = np.zeros_like(p), np.zeros_like(p)
    index = 0
    for light in lights:
        for emitter in getattr(light, "emitters", lambda: [])():
            inc = incidence(emitter, p)
            ndotl = _dot(n, inc.l)
            weight = np.where(inc.lit & (ndotl > 0), inc.falloff * inc.spot, 0.0)
            radiance = inc.radiance if visibility is None else _visible(visibility[index], len(p)) * inc.radiance
            diffuse += (weight * np.maximum(ndotl, 0.0))[:, None] * radiance
            spec += (weight * specular(reflection, n, inc.l, v, shininess))[:, None] * radiance
            index += 1
    return diffuse, spec


def _visible(v, count: int) -> np.ndarray:
    """One emitter's V as (N, 3) (from a number, (N,) or (N, 3))."""
    v = np.asarray(v, np.float64)
    return np.broadcast_to(v[:, None] if v.ndim == 1 else v, (count, 3))


@dataclass
class Terms:
    """The four terms of the lighting equation at N points, (N, 3) each, unclamped: the
    colour is clamp(emission + ambient + diffuse + specular)."""

    emission: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.emission + self.ambient + self.diffuse + self.specular


def lighting(p, n, v, material, lights, reflection: str, visibility=None) -> Terms:
    """The lighting equation at points p (N, 3) with unit normals n and view vectors v, for
    a Material (its coefficients, not its maps) and a list of light objects; visibility:
    each emitter's V (``light_sums``), None for the local model."""
    ambient = sum((light.radiance() for light in lights if not hasattr(light, "emitters")), np.zeros(3))
    diffuse, spec = light_sums(p, n, v, lights, reflection, material.shininess, visibility)
    count = len(p)
    return Terms(emission=np.broadcast_to(np.asarray(material.emission, np.float64), (count, 3)).copy(),
                 ambient=np.broadcast_to(np.asarray(material.ambient, np.float64) * ambient, (count, 3)).copy(),
                 diffuse=diffuse * np.asarray(material.diffuse, np.float64),
                 specular=spec * np.asarray(material.specular, np.float64))
