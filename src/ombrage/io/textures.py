"""Texture references of scene files and MTL materials -> ``Texture`` objects.

A texture is an image file (relative to the scene file) or a procedural table:
``{ checker = 8, colors = [[1, 1, 1], [0, 0, 0]] }`` or ``{ uv_grid = 8 }``.
Image files are taken as sRGB-encoded, and decoded to linear, when the scene's
``encoding = "srgb"``; with ``encoding = "linear"`` their values are used as they are, so
a texture shown under unit light comes out with the bytes it went in with.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..errors import ImageError, SceneError, cut
from ..texture import FILTERS, WRAPS, Texels, Texture, checker, uv_grid
from .files import InputFiles
from .images import read_texels

__all__ = ["texture_from_spec", "texture_from_file", "texture_from_array"]

@functools.cache
def _array_code_values(srgb: bool) -> np.ndarray:
    """(2, 256) float32: the value of each byte of an image given as an array (a glTF's):
    float32(k / 255), its colour row decoded from sRGB in float32 arithmetic, as
    ``texture_from_array`` has always decoded arrays (files are decoded in float64:
    images.code_values; the two differ in the last bit of some values)."""
    from .images import code_values, decode_srgb

    linear = code_values(8, False)[1]
    table = np.stack([decode_srgb(linear) if srgb else linear, linear]).astype(np.float32)
    table.flags.writeable = False
    return table


def texture_from_array(pixels, srgb: bool, filter: str = "trilinear", wrap: str = "repeat", name: str = "") -> Texture:
    """The texture of decoded pixels (H, W, C): uint8 codes (a glTF's embedded image: value
    k / 255), else values in [0, 1]; the colour channels are decoded from sRGB when
    ``srgb``, as for image files."""
    from .images import decode_srgb

    pixels = np.asarray(pixels)
    if pixels.dtype == np.uint8:
        bytes8 = pixels[..., None] if pixels.ndim == 2 else pixels
        if bytes8.ndim != 3 or not 1 <= bytes8.shape[2] <= 4 or bytes8.size == 0:
            raise SceneError(f"a texture must be (H, W, C) with C in 1..4, got shape {pixels.shape}", where=name)
        h, w, c = bytes8.shape
        codes = np.empty((h, w, 4), np.uint8)
        codes[..., :3] = bytes8[..., :1] if c <= 2 else bytes8[..., :3]
        codes[..., 3] = bytes8[..., c - 1] if c in (2, 4) else 255
        return Texture(texels=Texels(codes, c, _array_code_values(srgb)), filter=filter, wrap=wrap, name=name)
    data = np.array(pixels, dtype=np.float32)
    if data.ndim == 2:
        data = data[..., None]
    if srgb:
        colour = 1 if data.shape[2] <= 2 else 3
        data[..., :colour] = decode_srgb(data[..., :colour])
    return Texture(data, filter=filter, wrap=wrap, name=name)


def texture_from_file(path, srgb: bool, filter: str = "trilinear", wrap: str = "repeat", cache=None,
                      files: InputFiles | None = None) -> Texture:
    """The texture of an image file (ImageError if it is missing or unreadable); ``files``:
    the policy it is read under (io/files.py). ``cache`` (a dict): the textures of one
    file share its texels (and their mipmaps)."""
    path = Path(path)
    key = (str(path.resolve()), srgb)
    if cache is not None and key in cache:
        texels = cache[key]
    else:
        texels = read_texels(path, srgb=srgb, files=files)
        if cache is not None:
            cache[key] = texels
    return Texture(texels=texels, filter=filter, wrap=wrap, name=str(path), origin=str(path.resolve()))


def texture_from_spec(spec, folder: Path, srgb: bool, filter: str, wrap: str, where: str, cache=None,
                      files: InputFiles | None = None) -> Texture:
    """A scene file's texture value: a path string or a procedural table."""
    if filter not in FILTERS:
        raise SceneError(f"must be one of {', '.join(map(repr, FILTERS))}, got {cut(filter)!r}",
                         where=where.rsplit(".", 1)[0] + ".texture_filter")
    if wrap not in WRAPS:
        raise SceneError(f"must be one of {', '.join(map(repr, WRAPS))}, got {cut(wrap)!r}",
                         where=where.rsplit(".", 1)[0] + ".texture_wrap")
    if isinstance(spec, str):
        files = files or InputFiles()
        path = files.locate(spec, folder, SceneError, where=where)
        files.check(path, "image file", SceneError, where=where, noun="texture file")
        try:
            return texture_from_file(path, srgb, filter, wrap, cache, files)
        except ImageError as error:
            raise SceneError(error.what, where=f"{where} ({path})") from None
    if not isinstance(spec, dict):
        raise SceneError("expected an image file name or a table like { checker = 8 }", where=where)
    keys = set(spec)
    if keys <= {"checker", "colors"} and "checker" in keys:
        n = spec["checker"]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1024:
            raise SceneError(f"must be an integer in [1, 1024], got {cut(n)}", where=f"{where}.checker")
        colors = spec.get("colors", [[1, 1, 1], [0, 0, 0]])
        ok = (isinstance(colors, list) and len(colors) == 2 and all(
            isinstance(c, list) and len(c) == 3 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                        and 0 <= x for x in c) for c in colors))
        if not ok:
            raise SceneError(f"expected two colours [[r, g, b], [r, g, b]] of numbers >= 0, got {cut(colors)}",
                             where=f"{where}.colors")
        return checker(n, colors, filter=filter, wrap=wrap)
    if keys == {"uv_grid"}:
        n = spec["uv_grid"]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 256:
            raise SceneError(f"must be an integer in [1, 256], got {cut(n)}", where=f"{where}.uv_grid")
        return uv_grid(n, filter=filter, wrap=wrap)
    raise SceneError(f"unknown procedural texture {cut(sorted(map(str, keys)))}; use {{ checker = N, colors = [...] }} "
                     f"or {{ uv_grid = N }}", where=where)
