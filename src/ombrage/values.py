"""The numbers of a scene (settings, camera, lights, materials), checked and converted.

Every numeric value a user gives, from a scene file or from Python (``render(width=...)``,
``Camera(fov_y=...)``), goes through these functions before any arithmetic: it must be a
number (a Python or numpy number, never a bool or a string), it is converted to a Python
``int`` or ``float`` (so ``np.uint8(200) * np.uint8(200)`` never wraps around), and it is
checked against its range. A bad value raises ``SceneError`` naming its place (``where``)
and quoting the value cut short.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import SceneError, cut

__all__ = ["integer", "number", "vec3", "boolean", "choice", "kind_of", "WORLD_LIMIT", "WORLD_MIN_SIZE"]

# World coordinates (vertices once placed, the camera, lights) are at most 1e30 in
# magnitude, and an object is at least 1e-30 across: a frame's depth is float32 (its
# largest value is 3.4e38, its smallest normal one 1.2e-38), and the kernels square cross
# products of edges and distances to lights (float64 overflows beyond about 1e77).
# Measured: a sphere scaled by 2**k with its camera and light renders the same colours for
# |k| <= 95, and its depth is inf (taken for empty) from k = 127.
WORLD_LIMIT = 1e30
WORLD_MIN_SIZE = 1e-30


def _g(x: float) -> str:
    """A bound as a message shows it: 1e30, 0.5, 180."""
    return f"{x:g}".replace("e+", "e")


def kind_of(value) -> str:
    """What ``value`` is, for a message: "the string 'red'", "a Mesh", "the number 3"."""
    if value is None:
        return "None"
    if isinstance(value, (bool, np.bool_)):
        return f"the boolean {bool(value)}"
    if isinstance(value, (numbers.Number, np.generic)) and not isinstance(value, (str, bytes)):
        return f"the number {cut(value)}"
    if isinstance(value, (str, bytes)):
        return f"the {'string' if isinstance(value, str) else 'bytes'} {cut(repr(value))}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return f"{type(value).__name__} {cut(value)}"
    article = "an" if type(value).__name__[:1].lower() in "aeiou" else "a"
    return f"{article} {type(value).__name__}"


def _is_number(value) -> bool:
    return (isinstance(value, (numbers.Real, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def integer(value, where: str, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as a Python int (a Python or numpy integer; not a bool, not a float) in [lo, hi]."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise SceneError(f"expected an integer, got {kind_of(value)}", where=where)
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        bounds = (f"an integer in [{lo}, {hi}]" if lo is not None and hi is not None else
                  "a positive integer" if lo == 1 else f"an integer >= {lo}" if lo is not None
                  else f"an integer <= {hi}")
        raise SceneError(f"must be {bounds}, got {cut(value)}", where=where)
    return value


def number(value, where: str, lo: float | None = None, hi: float | None = None,
           open_lo: bool = False, open_hi: bool = False, unit: str = "") -> float:
    """``value`` as a finite Python float (any Python or numpy real number, not a bool), in
    the range [lo, hi] (``open_lo``/``open_hi``: that end excluded; ``unit`` for the message)."""
    if not _is_number(value):
        raise SceneError(f"expected a number, got {kind_of(value)}", where=where)
    try:
        x = float(value)
    except OverflowError:                    # an int of 400 digits
        raise SceneError(f"number too large ({cut(value)})", where=where) from None
    if not math.isfinite(x):
        raise SceneError(f"expected a finite number, got {x}", where=where)
    low = lo is not None and (x <= lo if open_lo else x < lo)
    high = hi is not None and (x >= hi if open_hi else x > hi)
    if low or high:
        left = "(" if open_lo else "["
        right = ")" if open_hi else "]"
        bounds = (f"in {left}{_g(lo)}, {_g(hi)}{right}" if lo is not None and hi is not None else
                  f"{'>' if open_lo else '>='} {_g(lo)}" if lo is not None else
                  f"{'below' if open_hi else 'at most'} {_g(hi)}")
        raise SceneError(f"must be {bounds}{' ' + unit if unit else ''}, got {x!r}", where=where)
    return x


def vec3(value, where: str, lo: float | None = None, hi: float | None = None, nonzero: bool = False,
         what: str = "3 finite numbers") -> tuple:
    """``value`` (any sequence or array of 3 numbers) as a tuple of 3 finite Python floats,
    each in [lo, hi]; ``nonzero``: not all 0."""
    values = None
    if not isinstance(value, (str, bytes, dict)):
        try:
            values = list(value)
        except TypeError:
            pass
    if values is None or len(values) != 3 or not all(_is_number(x) for x in values):
        raise SceneError(f"expected {what}, got {kind_of(value)}", where=where)
    try:
        out = tuple(float(x) for x in values)
    except OverflowError:
        raise SceneError(f"number too large in {cut(value)}", where=where) from None
    if not all(math.isfinite(x) for x in out):
        raise SceneError(f"expected {what}, got {cut(list(out))}", where=where)
    if lo is not None and any(x < lo for x in out):
        raise SceneError(f"must be >= {_g(lo)}, got {cut(list(out))}", where=where)
    if hi is not None and any(abs(x) > hi for x in out):
        raise SceneError(f"must be at most {_g(hi)} in magnitude, got {cut(list(out))}", where=where)
    if nonzero and not any(out):
        raise SceneError("must not be the zero vector", where=where)
    return out


def boolean(value, where: str) -> bool:
    """``value`` (a Python or numpy bool) as a Python bool."""
    if not isinstance(value, (bool, np.bool_)):
        raise SceneError(f"expected True or False, got {kind_of(value)}", where=where)
    return bool(value)


def choice(value, where: str, allowed, either: bool = False) -> str:
    """``value`` if it is one of the strings ``allowed`` (``either``: the message says
    "'a' or 'b'")."""
    if not isinstance(value, str) or value not in allowed:
        names = " or ".join(map(repr, allowed)) if either else "one of " + ", ".join(map(repr, allowed))
        raise SceneError(f"must be {names}, got {kind_of(value)}", where=where)
    return value
