"""Walls, the dominant room axis and the bird's-eye (BEV) wall / free-space map.

World z up, metres, radians. A wall is a near-vertical plane whose normal points into the room
(toward the camera) and behind which (almost) nothing is observed; its extent along the wall is
kept so that a short wall does not cut the whole room. The room yaw is defined modulo pi/2 and
returned in [-pi/4, pi/4).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import WallConfig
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

    @property
    def normal_xy(self) -> np.ndarray:
        """(2,) unit inward normal in world xy."""
        return self.plane[:2] / np.linalg.norm(self.plane[:2])

    def distance_xy(self, xy: np.ndarray) -> np.ndarray:
        """Signed horizontal distance (...,) metres of world xy (..., 2) to the wall, > 0 in the room."""
        norm = np.linalg.norm(self.plane[:2])
        return xy @ (self.plane[:2] / norm) + self.plane[3] / norm

    def along(self, xy: np.ndarray) -> np.ndarray:
        """Position (...,) metres of world xy (..., 2) along the wall direction ``(-n_y, n_x)``."""
        n = self.normal_xy
        return xy @ np.array([-n[1], n[0]])

    def segment_xy(self) -> np.ndarray:
        """(2, 2) world xy end points of the wall's observed extent."""
        n = self.normal_xy
        base = -self.distance_xy(np.zeros(2)) * n  # the wall's point nearest to the origin
        u = np.array([-n[1], n[0]])
        return np.stack([base + self.extent[0] * u, base + self.extent[1] * u])

    def spans(self, along: np.ndarray, margin: float) -> np.ndarray:
        """(...,) bool: positions ``along`` within the observed extent widened by ``margin`` metres."""
        return (along >= self.extent[0] - margin) & (along <= self.extent[1] + margin)


def _behind_around(P: np.ndarray, plane: np.ndarray, camera: np.ndarray, depth: float, along: tuple,
                   z_range: np.ndarray, room_depth: float) -> np.ndarray:
    """(N,) bool: points ``depth`` metres or more behind a vertical ``plane`` (on the side away from
    the camera), except those more than ``room_depth`` behind it whose line of sight crosses the
    plane inside the box of its inliers (``along`` extent x ``z_range``): those are seen through an
    opening of a wall (a doorway into the next room). What is left is what a furniture face has: the
    wall above and beside it, or just behind it through its gaps (a bookshelf's back)."""
    d = plane_distance(plane, P)
    out = d < -depth
    if not out.any():
        return out
    dc = float(plane_distance(plane, camera))
    Pb = P[out]
    q = camera + (dc / (dc - d[out]))[:, None] * (Pb - camera)  # where the ray to the point crosses the plane
    s = q[:, :2] @ np.array([-plane[1], plane[0]])
    through = ((s >= along[0]) & (s <= along[1]) & (q[:, 2] >= z_range[0]) & (q[:, 2] <= z_range[1])
               & (d[out] < -room_depth))
    out[np.flatnonzero(out)[through]] = False
    return out


def detect_walls(points: np.ndarray, camera_center: np.ndarray, rng: np.random.Generator,
                 config: WallConfig = WallConfig()) -> list[Wall]:
    """Walls among (N, 3) non-floor, non-ceiling world points by sequential vertical-plane RANSAC.

    Each round fits the best vertical plane of the remaining points and removes the points within
    ``shell * threshold`` of it (its inliers and their noisy fringe). A plane is kept as a wall when
    it has at least ``max(min_inliers, min_inlier_frac * N)`` inliers, its inliers span at least
    ``min_span`` metres vertically, and at most ``max_behind_frac`` of all points lie behind it
    (further than 2 * threshold on the side away from the camera): the face of a cabinet has the
    wall behind it, so it is not a wall. A plane parallel (``parallel_deg``) to a kept wall and within
    ``parallel_dist`` of it is dropped as that wall's fringe.
    """
    cfg = config
    P = np.asarray(points, dtype=np.float64)
    c = np.asarray(camera_center, dtype=np.float64)
    need = max(cfg.min_inliers, int(cfg.min_inlier_frac * len(P)))
    walls: list[Wall] = []
    rest = P
    for _ in range(cfg.max_rounds):
        if len(rest) < need:
            break
        plane, inl = ransac_plane(rest, rng, threshold=cfg.threshold, n_hyp=cfg.n_hyp, kind="vertical",
                                  max_tilt_deg=cfg.max_tilt_deg, n_score=cfg.n_score)
        if plane is None or inl.sum() < need:
            break
        if plane_distance(plane, c) < 0:
            plane = -plane
        Q = rest[inl]
        # drop the noise shell around the plane too, so the next round does not refit it
        rest = rest[np.abs(plane_distance(plane, rest)) > cfg.shell * cfg.threshold]
        z_range = np.array([Q[:, 2].min(), Q[:, 2].max()])
        u = np.array([-plane[1], plane[0]])
        s = Q[:, :2] @ u
        behind = float(np.mean(_behind_around(P, plane, c, 2 * cfg.threshold, (s.min(), s.max()), z_range,
                                                 cfg.opening_depth)))
        if z_range[1] - z_range[0] < cfg.min_span or behind > cfg.max_behind_frac:
            continue
        if any(w.plane[:3] @ plane[:3] > np.cos(np.radians(cfg.parallel_deg))
               and abs(w.plane[3] - plane[3]) < cfg.parallel_dist for w in walls):
            continue  # a parallel copy of a wall already found (its noisy fringe)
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


def room_yaw(walls: list[Wall], normals: np.ndarray | None = None, config: WallConfig = WallConfig()
             ) -> tuple[float, str]:
    """Dominant room yaw modulo pi/2, in [-pi/4, pi/4), and its source.

    Hypotheses: every wall's normal direction, and the peak of a Manhattan vote (histogram of
    4 * azimuth, ``yaw_bins`` bins) of the point ``normals`` (M, 3) with |n_z| <= ``max_normal_z``. Each hypothesis scores the inliers
    of the walls agreeing with it within ``agree_deg`` (modulo 90 degrees) plus the agreeing point
    normals; the best is refined by the inlier-weighted circular mean of the agreeing wall normals
    (source "walls"), or when no wall agrees, of the agreeing point normals (source "normals").
    Without walls or usable normals the yaw is 0 (source "none").
    """
    tol = np.radians(config.agree_deg)
    w_ang = _axis_angle(np.array([w.yaw for w in walls])) if walls else np.zeros(0)
    w_wt = np.array([w.n_inliers for w in walls], dtype=np.float64)
    n_ang = np.zeros(0)
    if normals is not None and len(normals):
        N = np.asarray(normals, dtype=np.float64)
        N = N[(np.abs(N[:, 2]) <= config.max_normal_z) & (np.linalg.norm(N[:, :2], axis=1) > 0.5)]
        n_ang = _axis_angle(np.arctan2(N[:, 1], N[:, 0]))
    hyps = list(w_ang)
    if len(n_ang):
        hist, edges = np.histogram(n_ang, bins=config.yaw_bins, range=(-np.pi / 4, np.pi / 4))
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


def wall_penetration(walls: list[Wall], xy: np.ndarray, extent_margin: float) -> np.ndarray:
    """Depth (...,) metres by which world points ``xy`` (..., 2) lie behind the walls (0 in front).

    A wall counts only for points whose position along it is within its observed extent widened by
    ``extent_margin``; the depth is the largest over the walls.
    """
    xy = np.asarray(xy, dtype=np.float64)
    out = np.zeros(xy.shape[:-1])
    for w in walls:
        inside = w.spans(w.along(xy), extent_margin)
        out = np.maximum(out, np.where(inside, np.maximum(-w.distance_xy(xy), 0.0), 0.0))
    return out
