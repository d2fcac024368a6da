"""Walls, the dominant room axis and the bird's-eye (BEV) wall / free-space map.

World z up, metres, radians. A wall is a near-vertical plane whose normal points into the room
(toward the camera) and behind which (almost) nothing is observed; its extent along the wall is
kept so that a short wall does not cut the whole room. The room yaw is defined modulo pi/2 and
returned in [-pi/4, pi/4).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .planes import plane_distance, ransac_plane


@dataclass(frozen=True)
class Wall:
    """plane (4,) with unit normal pointing into the room; extent (2,) min/max of the inliers along
    the wall direction ``(-n_y, n_x)`` (metres, world xy); z_range (2,) min/max inlier height;
    n_inliers: inliers in the analysed subset."""

    plane: np.ndarray
    extent: np.ndarray
    z_range: np.ndarray
    n_inliers: int

    @property
    def yaw(self) -> float:
        """Direction of the inward normal in the xy plane, radians."""
        return float(np.arctan2(self.plane[1], self.plane[0]))


def detect_walls(points: np.ndarray, camera_center: np.ndarray, rng: np.random.Generator, *,
                 threshold: float = 0.03, min_inliers: int = 100, min_inlier_frac: float = 0.02,
                 max_rounds: int = 8, max_behind_frac: float = 0.02, min_span: float = 0.8,
                 max_tilt_deg: float = 10.0, n_hyp: int = 128, shell: float = 2.0) -> list[Wall]:
    """Walls among (N, 3) non-floor, non-ceiling world points by sequential vertical-plane RANSAC.

    Each round fits the best vertical plane of the remaining points and removes the points within
    ``shell * threshold`` of it (its inliers and their noisy fringe). A plane
    is kept as a wall when it has at least ``max(min_inliers, min_inlier_frac * N)`` inliers, its
    inliers span at least ``min_span`` metres vertically, and at most ``max_behind_frac`` of all
    points lie behind it (further than 2 * threshold on the side away from the camera): the face of
    a cabinet has the wall behind it, so it is not a wall. A plane parallel (< 5 degrees) to a kept wall
    and within 0.15 m of it is dropped as that wall's fringe.
    """
    P = np.asarray(points, dtype=np.float64)
    c = np.asarray(camera_center, dtype=np.float64)
    need = max(min_inliers, int(min_inlier_frac * len(P)))
    walls: list[Wall] = []
    rest = P
    for _ in range(max_rounds):
        if len(rest) < need:
            break
        plane, inl = ransac_plane(rest, rng, threshold=threshold, n_hyp=n_hyp, kind="vertical",
                                  max_tilt_deg=max_tilt_deg, n_score=2000)
        if plane is None or inl.sum() < need:
            break
        if plane_distance(plane, c) < 0:
            plane = -plane
        Q = rest[inl]
        # drop the noise shell around the plane too, so the next round does not refit it
        rest = rest[np.abs(plane_distance(plane, rest)) > shell * threshold]
        z_range = np.array([Q[:, 2].min(), Q[:, 2].max()])
        behind = float(np.mean(plane_distance(plane, P) < -2 * threshold))
        if z_range[1] - z_range[0] < min_span or behind > max_behind_frac:
            continue
        if any(w.plane[:3] @ plane[:3] > np.cos(np.radians(5.0)) and abs(w.plane[3] - plane[3]) < 0.15
               for w in walls):
            continue  # a parallel copy of a wall already found (its noisy fringe)
        u = np.array([-plane[1], plane[0]])
        s = Q[:, :2] @ u
        walls.append(Wall(plane, np.array([s.min(), s.max()]), z_range, int(len(Q))))
    return walls


def _axis_angle(angles: np.ndarray) -> np.ndarray:
    """Angles (radians) -> the same directions modulo pi/2, in [-pi/4, pi/4)."""
    return (np.asarray(angles) + np.pi / 4) % (np.pi / 2) - np.pi / 4


def _circ_mean4(angles: np.ndarray, weights: np.ndarray) -> float:
    """Weighted mean of directions modulo pi/2 (the circular mean of 4 * angle, divided by 4)."""
    s = np.sum(weights * np.sin(4 * angles))
    c = np.sum(weights * np.cos(4 * angles))
    return float(_axis_angle(np.arctan2(s, c) / 4))


def room_yaw(walls: list[Wall], normals: np.ndarray | None = None, *, agree_deg: float = 3.0,
             max_normal_z: float = 0.3, bins: int = 180) -> tuple[float, str]:
    """Dominant room yaw modulo pi/2, in [-pi/4, pi/4), and its source.

    Hypotheses: every wall's normal direction, and the peak of a Manhattan vote (histogram of
    4 * azimuth) of the near-horizontal point ``normals`` (M, 3). Each hypothesis scores the inliers
    of the walls agreeing with it within ``agree_deg`` (modulo 90 degrees) plus the agreeing point
    normals; the best is refined by the inlier-weighted circular mean of the agreeing wall normals
    (source "walls"), or when no wall agrees, of the agreeing point normals (source "normals").
    Without walls or usable normals the yaw is 0 (source "none").
    """
    tol = np.radians(agree_deg)
    w_ang = _axis_angle(np.array([w.yaw for w in walls])) if walls else np.zeros(0)
    w_wt = np.array([w.n_inliers for w in walls], dtype=np.float64)
    n_ang = np.zeros(0)
    if normals is not None and len(normals):
        N = np.asarray(normals, dtype=np.float64)
        N = N[(np.abs(N[:, 2]) <= max_normal_z) & (np.linalg.norm(N[:, :2], axis=1) > 0.5)]
        n_ang = _axis_angle(np.arctan2(N[:, 1], N[:, 0]))
    hyps = list(w_ang)
    if len(n_ang):
        hist, edges = np.histogram(n_ang, bins=bins, range=(-np.pi / 4, np.pi / 4))
        hist = hist + np.roll(hist, 1) + np.roll(hist, -1)  # circular smoothing
        k = int(np.argmax(hist))
        hyps.append(0.5 * (edges[k] + edges[k + 1]))
    if not hyps:
        return 0.0, "none"

    def near(a, h):
        return np.abs(_axis_angle(a - h)) <= tol

    scores = [w_wt[near(w_ang, h)].sum() + near(n_ang, h).sum() for h in hyps]
    h = hyps[int(np.argmax(scores))]
    wm = near(w_ang, h)
    if wm.any():
        return _circ_mean4(w_ang[wm], w_wt[wm]), "walls"
    nm = near(n_ang, h)
    return _circ_mean4(n_ang[nm], np.ones(nm.sum())), "normals"


def wall_penetration(walls: list[Wall], xy: np.ndarray, extent_margin: float = 0.3) -> np.ndarray:
    """Depth (...,) metres by which world points ``xy`` (..., 2) lie behind the walls (0 in front).

    A wall counts only for points whose position along it is within its observed extent widened by
    ``extent_margin``; the depth is the largest over the walls.
    """
    xy = np.asarray(xy, dtype=np.float64)
    out = np.zeros(xy.shape[:-1])
    for w in walls:
        n = w.plane[:2] / np.linalg.norm(w.plane[:2])
        d = (xy @ w.plane[:2] + w.plane[3]) / np.linalg.norm(w.plane[:2])
        s = xy @ np.array([-n[1], n[0]])
        inside = (s >= w.extent[0] - extent_margin) & (s <= w.extent[1] + extent_margin)
        out = np.maximum(out, np.where(inside, np.maximum(-d, 0.0), 0.0))
    return out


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
            walls: list[Wall], cell: float = 0.05, margin: float = 0.5) -> BEVMap:
    """BEV map of (N, 3) world points with per-point masks (N,) bool: floor inliers, wall inliers and
    obstacles (non-structure points between floor and ceiling). Later labels win: FREE < OCCUPIED <
    WALL; cells behind a wall by more than one cell are OUTSIDE."""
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
    pen = wall_penetration(walls, centres).astype(np.float32)
    label[(pen > cell) & (label != WALL)] = OUTSIDE
    return BEVMap(lo, float(cell), label, pen)
