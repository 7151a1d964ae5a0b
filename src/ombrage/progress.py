"""Progress for the command line: a bar (tqdm) for jobs of many images, and a notice when
the kernels are being compiled (a first run) instead of a silence that looks like a hang.

Only the command-line modules use this; ``ombrage.jobs`` and the gallery report progress
through callbacks and print nothing themselves.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

__all__ = ["Bar", "compile_notice", "COMPILING"]

COMPILING = "compiling kernels (first run; once, 15-40 s)..."


class Bar:
    """frames done / total, rate, time left, on stderr; nothing unless ``enabled`` (the
    command's stderr is a terminal and --quiet is not given). ``say(line)`` prints a line
    above the bar (or through ``fallback`` when there is none)."""

    def __init__(self, unit: str, enabled: bool, fallback=None, description: str = "") -> None:
        self.unit, self.enabled, self.fallback, self.description = unit, enabled, fallback, description
        self.bar = None
        self.count = 0

    def start(self, total: int, kept: int = 0) -> None:
        self.count = kept
        if self.enabled and self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=kept, unit=self.unit, file=sys.stderr, dynamic_ncols=True,
                            desc=self.description or None, leave=True)

    def done(self, *_) -> None:
        self.count += 1
        if self.bar is not None:
            self.bar.update(1)

    def say(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        elif self.fallback is not None:
            self.fallback(line)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> "Bar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@contextmanager
def compile_notice(say, enabled: bool = True):
    """Calls ``say(COMPILING)`` once, when numba starts compiling a kernel in this process
    (numba's "numba:compile" event: fired on a cache miss only, never when a kernel is
    loaded from the cache)."""
    if not enabled:
        yield
        return
    from numba.core import event

    class _Listener(event.Listener):
        said = False

        def on_start(self, ev) -> None:
            if not self.said:
                self.said = True
                say(COMPILING)

        def on_end(self, ev) -> None:
            pass

    listener = _Listener()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
