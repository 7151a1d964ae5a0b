"""Float pixels to 8-bit bytes: the conversion of every 8-bit image ombrage delivers
(``Frame.image``, and the 8-bit PNGs of ``io.images.write_image``).

A value is clamped to [0, 1] (NaN and below 0 give 0), then, with ``linear`` encoding,
byte = floor(v * 255 + 0.5) in float32. With ``srgb`` encoding the colour channels (never
alpha) are sRGB-encoded first: the byte is a step function of v, read from a table
(``Srgb8``) built from ``io.images.encode_srgb`` itself, so it gives the bytes of the
float path exactly (tests/test_encode.py checks every float32 near every step) without a
``pow`` per value.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from .jit import allocating, inline

BUCKETS = 4096          # srgb table: [0, 1] in equal buckets, at most one step of the byte in each

Srgb8 = namedtuple("Srgb8", ["first", "step_at"])
Srgb8.__doc__ = """The sRGB byte as a step function of v in [0, 1], in BUCKETS + 1 equal buckets
(bucket k starts at k / BUCKETS; the last one holds 1 only): ``first`` uint8, the byte at
the start of the bucket; ``step_at`` float32, where in the bucket the byte becomes
first + 1 (a value past the bucket if it does not). No bucket holds two steps."""

F0, F1, F255, HALF, FBUCKETS = (np.float32(x) for x in (0.0, 1.0, 255.0, 0.5, BUCKETS))


@inline
def _clamp(v):
    """v clamped to [0, 1], NaN to 0 (as numpy's nan_to_num then clip; min and max would keep NaN)."""
    v = v if v > F0 else F0
    return v if v < F1 else F1


@inline
def to_byte(v, srgb, table):
    """The byte of one value v in [0, 1], float32: floor(v * 255 + 0.5), or its sRGB byte
    from the table (``Srgb8``) if srgb."""
    if srgb:
        k = np.int32(v * FBUCKETS)                      # exact: BUCKETS is a power of 2
        return table.first[k] + (1 if v >= table.step_at[k] else 0)
    return np.int32(v * F255 + HALF)                    # v >= 0: truncation is the floor


@inline
def _straight(c, a, behind):
    """A colour composited over the background with alpha a, back to straight colour (as
    Frame.rgba: (c - (1 - a) * background) / a, 0 where a = 0), in float32."""
    return (c - (F1 - a) * behind) / a if a > F0 else F0


@inline
def _load_row(src, unpremultiply, background, c_in, c_out, values):
    """values (W * c_out,) = the row's clamped floats in output order: the first c_out
    channels of src (W * c_in,) (straight colour and alpha if unpremultiply)."""
    width = len(values) // c_out
    if unpremultiply:                       # c_in = c_out = 4
        for j in range(width):
            a = src[4 * j + 3]
            for c in range(3):
                values[4 * j + c] = _clamp(_straight(src[4 * j + c], a, background[c]))
            values[4 * j + 3] = _clamp(a)
    elif c_in == 4 and c_out == 3:          # a frame's colour: RGB, alpha left out
        for j in range(width):
            for c in range(3):
                values[3 * j + c] = _clamp(src[4 * j + c])
    else:                                   # c_in = c_out: the same order
        for n in range(len(values)):
            values[n] = _clamp(src[n])


@allocating
def encode_rows(lo, hi, pixels, srgb, unpremultiply, background, table, out):
    """Rows [lo, hi) of out (H, W, K) uint8 from pixels (H, W, C) float32: K = C, or K = 3
    of C = 4 (RGB of RGBA), or with ``unpremultiply`` K = C = 4 and out gets ``Frame.rgba()``
    of a frame's colour over ``background`` (3,) float32. ``srgb``: sRGB-encode the colour
    channels (all but the alpha of K = 2 or 4); otherwise and for alpha, linear.

    Per row, two passes: gather the clamped values in output order, then one flat loop
    over them (numba vectorises it, with gathers from the table for sRGB)."""
    width, c_in, c_out = pixels.shape[1], pixels.shape[2], out.shape[2]
    values = np.empty(width * c_out, np.float32)
    for i in range(lo, hi):
        src, dst = pixels[i].reshape(width * c_in), out[i].reshape(width * c_out)
        _load_row(src, unpremultiply, background, c_in, c_out, values)
        if srgb:
            for n in range(len(values)):
                k = np.int32(values[n] * FBUCKETS)              # exact: BUCKETS is a power of 2
                dst[n] = table.first[k] + (1 if values[n] >= table.step_at[k] else 0)
            if c_out % 2 == 0:                                  # alpha: linear
                for j in range(width):
                    dst[c_out * j + c_out - 1] = np.int32(values[c_out * j + c_out - 1] * F255 + HALF)
        else:
            for n in range(len(values)):
                dst[n] = np.int32(values[n] * F255 + HALF)      # v >= 0: truncation is the floor
