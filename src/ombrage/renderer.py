"""One frame, stage by stage: vertex -> clip -> rasterize -> shade."""

from __future__ import annotations

import dataclasses
import os

import numba
import numpy as np

from .errors import SceneError
from .frame import AOVS, Frame
from .kernels.resolve import box_filter, min_filter
from .pipeline import opaque, shading
from .pipeline import shadows as shadow_stage
from .pipeline.blending import composite, light_glows
from .pipeline.clipping import clip
from .pipeline.parallel import parallel_for
from .pipeline.vertex import View, gather
from .scene import Scene

__all__ = ["render", "resolve_threads"]

COMPONENTS = ("emission", "ambient", "diffuse", "specular")


def resolve_threads(threads: int | None) -> int:
    """The thread count: the argument, else $OMBRAGE_THREADS, else all cores numba has."""
    limit = numba.config.NUMBA_NUM_THREADS
    if threads is None:
        env = os.environ.get("OMBRAGE_THREADS", "")
        threads = int(env) if env.strip().isdigit() and int(env) > 0 else limit
    return max(1, min(int(threads), limit))


def render(scene: Scene, aovs=(), **overrides) -> Frame:
    """Renders ``scene``; keyword arguments override its ``[render]`` settings
    (width=, height=, shading=, reflection=, background=, threads=, ...).

    ``aovs``: names among depth, normal, emission, ambient, diffuse, specular, shadow (one
    name as a string, or several). Every value is checked and converted to a Python number
    first (numpy numbers are welcome); raises SceneError for invalid settings or geometry.
    """
    import difflib

    from .errors import cut
    from .scene import RenderSettings
    from .values import kind_of

    if not isinstance(scene, Scene):
        raise SceneError(f"expected a Scene, got {kind_of(scene)}", where="scene")
    names = [f.name for f in dataclasses.fields(RenderSettings)]
    unknown = sorted(set(overrides) - set(names))
    if unknown:
        near = difflib.get_close_matches(unknown[0], names, n=1) if len(unknown[0]) < 64 else []
        hint = f"; did you mean {near[0]!r}?" if near else f"; valid settings: {', '.join(names)}"
        raise SceneError(f"unknown render setting {cut(unknown[0])!r}{hint}", file=scene.source, where="render")
    aovs = (aovs,) if isinstance(aovs, str) else aovs
    try:
        aovs = tuple(aovs)
    except TypeError:
        raise SceneError(f"expected AOV names, got {kind_of(aovs)}", file=scene.source, where="aovs") from None
    for name in aovs:
        if not isinstance(name, str) or name not in AOVS:
            raise SceneError(f"unknown AOV {cut(name)!r}; choose from {', '.join(AOVS)}", file=scene.source,
                             where="aovs")
    settings = (dataclasses.replace(scene.render, **overrides) if isinstance(scene.render, RenderSettings)
                else scene.render)
    checked = Scene(scene.objects, scene.lights, scene.camera, settings, scene.source, scene.inputs).validated()
    previous = numba.get_num_threads()
    numba.set_num_threads(resolve_threads(checked.render.threads))
    try:
        return _render(checked, checked.render, tuple(dict.fromkeys(aovs)))
    finally:
        numba.set_num_threads(previous)


def _render(scene: Scene, s, aovs) -> Frame:
    n = int(round(s.samples ** 0.5))
    if n == 1:
        return _render_samples(scene, s, aovs)
    fine = _render_samples(scene, dataclasses.replace(s, width=s.width * n, height=s.height * n, samples=1), aovs)
    return _downsample(fine, n)


def _downsample(fine: Frame, n: int) -> Frame:
    """Box filter of n x n samples per pixel: colour and lighting AOVs averaged (alpha is
    then the covered fraction), depth = the nearest sample, normals averaged and renormalised."""
    h, w = fine.depth.shape[0] // n, fine.depth.shape[1] // n

    def box(a):
        out = np.empty((h, w, a.shape[2]), np.float32)
        parallel_for(box_filter, h, a, n, out)
        return out

    depth = np.empty((h, w), np.float32)
    parallel_for(min_filter, h, fine.depth, n, depth)
    aovs = {name: box(a) for name, a in fine.aovs.items()}
    if "normal" in aovs:
        length = np.linalg.norm(aovs["normal"], axis=2, keepdims=True)
        aovs["normal"] = np.divide(aovs["normal"], length, out=np.zeros_like(aovs["normal"]), where=length > 0)
    return Frame(box(fine.color), depth, aovs, fine.encoding, fine.background)


def _render_samples(scene: Scene, s, aovs) -> Frame:
    """One frame at one sample per pixel, stage by stage, each handing the next its record."""
    view = View.of(scene.camera, s.width, s.height)
    geo = gather(scene.objects, view)                                   # vertex stage: Geometry
    tris = clip(geo, view)                                              # clipping: RasterInput
    glows = light_glows(scene.lights, view)
    layers = bool(tris.layered.any() or len(glows))
    maps = shadow_stage.prepare(scene.lights, geo, s.width, s.height, kept=True)   # shadow maps, or None
    raster = opaque.setup(tris, s)                                      # triangle set-up, tile bins: Raster
    drawn = None if layers else opaque.drawn(raster, tris)              # (the layers light every face)
    look = shading.prepare(geo, scene.lights, s, view, layers, maps, drawn)    # what shading reads: Shading
    wants = opaque.Wants(image=not layers and s.samples == 1, zndc=layers,
                         fragments="normal" in aovs or "shadow" in aovs,
                         components=any(a in COMPONENTS for a in aovs))
    image = opaque.render(raster, look, s, wants)                       # raster + shading: Target
    if layers:
        composite(tris, geo, look, s, view, glows, image)               # blending, over the image
    out = {name: image.components[index] for index, name in enumerate(COMPONENTS) if name in aovs}
    if "normal" in aovs:
        out["normal"] = _normals(image.face, image.bary, geo)
    if "shadow" in aovs:
        out["shadow"] = shadow_stage.shadow_aov(image.face, image.bary, look, scene.lights)
    return Frame(image.color, image.depth, out, s.encoding, tuple(s.background),
                 image8=image.image if wants.image else None)


def _normals(face, bary, geo) -> np.ndarray:
    """(H, W, 3) float32 interpolated unit world normals (0 where empty), from the Fragments'
    face (H, W) and barycentrics (H, W, 3)."""
    normal = np.zeros(bary.shape, np.float32)
    covered = face >= 0
    corners = geo.n_world[geo.faces[face[covered]]]                     # (P, 3, 3)
    n = np.einsum("pk,pkc->pc", bary[covered].astype(np.float64), corners)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    normal[covered] = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    return normal
