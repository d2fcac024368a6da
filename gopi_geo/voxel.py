"""Voxel-grid downsampling of point clouds (NumPy, one int64 key per voxel)."""
from __future__ import annotations

import numpy as np

from .errors import GopiInputError


def voxel_keys(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Integer voxel coordinates of (N, 3) points on a grid of ``size`` metres anchored at the origin.

    Returns (ijk (N, 3) int64, key (N,) int64), where ``key`` packs ijk into one integer (21 bits per
    axis, so coordinates within about ±10 km at 1 cm are exact).
    """
    if not size > 0:
        raise GopiInputError("voxel_size", f"must be positive, got {size!r}")
    ijk = np.floor(np.asarray(points, dtype=np.float64) / size).astype(np.int64)
    off = ijk + (1 << 20)
    key = (off[:, 0] << 42) | (off[:, 1] << 21) | off[:, 2]
    return ijk, key


def voxel_downsample(points: np.ndarray, size: float = 0.01, colors: np.ndarray | None = None):
    """Average the points (and colours) falling into each voxel of edge ``size`` metres.

    points: (N, 3) float; colors: optional (N, C) (uint8 or float). Returns (points (M, 3) float64,
    colors (M, C) same dtype or None), ordered by voxel key, so the result is deterministic.
    """
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise GopiInputError("points", f"expected shape Nx3, got {P.shape}")
    if len(P) == 0:
        return P.reshape(0, 3), (None if colors is None else np.asarray(colors)[:0])
    _, key = voxel_keys(P, size)
    uniq, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    M = len(uniq)
    out = np.zeros((M, 3))
    for d in range(3):
        out[:, d] = np.bincount(inv, weights=P[:, d], minlength=M)
    out /= counts[:, None]
    out_c = None
    if colors is not None:
        C = np.asarray(colors)
        acc = np.zeros((M, C.shape[1]))
        for d in range(C.shape[1]):
            acc[:, d] = np.bincount(inv, weights=C[:, d].astype(np.float64), minlength=M)
        acc /= counts[:, None]
        out_c = np.round(acc).astype(C.dtype) if np.issubdtype(C.dtype, np.integer) else acc.astype(C.dtype)
    return out, out_c
