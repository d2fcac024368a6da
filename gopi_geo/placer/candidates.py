"""Candidate generation: translations inside the frustum's footprint on the support surface times
the room-axis yaws, scored by the projection fit to M (``fit``), refined coarse-to-fine around the
best of every yaw direction, then the subset that gets the full checks.

World z up, metres, radians. Deterministic for a given ``rng``.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..categories import is_seat, is_wall_backed
from ..config import MASK_MODES, PlacerConfig
from ..errors import GopiInputError
from ..geometry.bev import furniture_bearing
from ..geometry.collision import FurnitureGeometry
from ..geometry.frustum import Frustum
from ..geometry.scene import SceneGeometry
from ..transforms import rotate_xy, wrap_angle
from .fit import (expected_object_rect, fit_points, inner_sides, mask_log_likelihood, rect_iou, support_heights,
                  visible_rects)
from .poses import axis_yaws, dedupe, direction_bins, local_grid, snap_to_axes, top_distinct, wall_yaws
from .records import Candidates

# the 12 edges of the frustum volume between z_near and z_far, as corner index pairs: near corners
# 0-3, far corners 4-7 (same order as Frustum.rays)
_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]


def frustum_corners(frustum: Frustum) -> np.ndarray:
    """(8, 3) world corners of the frustum volume: 4 at z_near then 4 at z_far."""
    return np.concatenate([frustum.corners(frustum.z_near), frustum.corners(frustum.z_far)])


def support_region(frustum: Frustum, z_lo: float, z_hi: float, buffer: float):
    """The xy region (a shapely Polygon) where an object spanning heights [z_lo, z_hi] can meet the
    frustum volume: the convex hull of the volume's corners within the slab and of its edges'
    crossings of the slab's two planes, grown by ``buffer`` metres. Empty when they do not meet."""
    from shapely.geometry import MultiPoint, Polygon

    C = frustum_corners(frustum)
    pts = [C[(C[:, 2] >= z_lo) & (C[:, 2] <= z_hi)]]
    for a, b in _EDGES if np.isfinite(z_lo) and np.isfinite(z_hi) else ():
        za, zb = C[a, 2], C[b, 2]
        for h in (z_lo, z_hi):
            if (za - h) * (zb - h) < 0:
                s = (h - za) / (zb - za)
                pts.append((C[a] + s * (C[b] - C[a]))[None])
    P = np.concatenate(pts)
    if len(P) < 3:
        return Polygon()
    hull = MultiPoint([tuple(p) for p in P[:, :2]]).convex_hull
    if hull.geom_type != "Polygon":  # a segment or a point: give it a sliver of area
        hull = hull.buffer(max(buffer, 1e-3))
    return hull.buffer(buffer) if buffer > 0 else hull


def grid_in_polygon(polygon, spacing: float, max_points: int, rng: np.random.Generator) -> np.ndarray:
    """(N, 2) points of a square grid of ``spacing`` metres inside ``polygon`` (the spacing grows until
    at most ``max_points`` remain), with a random sub-cell offset from ``rng``."""
    from shapely import contains_xy

    if polygon.is_empty:
        return np.zeros((0, 2))
    x0, y0, x1, y1 = polygon.bounds
    off = rng.uniform(0, 1, 2)
    for _ in range(12):  # the spacing grows by >= 5% a round: 12 rounds reach any max_points
        xs = np.arange(x0 + off[0] * spacing, x1, spacing)
        ys = np.arange(y0 + off[1] * spacing, y1, spacing)
        gx, gy = np.meshgrid(xs, ys)
        P = np.stack([gx.ravel(), gy.ravel()], 1)
        P = P[contains_xy(polygon, P[:, 0], P[:, 1])]
        if len(P) <= max_points:
            break
        spacing *= np.sqrt(len(P) / max_points) * 1.05
    if len(P) == 0:  # thinner than the grid: its centroid
        c = polygon.representative_point()
        P = np.array([[c.x, c.y]])
    return P


def coarse_poses(geom: SceneGeometry, furn: FurnitureGeometry, config: PlacerConfig, rng, fallbacks: list,
                 extra_yaws: np.ndarray | None = None):
    """Coarse candidates: a translation grid over the support region times the axis yaws (and
    ``extra_yaws`` (M,) radians). For a ceiling object under an unseen ceiling, the top height is
    sampled too. Returns t (N, 3), yaw (N,), free_z (bool: heights were sampled, not taken from a
    support plane)."""
    cfg = config.candidates
    h = float(furn.bounds[1, 2] - furn.bounds[0, 2])
    radius = 0.5 * float(np.linalg.norm(furn.bounds[1, :2] - furn.bounds[0, :2]))
    cam_xy = geom.camera.center[None, :2]
    free_z = furn.support == "ceiling" and geom.support.ceiling_source != "ransac"
    if furn.support == "ceiling":
        if free_z:
            floor = float(geom.support.floor_z(cam_xy)[0])
            # the ceiling is at least as high as anything seen
            lo = max(geom.camera.center[2] + cfg.ceiling_camera_clearance, floor + cfg.min_ceiling_height,
                     float(geom.points[:, 2].max()))
            tops = np.arange(lo, max(lo, floor + cfg.max_ceiling_height) + 1e-9, cfg.ceiling_step)
        else:
            tops = geom.support.ceiling_z(cam_xy)
        slabs = [(float(z) - h, float(z)) for z in tops]
    else:
        z_lo = float(geom.support.floor_z(cam_xy)[0])
        slabs = [(z_lo, z_lo + h)]
    yaws = axis_yaws(geom.room_yaw, cfg.n_between_yaws)
    if extra_yaws is not None and len(extra_yaws):
        yaws = np.concatenate([yaws, extra_yaws])
    # the object stands in front of what is seen around M, but may be anywhere nearer than that
    # (a pendant hangs well in front of the walls around it): search from near_min to z_far
    fr = replace(geom.frustum, z_near=min(geom.frustum.z_near, config.scene.frustum.near_min))
    T = []
    for z_lo, z_hi in slabs:
        region = support_region(fr, z_lo, z_hi, buffer=radius)
        if region.is_empty:
            continue
        n_max = max(cfg.max_translations // len(slabs), cfg.min_translations_per_slab)
        xy = grid_in_polygon(region, cfg.coarse_spacing, n_max, rng)
        z = np.full(len(xy), z_hi - furn.bounds[1, 2]) if free_z else support_heights(geom, furn, xy)
        T.append(np.c_[xy, z])
    if not T:  # the frustum misses the support slab: search under its whole footprint
        region = support_region(fr, -np.inf, np.inf, buffer=radius)
        xy = grid_in_polygon(region, cfg.coarse_spacing, cfg.max_translations, rng)
        z0 = slabs[len(slabs) // 2][1] - furn.bounds[1, 2] if free_z else None
        T.append(np.c_[xy, np.full(len(xy), z0) if free_z else support_heights(geom, furn, xy)])
        fallbacks.append("candidates:frustum_misses_support")
    T = np.concatenate(T)
    return np.repeat(T, len(yaws), 0), np.tile(yaws, len(T)), free_z


def footprint_corners(furn: FurnitureGeometry) -> np.ndarray:
    """(4, 2) object-frame xy corners of the furniture's bounding box, metres."""
    (x0, y0), (x1, y1) = furn.bounds[0, :2], furn.bounds[1, :2]
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def wall_contact(walls: list, footprint: np.ndarray, t: np.ndarray, yaw: np.ndarray, extent_margin: float,
                 gap: float, max_push: float) -> tuple[np.ndarray, np.ndarray]:
    """Poses moved out of the walls they cut: a pose whose footprint corners lie less than ``gap``
    metres in front of an observed wall (within its extent widened by ``extent_margin``), or behind
    it by at most ``max_push - gap``, moves along the wall's normal until its nearest corner is
    ``gap`` in front. Two passes over the walls, for corners. footprint (C, 2) object-frame xy
    corners, t (N, 3), yaw (N,). Returns (t (N, 3), moved (N,) bool). World xy, metres."""
    t = np.array(t, dtype=np.float64)
    moved = np.zeros(len(t), bool)
    if not walls or not len(t):
        return t, moved
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    fx, fy = rotate_xy(footprint[:, 0], footprint[:, 1], c, s)  # (N, C) corner offsets in world xy
    for _ in range(2):
        for w in walls:
            n = w.normal_xy
            xy = np.stack([fx + t[:, :1], fy + t[:, 1:2]], -1)  # (N, C, 2)
            d = np.where(w.spans(w.along(xy), extent_margin), w.distance_xy(xy), np.inf).min(1)
            shift = np.where((d < gap) & (gap - d <= max_push), gap - d, 0.0)
            hit = shift != 0
            t[hit, :2] += shift[hit, None] * n
            moved |= hit
    return t, moved


def wall_pull(walls: list, footprint: np.ndarray, t: np.ndarray, yaw: np.ndarray, cam_xy: np.ndarray,
              extent_margin: float, gap: float, max_pull: float, max_angle: float, min_pull: float):
    """Copies of wall-backed poses moved back along the viewing ray onto the wall behind them: a
    pose that faces an observed wall's inward normal (within ``max_angle`` radians) with that wall
    behind it is moved away from the camera (``cam_xy`` (2,)) until its nearest footprint corner is
    ``gap`` in front of the wall, when that takes between ``min_pull`` and ``max_pull`` metres and
    the moved corners stay within the wall's extent widened by ``extent_margin``; the nearest such
    wall wins. footprint (C, 2) object-frame xy corners, t (N, 3), yaw (N,). Returns (index (M,)
    of the poses copied, t (M, 3) of the copies). World xy, metres."""
    t = np.asarray(t, dtype=np.float64)
    if not walls or not len(t):
        return np.zeros(0, np.int64), np.zeros((0, 3))
    best = np.full(len(t), np.inf)  # metres along the ray to the nearest wall that takes the copy
    u = t[:, :2] - np.asarray(cam_xy, np.float64)[None]
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)  # (N, 2) the viewing ray in xy
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    fx, fy = rotate_xy(footprint[:, 0], footprint[:, 1], c, s)  # (N, C)
    xy = np.stack([fx + t[:, :1], fy + t[:, 1:2]], -1)  # (N, C, 2)
    forward = np.c_[np.cos(yaw), np.sin(yaw)]
    for w in walls:
        n = w.normal_xy
        un = u @ n  # < 0: moving along the ray approaches the wall
        facing = forward @ n >= np.cos(max_angle)
        d = w.distance_xy(xy).min(1)
        # metres along the ray; a ray within ~80 degrees of the wall's direction would slide along it
        step = np.where(un < -0.2, (d - gap) / np.maximum(-un, 1e-9), np.inf)
        moved = xy + step[:, None, None] * u[:, None, :]
        inside = w.spans(w.along(np.where(np.isfinite(moved), moved, 0.0)), extent_margin).all(1)
        ok = facing & inside & (step >= min_pull) & (step <= max_pull)
        best = np.where(ok & (step < best), step, best)
    idx = np.flatnonzero(np.isfinite(best))
    out = t[idx].copy()
    out[:, :2] += best[idx, None] * u[idx]
    return idx, out


def generate(geom: SceneGeometry, furn: FurnitureGeometry, category: str, config: PlacerConfig,
             rng: np.random.Generator, fallbacks: list) -> Candidates:
    """The candidates that get the full checks: coarse grid, projection fit to M, ``refine_rounds``
    of local grids around the ``n_refine`` best of every coarse yaw direction (plus, for seats, the
    yaw facing the nearest furniture seen), snapped onto the room axes, moved out of the walls they
    cut, then ``n_checked`` distinct ones (an equal share per coarse yaw direction) and, for
    wall-backed floor furniture, their copies pulled back onto the wall behind (``wall_pull``).
    Appends the fallbacks it used to ``fallbacks``."""
    cfg = config.candidates
    if cfg.mask not in MASK_MODES:
        raise GopiInputError("mask", f"must be one of {', '.join(MASK_MODES)}, got {cfg.mask!r}")
    eps = config.checks.zbuffer_eps
    pts = fit_points(furn, cfg.n_fit_points, rng)
    extra = (wall_yaws(geom.walls, geom.room_yaw, np.radians(cfg.wall_yaw_min_deg), cfg.wall_yaw_walls)
             if cfg.wall_yaw_walls > 0 and furn.support == "floor" and is_wall_backed(category) else None)
    T, Y, free_z = coarse_poses(geom, furn, config, rng, fallbacks, extra)
    expected = expected_object_rect(geom.frustum_rect, cfg.mask_padding, cfg.mask_padding_px, geom.camera)
    image = (geom.camera.width, geom.camera.height)
    ious = []  # the fit_iou descriptor of every fitted pose, in the order of the scores

    def fit(t, yaw):  # the search score: the mask likelihood, or the IoU under the first wave's rule
        if cfg.mask == "iou":
            rects = visible_rects(geom, pts, t, yaw, eps, cfg.fit_chunk)
            ious.append(rect_iou(rects, expected))
            return ious[-1]
        rects, behind = visible_rects(geom, pts, t, yaw, eps, cfg.fit_chunk, config.checks.free_margin)
        ious.append(rect_iou(rects, expected))
        ll = mask_log_likelihood(rects, geom.frustum_rect, image, cfg.mask_prior, cfg.mask)
        # a pose behind the room's structure fits a loose M as well as any: the free-space check
        # would reject it, so it must not crowd the candidates out
        return np.where(behind > config.checks.max_behind_structure, ll - cfg.behind_structure_penalty, ll)

    def on_support(t):  # a free-height candidate keeps the height it was sampled at
        if not free_z:
            t[:, 2] = support_heights(geom, furn, t[:, :2])
        return t

    score = fit(T, Y)
    allT, allY, allS = [T], [Y], [score]
    order = np.argsort(-score, kind="stable")
    # the projection barely tells front from back (a box fits M equally well either way), so keep
    # the best of every coarse yaw direction: the ranking decides between them
    ybin = direction_bins(Y, geom.room_yaw, cfg.n_between_yaws, extra)
    seeds = np.concatenate([top_distinct(order[ybin[order] == b], T, Y, cfg.n_refine,
                                         cfg.coarse_spacing * cfg.seed_min_dist_factor,
                                         np.radians(cfg.seed_min_yaw_deg)) for b in np.unique(ybin)]).astype(np.int64)
    st, sy, sscore = T[seeds], Y[seeds], score[seeds]
    step = cfg.refine_step
    for _ in range(cfg.refine_rounds):
        rt, ry, _ = local_grid(st, sy, step, cfg.refine_n, cfg.refine_yaw_step, cfg.refine_n_yaw)
        rs = fit(on_support(rt), ry)
        allT.append(rt)
        allY.append(ry)
        allS.append(rs)
        n_g = len(rt) // max(len(st), 1)
        best = rs.reshape(len(st), n_g).argmax(1) + np.arange(len(st)) * n_g
        better = rs[best] > sscore
        st = np.where(better[:, None], rt[best], st)
        sy = np.where(better, ry[best], sy)
        sscore = np.maximum(sscore, rs[best])
        step *= 0.5
    if cfg.seat_bearing_yaws and is_seat(category):
        d = config.descriptors
        by, found = furniture_bearing(geom.bev, st, d.bearing_k, d.bearing_max_dist, d.bearing_min_dist)
        if found.any():
            # one 3 x 3 local grid around each bearing: the bearing itself is only a few degrees off
            bt, byw, _ = local_grid(st[found], by[found], cfg.refine_step, 1, cfg.refine_yaw_step, cfg.refine_n_yaw)
            allT.append(on_support(bt))
            allY.append(byw)
            allS.append(fit(bt, byw))
    T, Y, score = np.concatenate(allT), np.concatenate(allY), np.concatenate(allS)  # the search scores
    fit_iou = np.concatenate(ious)
    n_generated = len(T)

    if cfg.axis_snap > 0:  # furniture a few degrees off the room axes stands on them
        Y = snap_to_axes(Y, geom.room_yaw, cfg.axis_snap)
    if cfg.wall_push > 0 and furn.support == "floor":
        # a loose M fixes the depth only roughly: a pose a few cm into a wall seen beside M stands in
        # front of it instead (the checks allow wall_tol of penetration, the truth has none)
        T, moved = wall_contact(geom.walls, footprint_corners(furn), T, Y, geom.wall_extent_margin, cfg.wall_gap,
                                cfg.wall_push)
        if moved.any():
            T[moved] = on_support(T[moved])
            score[moved] = fit(T[moved], Y[moved])
            fit_iou[moved] = ious.pop()
    ybin = direction_bins(Y, geom.room_yaw, cfg.n_between_yaws, extra)
    n_dir = 4 * (cfg.n_between_yaws + 1)
    share = -(-cfg.n_checked // n_dir)
    orders = [np.argsort(-score, kind="stable")]
    if cfg.mask != "iou" and cfg.iou_share > 0:  # also the careful-user fits: a loose M's best fit may be infeasible
        orders.append(np.argsort(-fit_iou, kind="stable"))
    shares = [share] if len(orders) == 1 else [share - int(round(cfg.iou_share * share)), int(round(cfg.iou_share * share))]
    picks = []
    for order, n in zip(orders, shares):
        picks += [dedupe(order[ybin[order] == b], T, Y, n, cfg.dedupe_cell, np.radians(cfg.dedupe_yaw_deg))
                  for b in np.unique(ybin)]
    pick = np.unique(np.concatenate(picks)) if len(orders) > 1 else np.concatenate(picks)
    if cfg.wall_pull > 0 and furn.support == "floor" and is_wall_backed(category):
        # a loose M leaves the depth along the viewing ray open by decimetres, and its most typical
        # margins put furniture that stands against a wall in front of it: the checked set also gets
        # each wall-backed pick moved back along the ray onto the wall behind it (the ranking decides)
        src, pt = wall_pull(geom.walls, footprint_corners(furn), T[pick], Y[pick], geom.camera.center[:2], geom.wall_extent_margin,
                            cfg.wall_pull_gap, cfg.wall_pull, np.radians(cfg.wall_pull_max_deg), cfg.wall_pull_min)
        if len(src):
            py = Y[pick][src]
            pt = on_support(pt)
            ps = fit(pt, py)
            T, Y = np.concatenate([T, pt]), np.concatenate([Y, py])
            score, fit_iou = np.concatenate([score, ps]), np.concatenate([fit_iou, ious.pop()])
            new = len(T) - len(pt) + dedupe(np.arange(len(pt)), pt, py, len(pt), cfg.dedupe_cell,
                                            np.radians(cfg.dedupe_yaw_deg))
            pick = np.concatenate([pick, new])
    if cfg.mask == "iou":
        return Candidates(T[pick], wrap_angle(Y[pick]), score[pick], int(n_generated), bool(free_z))
    # per seen side, relative to the case's best: 1 for the most typical margins, e^-0.5 one sd off per side
    ll = score[pick]
    finite = np.isfinite(ll)
    top = ll[finite].max() if finite.any() else 0.0
    n_sides = max(int(np.sum(inner_sides(geom.frustum_rect, image))), 1)
    mask_fit = np.where(finite, np.exp((np.where(finite, ll, top) - top) / n_sides), 0.0)
    return Candidates(T[pick], wrap_angle(Y[pick]), fit_iou[pick], int(n_generated), bool(free_z), mask_fit)
