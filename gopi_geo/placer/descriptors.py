"""The descriptors stage: what the ranking sees of each candidate (``records.Descriptors``), shared
by the ``geo`` heuristic and the learned scorer's features. Every function takes N candidate poses
(t (N, 3), yaw (N,)) and returns (N,) arrays. World z up, metres, radians."""
from __future__ import annotations

import numpy as np

from ..config import DescriptorConfig
from ..geometry.bev import FREE, OCCUPIED, OUTSIDE, UNKNOWN, WALL, BEVMap, furniture_bearing, labels_along_front
from ..geometry.collision import FurnitureGeometry
from ..geometry.scene import SceneGeometry
from .records import Candidates, Checks, Descriptors


def rect_edge_errors(rect: np.ndarray, ref: np.ndarray, scale: float) -> np.ndarray:
    """Signed edge offsets (N, 4) of rectangles (N, 4) from ref (4,), divided by ``scale`` pixels,
    as (left, top, right, bottom): positive = the rectangle sticks out of ref on that side."""
    r = np.asarray(rect, np.float64)
    d = np.stack([ref[0] - r[:, 0], ref[1] - r[:, 1], r[:, 2] - ref[2], r[:, 3] - ref[3]], 1)
    return d / max(scale, 1.0)


def wall_distances(walls: list, t: np.ndarray, yaw: np.ndarray, half_extent: np.ndarray, extent_margin: float,
                   max_dist: float, min_dist: float) -> np.ndarray:
    """Free distance (N, 4) from the object's faces to the nearest observed wall, along its back
    (-x), front (+x), left (+y) and right (-y) directions: the distance along the ray from the
    footprint centre to the wall, minus the half extent (2,) of the footprint in that direction;
    ``max_dist`` where no wall is hit, clipped to [min_dist, max_dist]."""
    c, s = np.cos(yaw), np.sin(yaw)
    dirs = np.stack([np.stack([-c, -s], -1), np.stack([c, s], -1), np.stack([-s, c], -1), np.stack([s, -c], -1)], 1)
    half = np.array([half_extent[0], half_extent[0], half_extent[1], half_extent[1]])
    out = np.full((len(t), 4), max_dist)
    xy = np.asarray(t)[:, :2]
    for w in walls:
        n = w.normal_xy
        d0 = w.distance_xy(xy)  # signed distance of the centre, > 0 in front of the wall
        denom = dirs @ n  # (N, 4): < 0 when moving toward the wall
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(denom < -1e-6, -d0[:, None] / denom, np.inf)
        fin = np.isfinite(lam)
        hit = xy[:, None, :] + np.where(fin, lam, 0.0)[..., None] * dirs
        ok = fin & (lam >= 0) & w.spans(w.along(hit), extent_margin)
        out = np.minimum(out, np.where(ok, lam - half, max_dist))
    return np.clip(out, min_dist, max_dist)


def bev_profile(bev: BEVMap, t: np.ndarray, yaw: np.ndarray, distances) -> dict:
    """Share of BEV labels sampled along the front direction at ``distances`` (metres) beyond the
    footprint centre: {"ahead_free", "ahead_blocked", "ahead_unknown"} (N,) each, plus
    "under_occupied" (N,), 1 when the footprint centre's cell is OCCUPIED, WALL or OUTSIDE."""
    lab = labels_along_front(bev, t, yaw, distances)
    lab0 = labels_along_front(bev, t, yaw, (0.0,))[:, 0]
    return {"ahead_free": (lab == FREE).mean(1), "ahead_blocked": np.isin(lab, (OCCUPIED, WALL, OUTSIDE)).mean(1),
            "ahead_unknown": (lab == UNKNOWN).mean(1), "under_occupied": np.isin(lab0, (OCCUPIED, WALL, OUTSIDE)) * 1.0}


def furniture_front_back(bev: BEVMap, t: np.ndarray, yaw: np.ndarray, distances) -> dict:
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


def faces_nearest_furniture(bev: BEVMap, t: np.ndarray, yaw: np.ndarray, config: DescriptorConfig) -> np.ndarray:
    """cos of the angle (N,) between each candidate's front and the bearing of the nearest furniture
    seen (``geometry.bev.furniture_bearing``); 0 where no furniture is within reach."""
    b, found = furniture_bearing(bev, t, config.bearing_k, config.bearing_max_dist, config.bearing_min_dist)
    return np.where(found, np.cos(np.asarray(yaw) - b), 0.0)


def compute(geom: SceneGeometry, furn: FurnitureGeometry, cands: Candidates, checks: Checks,
            config: DescriptorConfig = DescriptorConfig()) -> Descriptors:
    """Every descriptor (``records.Descriptors``) of the checked candidates."""
    t, yaw = cands.t, cands.yaw
    half = 0.5 * (furn.bounds[1, :2] - furn.bounds[0, :2])
    wd = wall_distances(geom.walls, t, yaw, half, geom.wall_extent_margin, config.max_wall_dist, config.min_wall_dist)
    fr = checks.frustum
    # M's rectangle in pixel indices (the frustum's corners are on the outer pixel edges)
    u0, v0, u1, v1 = geom.frustum.corners_uv[0].tolist() + geom.frustum.corners_uv[2].tolist()
    mrect = np.array([u0 + 0.5, v0 + 0.5, u1 - 0.5, v1 - 0.5])
    edges = rect_edge_errors(fr.rect, mrect, max(mrect[2] - mrect[0], mrect[3] - mrect[1]) + 1)
    return Descriptors(
        fit_iou=cands.fit_iou, mask_fit=cands.mask_fit, overflow=fr.value, coverage=fr.coverage, inside_frustum=fr.inside,
        edge_left=edges[:, 0], edge_top=edges[:, 1], edge_right=edges[:, 2], edge_bottom=edges[:, 3],
        wall_back=wd[:, 0], wall_front=wd[:, 1], wall_left=wd[:, 2], wall_right=wd[:, 3], wall_pen=checks.wall.value,
        axis_align=axis_alignment(yaw, geom.room_yaw), faces_camera=faces_camera(t, yaw, geom.camera.center),
        **bev_profile(geom.bev, t, yaw, config.ahead),
        hidden=checks.free_space.hidden, behind_structure=checks.free_space.behind_structure,
        collision=checks.collision.value, collides=checks.collision.collides * 1.0, n_failed=checks.n_failed,
        cam_dist=np.linalg.norm(t[:, :2] - geom.camera.center[:2], axis=1), support_gap=checks.support.value,
        **furniture_front_back(geom.bev, t, yaw, config.furniture_reach),
        faces_nearest_furniture=faces_nearest_furniture(geom.bev, t, yaw, config),
    )
