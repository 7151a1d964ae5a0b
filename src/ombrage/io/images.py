"""Image output: the only place where linear floats become file bytes.

PNG 8-bit (Pillow) or 16-bit (a small encoder: Pillow cannot write 16-bit RGB), .npy
float32 as computed, and .exr where the ``OpenEXR`` package is installed. Every file is
written to a temporary file beside the target and renamed, so a failure never leaves
a partial file nor harms an existing one.
"""

from __future__ import annotations

import functools
import os
import stat
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np

from ..errors import ImageError

__all__ = ["encode_srgb", "decode_srgb", "to_bytes", "write_image", "atomic_write", "read_image", "read_texels",
           "code_values", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".png", ".npy", ".exr")


def encode_srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) of values in [0, 1]."""
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def _srgb_bytes(values: np.ndarray) -> np.ndarray:
    """The 8-bit byte of float32 values in [0, 1], sRGB-encoded: the definition that
    ``srgb8_table`` tabulates (float32 throughout)."""
    return np.floor(encode_srgb(values) * np.float32(255) + np.float32(0.5)).astype(np.uint8)


@functools.cache
def srgb8_table():
    """kernels.encode.Srgb8 of ``_srgb_bytes``, by bisection over the float32 bit patterns:
    for each byte b the smallest v in [0, 1] whose byte is b or more (all 255 at once); then
    each bucket's first byte, and the v where the next one starts. Checks that no bucket
    holds two steps (so the table gives ``_srgb_bytes`` of every float32: tests/test_encode.py)."""
    from ..kernels.encode import BUCKETS, Srgb8

    def byte_of(bits):
        return _srgb_bytes(bits.astype(np.uint32).view(np.float32)).astype(np.int32)

    wanted = np.arange(1, 256)
    lo, hi = np.zeros(255, np.int64), np.full(255, np.float32(1).view(np.uint32), np.int64)
    while np.any(hi - lo > 1):                         # invariant: byte(lo) < wanted <= byte(hi)
        mid = (lo + hi) // 2
        up = byte_of(mid) >= wanted
        hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
    next_at = np.concatenate([[0.0], hi.astype(np.uint32).view(np.float32), [2.0]]).astype(np.float32)
    starts = np.arange(BUCKETS + 1, dtype=np.float32) / np.float32(BUCKETS)
    first = _srgb_bytes(starts)
    ends = np.nextafter(starts[1:], np.float32(0))     # the last float32 of each bucket
    if np.any(_srgb_bytes(ends).astype(np.int32) - first[:-1] > 1) or np.any(np.diff(next_at) <= 0):
        raise AssertionError("srgb8_table: a bucket holds two steps of the byte")
    return Srgb8(first, next_at[first.astype(np.int64) + 1])


def to_bytes(pixels: np.ndarray, encoding: str = "linear", channels: int | None = None,
             background=None, threads: int | None = None) -> np.ndarray:
    """(H, W, K) uint8 of (H, W, C) float pixels (C = 1 to 4; linear), the bytes of an 8-bit
    PNG: clamped to [0, 1], sRGB-encoded if ``encoding == "srgb"`` (colour channels only,
    not the alpha of C = 2 or 4), v -> floor(v * 255 + 0.5). K = ``channels``: C (the
    default), or 3 of 4 (RGB of RGBA). ``background`` (3 floats): pixels is a frame's
    colour (H, W, 4) over that background, turned back to straight colour (``Frame.rgba``).
    Rows are split over ``threads`` (default: numba's count)."""
    import numba

    from ..kernels.encode import encode_rows
    from ..pipeline.parallel import parallel_for

    pixels = np.ascontiguousarray(pixels, dtype=np.float32)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    height, width, c = pixels.shape
    k = c if channels is None else channels
    unpremultiply = background is not None
    if (c, k) not in ([(4, 4)] if unpremultiply else [(c, c), (4, 3)]):
        raise ValueError(f"cannot make {k} channels of {c}" + (" with a background" if unpremultiply else ""))
    behind = np.zeros(3, np.float32) if background is None else np.asarray(background, np.float32).reshape(3)
    out = np.empty((height, width, k), np.uint8)
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        parallel_for(encode_rows, height, pixels, encoding == "srgb", unpremultiply, behind, srgb8_table(), out,
                     grain=16)
    finally:
        numba.set_num_threads(previous)
    return out


def atomic_write(path, write) -> None:
    """Calls ``write(tmp_path)`` then renames tmp_path onto ``path`` (same folder).

    The temporary file is flushed to disk before the rename, and gets the mode an
    ordinary new file would (or the replaced file's). On any failure, Ctrl-C included,
    it is removed and ``path`` is left as it was; OSErrors become ImageError naming ``path``.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ImageError("the output folder does not exist", file=str(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
    except OSError as e:
        raise ImageError(f"cannot write: {e.strerror or e}", file=str(path)) from None
    try:
        os.close(fd)
        os.chmod(tmp, _file_mode(path))
        write(tmp)
        _fsync(tmp)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            Path(tmp).unlink(missing_ok=True)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise ImageError(f"cannot write: {e.strerror or e}", file=str(path)) from None
        raise
    _fsync(folder, directory=True)


def _file_mode(path: Path) -> int:
    """The permission bits for the new file: the replaced file's, else 0o666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        pass
    try:                                          # Linux: read the umask without changing it
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def _fsync(path, directory: bool = False) -> None:
    """Flushes a file (or a folder's entries) to disk; best effort for folders."""
    if os.name != "posix":
        return
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    except OSError:
        if directory:
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not directory:
            raise
    finally:
        os.close(fd)


class _Chunks:
    """A file seen through ``write`` only: numpy then writes an array in chunks through
    Python's file object, whose OSError says "No space left on device" on a full disk
    (numpy's own writer for real files says "problem writing element 2048")."""

    def __init__(self, fh) -> None:
        self.write = fh.write


def _save_npy(tmp, pixels) -> None:
    with open(tmp, "wb") as fh:
        np.lib.format.write_array(_Chunks(fh), np.ascontiguousarray(pixels, dtype=np.float32))


def _png16(rgb16: np.ndarray) -> bytes:
    """A 16-bit RGB or RGBA PNG of a (H, W, C) uint16 array."""
    height, width, channels = rgb16.shape
    rows = rgb16.astype(">u2").reshape(height, -1).view(np.uint8)
    raw = np.concatenate([np.zeros((height, 1), np.uint8), rows], axis=1).tobytes()

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 16, 2 if channels == 3 else 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def write_image(path, pixels: np.ndarray, encoding: str = "linear", bits: int = 8) -> None:
    """Writes (H, W, C) float pixels (C = 1, 3 or 4; linear) to ``path`` by its suffix.

    PNG: clamped to [0, 1], sRGB-encoded if ``encoding == "srgb"`` (alpha never), then
    quantized to ``bits`` (8 or 16). .npy and .exr keep the linear floats as they are.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    pixels = np.asarray(pixels, dtype=np.float32)
    if suffix == ".npy":
        atomic_write(path, lambda tmp: _save_npy(tmp, pixels))
        return
    if suffix == ".exr":
        _write_exr(path, pixels)
        return
    if suffix != ".png":
        raise ImageError(f"unknown image format {suffix or '(none)'!r}; use one of {', '.join(IMAGE_SUFFIXES)}",
                         file=str(path))
    if bits not in (8, 16):
        raise ImageError(f"PNG bit depth must be 8 or 16, got {bits!r}", file=str(path))
    if bits == 8:
        write_png8(path, to_bytes(pixels, encoding))
    else:
        values = np.clip(np.nan_to_num(pixels, nan=0.0), 0.0, 1.0)
        if encoding == "srgb":
            values[..., :3] = encode_srgb(values[..., :3])
        q = np.floor(values * 65535 + 0.5).astype(np.uint16)
        if values.ndim == 2 or values.shape[-1] == 1:
            q = q.reshape(q.shape[0], q.shape[1])
        if q.ndim == 2:
            q = np.repeat(q[..., None], 3, axis=2)
        data = _png16(q)
        atomic_write(path, lambda tmp: Path(tmp).write_bytes(data))


def write_png8(path, data: np.ndarray) -> None:
    """Writes (H, W, C) uint8 bytes (C = 1, 3 or 4) as an 8-bit PNG, atomically."""
    from PIL import Image

    image = Image.fromarray(data[..., 0] if data.shape[2] == 1 else data)
    atomic_write(Path(path), lambda tmp: image.save(tmp, format="PNG"))


def _write_exr(path: Path, pixels: np.ndarray) -> None:
    try:
        import OpenEXR
    except ImportError:
        raise ImageError("writing .exr needs the 'openexr' package (pip install openexr)", file=str(path)) from None
    names = "RGBA"[: pixels.shape[-1]] if pixels.ndim == 3 else "Y"
    channels = {n: np.ascontiguousarray(pixels[..., i] if pixels.ndim == 3 else pixels) for i, n in enumerate(names)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    atomic_write(path, lambda tmp: OpenEXR.File(header, channels).write(tmp))


def decode_srgb(encoded: np.ndarray) -> np.ndarray:
    """The inverse of ``encode_srgb``: sRGB-encoded values in [0, 1] -> linear."""
    x = np.clip(encoded, 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


@functools.cache
def code_values(bits: int, srgb: bool) -> np.ndarray:
    """(2, 2**bits) float32, read-only: the linear value of each code of a ``bits``-bit image
    file, the colour row (decoded from sRGB if ``srgb``) then the alpha row (always linear).
    Code k is k / (2**bits - 1) in float64 (and decode_srgb of it), rounded to float32: the
    values ``read_image`` gives (tests/test_texture.py checks the table against that formula)."""
    linear = np.arange(1 << bits, dtype=np.float64) / float((1 << bits) - 1)
    table = np.stack([decode_srgb(linear) if srgb else linear, linear]).astype(np.float32)
    table.flags.writeable = False
    return table


def read_texels(path, srgb: bool = False, files=None):
    """An image file as a texture's ``Texels`` (texture.py), decoded once: 8-bit images as
    uint8 codes, 16-bit grey ones as uint16 codes, each read through ``code_values``; 32-bit
    integer and float images as float32 values. Row 0 = top.

    ``srgb``: the file's colour channels are sRGB-encoded, decode them to linear (alpha
    is always linear). Corrupt files and decompression bombs (beyond Pillow's pixel
    limit) raise ImageError naming the file. ``files``: the ``InputFiles`` policy it is
    read under (io/files.py; by default, anywhere): only a regular file is read.
    """
    from .files import InputFiles

    path = Path(path)
    with (files or InputFiles()).open(path, "image file", ImageError) as fh:
        return decode_texels(fh, str(path), srgb)


def read_image(path, srgb: bool = False, files=None) -> np.ndarray:
    """An image file as (H, W, C) float32 in [0, 1] (float images: as they are), row 0 =
    top; C = 1 to 4: the values of ``read_texels`` (its arguments and errors)."""
    return read_texels(path, srgb, files).values()


_8_BIT = {"L": "L", "LA": "LA", "RGB": "RGB", "RGBA": "RGBA", "1": "L"}    # else converted to RGBA
_16_BIT = ("I;16", "I;16B", "I;16L")


def decode_texels(source, name: str, srgb: bool = False):
    """The ``Texels`` of an image file's bytes (a path, a binary file or a ``BytesIO``):
    ImageError naming ``name`` for a corrupt file, a decompression bomb (an image of more
    than Pillow's ``MAX_IMAGE_PIXELS``, whatever its size on disk), an image without pixels
    or with non-finite values."""
    import warnings

    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(source) as image:
                check_image_size(image.size, name)
                image.load()
                if image.width * image.height == 0:
                    raise ImageError("the image has no pixels", file=name)
                if image.mode in _16_BIT:
                    return _grey16(image, srgb)
                if image.mode in ("I", "F"):
                    return _float_image(image, srgb, name)
                target = _8_BIT.get(image.mode, "RGBA")
                return _bytes8(image if image.mode == target else image.convert(target), srgb)
    except ImageError:
        raise
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as e:
        raise ImageError(f"image too large to decode safely ({e})", file=name) from None
    except MemoryError:
        raise ImageError("not enough memory to decode this image", file=name) from None
    except Exception as e:                        # Pillow's plugins raise many kinds on bad data
        raise ImageError(f"not a readable image ({type(e).__name__}: {_no_quotes(e)})", file=name) from None


def _strips(image, mode: str | None = None):
    """(first row, the image's rows from there as an array, converted to ``mode``) over the
    image, 256 KB at a time: the whole image is never copied at once beside the texels
    made of it."""
    step = max(1, (1 << 16) // max(1, image.width))
    for y in range(0, image.height, step):
        strip = image.crop((0, y, image.width, min(image.height, y + step)))
        yield y, np.asarray(strip if mode is None else strip.convert(mode))


def _bytes8(image, srgb: bool):
    """The Texels of an 8-bit L, LA, RGB or RGBA image: its bytes as RGBA codes (Pillow's
    conversion to RGBA, strip by strip: grey repeated, alpha kept or 255)."""
    from ..texture import Texels

    codes = np.empty((image.height, image.width, 4), np.uint8)
    for y, rows in _strips(image, "RGBA"):
        codes[y:y + rows.shape[0]] = rows
    return Texels(codes, len(image.mode), code_values(8, srgb))


def _grey16(image, srgb: bool):
    """The Texels of a 16-bit grey image: its values as uint16 codes (grey, grey, grey, 65535)."""
    from ..texture import Texels

    codes = np.empty((image.height, image.width, 4), np.uint16)
    for y, rows in _strips(image):
        codes[y:y + rows.shape[0], :, :3] = rows[..., None]
        codes[y:y + rows.shape[0], :, 3] = 65535
    return Texels(codes, 1, code_values(16, srgb))


def _float_image(image, srgb: bool, name: str):
    """The float32 Texels of a 32-bit integer (I: k / (2**31 - 1)) or float (F) grey image."""
    from ..texture import Texels

    codes = np.empty((image.height, image.width, 4), np.float32)
    for y, rows in _strips(image):
        values = rows.astype(np.float64) / (2**31 - 1) if image.mode == "I" else rows.astype(np.float64)
        if not np.all(np.isfinite(values)):
            raise ImageError("the image has non-finite (NaN or infinite) values", file=name)
        if srgb:
            values = decode_srgb(values)
        codes[y:y + rows.shape[0], :, :3] = values[..., None]
        codes[y:y + rows.shape[0], :, 3] = 1.0
    return Texels(codes, 1)


def check_image_size(size, name: str) -> None:
    """ImageError if an image of ``size`` (width, height) is a decompression bomb: more
    pixels than Pillow's ``MAX_IMAGE_PIXELS`` (the limit every texture has, glTF's too)."""
    from PIL import Image

    width, height = size
    limit = Image.MAX_IMAGE_PIXELS
    if limit is not None and width * height > limit:
        raise ImageError(f"image too large to decode safely ({width}x{height} = {width * height} pixels; the "
                         f"limit is {limit} pixels)", file=name)


def _no_quotes(error: Exception) -> str:
    """The first line of an exception's message, quoted parts (the file's bytes) left out."""
    import re

    text = (str(error).splitlines() or [""])[0]
    return re.sub(r"'[^']*'|\"[^\"]*\"|b'[^']*'", "'…'", text)[:200]
