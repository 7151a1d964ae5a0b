"""Supersampling resolve: n x n samples per pixel down to one."""

from __future__ import annotations

import numpy as np

from .jit import kernel


@kernel
def box_filter(row0, row1, fine, n, out):
    """Rows row0..row1-1 of out (H, W, C) float32 = the mean of each n x n block of fine (H*n, W*n, C)."""
    height, width, channels = out.shape
    scale = 1.0 / (n * n)
    for i in range(row0, row1):
        for j in range(width):
            for c in range(channels):
                acc = 0.0
                for a in range(n):
                    for b in range(n):
                        acc += fine[i * n + a, j * n + b, c]
                out[i, j, c] = acc * scale


@kernel
def min_filter(row0, row1, fine, n, out):
    """Rows row0..row1-1 of out (H, W) float32 = the minimum of each n x n block of fine (H*n, W*n)."""
    height, width = out.shape
    for i in range(row0, row1):
        for j in range(width):
            m = np.inf
            for a in range(n):
                for b in range(n):
                    m = min(m, fine[i * n + a, j * n + b])
            out[i, j] = m
