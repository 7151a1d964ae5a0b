"""Supersampling resolve: n x n samples per pixel down to one."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, error_model="numpy", parallel=True)
def box_filter(fine, n, out):
    """out (H, W, C) float32 = the mean of each n x n block of fine (H*n, W*n, C)."""
    height, width, channels = out.shape
    scale = 1.0 / (n * n)
    for i in prange(height):
        for j in range(width):
            for c in range(channels):
                acc = 0.0
                for a in range(n):
                    for b in range(n):
                        acc += fine[i * n + a, j * n + b, c]
                out[i, j, c] = acc * scale


@njit(cache=True, error_model="numpy", parallel=True)
def min_filter(fine, n, out):
    """out (H, W) float32 = the minimum of each n x n block of fine (H*n, W*n)."""
    height, width = out.shape
    for i in prange(height):
        for j in range(width):
            m = np.inf
            for a in range(n):
                for b in range(n):
                    m = min(m, fine[i * n + a, j * n + b])
            out[i, j] = m
