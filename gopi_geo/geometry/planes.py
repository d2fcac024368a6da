"""Plane fitting: least squares, constrained vectorised RANSAC, and the support planes (floor,
ceiling) of a scene.

A plane is a (4,) array (a, b, c, d) with unit normal (a, b, c) and ``n·x + d = 0`` (world metres).
Gravity is -z: horizontal planes have normals near ±z, vertical planes near-horizontal normals.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import SupportConfig
from ..errors import GopiInputError


def fit_plane_lsq(points: np.ndarray) -> np.ndarray:
    """Total-least-squares plane (4,) of (N >= 3, 3) points (SVD of the centred points)."""
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 3:
        raise GopiInputError("points", f"need at least 3 points of shape Nx3, got {P.shape}")
    c = P.mean(0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    n = vt[2]
    return np.r_[n, -n @ c]


def plane_distance(plane: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Signed distances (...,) of (..., 3) points to ``plane`` (4,), positive on the normal's side."""
    P = np.asarray(points, dtype=np.float64)
    return P @ plane[:3] + plane[3]


def plane_height_at(plane: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Height z (...,) of a non-vertical ``plane`` above the world points ``xy`` (..., 2)."""
    xy = np.asarray(xy, dtype=np.float64)
    a, b, c, d = plane
    return -(a * xy[..., 0] + b * xy[..., 1] + d) / c


def ransac_plane(points: np.ndarray, rng: np.random.Generator, *, threshold: float, n_hyp: int, n_score: int,
                 kind: str, max_tilt_deg: float, refine_points: np.ndarray | None = None):
    """Best plane of (N, 3) points by vectorised RANSAC (all hypotheses scored at once).

    kind: "horizontal" keeps hypotheses whose normal is within ``max_tilt_deg`` of ±z (3-point
    samples), "vertical" samples 2 points and fits the vertical plane through them (its refit must
    stay within ``max_tilt_deg`` of vertical), "any" no constraint. ``threshold`` metres, ``n_hyp``
    hypotheses. Hypotheses are scored on a random subset of ``n_score`` points; the winner is refined by
    least squares on its inliers among ``refine_points`` (default: ``points``) three times, the later
    fits within a robust band (3 MAD-sigmas, at least threshold / 10), and must still satisfy the
    constraint. Returns (plane (4,), inlier mask over ``refine_points``) or (None, None).
    """
    P = np.asarray(points, dtype=np.float64)
    if len(P) < 3:
        return None, None
    S = P[rng.choice(len(P), n_score, replace=False)] if len(P) > n_score else P
    cos_t = np.cos(np.radians(max_tilt_deg))
    if kind == "vertical":
        ij = rng.integers(0, len(P), (n_hyp, 2))
        d = P[ij[:, 1], :2] - P[ij[:, 0], :2]
        n = np.stack([-d[:, 1], d[:, 0], np.zeros(n_hyp)], 1)
    else:
        ij = rng.integers(0, len(P), (n_hyp, 3))
        n = np.cross(P[ij[:, 1]] - P[ij[:, 0]], P[ij[:, 2]] - P[ij[:, 0]])
    norm = np.linalg.norm(n, axis=1)
    good = norm > 1e-9
    n = n[good] / norm[good, None]
    p0 = P[ij[good, 0]]
    if kind == "horizontal":
        keep = np.abs(n[:, 2]) >= cos_t
        n, p0 = n[keep], p0[keep]
    if len(n) == 0:
        return None, None
    d0 = -np.einsum("ij,ij->i", n, p0)
    score = (np.abs(S @ n.T + d0) <= threshold).sum(0)
    best = int(np.argmax(score))
    plane = np.r_[n[best], d0[best]]
    Q = P if refine_points is None else np.asarray(refine_points, dtype=np.float64)
    inl = np.abs(plane_distance(plane, Q)) <= threshold
    band = threshold
    for _ in range(3):
        fit = np.abs(plane_distance(plane, Q)) <= band
        if fit.sum() < 3:
            return None, None
        plane = fit_plane_lsq(Q[fit])
        r = np.abs(plane_distance(plane, Q))
        inl = r <= threshold
        # robust band for the next refit: 3 sigma (MAD) of the inliers' residuals, within
        # [threshold / 10, threshold], so that points of a meeting plane (a wall's foot on the floor)
        # barely bias a clean fit
        band = float(np.clip(3.0 * 1.4826 * np.median(r[inl]), threshold / 10, threshold)) if inl.any() else threshold
    tilt_ok = {"horizontal": abs(plane[2]) >= cos_t, "vertical": abs(plane[2]) <= np.sin(np.radians(max_tilt_deg)),
               "any": True}[kind]
    if not tilt_ok:
        return None, None
    return plane, inl


@dataclass(frozen=True)
class SupportPlanes:
    """Floor and ceiling planes (4,) with normals pointing into the room (floor +z, ceiling -z).

    floor_source / ceiling_source say how each was found: "ransac" (fitted plane), or a fallback:
    floor "floor_strip" (the plane of the few points found well below every large plane: a strip
    of floor beside a bed that fills the view; seen, so trusted), "lowest_points" (a horizontal
    plane at a low percentile of the point heights below the camera: a guess), "camera_height" (camera z - default camera height: nothing
    seen below, or only a plane less than ``min_camera_height`` under the camera, a furniture top); ceiling "highest_points" (a high
    percentile of the heights above the camera, when above floor + min room height) or
    "floor_plus_default" (floor + default room height). floor_inliers / ceiling_inliers: counts of
    the fitted planes' inliers in the analysed subset (0 for fallbacks).
    """

    floor: np.ndarray
    ceiling: np.ndarray
    floor_source: str
    ceiling_source: str
    floor_inliers: int = 0
    ceiling_inliers: int = 0

    def floor_z(self, xy) -> np.ndarray:
        """Floor height (...,) at world xy (..., 2)."""
        return plane_height_at(self.floor, xy)

    def ceiling_z(self, xy) -> np.ndarray:
        """Ceiling height (...,) at world xy (..., 2)."""
        return plane_height_at(self.ceiling, xy)


def _horizontal(z: float, up: bool) -> np.ndarray:
    return np.array([0.0, 0.0, 1.0, -z]) if up else np.array([0.0, 0.0, -1.0, z])


def horizontal_planes(z: np.ndarray, threshold: float, need: int, bin_size: float, prominence: float
                      ) -> list[tuple[float, int]]:
    """Horizontal planes z = h among point heights ``z`` (N,): exhaustive 1-D consensus (every
    ``bin_size`` height is a hypothesis, scored by its inliers within ``threshold``), keeping the
    local maxima with at least ``need`` inliers and ``prominence`` times the inliers of the heights
    3 thresholds above and below, each refined to the median of its inliers.
    Returns [(h, n_inliers), ...] sorted by height."""
    z = np.sort(np.asarray(z, dtype=np.float64))
    if len(z) < need or len(z) == 0:
        return []
    hyp = np.arange(z[0], z[-1] + bin_size, bin_size)
    cnt = np.searchsorted(z, hyp + threshold, "right") - np.searchsorted(z, hyp - threshold, "left")
    w = int(round(2 * threshold / bin_size))  # one plane per 2-threshold band
    off = int(round(3 * threshold / bin_size))
    pad = np.r_[np.zeros(off, cnt.dtype), cnt, np.zeros(off, cnt.dtype)]
    # a plane is a peak of the height density, not a slice of a vertical surface (a wall seen
    # edge-on has as many points at every height): at least ``prominence`` times the density
    # 3 thresholds above and below
    around = np.maximum(pad[:len(cnt)], pad[2 * off:])
    out = []
    i = 0
    while i < len(hyp):
        c = cnt[i]
        if c >= need and c == cnt[max(i - w, 0):i + w + 1].max() and c >= prominence * around[i]:
            inl = z[(z >= hyp[i] - threshold) & (z <= hyp[i] + threshold)]
            out.append((float(np.median(inl)), int(len(inl))))
            i += w + 1
        else:
            i += 1
    return out


def fit_support_planes(points: np.ndarray, camera_center: np.ndarray,
                       config: SupportConfig = SupportConfig()) -> SupportPlanes:
    """Floor and ceiling of (N, 3) world points (a subset of the scene, a few thousand points is enough).

    Gravity is exactly -z (the case format), so floor and ceiling are exactly horizontal planes
    z = h: a 1-D consensus over heights (``horizontal_planes``), run separately below and above the
    camera centre (the height pre-filter: the ceiling is often the largest plane). Among the planes
    with at least ``max(min_inliers, min_inlier_frac * N)`` inliers, the floor is the LOWEST one
    below the camera: a bed or table top is a plane too, higher and often larger than the sliver of
    floor left visible around M. The ceiling is the highest plane above the camera at least
    ``min_room_height`` above the floor. Fallbacks are documented on ``SupportPlanes``. Exhaustive
    and deterministic (no random sampling).
    """
    cfg = config
    P = np.asarray(points, dtype=np.float64)
    cz = float(np.asarray(camera_center, float)[2])
    need = max(cfg.min_inliers, int(cfg.min_inlier_frac * len(P)))

    def planes_in(Q):
        return horizontal_planes(Q[:, 2], cfg.threshold, need, cfg.bin_size, cfg.prominence)

    below = P[P[:, 2] < cz - cfg.camera_band]
    above = P[P[:, 2] > cz + cfg.camera_band]
    floors, strip = planes_in(below), []
    if floors:
        h, fn = floors[0]  # the lowest: never a furniture top above a visible strip of floor
        low = below[below[:, 2] < h - cfg.below_gap]
        if len(low) >= max(cfg.min_points_below, cfg.below_share * len(below)):
            # points well below the lowest plane: a strip of floor too small to be a plane of its own
            # (a bed fills the view): the floor is down there (its own small plane, or their bottom)
            floors, below = [], low
            strip = horizontal_planes(low[:, 2], cfg.threshold, cfg.min_points_below, cfg.bin_size, cfg.prominence)
        elif cz - h < cfg.min_camera_height:
            floors, below = [], below[:0]  # a plane just under the camera is a furniture top; nothing lower is seen
    if floors:
        floor, f_src = _horizontal(h, True), "ransac"
    elif strip:
        floor, f_src, fn = _horizontal(strip[0][0], True), "floor_strip", strip[0][1]
    elif len(below) >= cfg.min_points_fallback:
        floor, f_src, fn = _horizontal(float(np.percentile(below[:, 2], cfg.lowest_percentile)), True), "lowest_points", 0
    else:
        floor, f_src, fn = _horizontal(cz - cfg.default_camera_height, True), "camera_height", 0
    floor_z0 = -floor[3] / floor[2]
    ceils = [c for c in planes_in(above) if c[0] - floor_z0 >= cfg.min_room_height]
    if ceils:
        h, cn = ceils[-1]  # the highest
        ceiling, c_src = _horizontal(h, False), "ransac"
    else:
        cn = 0
        enough = len(above) >= cfg.min_points_fallback
        hi = float(np.percentile(above[:, 2], cfg.highest_percentile)) if enough else -np.inf
        if hi - floor_z0 >= cfg.min_room_height:
            ceiling, c_src = _horizontal(hi, False), "highest_points"
        else:
            ceiling = _horizontal(max(floor_z0 + cfg.default_room_height, cz + cfg.min_ceiling_clearance), False)
            c_src = "floor_plus_default"
    return SupportPlanes(floor, ceiling, f_src, c_src, fn, cn)
