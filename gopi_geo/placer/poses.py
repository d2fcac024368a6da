"""Sets of candidate poses: the room-axis yaws, local grids around poses, snapping onto the axes,
and picking distinct poses (non-maximum suppression). Poses are t (N, 3) metres and yaw (N,)
radians about world +z."""
from __future__ import annotations

import numpy as np

from ..transforms import wrap_angle


def axis_yaws(room_yaw: float, n_between: int) -> np.ndarray:
    """(4 * (n_between + 1),) yaws: the 4 room-axis directions, plus ``n_between`` evenly spaced
    directions between each pair of neighbours (n_between = 1: the diagonals)."""
    k = 4 * (n_between + 1)
    return room_yaw + np.arange(k) * (2 * np.pi / k)


def local_grid(t: np.ndarray, yaw: np.ndarray, step: float, n: int, yaw_step: float, n_yaw: int):
    """Refinement neighbourhood of K poses: a (2n+1)^2 translation grid of ``step`` metres in xy and
    2 n_yaw + 1 yaws ``yaw_step`` apart, around each. Returns t (K * G, 3), yaw (K * G,), parent (K * G,)."""
    o = np.arange(-n, n + 1) * step
    ox, oy = np.meshgrid(o, o)
    off = np.stack([ox.ravel(), oy.ravel(), np.zeros(ox.size)], 1)
    dy = np.arange(-n_yaw, n_yaw + 1) * yaw_step
    G = len(off) * len(dy)
    T = (t[:, None, None, :] + off[None, :, None, :] + np.zeros((1, 1, len(dy), 1))).reshape(-1, 3)
    Y = (yaw[:, None, None] + np.zeros((1, len(off), 1)) + dy[None, None, :]).reshape(-1)
    parent = np.repeat(np.arange(len(t)), G)
    return T, Y, parent


def axis_offset(yaw, room_yaw: float):
    """Signed offset (radians, same shape as ``yaw``) of each yaw from the nearest room axis
    (room_yaw + k pi/2), in [-pi/4, pi/4)."""
    return wrap_angle(4.0 * (np.asarray(yaw, float) - room_yaw)) / 4.0


def snap_to_axes(yaw: np.ndarray, room_yaw: float, tol: float) -> np.ndarray:
    """Yaws (N,) within ``tol`` radians of a room axis (room_yaw + k pi/2) set exactly to it."""
    d = axis_offset(yaw, room_yaw)
    return np.where(np.abs(d) < tol, yaw - d, yaw)


def yaw_bins(yaw: np.ndarray, room_yaw: float, n_between: int) -> np.ndarray:
    """Index (N,) of the nearest coarse yaw direction (``axis_yaws``) of each yaw."""
    k = 4 * (n_between + 1)
    return np.round(wrap_angle(np.asarray(yaw) - room_yaw) / (2 * np.pi / k)).astype(np.int64) % k


def wall_yaws(walls: list, room_yaw: float, min_off: float, max_walls: int) -> np.ndarray:
    """(M,) inward-normal yaws (radians) of up to ``max_walls`` walls (largest first) whose direction
    is more than ``min_off`` radians off the room axes (modulo pi/2) and off each other's."""
    out: list = []
    for w in sorted(walls, key=lambda w: -w.n_inliers):
        if len(out) >= max_walls:
            break
        if abs(float(axis_offset(w.yaw, room_yaw))) > min_off and all(abs(wrap_angle(w.yaw - y)) > min_off for y in out):
            out.append(float(wrap_angle(w.yaw)))
    return np.array(out, dtype=np.float64)


def direction_bins(yaw: np.ndarray, room_yaw: float, n_between: int, extra: np.ndarray | None = None) -> np.ndarray:
    """Index (N,) of the nearest coarse direction of each yaw: the ``axis_yaws`` (0 .. K-1) and the
    ``extra`` directions (K, K+1, ...). Without extras, ``yaw_bins``."""
    if extra is None or not len(extra):
        return yaw_bins(yaw, room_yaw, n_between)
    dirs = np.concatenate([axis_yaws(room_yaw, n_between), np.asarray(extra, np.float64)])
    return np.abs(wrap_angle(np.asarray(yaw)[:, None] - dirs[None, :])).argmin(1).astype(np.int64)


def top_distinct(order: np.ndarray, t: np.ndarray, yaw: np.ndarray, k: int, min_dist: float, min_yaw: float) -> list:
    """Greedy non-maximum suppression: up to k indices from ``order`` (best first) whose poses differ
    from every kept one by >= min_dist metres in xy or >= min_yaw radians in yaw."""
    keep: list = []
    kt = np.zeros((0, 2))
    ky = np.zeros(0)
    for i in order:
        if len(keep):
            near = np.hypot(*(kt - t[i, :2]).T) < min_dist
            if np.any(near & (np.abs(wrap_angle(ky - yaw[i])) < min_yaw)):
                continue
        keep.append(int(i))
        kt = np.vstack([kt, t[i, :2]])
        ky = np.append(ky, yaw[i])
        if len(keep) >= k:
            break
    return keep


def dedupe(order: np.ndarray, t: np.ndarray, yaw: np.ndarray, k: int, cell: float, yaw_cell: float) -> np.ndarray:
    """Up to k indices from ``order`` (best first), at most one per (cell x cell m, yaw_cell rad) bin:
    a vectorised, grid-based version of ``top_distinct`` for large candidate sets."""
    key = np.stack([np.floor(t[order, 0] / cell), np.floor(t[order, 1] / cell),
                    np.floor(wrap_angle(yaw[order]) / yaw_cell)], 1).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return order[np.sort(first)[:k]]
