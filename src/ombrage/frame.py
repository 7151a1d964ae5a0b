"""The result of a render: linear float colour, depth, and optional AOVs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .io.images import to_bytes, write_image, write_png8

__all__ = ["Frame", "AOVS"]

AOVS = ("depth", "normal", "emission", "ambient", "diffuse", "specular", "shadow")


@dataclass
class Frame:
    """color (H, W, 4) float32 linear, clamped, alpha = coverage; row 0 = top.
    depth (H, W) float32 view-space distance along -Z, +inf where empty.
    aovs: name -> (H, W, 3) float32 (``normal``: world-space unit normals; the lighting
    components unclamped, so emission + ambient + diffuse + specular = colour before clamping;
    ``shadow``: the visibility V of the lights that cast shadows, docs/shadows.md).
    A frame rendered with its 8-bit image (``image8``: one sample a pixel, no layers) keeps
    color, depth and image8 read-only: the renderer may draw its next frame into them once
    no view of them is left (pipeline/recycle.py); ``np.array(frame.depth)`` gives a copy
    of one's own.
    """

    color: np.ndarray
    depth: np.ndarray
    aovs: dict = field(default_factory=dict)
    encoding: str = "linear"
    background: tuple = (0.0, 0.0, 0.0)
    image8: np.ndarray | None = field(default=None, repr=False)   # (H, W, 3) uint8, see image()

    def __post_init__(self) -> None:
        if self.image8 is not None:       # written with the colour: keep the two the same
            for array in (self.color, self.depth, self.image8):   # (and the renderer may recycle them)
                array.flags.writeable = False
            self._image8_of = self.color

    def _own_image8(self, encoding: str | None, alpha: bool) -> bool:
        """Whether image8, the 8-bit image the renderer wrote beside the colour, is image()'s
        answer: the frame's own encoding, no alpha, and the colour still the array it was
        made from, read-only (an array set in its place, or made writable, is encoded anew)."""
        return (self.image8 is not None and not alpha and (encoding or self.encoding) == self.encoding
                and self.color is getattr(self, "_image8_of", None) and not self.color.flags.writeable)

    def rgba(self) -> np.ndarray:
        """(H, W, 4) float32 for compositing over other images: the scene without its
        background, straight (not premultiplied) colour, alpha = coverage * opacity."""
        a = self.color[..., 3:4]
        behind = (1.0 - a) * np.asarray(self.background, np.float32)
        rgb = np.divide(self.color[..., :3] - behind, a, out=np.zeros_like(self.color[..., :3]), where=a > 0)
        return np.concatenate([np.clip(rgb, 0.0, 1.0), a], axis=2)

    def image(self, encoding: str | None = None, alpha: bool = False, threads: int | None = None) -> np.ndarray:
        """(H, W, 3) uint8, or (H, W, 4) with ``alpha``: the frame as an 8-bit image in
        memory, the bytes ``save`` writes to an 8-bit PNG (RGB over the background, or
        ``rgba()`` if ``alpha``; ``encoding`` defaults to the frame's). One pass over the
        pixels (kernels/encode.py), split over ``threads`` (default: numba's count)."""
        if self._own_image8(encoding, alpha):
            return self.image8
        background = self.background if alpha else None
        return to_bytes(self.color, encoding or self.encoding, 4 if alpha else 3, background, threads)

    def to_pil(self, encoding: str | None = None, alpha: bool = False):
        """The frame as a Pillow image ("RGB", or "RGBA" with ``alpha``): ``image()``'s bytes."""
        from PIL import Image

        return Image.fromarray(self.image(encoding, alpha), "RGBA" if alpha else "RGB")

    def _repr_png_(self) -> bytes:
        """PNG bytes of ``image()``: what Jupyter shows for a Frame."""
        import io

        out = io.BytesIO()
        self.to_pil().save(out, format="PNG")
        return out.getvalue()

    def save(self, path, encoding: str | None = None, bits: int = 8, alpha: bool = False) -> None:
        """Writes the colour (RGB over the background, or ``rgba()`` if ``alpha``) to a
        .png, .npy or .exr file."""
        if bits == 8 and Path(path).suffix.lower() == ".png" and self._own_image8(encoding, alpha):
            write_png8(path, self.image8)
            return
        pixels = self.rgba() if alpha else self.color[..., :3]
        write_image(path, pixels, encoding or self.encoding, bits)

    def aov_image(self, name: str) -> np.ndarray:
        """(H, W, 3) float32 displayable version of an AOV: depth normalised to [0, 1]
        (near = white, far and empty = black), normals mapped from [-1, 1] to [0, 1]."""
        if name == "depth":
            d = self.depth
            finite = np.isfinite(d)
            img = np.zeros(d.shape, np.float32)
            if finite.any():
                lo, hi = d[finite].min(), d[finite].max()
                img[finite] = 1.0 - (d[finite] - lo) / (hi - lo) if hi > lo else 1.0
            return np.repeat(img[..., None], 3, axis=2)
        if name == "normal":
            return np.where(np.any(self.aovs["normal"] != 0, axis=2, keepdims=True),
                            self.aovs["normal"] * 0.5 + 0.5, 0.0).astype(np.float32)
        return self.aovs[name]

    def save_aovs(self, path, names, encoding: str | None = None, bits: int = 8) -> list[Path]:
        """Writes AOV ``name`` beside ``path`` as ``STEM.name.SUFFIX``; returns the paths.
        Float formats (.npy, .exr) get raw values (depth in view units, +inf where empty)."""
        path = Path(path)
        written = []
        for name in names:
            target = path.with_name(f"{path.stem}.{name}{path.suffix}")
            raw = path.suffix.lower() in (".npy", ".exr")
            if raw:
                data = self.depth if name == "depth" else self.aovs[name]
            else:
                data = self.aov_image(name)
            enc = "linear" if name in ("depth", "normal", "shadow") else (encoding or self.encoding)
            write_image(target, data, enc, bits)
            written.append(target)
        return written
