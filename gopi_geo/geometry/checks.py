"""Batch feasibility checks of N candidate poses of one furniture against an analysed scene.

Every check takes (scene geometry, furniture geometry, t (N, 3), yaw (N,), CheckConfig) and returns
per-pose arrays: ``passed`` (N,) bool and the measured ``value`` (N,) float (plus check-specific extras).
World z up, metres, radians. Build the furniture geometry once with ``prepare_furniture``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import CheckConfig
from ..transforms import pose_points
from .collision import CollisionCheck, FreeSpaceCheck, FurnitureGeometry, check_collision, check_free_space, check_poses
from .planes import plane_height_at
from .projection import mask_coverage, overflow_ratio, project_posed, visibility_at, visible_rect
from .scene import SceneGeometry
from .walls import wall_penetration


@dataclass(frozen=True)
class SupportCheck:
    """passed (N,) bool; value (N,) signed gap metres: floor objects bottom - floor height at the
    footprint centre (> 0 floating, < 0 sunk), ceiling objects ceiling height - top; support_z (N,)
    the fitted plane's height there."""

    passed: np.ndarray
    value: np.ndarray
    support_z: np.ndarray


def check_support(geom: SceneGeometry, furn: FurnitureGeometry, t, yaw, config: CheckConfig = CheckConfig()
                  ) -> SupportCheck:
    """Bottom on the floor (or top at the ceiling for ceiling objects) within ``support_tol`` metres, the
    support height taken from the fitted plane at the pose's xy."""
    T, _ = check_poses(t, yaw)
    tol = config.support_tol
    if furn.support == "ceiling":
        z = plane_height_at(geom.support.ceiling, T[:, :2])
        gap = z - (T[:, 2] + furn.bounds[1, 2])
    else:
        z = plane_height_at(geom.support.floor, T[:, :2])
        gap = T[:, 2] + furn.bounds[0, 2] - z
    return SupportCheck(np.abs(gap) <= tol, gap, z)


@dataclass(frozen=True)
class WallCheck:
    """passed (N,) bool; value (N,) the ``percentile`` of the footprint's penetration depth behind the
    walls, metres; max_depth (N,) the largest."""

    passed: np.ndarray
    value: np.ndarray
    max_depth: np.ndarray


def check_walls(geom: SceneGeometry, furn: FurnitureGeometry, t, yaw, config: CheckConfig = CheckConfig()
                ) -> WallCheck:
    """Footprint vs the observed walls: the penetration depth of the (shrunk) footprint samples behind
    them (``wall_penetration``); passes when its ``wall_percentile`` is <= ``wall_tol``."""
    T, Y = check_poses(t, yaw)
    fp = np.c_[furn.footprint, np.zeros(len(furn.footprint))]
    xy = pose_points(fp, T, Y)[..., :2]
    pen = wall_penetration(geom.walls, xy, geom.wall_extent_margin)
    val = np.percentile(pen, config.wall_percentile, axis=1)
    return WallCheck(val <= config.wall_tol, val, pen.max(1))


@dataclass(frozen=True)
class FrustumCheck:
    """passed (N,) bool (something visible and r <= max_overflow); value (N,) overflow ratio
    r = |R_pred \\ M| / |R_pred| (1 when nothing is visible); rect (N, 4) visible bounding rectangle
    (u0, v0, u1, v1) inclusive; coverage (N,) share of M covered by the visible projection;
    n_visible (N,); inside (N,) share of the furniture points inside the lateral frustum."""

    passed: np.ndarray
    value: np.ndarray
    rect: np.ndarray
    coverage: np.ndarray
    n_visible: np.ndarray
    inside: np.ndarray


def check_frustum(geom: SceneGeometry, furn: FurnitureGeometry, t, yaw, config: CheckConfig = CheckConfig()
                  ) -> FrustumCheck:
    """Project the posed furniture points with the scene camera, z-buffer against the masked scene
    depth (``zbuffer_eps``), and compare the visible part's bounding rectangle with M: passes when
    something is visible and r <= ``max_overflow`` (0.1)."""
    T, Y = check_poses(t, yaw)
    mo, eps, cell = config.max_overflow, config.zbuffer_eps, config.coverage_cell
    cam = geom.camera
    pix, z, ok = project_posed(cam, furn.points, T, Y)
    vis = visibility_at(pix, z, ok, geom.depth, geom.mask, eps)
    rect = visible_rect(pix, vis, cam.width)
    r = overflow_ratio(rect, geom.mask_sat)
    cov = mask_coverage(pix, vis, geom.mask, cell)
    nvis = vis.sum(1)
    # inside the lateral frustum <=> projecting into M's rectangle (its planes pass through the pixel
    # edges u0 - 0.5 .. u1 + 0.5), up to points exactly on a plane
    u0, v0, u1, v1 = geom.frustum_rect
    u, v = pix % cam.width, pix // cam.width
    inside = (ok & (u >= u0) & (u <= u1) & (v >= v0) & (v <= v1)).mean(1)
    return FrustumCheck((nvis > 0) & (r <= mo), r, rect, cov, nvis, inside)


__all__ = ["SupportCheck", "WallCheck", "FrustumCheck", "CollisionCheck", "FreeSpaceCheck", "check_support",
           "check_walls", "check_frustum", "check_collision", "check_free_space"]
