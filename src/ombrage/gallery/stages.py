"""The renderer's stages on one scene, as arrays, for the course's figure 1.

This is the gallery's only module that reaches into ``ombrage.pipeline``: it chains the
stages the way ``renderer._render_samples`` does (vertex.gather -> clipping.clip ->
raster.rasterize) and keeps what each one hands the next. When the pipeline's interfaces
change, ``pipeline_stages`` is the one function to adapt. Drawing the arrays as pictures
is ``stage_images.py``'s job.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

__all__ = ["PipelineStages", "pipeline_stages"]


@dataclass(frozen=True)
class PipelineStages:
    """One frame's trip down the pipeline (W x H pixels, V vertices, F faces, T triangles).

    vertices: (V, 2) float64 pixel positions (x right, y down) of the transformed vertices;
    vertex_inside: (V,) bool, inside the view volume (between near and far, on screen);
    triangles: (T, 3, 2) float64 pixel positions of the triangles handed to the rasterizer;
    triangle_depth: (T, 3) float64 their corners' view-space depth (distance along -Z);
    is_piece: (T,) bool, made by clipping a face that crossed a plane;
    faces_dropped: faces not drawn at all (entirely outside);
    faces_cut: faces replaced by pieces;
    face: (H, W) int32 the face each pixel shows (-1: none), the rasterizer's fragments;
    depth: (H, W) float32 the fragments' depth (+inf where empty);
    color: (H, W, 4) float32 the shaded frame, as ``ombrage.render`` gives it;
    frame_depth: (H, W) float32 that frame's depth, to compare with ``depth``;
    near, far: the camera's planes.
    """

    width: int
    height: int
    vertices: np.ndarray
    vertex_inside: np.ndarray
    triangles: np.ndarray
    triangle_depth: np.ndarray
    is_piece: np.ndarray
    faces_dropped: int
    faces_cut: int
    face: np.ndarray
    depth: np.ndarray
    color: np.ndarray
    frame_depth: np.ndarray
    near: float
    far: float


def _pixels(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """(N, 2) pixel positions of clip-space points (w > 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :2] / clip[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height], axis=1)


def pipeline_stages(scene, width: int | None = None, height: int | None = None) -> PipelineStages:
    """Runs ``scene`` through the pipeline's stages at its own size (or width x height) and
    returns what each stage produced. Opaque surfaces only (transparent and halo surfaces
    take the blending stage's own path), one sample per pixel."""
    from ..pipeline.clipping import clip
    from ..pipeline.raster import rasterize
    from ..pipeline.vertex import View, gather
    from ..renderer import render

    sizes = {k: v for k, v in (("width", width), ("height", height)) if v is not None}
    s = dataclasses.replace(scene.render, **sizes)
    w, h, cam = s.width, s.height, scene.camera
    view = View.of(cam, w, h)
    geo = gather(scene.objects, view)                                               # vertex stage
    ri = clip(geo, view)                                                            # clipping
    frags = rasterize(ri, w, h, s.cull_backfaces, s.perspective_correct,           # rasterization
                      select=~ri.layered if ri.layered.any() else None)
    frame = render(scene, samples=1, **sizes)                                       # shading, blending

    kept = np.flatnonzero(~ri.skip)
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = geo.clip[:, :3] / geo.clip[:, 3:4]
    inside = (geo.clip[:, 3] > 0) & np.all(np.abs(ndc) <= 1.0, axis=1)
    cut = len(np.unique(ri.parent))
    return PipelineStages(
        w, h, _pixels(geo.clip, w, h), inside,
        _pixels(ri.clip[ri.tris[kept].ravel()], w, h).reshape(-1, 3, 2), ri.view_depth[ri.tris[kept]],
        kept >= ri.n_faces, int(np.count_nonzero(ri.skip[:ri.n_faces])) - cut, cut,
        np.array(frags.face), np.array(frags.depth), frame.color, frame.depth, float(cam.near), float(cam.far))
