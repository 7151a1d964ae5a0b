"""Textures (course figure 2: texture mapping is pasting an image, apart from shading).

A ``Texture`` holds linear float32 texels, ``(H, W, C)``, row 0 = the TOP of the image,
and how to sample them: ``filter`` ("nearest" | "bilinear" | "trilinear", the last with
mipmaps) and ``wrap`` ("repeat" | "clamp" | "mirror"). Conventions (OpenGL's): u grows to
the right, v = 0 is the BOTTOM row, texel centres sit at (u * W - 0.5, v * H - 0.5).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError, cut

__all__ = ["Texture", "checker", "uv_grid", "TexturePack", "pack_textures", "FILTERS", "WRAPS"]

FILTERS = ("nearest", "bilinear", "trilinear")
WRAPS = ("repeat", "clamp", "mirror")


@dataclass(eq=False)
class Texture:
    """data: (H, W, C) float32 linear, C in 1..4; row 0 = top of the image."""

    data: np.ndarray
    filter: str = "trilinear"
    wrap: str = "repeat"
    name: str = ""
    origin: object = None     # what a scene file says to make it: an absolute path or a table
    _levels: list | None = field(default=None, repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data, dtype=np.float32)
        if data.ndim == 2:
            data = data[..., None]
        if data.ndim != 3 or not 1 <= data.shape[2] <= 4 or data.shape[0] < 1 or data.shape[1] < 1:
            raise SceneError(f"a texture must be (H, W, C) with C in 1..4, got shape {data.shape}", where=self.name)
        self.data = np.ascontiguousarray(data)

    def check(self, where: str) -> None:
        if self.filter not in FILTERS:
            raise SceneError(f"must be one of {', '.join(map(repr, FILTERS))}, got {cut(self.filter)!r}",
                             where=f"{where}_filter")
        if self.wrap not in WRAPS:
            raise SceneError(f"must be one of {', '.join(map(repr, WRAPS))}, got {cut(self.wrap)!r}",
                             where=f"{where}_wrap")

    @property
    def rgba(self) -> np.ndarray:
        """(H, W, 4) float32: grey -> RGB, missing alpha = 1. Computed once: treat ``data``
        as read-only (make a new Texture for new texels)."""
        if "rgba" not in self._cache:
            self._cache["rgba"] = self._rgba()
        return self._cache["rgba"]

    @property
    def opaque(self) -> bool:
        """Whether every texel's alpha is 1."""
        if "opaque" not in self._cache:
            self._cache["opaque"] = bool(self.data.shape[2] in (1, 3) or float(self.rgba[..., 3].min()) >= 1.0)
        return self._cache["opaque"]

    def flat(self, mipmapped: bool) -> np.ndarray:
        """(N,) float32: the levels (all, or level 0 only) one after the other, RGBA interleaved."""
        key = ("flat", mipmapped)
        if key not in self._cache:
            levels = self.levels() if mipmapped else self.levels()[:1]
            self._cache[key] = np.concatenate([a.reshape(-1) for a in levels]).astype(np.float32)
        return self._cache[key]

    def _rgba(self) -> np.ndarray:
        d = self.data
        c = d.shape[2]
        rgb = np.repeat(d[..., :1], 3, axis=2) if c in (1, 2) else d[..., :3]
        alpha = d[..., 3:4] if c == 4 else d[..., 1:2] if c == 2 else np.ones_like(d[..., :1])
        return np.concatenate([rgb, alpha], axis=2)

    def levels(self) -> list:
        """The mipmap pyramid: level 0 is ``rgba``, each next level half the size (floor,
        at least 1) by a 2x2 box filter, down to 1x1. Computed once."""
        if self._levels is None:
            levels = [self.rgba]
            while max(levels[-1].shape[:2]) > 1:
                levels.append(_half(levels[-1]))
            self._levels = levels
        return self._levels


def _half(a: np.ndarray) -> np.ndarray:
    h, w = a.shape[:2]
    rows = np.minimum(np.arange(max(1, h // 2)) * 2 + np.array([[0], [1]]), h - 1)
    cols = np.minimum(np.arange(max(1, w // 2)) * 2 + np.array([[0], [1]]), w - 1)
    out = sum(a[r][:, c] for r in rows for c in cols) / 4.0
    return np.ascontiguousarray(out, dtype=np.float32)


def checker(n: int = 8, colors=((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)), texels_per_square: int = 16, **kw) -> Texture:
    """An n x n checkerboard over [0, 1]^2; the square at u, v near 0 has colors[0]."""
    size = n * texels_per_square
    k = np.arange(size) // texels_per_square
    parity = (k[:, None] + k[None, :]) % 2                  # rows from the top
    parity = parity[::-1] if n % 2 == 0 else parity         # the bottom-left square is colors[0]
    c = np.asarray(colors, dtype=np.float32)
    origin = {"checker": n, "colors": np.asarray(colors, np.float64).tolist()} if texels_per_square == 16 else None
    return Texture(c[parity], name=kw.pop("name", f"checker {n}"), origin=origin, **kw)


def uv_grid(n: int = 8, texels_per_cell: int = 32, **kw) -> Texture:
    """A UV test grid: red grows with u, green with v, thin white lines every 1/n."""
    size = n * texels_per_cell
    t = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(t, t[::-1])
    img = np.stack([u, v, np.full_like(u, 0.25)], axis=-1)
    line = (np.arange(size) % texels_per_cell) == 0
    img[line[::-1], :] = 1.0
    img[:, line] = 1.0
    origin = {"uv_grid": n} if texels_per_cell == 32 else None
    return Texture(img.astype(np.float32), name=kw.pop("name", f"uv grid {n}"), origin=origin, **kw)


@dataclass(frozen=True)
class TexturePack:
    """Every texture of a frame, flattened for the kernels.

    texels (N,) float32 all levels of all textures, RGBA interleaved; levels (L, 3) int64
    rows (offset, height, width); info (T, 5) int64 rows (first level, level count,
    filter index, wrap index, 1 if the alpha channel is not 1 everywhere else 0: the
    kernels then neither read nor filter it).
    """

    texels: np.ndarray
    levels: np.ndarray
    info: np.ndarray


def pack_textures(textures: list) -> TexturePack:
    """Packs textures (a list of Texture, indexed as materials refer to them)."""
    chunks, levels, info, offset = [], [], [], 0
    for tex in textures:
        mipmapped = tex.filter == "trilinear"
        pyramid = tex.levels() if mipmapped else tex.levels()[:1]
        info.append((len(levels), len(pyramid), FILTERS.index(tex.filter), WRAPS.index(tex.wrap), int(not tex.opaque)))
        for a in pyramid:
            levels.append((offset, a.shape[0], a.shape[1]))
            offset += a.size
        chunks.append(tex.flat(mipmapped))
    if not chunks:
        texels = np.zeros(4, np.float32)
    else:
        texels = chunks[0] if len(chunks) == 1 else np.concatenate(chunks)
    return TexturePack(texels, np.array(levels, np.int64).reshape(-1, 3), np.array(info, np.int64).reshape(-1, 5))
