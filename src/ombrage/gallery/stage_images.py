"""Figure 1's pictures of the pipeline's stages, drawn from ``stages.PipelineStages``:
the transformed vertices as dots, the clipped triangles as a wireframe, the fragments
coloured by the triangle they belong to. Each returns (H, W, 3) uint8."""

from __future__ import annotations

import colorsys

import numpy as np

__all__ = ["STAGE_IMAGES", "vertices_image", "triangles_image", "fragments_image", "triangle_colors"]

INSIDE = (235, 235, 240)          # a vertex inside the view volume
OUTSIDE = (235, 80, 60)           # a vertex outside it (here: beyond the far plane)
EDGE = (120, 150, 200)            # a triangle passed on as it was
PIECE = (255, 170, 40)            # a triangle made by clipping
GOLDEN = 0.6180339887498949       # hue step: neighbouring face numbers get distant hues


def _canvas(stages, background):
    from PIL import Image

    rgb = tuple(int(round(255 * min(max(float(c), 0.0), 1.0))) for c in background)
    return Image.new("RGB", (stages.width, stages.height), rgb)


def _line_width(stages) -> int:
    return 1 if stages.width < 480 else 2


def vertices_image(stages, background=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Each vertex where the vertex stage put it on screen: a dot, white inside the view
    volume, red outside it."""
    from PIL import ImageDraw

    image = _canvas(stages, background)
    draw = ImageDraw.Draw(image)
    r = max(0.5, stages.width / 400)
    finite = np.all(np.isfinite(stages.vertices), axis=1)
    for inside, color in ((False, OUTSIDE), (True, INSIDE)):
        for x, y in stages.vertices[finite & (stages.vertex_inside == inside)]:
            draw.ellipse((x - r, y - r, x + r, y + r), fill=color)
    return np.asarray(image, dtype=np.uint8).copy()


def triangles_image(stages, background=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The triangles the clipping stage hands the rasterizer, as a wireframe: blue the faces
    passed on whole, orange the pieces cut from faces that crossed a plane."""
    from PIL import ImageDraw

    image = _canvas(stages, background)
    draw = ImageDraw.Draw(image)
    width = _line_width(stages)
    for piece, color in ((False, EDGE), (True, PIECE)):
        for tri in stages.triangles[stages.is_piece == piece]:
            if np.all(np.isfinite(tri)):
                draw.line([tuple(p) for p in tri] + [tuple(tri[0])], fill=color, width=width)
    return np.asarray(image, dtype=np.uint8).copy()


def triangle_colors(face: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 a colour per face number (hues a golden-ratio step apart)."""
    ids = np.unique(face[face >= 0])
    table = np.array([colorsys.hsv_to_rgb((i * GOLDEN) % 1.0, 0.55, 0.95) for i in ids]).reshape(-1, 3)
    out = np.zeros(face.shape + (3,), np.uint8)
    out[face >= 0] = np.round(255 * table[np.searchsorted(ids, face[face >= 0])]).astype(np.uint8)
    return out


def fragments_image(stages, background=(0.0, 0.0, 0.0)) -> np.ndarray:
    """What the rasterizer keeps at each pixel (the nearest fragment, z-buffer), coloured by
    the triangle it belongs to; the background where there is none."""
    out = np.asarray(_canvas(stages, background), dtype=np.uint8).copy()
    covered = stages.face >= 0
    out[covered] = triangle_colors(stages.face)[covered]
    return out


STAGE_IMAGES = {"vertices": vertices_image, "triangles": triangles_image, "fragments": fragments_image}
