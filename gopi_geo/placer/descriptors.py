"""Per-candidate geometric descriptors, shared by the heuristic ranking (``geo``) and the learned
scorer's features. Every function takes N candidate poses (t (N, 3), yaw (N,)) and returns (N,)
arrays. World z up, metres, radians."""
from __future__ import annotations

import numpy as np

from ..geometry.projection import rect_area
from ..geometry.walls import FREE, OCCUPIED, OUTSIDE, UNKNOWN, WALL

MAX_WALL_DIST = 5.0


def rect_iou(rect: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """IoU (N,) of inclusive pixel rectangles (N, 4) with one rectangle ref (4,)."""
    r = np.asarray(rect, np.int64)
    iu0, iv0 = np.maximum(r[:, 0], ref[0]), np.maximum(r[:, 1], ref[1])
    iu1, iv1 = np.minimum(r[:, 2], ref[2]), np.minimum(r[:, 3], ref[3])
    inter = np.maximum(iu1 - iu0 + 1, 0) * np.maximum(iv1 - iv0 + 1, 0)
    union = rect_area(r) + rect_area(np.asarray(ref)[None])[0] - inter
    return np.where(union > 0, inter / np.maximum(union, 1), 0.0)


def rect_edge_errors(rect: np.ndarray, ref: np.ndarray, scale: float) -> np.ndarray:
    """Signed edge offsets (N, 4) of rectangles (N, 4) from ref (4,), divided by ``scale`` pixels,
    as (left, top, right, bottom): positive = the rectangle sticks out of ref on that side."""
    r = np.asarray(rect, np.float64)
    d = np.stack([ref[0] - r[:, 0], ref[1] - r[:, 1], r[:, 2] - ref[2], r[:, 3] - ref[3]], 1)
    return d / max(scale, 1.0)


def wall_distances(walls: list, t: np.ndarray, yaw: np.ndarray, half_extent: np.ndarray) -> np.ndarray:
    """Free distance (N, 4) from the object's faces to the nearest observed wall, along its back
    (-x), front (+x), left (+y) and right (-y) directions: the distance along the ray from the
    footprint centre to the wall, minus the half extent (2,) of the footprint in that direction.
    ``MAX_WALL_DIST`` where no wall is hit."""
    c, s = np.cos(yaw), np.sin(yaw)
    dirs = np.stack([np.stack([-c, -s], -1), np.stack([c, s], -1), np.stack([-s, c], -1), np.stack([s, -c], -1)], 1)
    half = np.array([half_extent[0], half_extent[0], half_extent[1], half_extent[1]])
    out = np.full((len(t), 4), MAX_WALL_DIST)
    xy = np.asarray(t)[:, :2]
    for w in walls:
        n = w.plane[:2] / np.linalg.norm(w.plane[:2])
        off = w.plane[3] / np.linalg.norm(w.plane[:2])
        d0 = xy @ n + off  # signed distance of the centre, > 0 in front of the wall
        denom = dirs @ n  # (N, 4): < 0 when moving toward the wall
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(denom < -1e-6, -d0[:, None] / denom, np.inf)
        fin = np.isfinite(lam)
        hit = xy[:, None, :] + np.where(fin, lam, 0.0)[..., None] * dirs
        along = hit @ np.array([-n[1], n[0]])
        ok = fin & (lam >= 0) & (along >= w.extent[0] - 0.3) & (along <= w.extent[1] + 0.3)
        out = np.minimum(out, np.where(ok, lam - half, MAX_WALL_DIST))
    return np.clip(out, -1.0, MAX_WALL_DIST)


def labels_along_front(bev, t: np.ndarray, yaw: np.ndarray, distances) -> np.ndarray:
    """BEV labels (N, K) at signed ``distances`` (K,) metres from each footprint centre t (N, 3)
    along its front direction (negative = behind); UNKNOWN off the map."""
    xy = np.asarray(t)[:, :2]
    front = np.stack([np.cos(yaw), np.sin(yaw)], -1)
    i, j, ok = bev.cell_of(xy[:, None, :] + np.asarray(distances)[None, :, None] * front[:, None, :])
    return np.where(ok, bev.label[i, j], UNKNOWN)


def bev_profile(bev, t: np.ndarray, yaw: np.ndarray, distances=(0.3, 0.6, 1.0, 1.5)) -> dict:
    """Share of BEV labels sampled along the front direction at ``distances`` beyond the footprint
    centre: {"ahead_free", "ahead_blocked", "ahead_unknown"} (N,) each, plus "under_occupied" (N,),
    1 when the footprint centre's cell is OCCUPIED, WALL or OUTSIDE."""
    lab = labels_along_front(bev, t, yaw, distances)
    lab0 = labels_along_front(bev, t, yaw, (0.0,))[:, 0]
    return {"ahead_free": (lab == FREE).mean(1), "ahead_blocked": np.isin(lab, (OCCUPIED, WALL, OUTSIDE)).mean(1),
            "ahead_unknown": (lab == UNKNOWN).mean(1), "under_occupied": np.isin(lab0, (OCCUPIED, WALL, OUTSIDE)) * 1.0}


def furniture_front_back(bev, t: np.ndarray, yaw: np.ndarray, distances=(0.3, 0.45, 0.6, 0.8, 1.0)) -> dict:
    """Share of BEV cells holding furniture (OCCUPIED, not wall) at ``distances`` metres from the
    footprint centre straight ahead and straight behind: {"furniture_ahead", "furniture_behind"}
    (N,) each. A seat faces its table or desk: furniture ahead, not behind."""
    D = np.asarray(distances, dtype=np.float64)
    return {name: (labels_along_front(bev, t, yaw, sign * D) == OCCUPIED).mean(1)
            for name, sign in (("furniture_ahead", 1.0), ("furniture_behind", -1.0))}


def axis_alignment(yaw: np.ndarray, room_yaw: float) -> np.ndarray:
    """cos(4 (yaw - room_yaw)) (N,): 1 on a room axis, -1 on a diagonal."""
    return np.cos(4.0 * (np.asarray(yaw) - room_yaw))


def faces_camera(t: np.ndarray, yaw: np.ndarray, camera_center: np.ndarray) -> np.ndarray:
    """cos of the angle (N,) between the object's front and the direction from it to the camera (xy)."""
    v = np.asarray(camera_center)[:2] - np.asarray(t)[:, :2]
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)
    return v[:, 0] * np.cos(yaw) + v[:, 1] * np.sin(yaw)


def furniture_bearing(bev, t: np.ndarray, k: int = 8, max_dist: float = 1.2, min_dist: float = 0.15):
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


def faces_nearest_furniture(bev, t: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """cos of the angle (N,) between each candidate's front and ``furniture_bearing``; 0 where no
    furniture is seen within reach."""
    b, found = furniture_bearing(bev, t)
    return np.where(found, np.cos(np.asarray(yaw) - b), 0.0)
