"""Frames for the page: what a render becomes on screen (8-bit pixels, then PNG, JPEG).

``pixels8`` quantises exactly as ``io.images.write_image`` does for an 8-bit PNG (tests
hold the two together), so the exact frame the page shows is, pixel for pixel, the PNG
that ``ombrage render`` writes of the saved scene.
"""

from __future__ import annotations

import io

import numpy as np

from ..io.images import encode_srgb

__all__ = ["DISPLAYS", "INTERACTIVE_PIXELS", "display_pixels", "encode", "pixels8", "side_by_side"]

DISPLAYS = ("color", "depth", "normal", "emission", "ambient", "diffuse", "specular")
INTERACTIVE_PIXELS = 320 * 240       # an interactive frame has at most this many pixels
GAP = 4                              # pixels between the panels of a comparison


def pixels8(values: np.ndarray, encoding: str) -> np.ndarray:
    """(H, W, 3) float -> uint8 as an 8-bit PNG of write_image: clamped, sRGB-encoded if
    asked, floor(x * 255 + 0.5)."""
    v = np.clip(np.nan_to_num(np.asarray(values, dtype=np.float32), nan=0.0), 0.0, 1.0)
    if encoding == "srgb":
        v = encode_srgb(v)
    return np.floor(v * 255 + 0.5).astype(np.uint8)


def display_pixels(frame, display: str) -> np.ndarray:
    """The uint8 image of one display of a frame: the colour, or an AOV as ``ombrage
    render --aov`` writes it (depth and normals linear, the lighting components in the
    scene's encoding)."""
    if display == "color":
        return pixels8(frame.color[..., :3], frame.encoding)
    encoding = "linear" if display in ("depth", "normal") else frame.encoding
    return pixels8(frame.aov_image(display), encoding)


def side_by_side(images: list) -> np.ndarray:
    """Panels of one height, left to right, GAP pixels of dark grey between them."""
    height = images[0].shape[0]
    gap = np.full((height, GAP, 3), 40, np.uint8)
    parts = []
    for k, image in enumerate(images):
        parts += ([gap] if k else []) + [image]
    return np.concatenate(parts, axis=1)


def encode(image: np.ndarray, exact: bool) -> tuple:
    """(bytes, MIME type): PNG (lossless, for the exact frame) or JPEG (interactive)."""
    from PIL import Image

    buffer = io.BytesIO()
    if exact:
        Image.fromarray(image).save(buffer, format="PNG", compress_level=1)
        return buffer.getvalue(), "image/png"
    Image.fromarray(image).save(buffer, format="JPEG", quality=85)
    return buffer.getvalue(), "image/jpeg"
