"""Rigid motions about the vertical: angle wrapping, rotations about +z and the yaw rotation of
xy coordinates (the one place it is written). Radians; world z up."""
from __future__ import annotations

import numpy as np


def wrap_angle(a):
    """Wrap angle(s) in radians to [-pi, pi). Accepts a float or an array of any shape."""
    out = (np.asarray(a, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi
    return float(out) if np.ndim(out) == 0 else out


def rot_z(yaw) -> np.ndarray:
    """Rotation(s) about +z. yaw: float or (N,) radians -> (3, 3) or (N, 3, 3)."""
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    z, o = np.zeros_like(c), np.ones_like(c)
    R = np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)
    return R


def rotate_xy(x, y, c, s):
    """(x, y) rotated about +z by the yaw whose cosine and sine are ``c`` and ``s`` (any broadcastable
    arrays, any float dtype): returns (c x - s y, s x + c y). Pass ``-s`` for the inverse rotation."""
    return c * x - s * y, s * x + c * y


def pose_points(points: np.ndarray, t: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Object-frame points (P, 3) posed by t (N, 3) metres, yaw (N,) radians -> world points (N, P, 3)."""
    P = np.asarray(points, dtype=np.float64)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    out = np.empty((len(t), len(P), 3))
    x, y = rotate_xy(P[:, 0], P[:, 1], c, s)
    out[..., 0] = x + t[:, 0:1]
    out[..., 1] = y + t[:, 1:2]
    out[..., 2] = P[:, 2] + t[:, 2:3]
    return out


def axis_rotation(axis: np.ndarray, sin_a: float, cos_a: float) -> np.ndarray:
    """(3, 3) rotation about the unit ``axis`` (3,) by the angle with sine ``sin_a`` and cosine ``cos_a``
    (Rodrigues' formula)."""
    k = np.asarray(axis, dtype=np.float64)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + sin_a * K + (1 - cos_a) * (K @ K)
