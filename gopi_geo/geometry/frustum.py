"""The insertion frustum: the back-projection of the bounding rectangle of M.

World z up, metres. The four lateral planes pass through the camera centre and two adjacent corner
rays of M's rectangle, taken at the outer pixel edges ``(u0 - 0.5, v0 - 0.5)`` ..
``(u1 + 0.5, v1 + 0.5)`` (integer pixel coordinates are pixel centres). Normals n_j are unit and point
out of the frustum, so ``d_j(x) = <n_j, x - q_j>`` is <= 0 inside and ``max_j d_j(x) <= 0`` is the
inside test.

Near and far depths (metres along the camera z axis): z_n and z_f = z_n + L are chosen from the
observed depth in a ring of pixels around M's rectangle (the furniture stands between what is seen
in front of and behind it): z_n = max(near_min, p5 - margin), z_f = max(z_n + L_min, p95 + margin),
with p5 / p95 the 5th / 95th percentiles of the ring's valid depths. Without valid depth in the ring
the fixed fallback z_n = near_min, L = default_length is used (``source = "fixed"``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..camera import Camera
from ..config import FrustumConfig
from ..errors import GopiInputError


@dataclass(frozen=True)
class Frustum:
    """normals (4, 3) outward unit normals n_j (left, top, right, bottom in the image); points (4, 3)
    q_j on each plane (the camera centre); corners_uv (4, 2) rectangle corners (pixel edges, order
    top-left, top-right, bottom-right, bottom-left); rays (4, 3) world corner rays with camera z = 1;
    center (3,) camera centre; z_near, z_far metres along camera z; source "ring" | "fixed"."""

    normals: np.ndarray
    points: np.ndarray
    corners_uv: np.ndarray
    rays: np.ndarray
    center: np.ndarray
    z_near: float
    z_far: float
    source: str

    @property
    def length(self) -> float:
        return self.z_far - self.z_near

    def corners(self, z: float) -> np.ndarray:
        """(4, 3) world corners of the cross-section at depth z."""
        return self.center + z * self.rays


def frustum_from_rect(camera: Camera, rect, z_near: float, z_far: float, source: str = "given") -> Frustum:
    """Frustum of the pixel rectangle ``rect`` = (u0, v0, u1, v1) (inclusive pixel indices)."""
    u0, v0, u1, v1 = (float(x) for x in rect)
    if not (u1 >= u0 and v1 >= v0):
        raise GopiInputError("rect", f"expected u0 <= u1 and v0 <= v1, got {rect}")
    if not 0 < z_near < z_far:
        raise GopiInputError("z_near/z_far", f"need 0 < z_near < z_far, got {z_near}, {z_far}")
    uv = np.array([[u0 - 0.5, v0 - 0.5], [u1 + 0.5, v0 - 0.5], [u1 + 0.5, v1 + 0.5], [u0 - 0.5, v1 + 0.5]])
    rays = camera.rays(uv)
    c = camera.center
    # planes: left (TL, BL), top (TL, TR), right (TR, BR), bottom (BR, BL); outward = away from the axis
    pairs = [(3, 0), (0, 1), (1, 2), (2, 3)]
    inside_dir = rays.mean(0)
    normals = []
    for a, b in pairs:
        n = np.cross(rays[a], rays[b])
        n /= np.linalg.norm(n)
        if n @ inside_dir > 0:
            n = -n
        normals.append(n)
    return Frustum(np.array(normals), np.tile(c, (4, 1)), uv, rays, c, float(z_near), float(z_far), source)


def insertion_frustum(depth: np.ndarray, mask: np.ndarray, camera: Camera,
                      config: FrustumConfig = FrustumConfig()) -> Frustum:
    """The insertion frustum of mask M (H, W) bool with near/far from the depth (H, W) around M."""
    M = np.asarray(mask, bool)
    D = np.asarray(depth)
    if M.shape != (camera.height, camera.width) or D.shape != M.shape:
        raise GopiInputError("mask", f"mask {M.shape} / depth {D.shape} do not match camera {camera.height}x{camera.width}")
    rows = np.flatnonzero(M.any(1))
    cols = np.flatnonzero(M.any(0))
    if len(rows) == 0:
        raise GopiInputError("mask", "is empty")
    u0, u1, v0, v1 = cols[0], cols[-1], rows[0], rows[-1]
    w = max(config.ring_px, int(config.ring_frac * max(u1 - u0 + 1, v1 - v0 + 1)))
    r0, r1 = max(v0 - w, 0), min(v1 + w, camera.height - 1)
    c0, c1 = max(u0 - w, 0), min(u1 + w, camera.width - 1)
    win = D[r0:r1 + 1, c0:c1 + 1]
    ring = win[(win > 0) & np.isfinite(win) & ~M[r0:r1 + 1, c0:c1 + 1]]
    if len(ring) >= config.min_ring_pixels:
        p5, p95 = np.percentile(ring, [5.0, 95.0])
        zn = max(config.near_min, float(p5) - config.margin)
        zf = max(zn + config.min_length, float(p95) + config.margin)
        src = "ring"
    else:
        zn, zf, src = config.near_min, config.near_min + config.default_length, "fixed"
    return frustum_from_rect(camera, (u0, v0, u1, v1), zn, zf, src)


def frustum_signed_distances(frustum: Frustum, points: np.ndarray) -> np.ndarray:
    """Signed distances (..., 4) of world points (..., 3) to the 4 lateral planes, metres;
    negative inside. ``d.max(-1) <= 0`` tests the (infinite) lateral frustum."""
    P = np.asarray(points, dtype=np.float64)
    if P.shape[-1] != 3:
        raise GopiInputError("points", f"expected shape (..., 3), got {P.shape}")
    return (P - frustum.center) @ frustum.normals.T
