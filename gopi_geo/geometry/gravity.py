"""Gravity from the depth alone: the up direction and the camera height of one RGB-D frame with no
pose (``gopi-geo import`` without --extrinsics / --pose).

Assumption: the camera is roughly upright, world up within ``max_tilt_deg`` (60) of the image's up
direction (camera -y), i.e. pitch and roll within about +-60 degrees. Then walls (normals
perpendicular to up) and ceilings (normals facing down toward the camera) are outside the cone, and
the largest plane of up-facing points below the camera is a floor or a furniture top: both give the
up direction. Along that up, the floor is the LOWEST horizontal plane (1-D height consensus, as in
``planes.fit_support_planes``), and the camera height is its distance to it.

Frames: OpenCV camera (x right, y down, z forward), metres; the returned world has z up, the camera
at (0, 0, height), world x = the camera's x made horizontal, world y = its forward made horizontal.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..camera import UPRIGHT_FROM_OPENCV, Camera, check_intrinsics
from ..config import GravityConfig, SupportConfig
from ..errors import GopiInputError
from .planes import fit_plane_lsq, fit_support_planes, ransac_plane
from .pointcloud import backproject_valid, pixel_normals

FLOOR_SOURCES = {"ransac": "lowest_plane", "floor_strip": "floor_strip", "lowest_points": "lowest_points"}  # names in import.json
IMAGE_UP = np.array([0.0, -1.0, 0.0])  # the image's up direction in camera coordinates (OpenCV y down)


@dataclass(frozen=True, eq=False)
class GravityEstimate:
    """T_world_from_camera (4, 4) with world z up; up_camera (3,) unit world up in camera coordinates;
    camera_height: metres above the floor; provenance: the method and what it assumed (JSON-ready)."""

    T_world_from_camera: np.ndarray
    up_camera: np.ndarray
    camera_height: float
    provenance: dict


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle in degrees between two (3,) vectors."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def pose_from_up(up_camera: np.ndarray, camera_height: float) -> np.ndarray:
    """T_world_from_camera (4, 4) for a camera whose world up is ``up_camera`` (3,) in camera
    coordinates: world z = up, world x = camera x made horizontal, y = z x x; camera at (0, 0, height)."""
    z = np.asarray(up_camera, float) / np.linalg.norm(up_camera)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:
        raise GopiInputError("up", "the up direction is the camera's x axis (camera rolled 90 degrees)")
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z])  # rows: world axes in camera coordinates
    T[:3, 3] = [0.0, 0.0, float(camera_height)]
    return T


def _up_plane(P: np.ndarray, rng, cfg: GravityConfig):
    """Up (3,) from the largest plane of up-facing camera points P (N, 3), oriented toward the camera."""
    plane, inl = ransac_plane(P @ UPRIGHT_FROM_OPENCV.T, rng, threshold=cfg.threshold, n_hyp=cfg.n_hyp,
                              n_score=cfg.n_score, kind="horizontal", max_tilt_deg=cfg.max_tilt_deg)
    if plane is None or inl.sum() < cfg.min_plane_points:
        return None, 0
    n = UPRIGHT_FROM_OPENCV.T @ plane[:3]
    if plane[3] < 0:  # the camera (origin) on the normal's side
        n = -n
    if angle_deg(n, IMAGE_UP) > cfg.max_tilt_deg:
        return None, 0
    return n / np.linalg.norm(n), int(inl.sum())


def _floor(h: np.ndarray, cfg: SupportConfig) -> tuple[float | None, str, int]:
    """Floor height (camera at 0) among point heights h (N,) along up: ``fit_support_planes``' floor
    (the lowest plane below the camera), None when nothing below it is seen."""
    sp = fit_support_planes(np.c_[np.zeros((len(h), 2)), h], np.zeros(3), cfg)
    if sp.floor_source == "camera_height":
        return None, "default_camera_height", 0
    return float(-sp.floor[3] / sp.floor[2]), FLOOR_SOURCES[sp.floor_source], sp.floor_inliers


def estimate_gravity(depth: np.ndarray, K: np.ndarray, config: GravityConfig = GravityConfig(),
                     seed: int = 0) -> GravityEstimate:
    """Up direction and camera height of a frame from its depth (H, W) metres (0 = invalid) and K (3, 3).

    Method (``provenance["method"]``): "ransac_plane" (largest up-facing plane), else "normal_cluster"
    (mean of the up-facing pixel normals), else "assumed_upright" (up = image up). The floor is the
    lowest horizontal plane along up ("lowest_plane"), else a low percentile of the heights below the
    camera ("lowest_points"), else ``support.default_camera_height`` ("default_camera_height").
    """
    cfg = config
    K = check_intrinsics(K)
    D = np.asarray(depth, dtype=np.float64)
    if D.ndim != 2:
        raise GopiInputError("depth", f"expected an HxW array, got shape {D.shape}")
    D = np.where(np.isfinite(D) & (D > 0), D, 0.0)
    H, W = D.shape
    cam = Camera(K, np.eye(4), W, H)
    rng = np.random.default_rng(seed)
    P, rows, cols = backproject_valid(D, cam)
    if len(P) > cfg.n_points:
        keep = np.sort(rng.choice(len(P), cfg.n_points, replace=False))
        P, rows, cols = P[keep], rows[keep], cols[keep]
    step = max(1, round(min(cam.fx, cam.fy) * float(np.tan(np.radians(cfg.normal_step_deg)))))
    N, ok = pixel_normals(D, cam, rows, cols, step, cfg.max_jump)
    facing = ok & (N @ IMAGE_UP >= np.cos(np.radians(cfg.max_tilt_deg)))
    up, n_plane, method = None, 0, "assumed_upright"
    if facing.sum() >= cfg.min_plane_points:
        up, n_plane = _up_plane(P[facing], rng, cfg)
        method = "ransac_plane"
        if up is None:
            m = N[facing].mean(0)
            up, method = m / np.linalg.norm(m), "normal_cluster"
    if up is None:
        up = IMAGE_UP.copy()
    floor_h, floor_src, n_floor = _floor(P @ up, cfg.support)
    refined = False
    if floor_h is not None and floor_src == "lowest_plane":
        on = facing & (np.abs(P @ up - floor_h) <= cfg.support.threshold)
        if on.sum() >= cfg.min_plane_points:
            n = fit_plane_lsq(P[on])[:3]
            n = n if n @ up > 0 else -n
            if angle_deg(n, up) <= cfg.refine_agree_deg:
                up, refined = n / np.linalg.norm(n), True
                floor_h, floor_src, n_floor = _floor(P @ up, cfg.support)
    height = cfg.support.default_camera_height if floor_h is None else -floor_h
    T = pose_from_up(up, height)
    prov = {
        "source": "scene_gravity", "method": method, "floor_source": floor_src,
        "assumption": f"camera roughly upright: world up within {cfg.max_tilt_deg:g} deg of the image's up; "
                      "the lowest horizontal plane below the camera is the floor",
        "up_camera": [round(float(v), 6) for v in up], "camera_height_m": round(float(height), 4),
        "forward_elevation_deg": round(float(np.degrees(np.arcsin(np.clip(up[2], -1, 1)))), 3),  # < 0: looking down
        "roll_deg": round(float(np.degrees(np.arcsin(np.clip(up[0], -1, 1)))), 3),  # > 0: image right side higher
        "plane_inliers": n_plane, "floor_inliers": n_floor, "refined_on_floor": refined,
        "points_analysed": len(P), "up_facing_points": int(facing.sum()), "normal_step_px": step,
    }
    return GravityEstimate(T, up, float(height), prov)
