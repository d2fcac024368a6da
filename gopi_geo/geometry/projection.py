"""Batched projection of posed point sets with the scene camera, z-buffered against the masked
scene depth: visibility, the visible part's bounding rectangle, its overflow outside M, the
coverage of M. General functions (points + camera + depth + mask in, numbers out), reused by the
frustum check and by the metrics.

Conventions: pixel (u, v) = (column, row), integer coordinates are pixel centres, a point falls in
pixel ``(round(u), round(v))``. Depth: metres along camera z, 0 = invalid (unknown). Rectangles are
(u0, v0, u1, v1) inclusive pixel indices; an empty rectangle is (-1, -1, -2, -2) (area 0).
"""
from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..errors import GopiInputError
from ..transforms import rot_z

EMPTY_RECT = (-1, -1, -2, -2)


def project_pixels(camera: Camera, points: np.ndarray):
    """Project world points (..., 3). Returns (pix (...,) int64 flat pixel index v * W + u, z (...,)
    metres along camera z, in_image (...,) bool: in front of the camera and inside the image);
    ``pix`` is 0 where not ``in_image``."""
    P = np.asarray(points, dtype=np.float64)
    if P.shape[-1] != 3:
        raise GopiInputError("points", f"expected shape (..., 3), got {P.shape}")
    R, t = camera.R_world_from_camera, camera.T_world_from_camera[:3, 3]
    Pc = (P - t) @ R
    z = Pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.rint(camera.fx * Pc[..., 0] / z + camera.cx)
        v = np.rint(camera.fy * Pc[..., 1] / z + camera.cy)
    ok = (z > 1e-6) & (u >= 0) & (u < camera.width) & (v >= 0) & (v < camera.height)
    pix = np.where(ok, v * camera.width + u, 0).astype(np.int64)
    return pix, z, ok


def project_posed(camera: Camera, points: np.ndarray, t: np.ndarray, yaw: np.ndarray):
    """``project_pixels`` of object-frame points (P, 3) posed by t (N, 3), yaw (N,) (float32, one
    batched 3x3 per pose, no (N, P, 3) world array). Returns pix, z, in_image, each (N, P)."""
    R, c = camera.R_world_from_camera, camera.T_world_from_camera[:3, 3]
    A = np.einsum("ji,njk->nik", R, rot_z(np.asarray(yaw, dtype=np.float64))).astype(np.float32)
    b = ((np.asarray(t, dtype=np.float64) - c) @ R).astype(np.float32)  # (N, 3) camera-frame offset
    P = np.asarray(points, dtype=np.float32)
    x, y, z = (A[:, k, 0:1] * P[:, 0] + A[:, k, 1:2] * P[:, 1] + A[:, k, 2:3] * P[:, 2] + b[:, k:k + 1]
               for k in range(3))
    return _pixels(camera, x, y, z)


def _pixels(camera: Camera, x, y, z):
    with np.errstate(divide="ignore", invalid="ignore"):
        iz = 1.0 / z
        u = np.rint(x * iz * np.float32(camera.fx) + np.float32(camera.cx))
        v = np.rint(y * iz * np.float32(camera.fy) + np.float32(camera.cy))
    ok = (z > 1e-6) & (u >= 0) & (u < camera.width) & (v >= 0) & (v < camera.height)
    with np.errstate(invalid="ignore"):  # NaN / inf coordinates cast to garbage, zeroed below (not ok)
        pix = (v.astype(np.int64) * camera.width + u.astype(np.int64)) if u.size else np.zeros(u.shape, np.int64)
    np.copyto(pix, 0, where=~ok)
    return pix, z, ok


def zbuffer_visibility(camera: Camera, points: np.ndarray, depth: np.ndarray, mask: np.ndarray | None,
                       eps: float):
    """Which world points (..., 3) are visible against the scene depth (H, W).

    A point is visible when it projects into the image in front of the camera and, at its pixel, the
    scene depth is unknown (0, or the pixel is in ``mask`` (H, W) bool) or not nearer than the point
    by more than ``eps`` metres. Self-occlusion among the points is not resolved (it does not change
    a bounding rectangle). Returns (visible (...,) bool, pix (...,) flat pixel index, in_image
    (...,) bool, z (...,) depth of the point).
    """
    D = np.asarray(depth)
    if D.shape != (camera.height, camera.width):
        raise GopiInputError("depth", f"shape {D.shape} does not match camera {camera.height}x{camera.width}")
    pix, z, ok = project_pixels(camera, points)
    return visibility_at(pix, z, ok, D, mask, eps), pix, ok, z


def visibility_at(pix: np.ndarray, z: np.ndarray, in_image: np.ndarray, depth: np.ndarray,
                  mask: np.ndarray | None, eps: float) -> np.ndarray:
    """The visibility test of ``zbuffer_visibility`` for already projected points (pix, z, in_image
    from ``project_pixels`` / ``project_posed``); depth (H, W), mask (H, W) bool or None."""
    d = np.asarray(depth).reshape(-1)[pix]
    unknown = ~(d > 0)
    if mask is not None:
        unknown |= np.asarray(mask, bool).reshape(-1)[pix]
    return in_image & (unknown | (z <= d + eps))


def visible_rect(pix: np.ndarray, visible: np.ndarray, width: int) -> np.ndarray:
    """Bounding rectangles (..., 4) int64 (u0, v0, u1, v1) of the visible pixels of each point set:
    pix, visible (..., P). ``EMPTY_RECT`` where nothing is visible."""
    u = pix % width
    v = pix // width
    big = np.iinfo(np.int64).max
    u0 = np.where(visible, u, big).min(-1)
    v0 = np.where(visible, v, big).min(-1)
    u1 = np.where(visible, u, -1).max(-1)
    v1 = np.where(visible, v, -1).max(-1)
    rect = np.stack([u0, v0, u1, v1], -1)
    empty = ~visible.any(-1)
    rect[empty] = EMPTY_RECT
    return rect


def rect_area(rect: np.ndarray) -> np.ndarray:
    """Pixel count (...,) of inclusive rectangles (..., 4); 0 for empty ones."""
    r = np.asarray(rect)
    return np.maximum(r[..., 2] - r[..., 0] + 1, 0) * np.maximum(r[..., 3] - r[..., 1] + 1, 0)


def summed_area(mask: np.ndarray) -> np.ndarray:
    """Summed-area table (H + 1, W + 1) int64 of a (H, W) bool/int image (S[v, u] = sum of [:v, :u])."""
    S = np.zeros((mask.shape[0] + 1, mask.shape[1] + 1), np.int64)
    S[1:, 1:] = np.asarray(mask, np.int64).cumsum(0).cumsum(1)
    return S


def rect_sum(sat: np.ndarray, rect: np.ndarray) -> np.ndarray:
    """Sum (...,) of the image behind ``sat`` inside inclusive rectangles (..., 4), clipped to the
    image; 0 for empty rectangles."""
    H, W = sat.shape[0] - 1, sat.shape[1] - 1
    r = np.asarray(rect, np.int64)
    u0, v0 = np.clip(r[..., 0], 0, W), np.clip(r[..., 1], 0, H)
    u1, v1 = np.clip(r[..., 2] + 1, 0, W), np.clip(r[..., 3] + 1, 0, H)
    s = sat[v1, u1] - sat[v0, u1] - sat[v1, u0] + sat[v0, u0]
    return np.where((u1 > u0) & (v1 > v0), s, 0)


def overflow_ratio(rect: np.ndarray, mask_sat: np.ndarray) -> np.ndarray:
    """r = |R \\ M| / |R| (...,) for inclusive rectangles R (..., 4) and the summed-area table of M;
    1.0 for an empty R (nothing visible counts as a full miss)."""
    area = rect_area(rect)
    inside = rect_sum(mask_sat, rect)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(area > 0, 1.0 - inside / np.maximum(area, 1), 1.0)
    return r


def mask_coverage(pix: np.ndarray, visible: np.ndarray, mask: np.ndarray, cell: int) -> np.ndarray:
    """Fraction (...,) of M covered by the visible projection, on a grid of ``cell`` x ``cell`` pixel
    blocks (sparse points leave holes at full resolution): the share of the blocks touching M that
    hold at least one visible point. pix, visible: (..., P); mask (H, W) bool."""
    M = np.asarray(mask, bool)
    H, W = M.shape
    gh, gw = -(-H // cell), -(-W // cell)
    Mp = np.zeros((gh * cell, gw * cell), bool)
    Mp[:H, :W] = M
    mcell = Mp.reshape(gh, cell, gw, cell).any((1, 3)).reshape(-1)
    n_m = int(mcell.sum())
    lead = pix.shape[:-1]
    n = int(np.prod(lead)) if lead else 1
    pf = pix.reshape(n, -1)
    vf = visible.reshape(n, -1)
    cellid = (pf // W // cell) * gw + (pf % W) // cell
    hit = vf & mcell[cellid]
    key = np.arange(n)[:, None] * (gh * gw) + cellid
    seen = np.zeros(n * gh * gw, bool)
    seen[key[hit]] = True
    counts = seen.reshape(n, gh * gw).sum(1)
    return (counts / max(n_m, 1)).reshape(lead)
