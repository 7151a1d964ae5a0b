"""Textures (course figure 2: texture mapping is pasting an image, apart from shading).

A ``Texture`` is texels and how to sample them: ``filter`` ("nearest" | "bilinear" |
"trilinear", the last with mipmaps) and ``wrap`` ("repeat" | "clamp" | "mirror").
Conventions (OpenGL's): u grows to the right, v = 0 is the BOTTOM row, texel centres sit
at (u * W - 0.5, v * H - 0.5); row 0 of the arrays is the TOP of the image.

The texels (``Texels``) are stored once, compactly, in the layout the kernels read: level 0
as the image file's own codes (uint8 for 8-bit images, uint16 for 16-bit ones) with a
table of the float32 value of each code, or as float32 values (float images, arrays);
RGBA interleaved (grey repeated into RGB, a missing alpha the largest code). A kernel
reads code k as ``table[k]``: the very float32 an image decoder makes of it, so the
texel values are those of a float32 image. Mipmap levels (trilinear) are float32,
built once, on first use, from the level-0 values (docs/performance.md, "Textures").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import SceneError, cut
from .layout import LEVEL_COLUMNS, STORED_BYTE, STORED_FLOAT, STORED_WORD, TEXTURE_COLUMNS

__all__ = ["Texture", "Texels", "checker", "uv_grid", "pack_textures", "pack_bytes",
           "mip_shapes", "FILTERS", "WRAPS"]

FILTERS = ("nearest", "bilinear", "trilinear")
WRAPS = ("repeat", "clamp", "mirror")
STORAGE = {np.dtype(np.float32): STORED_FLOAT, np.dtype(np.uint8): STORED_BYTE, np.dtype(np.uint16): STORED_WORD}
DTYPES = {kind: dtype for dtype, kind in STORAGE.items()}


@dataclass(eq=False)
class Texels:
    """A texture's texels as stored: its one copy of level 0, and its mipmaps once made.

    codes (H, W, 4) RGBA: uint8 or uint16 codes, or float32 values; channels: what the
    image has (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA); table (2, 2**bits) float32, for
    codes: row 0 the value of a colour code, row 1 of an alpha code (non-decreasing);
    mips (N,) float32: levels 1.. one after the other, RGBA interleaved (``mipmaps``)."""

    codes: np.ndarray
    channels: int
    table: np.ndarray | None = None
    mips: np.ndarray | None = field(default=None, repr=False)
    _opaque: bool | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        codes, table = self.codes, self.table
        if codes.ndim != 3 or codes.shape[2] != 4 or codes.dtype not in STORAGE or not codes.flags.c_contiguous:
            raise ValueError(f"texels must be C-contiguous (H, W, 4) uint8, uint16 or float32, got {codes.shape} "
                             f"{codes.dtype}")
        if (table is None) != (codes.dtype == np.float32) or table is not None and (
                table.shape != (2, 1 << 8 * codes.itemsize) or table.dtype != np.float32
                or np.any(np.diff(table[1]) < 0)):
            raise ValueError("codes need a (2, 2**bits) float32 table whose alpha row does not decrease")

    @classmethod
    def of_values(cls, data, where: str = "") -> Texels:
        """Float32 texels of values (H, W, C), C in 1..4 (any numeric type, as floats)."""
        data = np.asarray(data, dtype=np.float32)
        if data.ndim == 2:
            data = data[..., None]
        if data.ndim != 3 or not 1 <= data.shape[2] <= 4 or data.shape[0] < 1 or data.shape[1] < 1:
            raise SceneError(f"a texture must be (H, W, C) with C in 1..4, got shape {data.shape}", where=where)
        h, w, c = data.shape
        codes = np.empty((h, w, 4), np.float32)
        codes[..., :3] = data[..., :1] if c <= 2 else data[..., :3]
        codes[..., 3] = data[..., c - 1] if c in (2, 4) else 1.0
        return cls(codes, c)

    @property
    def shape(self) -> tuple:
        """(H, W) of level 0."""
        return self.codes.shape[:2]

    @property
    def opaque(self) -> bool:
        """Whether every texel's alpha is 1."""
        if self._opaque is None:
            if self.channels in (1, 3):
                self._opaque = True
            else:
                lowest = self.codes[..., 3].min()           # the alpha row does not decrease
                self._opaque = bool((lowest if self.table is None else self.table[1][lowest]) >= 1.0)
        return self._opaque

    def rgba(self, rows=slice(None)) -> np.ndarray:
        """(h, W, 4) float32: the values of level 0's ``rows``, a new array."""
        codes = self.codes[rows]
        if self.table is None:
            return codes.copy()
        out = np.empty(codes.shape, np.float32)
        np.take(self.table[0], codes[..., :3], out=out[..., :3])
        np.take(self.table[1], codes[..., 3], out=out[..., 3])
        return out

    def values(self) -> np.ndarray:
        """(H, W, channels) float32: level 0 as the image had it (grey, grey + alpha, ...)."""
        rgba = self.rgba()
        pick = {1: [0], 2: [0, 3], 3: [0, 1, 2], 4: [0, 1, 2, 3]}[self.channels]
        return np.ascontiguousarray(rgba[..., pick]) if self.channels != 4 else rgba

    def mipmaps(self) -> list:
        """Levels 1.. (views (h, w, 4) float32), each half the last (floor, at least 1) by a
        2x2 box filter, down to 1x1; made once."""
        if self.mips is None:
            self.mips = _mipmaps(self)
        views, at = [], 0
        for h, w in mip_shapes(*self.shape):
            views.append(self.mips[at:at + h * w * 4].reshape(h, w, 4))
            at += h * w * 4
        return views

    def mip_bytes(self) -> int:
        """The size of the mipmaps (made or not)."""
        return sum(h * w * 16 for h, w in mip_shapes(*self.shape))


def mip_shapes(h: int, w: int) -> list:
    """(h, w) of mipmap levels 1.. of an h x w level 0, down to 1 x 1."""
    shapes = []
    while max(h, w) > 1:
        h, w = max(1, h // 2), max(1, w // 2)
        shapes.append((h, w))
    return shapes


def _mipmaps(texels: Texels, buffer: np.ndarray | None = None) -> np.ndarray:
    """The mipmap levels of ``texels`` one after the other in ``buffer`` (float32, of
    ``mip_bytes() / 4``; by default a new one): level 1 made from level 0's codes
    (kernels/texture.py ``half_codes``: level 0 is never held as floats), each next level
    from the last (``half_values``), on numba's threads."""
    from .kernels.texture import half_codes, half_values
    from .pipeline.parallel import parallel_for

    shapes = mip_shapes(*texels.shape)
    if buffer is None:
        buffer = np.empty(sum(h * w * 4 for h, w in shapes), np.float32)
    below, at = texels.codes, 0
    for h, w in shapes:
        level = buffer[at:at + h * w * 4].reshape(h, w, 4)
        if below.dtype == np.float32:
            parallel_for(half_values, h, below, level, grain=8)
        else:
            parallel_for(half_codes, h, below, texels.table, level, grain=8)
        below, at = level, at + h * w * 4
    return buffer


@dataclass(eq=False, init=False)
class Texture:
    """Texels and how to sample them. ``Texture(data)``: data (H, W, C) float linear, C in
    1..4, row 0 = the top of the image (stored as float32); image files and procedural
    textures give compact ``texels`` (io/textures.py, ``checker``). ``dataclasses.replace``
    (another filter or wrap) shares the texels, and their mipmaps."""

    texels: Texels = field(repr=False)
    filter: str
    wrap: str
    name: str
    origin: object      # what a scene file says to make it: an absolute path or a table

    def __init__(self, data=None, filter: str = "trilinear", wrap: str = "repeat", name: str = "",
                 origin=None, texels: Texels | None = None) -> None:
        if (data is None) == (texels is None):
            raise TypeError("Texture takes data or texels, one of them")
        self.texels = Texels.of_values(data, name) if texels is None else texels
        self.filter, self.wrap, self.name, self.origin = filter, wrap, name, origin

    def check(self, where: str) -> None:
        if self.filter not in FILTERS:
            raise SceneError(f"must be one of {', '.join(map(repr, FILTERS))}, got {cut(self.filter)!r}",
                             where=f"{where}_filter")
        if self.wrap not in WRAPS:
            raise SceneError(f"must be one of {', '.join(map(repr, WRAPS))}, got {cut(self.wrap)!r}",
                             where=f"{where}_wrap")

    @property
    def shape(self) -> tuple:
        """(H, W): the texels of level 0."""
        return self.texels.shape

    @property
    def data(self) -> np.ndarray:
        """(H, W, C) float32 linear values, C as the image has them: a new array each time
        (for tests and tools; the renderer reads ``texels``)."""
        return self.texels.values()

    @property
    def rgba(self) -> np.ndarray:
        """(H, W, 4) float32: grey -> RGB, missing alpha = 1; a new array each time."""
        return self.texels.rgba()

    @property
    def opaque(self) -> bool:
        """Whether every texel's alpha is 1."""
        return self.texels.opaque

    def levels(self) -> list:
        """The mipmap pyramid, (h, w, 4) float32 each: level 0 is ``rgba`` (a new array), each
        next level half the size (floor, at least 1) by a 2x2 box filter, down to 1x1."""
        return [self.rgba, *self.texels.mipmaps()]


def checker(n: int = 8, colors=((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)), texels_per_square: int = 16, **kw) -> Texture:
    """An n x n checkerboard over [0, 1]^2; the square at u, v near 0 has colors[0]. Two RGB
    colours are stored as byte codes (code 3 p + c is channel c of colour p)."""
    size = n * texels_per_square
    k = np.arange(size) // texels_per_square
    parity = (k[:, None] + k[None, :]) % 2                  # rows from the top
    parity = parity[::-1] if n % 2 == 0 else parity         # the bottom-left square is colors[0]
    c = np.asarray(colors, dtype=np.float32)
    origin = {"checker": n, "colors": np.asarray(colors, np.float64).tolist()} if texels_per_square == 16 else None
    name = kw.pop("name", f"checker {n}")
    if c.shape != (2, 3):
        return Texture(c[parity], name=name, origin=origin, **kw)
    codes = np.empty((size, size, 4), np.uint8)
    codes[..., :3] = (3 * parity)[..., None] + np.arange(3, dtype=np.uint8)
    codes[..., 3] = 255
    table = np.ones((2, 256), np.float32)
    table[0, :6] = c.reshape(-1)
    return Texture(texels=Texels(codes, 3, table), name=name, origin=origin, **kw)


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


def pack_textures(textures: list):
    """Every texture of a frame (a list of Texture, indexed as materials refer to them) as the
    kernels read them: kernels/bundles.py TexelPack. Makes the mipmaps of trilinear textures
    (once). The kernels read each kind of storage from one array: a texture alone is read
    where it is stored; several are moved, once, into one shared buffer, which becomes
    their one copy (the next frames of the same textures copy nothing)."""
    from .kernels.bundles import TexelPack

    at = {}                                         # (id(texels), "codes" or "mips") -> offset in its array
    arrays = {kind: _shared(slots, DTYPES[kind], at) for kind, slots in _slots(textures).items()}
    tables, table_at = [], {}
    for tex in textures:
        if tex.texels.table is not None and id(tex.texels.table) not in table_at:
            table_at[id(tex.texels.table)] = sum(t.size for t in tables)
            tables.append(tex.texels.table)
    levels, info = [], []
    for tex in textures:
        texels, mipmapped = tex.texels, tex.filter == "trilinear"
        first, (h, w) = len(levels), texels.shape
        colour = table_at.get(id(texels.table), -1)
        alpha = -1 if colour < 0 else colour + texels.table.shape[1]
        levels.append((at[id(texels), "codes"], h, w, STORAGE[texels.codes.dtype], colour, alpha))
        if mipmapped:
            offset = at[id(texels), "mips"]
            for mh, mw in mip_shapes(h, w):
                levels.append((offset, mh, mw, STORED_FLOAT, -1, -1))
                offset += mh * mw * 4
        info.append((first, len(levels) - first, FILTERS.index(tex.filter), WRAPS.index(tex.wrap),
                     int(not tex.opaque)))
    table = np.concatenate([t.reshape(-1) for t in tables]) if tables else np.zeros(1, np.float32)
    return TexelPack(floats=arrays[STORED_FLOAT], bytes8=arrays[STORED_BYTE], words16=arrays[STORED_WORD],
                     tables=table, levels=np.array(levels, np.int64).reshape(-1, LEVEL_COLUMNS),
                     info=np.array(info, np.int64).reshape(-1, TEXTURE_COLUMNS))


def _slots(textures: list) -> dict:
    """kind of storage -> [(texels, "codes" or "mips")]: the arrays of each kind that the
    distinct Texels of ``textures`` need (mips: one of the textures sharing them is trilinear)."""
    slots = {STORED_FLOAT: [], STORED_BYTE: [], STORED_WORD: []}
    seen = set()
    for tex in textures:
        if id(tex.texels) not in seen:
            seen.add(id(tex.texels))
            slots[STORAGE[tex.texels.codes.dtype]].append((tex.texels, "codes"))
    for texels in {id(t.texels): t.texels for t in textures if t.filter == "trilinear"}.values():
        slots[STORED_FLOAT].append((texels, "mips"))
    return slots


def _size(texels: Texels, attribute: str) -> int:
    """The elements of the array ``attribute`` of texels (its mipmaps: made or not)."""
    return texels.codes.size if attribute == "codes" else texels.mip_bytes() // 4


def _in_one_buffer(slots: list):
    """The 1-D array that every (made) array of ``slots`` is a view of, or None."""
    arrays = [getattr(texels, attribute) for texels, attribute in slots]
    base = arrays[0].base if arrays[0] is not None else None
    if isinstance(base, np.ndarray) and base.ndim == 1 and all(a is not None and a.base is base for a in arrays):
        return base
    return None


def _shared(slots: list, dtype, at: dict) -> np.ndarray:
    """One 1-D array holding the arrays of ``slots`` (texels, attribute), their offsets into
    ``at``: the array itself for one; for several, the buffer they already share, or a new
    one that each is moved into (its old array freed as soon as it is moved), mipmaps still
    to make being made in it."""
    if not slots:
        return np.zeros(4, dtype)
    if len(slots) == 1:
        texels, attribute = slots[0]
        if attribute == "mips":
            texels.mipmaps()
        at[id(texels), attribute] = 0
        return getattr(texels, attribute).reshape(-1)
    base = _in_one_buffer(slots)
    if base is not None:
        for texels, attribute in slots:
            at[id(texels), attribute] = (getattr(texels, attribute).ctypes.data - base.ctypes.data) // base.itemsize
        return base
    sizes = [_size(texels, attribute) for texels, attribute in slots]
    buffer, offset = np.empty(sum(sizes), dtype), 0
    for (texels, attribute), size in zip(slots, sizes):
        view, old = buffer[offset:offset + size], getattr(texels, attribute)
        if old is None:
            texels.mips = _mipmaps(texels, view)
        else:
            view[:] = old.reshape(-1)
            setattr(texels, attribute, view.reshape(old.shape))
        del old
        at[id(texels), attribute], offset = offset, offset + size
    return buffer


# glibc returns a freed array's memory to the system at once when it was mapped on its own:
# always from 32 MiB (its largest mmap threshold), below that perhaps not (it may stay in
# the heap). So moving several arrays into one buffer costs, at the peak, the largest of the
# big ones and all of the small ones.
ALWAYS_RETURNED = 32 << 20


def pack_bytes(textures: list) -> int:
    """The bytes ``pack_textures(textures)`` allocates beyond the texels already stored,
    at its peak (the frame's memory check counts them): the mipmaps still to make, and the
    arrays moved into a shared buffer while their old copies are not yet freed."""
    total = 0
    for slots in _slots(textures).values():
        total += sum(texels.mip_bytes() for texels, attribute in slots
                     if attribute == "mips" and texels.mips is None)
        if len(slots) > 1 and _in_one_buffer(slots) is None:
            moved = [getattr(t, a).nbytes for t, a in slots if getattr(t, a) is not None]
            total += (sum(b for b in moved if b < ALWAYS_RETURNED)
                      + max((b for b in moved if b >= ALWAYS_RETURNED), default=0))
    return total
