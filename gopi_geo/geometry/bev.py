"""The bird's-eye (BEV) map of what is observed, and the queries the placer asks of it: labels
along a candidate's front, and the bearing of the nearest furniture seen.

World z up, metres, radians. Cells are labelled UNKNOWN, FREE (floor seen, nothing on it),
OCCUPIED (furniture: non-structure points between floor and ceiling), WALL, OUTSIDE (behind a wall).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .walls import Wall, wall_penetration

UNKNOWN, FREE, OCCUPIED, WALL, OUTSIDE = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class BEVMap:
    """Bird's-eye map of what is observed, on a grid of ``cell`` metres with cell (i, j) centred at
    ``origin + (i + 0.5, j + 0.5) * cell`` (i along world x, j along y).

    label (nx, ny) uint8: UNKNOWN 0, FREE 1 (the floor is seen there and nothing stands on it),
    OCCUPIED 2 (non-structure points between floor and ceiling), WALL 3 (wall inliers), OUTSIDE 4
    (behind a wall). penetration (nx, ny) float32: depth behind the walls at the cell centre
    (``wall_penetration``).
    """

    origin: np.ndarray
    cell: float
    label: np.ndarray
    penetration: np.ndarray

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(..., 2) world xy -> (i, j, inside-grid bool), each (...,)."""
        ij = np.floor((np.asarray(xy, dtype=np.float64) - self.origin) / self.cell).astype(np.int64)
        i, j = ij[..., 0], ij[..., 1]
        ok = (i >= 0) & (j >= 0) & (i < self.label.shape[0]) & (j < self.label.shape[1])
        return np.where(ok, i, 0), np.where(ok, j, 0), ok


def bev_map(points: np.ndarray, floor_mask: np.ndarray, wall_mask: np.ndarray, obstacle_mask: np.ndarray,
            walls: list[Wall], cell: float, margin: float, extent_margin: float) -> BEVMap:
    """BEV map of (N, 3) world points with per-point masks (N,) bool: floor inliers, wall inliers and
    obstacles (non-structure points between floor and ceiling). Later labels win: FREE < OCCUPIED <
    WALL; cells behind a wall by more than one cell are OUTSIDE. ``cell`` and ``margin`` (around the
    points) metres; walls act ``extent_margin`` beyond their observed ends."""
    P = np.asarray(points, dtype=np.float64)
    x, y = P[:, 0], P[:, 1]
    lo = np.array([x.min(), y.min()]) - margin
    hi = np.array([x.max(), y.max()]) + margin
    shape = tuple(np.ceil((hi - lo) / cell).astype(int))
    label = np.zeros(shape, np.uint8)
    flat = (np.floor((x - lo[0]) * (1.0 / cell)).astype(np.int64) * shape[1]
            + np.floor((y - lo[1]) * (1.0 / cell)).astype(np.int64))
    lab_flat = label.reshape(-1)
    for m, lab in ((floor_mask, FREE), (obstacle_mask, OCCUPIED), (wall_mask, WALL)):
        lab_flat[flat[m]] = lab
    gi, gj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    centres = lo + (np.stack([gi, gj], -1) + 0.5) * cell
    pen = wall_penetration(walls, centres, extent_margin).astype(np.float32)
    label[(pen > cell) & (label != WALL)] = OUTSIDE
    return BEVMap(lo, float(cell), label, pen)


def labels_along_front(bev: BEVMap, t: np.ndarray, yaw: np.ndarray, distances) -> np.ndarray:
    """BEV labels (N, K) at signed ``distances`` (K,) metres from each footprint centre t (N, 3)
    along its front direction (negative = behind); UNKNOWN off the map."""
    xy = np.asarray(t)[:, :2]
    front = np.stack([np.cos(yaw), np.sin(yaw)], -1)
    i, j, ok = bev.cell_of(xy[:, None, :] + np.asarray(distances)[None, :, None] * front[:, None, :])
    return np.where(ok, bev.label[i, j], UNKNOWN)


def furniture_bearing(bev: BEVMap, t: np.ndarray, k: int, max_dist: float, min_dist: float):
    """Direction to the nearest furniture seen around each footprint centre t (N, 3): the world yaw
    (N,) of the mean unit vector to the ``k`` nearest OCCUPIED BEV cells between ``min_dist`` and
    ``max_dist`` metres, and found (N,) bool (False where no such cell: yaw 0). A seat at a round or
    rectangular table faces along this bearing."""
    xy = np.asarray(t, np.float64)[:, :2]
    occ = np.argwhere(bev.label == OCCUPIED)
    yaw, found = np.zeros(len(xy)), np.zeros(len(xy), bool)
    if len(occ) == 0 or len(xy) == 0:
        return yaw, found
    from scipy.spatial import cKDTree

    C = bev.origin + (occ + 0.5) * bev.cell
    # cells nearer than min_dist (at most ~30 of them at 5 cm) are skipped, so ask for more than k
    q = min(k + int(np.ceil(np.pi * (min_dist / bev.cell + 1) ** 2)), len(C))
    r, idx = cKDTree(C).query(xy, k=q, distance_upper_bound=max_dist)
    r, idx = r.reshape(len(xy), q), idx.reshape(len(xy), q)
    ok = np.isfinite(r) & (r >= min_dist)
    ok &= np.cumsum(ok, 1) <= k
    u = (C[np.where(ok, idx, 0)] - xy[:, None, :]) / np.where(ok, r, 1.0)[..., None]
    v = (u * ok[..., None]).sum(1)
    found = ok.any(1) & (np.hypot(v[:, 0], v[:, 1]) > 1e-9)
    yaw = np.where(found, np.arctan2(v[:, 1], v[:, 0]), 0.0)
    return yaw, found
