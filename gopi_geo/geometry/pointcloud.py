"""Scene points from a depth map: vectorised back-projection and image-space normals.

Frames: world z up, metres; OpenCV camera; depth in metres along camera z, 0 = invalid.
"""
from __future__ import annotations

import numpy as np

from ..errors import GopiInputError
from ..types import Camera


def _check_depth(depth, camera: Camera) -> np.ndarray:
    D = np.asarray(depth)
    if D.shape != (camera.height, camera.width):
        raise GopiInputError("depth", f"shape {D.shape} does not match camera {camera.height}x{camera.width}")
    return D


def backproject_pixels(depth: np.ndarray, camera: Camera, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """World points (N, 3) of the pixels (rows (N,), cols (N,)) of ``depth`` (H, W) metres.

    No validity test: a pixel of depth 0 maps to the camera centre.
    """
    D = _check_depth(depth, camera)
    z = D[rows, cols].astype(np.float64)
    x = (cols - camera.cx) * (z / camera.fx)
    y = (rows - camera.cy) * (z / camera.fy)
    R, t = camera.R_world_from_camera, camera.T_world_from_camera[:3, 3]
    return np.stack([R[d, 0] * x + R[d, 1] * y + R[d, 2] * z + t[d] for d in range(3)], 1)


def backproject_valid(depth: np.ndarray, camera: Camera, valid: np.ndarray | None = None):
    """Back-project every pixel with finite depth > 0 (and ``valid`` (H, W) bool, if given).

    Returns (points (N, 3) world metres, rows (N,) int64, cols (N,) int64), in row-major pixel order.
    """
    D = _check_depth(depth, camera)
    ok = D > 0  # False for NaN
    ok &= D < np.inf
    if valid is not None:
        ok &= np.asarray(valid, bool)
    idx = np.flatnonzero(ok)
    rows = idx // camera.width
    cols = idx - rows * camera.width
    return backproject_pixels(D, camera, rows, cols), rows, cols


def pixel_normals(depth: np.ndarray, camera: Camera, rows: np.ndarray, cols: np.ndarray, step: int,
                  max_jump: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit world normals (N, 3) at pixels (rows, cols) from central differences of the back-projected
    depth ``step`` pixels away (larger steps average out depth noise), oriented toward the camera.

    Returns (normals (N, 3), ok (N,) bool); ``ok`` is False where a neighbour is invalid, off-image or
    more than ``max_jump`` (relative depth) away (a depth edge), and the normal there is 0.
    """
    D = _check_depth(depth, camera)
    H, W = D.shape
    rows = np.asarray(rows, np.int64)
    cols = np.asarray(cols, np.int64)
    c0, c1 = np.clip(cols - step, 0, W - 1), np.clip(cols + step, 0, W - 1)
    r0, r1 = np.clip(rows - step, 0, H - 1), np.clip(rows + step, 0, H - 1)
    z = D[rows, cols].astype(np.float64)
    zs = [D[rows, c0], D[rows, c1], D[r0, cols], D[r1, cols]]
    ok = (z > 0) & (c0 == cols - step) & (c1 == cols + step) & (r0 == rows - step) & (r1 == rows + step)
    for zn in zs:
        ok &= (zn > 0) & (np.abs(zn - z) <= max_jump * z)
    pa = backproject_pixels(D, camera, rows, c0)
    pb = backproject_pixels(D, camera, rows, c1)
    pc = backproject_pixels(D, camera, r0, cols)
    pd = backproject_pixels(D, camera, r1, cols)
    n = np.cross(pb - pa, pd - pc)
    norm = np.linalg.norm(n, axis=1)
    ok &= norm > 0
    n = np.where(ok[:, None], n / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
    p = backproject_pixels(D, camera, rows, cols)
    flip = np.einsum("ij,ij->i", n, camera.center - p) < 0
    n[flip] *= -1.0
    return n, ok
