"""Candidate poses: translations inside the frustum's footprint on the support surface, yaws from
the room axes. World z up, metres, radians."""
from __future__ import annotations

import numpy as np

from ..geometry.frustum import Frustum

# the 12 edges of the frustum volume between z_near and z_far, as corner index pairs: near corners
# 0-3, far corners 4-7 (same order as Frustum.rays)
_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]


def frustum_corners(frustum: Frustum) -> np.ndarray:
    """(8, 3) world corners of the frustum volume: 4 at z_near then 4 at z_far."""
    return np.concatenate([frustum.corners(frustum.z_near), frustum.corners(frustum.z_far)])


def support_region(frustum: Frustum, z_lo: float, z_hi: float, buffer: float = 0.0):
    """The xy region (a shapely Polygon) where an object spanning heights [z_lo, z_hi] can meet the
    frustum volume: the convex hull of the volume's corners within the slab and of its edges'
    crossings of the slab's two planes, grown by ``buffer`` metres. Empty when they do not meet."""
    from shapely.geometry import MultiPoint, Polygon

    C = frustum_corners(frustum)
    pts = [C[(C[:, 2] >= z_lo) & (C[:, 2] <= z_hi)]]
    for a, b in _EDGES if np.isfinite(z_lo) and np.isfinite(z_hi) else ():
        za, zb = C[a, 2], C[b, 2]
        for h in (z_lo, z_hi):
            if (za - h) * (zb - h) < 0:
                s = (h - za) / (zb - za)
                pts.append((C[a] + s * (C[b] - C[a]))[None])
    P = np.concatenate(pts)
    if len(P) < 3:
        return Polygon()
    hull = MultiPoint([tuple(p) for p in P[:, :2]]).convex_hull
    if hull.geom_type != "Polygon":
        hull = hull.buffer(max(buffer, 1e-3))
    return hull.buffer(buffer) if buffer > 0 else hull


def grid_in_polygon(polygon, spacing: float, max_points: int, rng: np.random.Generator) -> np.ndarray:
    """(N, 2) points of a square grid of ``spacing`` metres inside ``polygon`` (the spacing grows until
    at most ``max_points`` remain), with a random sub-cell offset from ``rng``."""
    from shapely import contains_xy

    if polygon.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = polygon.bounds
    off = rng.uniform(0, 1, 2)
    for _ in range(12):
        xs = np.arange(x0 + off[0] * spacing, x1, spacing)
        ys = np.arange(y0 + off[1] * spacing, y1, spacing)
        gx, gy = np.meshgrid(xs, ys)
        P = np.stack([gx.ravel(), gy.ravel()], 1)
        P = P[contains_xy(polygon, P[:, 0], P[:, 1])]
        if len(P) <= max_points:
            break
        spacing *= np.sqrt(len(P) / max_points) * 1.05
    if len(P) == 0:  # thinner than the grid: its centroid
        c = polygon.representative_point()
        P = np.array([[c.x, c.y]])
    return P


def axis_yaws(room_yaw: float, n_between: int = 1) -> np.ndarray:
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
