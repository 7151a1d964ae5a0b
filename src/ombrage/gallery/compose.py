"""Figures from panels: labelled tiles side by side, rows stacked; and thumbnails.

Images here are (H, W, 3) uint8, the bytes of the panel PNGs, so a panel inside a
figure is exactly the image ``ombrage render`` writes for its scene file.
"""

from __future__ import annotations

import functools
import math
import unicodedata
from collections import Counter
from pathlib import Path

import numpy as np

__all__ = ["read_png", "save_png", "labelled", "compose", "thumbnail", "GAP", "WHITE"]

GAP = 8                       # pixels between tiles and around the figure
WHITE = 255
INK = (30, 30, 35)


def read_png(path) -> np.ndarray:
    """(H, W, 3) uint8: the file's pixels as stored."""
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=np.uint8).copy()


def save_png(path, pixels: np.ndarray, optimize: bool = False) -> None:
    """Writes (H, W, 3) uint8 to a PNG (via a temporary file, renamed)."""
    from PIL import Image

    from ..io.images import atomic_write

    image = Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8))
    atomic_write(Path(path), lambda tmp: image.save(tmp, format="PNG", optimize=optimize))


@functools.lru_cache(maxsize=32)
def _font(size: int):
    """(font, unicode): a TrueType font with accents and Greek if one is found, else
    Pillow's built-in font (then labels are written in ASCII)."""
    from PIL import ImageFont

    candidates = ["DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"]
    try:
        import matplotlib

        candidates.append(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"))
    except ImportError:
        pass
    for name in candidates:
        try:
            return ImageFont.truetype(name, size), True
        except OSError:
            continue
    try:
        return ImageFont.load_default(size=size), False
    except TypeError:                           # Pillow < 10.1: a fixed bitmap font
        return ImageFont.load_default(), False


def _ascii(text: str) -> str:
    text = text.replace("θ", "theta").replace("°", " deg").replace("×", "x")
    return unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")


def labelled(tile: np.ndarray, text: str, size: int) -> np.ndarray:
    """The tile with ``text`` centred in a white strip beneath it (shrunk to fit)."""
    from PIL import Image, ImageDraw

    height, width = tile.shape[:2]
    strip_h = int(round(size * 1.6))
    for s in range(size, 5, -1):
        font, unicode_ok = _font(s)
        shown = text if unicode_ok else _ascii(text)
        left, top, right, bottom = font.getbbox(shown)
        if right - left <= width - 4:
            break
    strip = Image.new("RGB", (width, strip_h), (WHITE,) * 3)
    draw = ImageDraw.Draw(strip)
    draw.text(((width - (right - left)) / 2 - left, (strip_h - (bottom - top)) / 2 - top), shown, font=font, fill=INK)
    return np.concatenate([tile, np.asarray(strip, dtype=np.uint8)], axis=0)


def _pad(img: np.ndarray, height: int, width: int) -> np.ndarray:
    out = np.full((height, width, 3), WHITE, np.uint8)
    top, left = 0, (width - img.shape[1]) // 2
    out[top:top + img.shape[0], left:left + img.shape[1]] = img
    return out


def compose(rows, gap: int = GAP) -> np.ndarray:
    """rows: lists of (H, W, 3) uint8 tiles -> one image, a ``gap`` of white between
    tiles and around; each row's tiles top-aligned, rows centred."""
    rows = [r for r in rows if r]
    if not rows:
        return np.full((2 * gap, 2 * gap, 3), WHITE, np.uint8)
    strips = []
    for row in rows:
        h = max(t.shape[0] for t in row)
        parts = []
        for k, tile in enumerate(row):
            if k:
                parts.append(np.full((h, gap, 3), WHITE, np.uint8))
            parts.append(_pad(tile, h, tile.shape[1]))
        strips.append(np.concatenate(parts, axis=1))
    width = max(s.shape[1] for s in strips) + 2 * gap
    out = [np.full((gap, width, 3), WHITE, np.uint8)]
    for s in strips:
        out.append(_pad(s, s.shape[0], width))
        out.append(np.full((gap, width, 3), WHITE, np.uint8))
    return np.concatenate(out, axis=0)


def _fit(img: np.ndarray, width: int, height: int) -> np.ndarray:
    """The image scaled to fit a width x height cell (aspect kept), centred on white."""
    from PIL import Image

    scale = min(width / img.shape[1], height / img.shape[0])
    w, h = max(1, int(round(img.shape[1] * scale))), max(1, int(round(img.shape[0] * scale)))
    small = np.asarray(Image.fromarray(img).resize((w, h), Image.LANCZOS), dtype=np.uint8)
    out = np.full((height, width, 3), WHITE, np.uint8)
    top, left = (height - h) // 2, (width - w) // 2
    out[top:top + h, left:left + w] = small
    return out


def thumbnail(tiles, width: int = 200, height: int = 150) -> np.ndarray:
    """A small picture of a figure, ``width`` x ``height``: its panels (unlabelled) in
    the grid that fills that box best, on white."""
    tiles = list(tiles)
    cell_h, cell_w = Counter(t.shape[:2] for t in tiles).most_common(1)[0][0]   # the usual panel size
    gap = max(2, cell_w // 60)
    best = None
    for cols in range(1, len(tiles) + 1):
        rows = math.ceil(len(tiles) / cols)
        grid_w, grid_h = cols * cell_w + (cols - 1) * gap, rows * cell_h + (rows - 1) * gap
        scale = min(width / grid_w, height / grid_h)
        if best is None or scale > best[0] + 1e-9:
            best = (scale, cols, rows, grid_w, grid_h)
    _, cols, rows, grid_w, grid_h = best
    grid = np.full((grid_h, grid_w, 3), WHITE, np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, cols)
        y, x = r * (cell_h + gap), c * (cell_w + gap)
        grid[y:y + cell_h, x:x + cell_w] = _fit(tile, cell_w, cell_h)
    return _fit(grid, width, height)
