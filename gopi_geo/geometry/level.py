"""Refining the reported gravity: the up direction that makes the scene's horizontal surfaces
(floor, table and bed tops, ceiling) flattest, and the rotation about the camera centre that makes
it +z. World z up, metres, radians.

The score of a direction u is the sum of squared counts of the points' heights u . p in bins: it
peaks when every horizontal surface falls into few bins, while walls spread over all heights
whatever u (an exhaustive search over a small grid of directions, then a finer one).
"""
from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..config import LevelConfig
from ..transforms import axis_rotation


def direction_grid(max_deg: float, step_deg: float, center=(0.0, 0.0, 1.0)) -> np.ndarray:
    """(K, 3) unit directions within ``max_deg`` of ``center`` (3,): the centre and rings
    ``step_deg`` apart, each ring sampled about every ``step_deg``."""
    out = [np.array([0.0, 0.0, 1.0])]
    for a in np.arange(step_deg, max_deg + 1e-9, step_deg):
        n = max(6, int(round(2 * np.pi * a / step_deg)))
        phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
        t = np.radians(a)
        out.append(np.stack([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), np.full(n, np.cos(t))], 1))
    D = np.vstack(out)
    return D @ rotation_to_z(np.asarray(center, dtype=np.float64))  # rotate z onto centre (R^T v, row-wise)


def flatness(points: np.ndarray, directions: np.ndarray, bin_size: float) -> np.ndarray:
    """(K,) sum of squared height-bin counts of points (N, 3) along each direction (K, 3)."""
    h = points.astype(np.float32) @ directions.T.astype(np.float32)
    b = ((h - h.min(0)) * np.float32(1.0 / bin_size)).astype(np.int64)  # >= 0: truncation is floor
    nb = int(b.max()) + 1
    counts = np.bincount((b + np.arange(len(directions)) * nb).ravel(), minlength=len(directions) * nb)
    return (counts.reshape(len(directions), nb).astype(np.float64) ** 2).sum(1)


def estimate_up(points: np.ndarray, rng: np.random.Generator, config: LevelConfig = LevelConfig()):
    """Up direction (3,) unit that makes the (N, 3) points' horizontal surfaces flattest, within
    ``search_deg`` of +z (the reported up), ``n_points`` of them used; and its gain: how much flatter
    the heights are along it than along +z (relative, >= 0)."""
    P = np.asarray(points, dtype=np.float64)
    if len(P) > config.n_points:
        P = P[rng.choice(len(P), config.n_points, replace=False)]
    P = P - P.mean(0)
    D = direction_grid(config.search_deg, config.coarse_step_deg)
    best = D[int(np.argmax(flatness(P, D, config.coarse_bin)))]
    D = direction_grid(config.coarse_step_deg, config.fine_step_deg, best)
    D = np.vstack([D, [0.0, 0.0, 1.0]])
    F = flatness(P, D, config.fine_bin)
    k = int(np.argmax(F))
    return D[k], float(F[k] / max(F[-1], 1.0) - 1.0)


def levelling(points: np.ndarray, rng: np.random.Generator, config: LevelConfig = LevelConfig()):
    """Whether and how to level a scene of (N, 3) points: (R (3, 3) rotation to apply about the camera
    centre, its angle in degrees, a note for ``fallbacks`` or None). The reported gravity is kept
    (identity, 0) unless the scene is ``min_gain`` flatter along an up ``min_correction_deg`` to
    ``max_correction_deg`` off; an estimate beyond that is noted and not applied."""
    up, gain = estimate_up(points, rng, config)
    angle = float(np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0))))
    if gain < config.min_gain or angle < config.min_correction_deg:
        return np.eye(3), 0.0, None  # the reported gravity explains the scene about as well
    if angle > config.max_correction_deg:
        return np.eye(3), 0.0, f"gravity:kept_reported (the scene says {angle:.1f} deg off)"
    return rotation_to_z(up), angle, f"gravity:levelled_{angle:.1f}deg"


def rotation_to_z(up: np.ndarray) -> np.ndarray:
    """(3, 3) rotation taking the unit vector ``up`` (3,) to +z by the shortest arc."""
    u = np.asarray(up, dtype=np.float64)
    axis = np.cross(u, [0.0, 0.0, 1.0])
    s, c = np.linalg.norm(axis), float(u[2])
    if s < 1e-12:
        return np.eye(3)
    return axis_rotation(axis / s, s, c)


def level_camera(camera: Camera, R: np.ndarray) -> Camera:
    """The camera in the levelled world: the world rotated by ``R`` (3, 3) about the camera centre."""
    T = np.eye(4)
    T[:3, :3] = R @ camera.R_world_from_camera
    T[:3, 3] = camera.center
    return Camera(camera.K, T, camera.width, camera.height)


def unlevel_poses(t: np.ndarray, yaw: np.ndarray, R: np.ndarray, center: np.ndarray):
    """Poses t (N, 3), yaw (N,) found in the levelled world back in the reported one: positions
    rotated by R^T about the camera ``center`` (3,), yaws of the rotated front direction."""
    t = np.asarray(t, dtype=np.float64)
    back = (t - center) @ R + center  # R^T (t - c) + c, row-wise
    front = np.stack([np.cos(yaw), np.sin(yaw), np.zeros(len(yaw))], 1) @ R
    return back, np.arctan2(front[:, 1], front[:, 0])
