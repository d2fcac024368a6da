"""Benchmark metrics: the paper's (Support, Wall collision, Frustum, Overall, TransAcc, YawAcc) and ours
(furniture-furniture collision, symmetry-aware yaw).

Every metric is computed from the case (scene + furniture) and its ``reference.json`` only, never from a
method's own estimates (its floor fit, its checks). Two steps, so that one measurement serves every
threshold preset and the success-vs-threshold curves:

- ``measure(pose, case, ref, config)`` -> dict of measured values (metres, degrees, ratios);
- ``judge(measured, thresholds)`` -> dict of pass flags for one preset.

``evaluate`` does both. Frames and units: world z up, metres, radians inside, degrees in the reported
``yaw_err_deg`` values; the scene camera is OpenCV. See docs/evaluation.md for the definitions and choices
(e.g. sensor holes outside M count as occluded in the frustum metric, never as free).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from gopi_geo.categories import symmetry_order, yaw_error  # noqa: F401  (the metrics' yaw error, re-exported)
from gopi_geo.errors import GopiInputError
from gopi_geo.types import FurniturePrior, Pose, SceneObservation, as_pose, rot_z


# ----------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class Thresholds:
    """One threshold preset. Lengths in metres, yaw in degrees, frus a ratio in [0, 1].

    z_floor / z_ceiling: Support, |t_z - t*_z| for floor / ceiling objects; col: Wall collision, the
    95th percentile of the penetration depth; frus: Frustum, |R_pred minus M| / |R_pred|; trans, yaw_deg:
    TransAcc and YawAcc (the paper's 0.3 m and 10 deg in every preset); contact: furniture-furniture
    collision, the deepest furniture point inside another object's box.
    """

    name: str = "medium"
    z_floor: float = 0.05
    z_ceiling: float = 0.30
    col: float = 0.05
    frus: float = 0.10
    trans: float = 0.30
    yaw_deg: float = 10.0
    contact: float = 0.02


STRICT = Thresholds("strict", 0.02, 0.15, 0.02, 0.05, contact=0.01)
MEDIUM = Thresholds("medium")
LOOSE = Thresholds("loose", 0.10, 0.50, 0.10, 0.20, contact=0.05)
PRESETS = {t.name: t for t in (STRICT, MEDIUM, LOOSE)}


@dataclass(frozen=True)
class MetricConfig:
    """How the measurements are made (not thresholds).

    bev_res: BEV raster cell, metres; footprint_close_px: closing radius (cells) that turns the splatted
    furniture points into a solid footprint; splat_m: world size of one projected furniture point (its
    splat is this wide in pixels at its depth, at most max_splat_px). The default 0 gives every point
    its own pixel only: the frustum metric needs the bounding rectangle of the visible pixels, whose
    extremes are points, and wider splats bleed past occlusion edges (a chair leg beside a closer object
    then "shows" on the floor behind). depth_eps: a furniture point is visible where the scene depth is
    >= its depth - depth_eps; max_points: furniture points used (a deterministic stride subsample above).
    """

    bev_res: float = 0.01
    footprint_close_px: int = 2
    splat_m: float = 0.0
    max_splat_px: int = 3
    depth_eps: float = 0.03
    max_points: int = 40_000


def orientation_kind(category: str, free_orientation: bool | None) -> str:
    """How determinable a target's reference yaw is, for the yaw breakdown: "symmetric" (no yaw,
    e.g. a round table), "symmetric_180" (a rectangular table), "free" (the generator gave it a
    random yaw or jittered it off its wall / group alignment: reference ``free_orientation``),
    "fixed" (wall-, group- or axis-aligned) or "unspecified" (the reference does not say)."""
    order = symmetry_order(category)
    if order == 0:
        return "symmetric"
    if order == 2:
        return "symmetric_180"
    if free_orientation is None:
        return "unspecified"
    return "free" if free_orientation else "fixed"


# ----------------------------------------------------------------------------- helpers
def object_points(furniture: FurniturePrior, max_points: int = 40_000) -> np.ndarray:
    """(N, 3) object-frame points that stand for the furniture's shape: its fused points plus its mesh
    vertices when it has a mesh (exact corners), subsampled by a fixed stride above ``max_points``."""
    pts = furniture.points
    if furniture.mesh is not None and len(getattr(furniture.mesh, "vertices", ())):
        pts = np.concatenate([pts, np.asarray(furniture.mesh.vertices, dtype=np.float64)])
    if len(pts) > max_points:
        pts = pts[:: int(math.ceil(len(pts) / max_points))]
    return pts


def _points_in_polygon(poly: np.ndarray, xy: np.ndarray) -> np.ndarray:
    from matplotlib.path import Path as MPath

    return MPath(poly).contains_points(xy)


# ----------------------------------------------------------------------------- the paper's metrics
def support_error(pose: Pose, ref_pose: Pose) -> float:
    """Support error e_z = |t_z - t*_z| in metres."""
    return abs(float(pose.t[2]) - float(ref_pose.t[2]))


def wall_penetration(world_pts: np.ndarray, room_polygon: np.ndarray, cfg: MetricConfig = MetricConfig()) -> dict:
    """Wall collision in bird's-eye view.

    world_pts: (N, 3) posed furniture points (world); room_polygon: (M, 2) CCW floor outline along the
    inner wall faces. The footprint is rasterised at ``cfg.bev_res`` (points splatted to cells, closed by
    ``footprint_close_px`` cells, holes filled); the wall map is every cell whose centre lies outside the
    polygon; the penetration of a footprint cell in the wall is the wall map's Euclidean distance transform
    (distance to the nearest free cell centre) minus half a cell, in metres. Returns {"col_p95": 95th
    percentile of the penetration over the footprint cells inside the wall (0 when none), "col_max",
    "col_frac": share of footprint cells inside the wall, "footprint_m2"}.
    """
    poly = np.asarray(room_polygon, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise GopiInputError("room_polygon", f"expected an Nx2 polygon with N >= 3, got shape {poly.shape}")
    res, k = cfg.bev_res, cfg.footprint_close_px
    xy = world_pts[:, :2]
    pad = (k + 2) * res
    lo = np.minimum(xy.min(0), poly.min(0)) - pad
    hi = np.maximum(xy.max(0), poly.max(0)) + pad
    shape = tuple(np.ceil((hi - lo) / res).astype(int) + 1)  # (nx, ny)
    ij = np.floor((xy - lo) / res).astype(int)
    foot = np.zeros(shape, bool)
    foot[ij[:, 0], ij[:, 1]] = True
    if k > 0:
        yy, xx = np.mgrid[-k:k + 1, -k:k + 1]
        disk = xx**2 + yy**2 <= k * k
        foot = ndimage.binary_closing(foot, structure=disk)
    foot = ndimage.binary_fill_holes(foot)
    gi, gj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    centres = np.stack([lo[0] + (gi.ravel() + 0.5) * res, lo[1] + (gj.ravel() + 0.5) * res], -1)
    wall = ~_points_in_polygon(poly, centres).reshape(shape)
    n_foot = int(foot.sum())
    hit = foot & wall
    if not hit.any():
        return {"col_p95": 0.0, "col_max": 0.0, "col_frac": 0.0, "footprint_m2": n_foot * res * res}
    dist = ndimage.distance_transform_edt(wall)
    pen = np.maximum(dist[hit] - 0.5, 0.0) * res
    return {"col_p95": float(np.percentile(pen, 95)), "col_max": float(pen.max()),
            "col_frac": float(hit.sum() / max(n_foot, 1)), "footprint_m2": n_foot * res * res}


def zbuffer(camera, world_pts: np.ndarray, cfg: MetricConfig = MetricConfig()) -> np.ndarray:
    """Splat posed furniture points into the scene camera: (H, W) float64 nearest depth (metres along
    camera z), inf where no point lands. Each point covers a square of half-width
    round(0.5 * splat_m * f / z) pixels (at most max_splat_px); points behind the camera are dropped."""
    H, W = camera.height, camera.width
    uv, z = camera.project(world_pts)
    ok = (z > 1e-3) & np.all(np.isfinite(uv), -1)
    uv, z = uv[ok], z[ok]
    r = np.clip(np.round(0.5 * cfg.splat_m * camera.fx / z), 0, cfg.max_splat_px).astype(int)
    u0, v0 = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    zb = np.full(H * W, np.inf)
    for du in range(-cfg.max_splat_px, cfg.max_splat_px + 1):
        for dv in range(-cfg.max_splat_px, cfg.max_splat_px + 1):
            sel = r >= max(abs(du), abs(dv))
            if not sel.any():
                continue
            u, v = u0[sel] + du, v0[sel] + dv
            inside = (u >= 0) & (u < W) & (v >= 0) & (v < H)
            np.minimum.at(zb, v[inside] * W + u[inside], z[sel][inside])
    return zb.reshape(H, W)


def frustum_overflow(world_pts: np.ndarray, scene: SceneObservation, cfg: MetricConfig = MetricConfig()) -> dict:
    """Frustum metric: r = |R_pred minus M| / |R_pred|.

    The posed furniture is z-buffered (``zbuffer``) against the masked scene depth: a furniture pixel is
    visible inside M (the scene there is unknown, removed by the user's rectangle) or, outside M, where
    the scene has a valid depth >= the furniture depth - depth_eps. Pixels outside M without a depth
    reading (sensor holes) are treated as occluded, never as free space, so a hole cannot make the
    furniture visible outside M. R_pred is the bounding rectangle of the visible pixels (inclusive, in
    the original image); r = 1 when nothing is visible (off-image or fully occluded). Returns {"frus_r",
    "vis_px", "proj_px", "hole_px" (furniture pixels on holes outside M), "R_pred" [u0, v0, u1, v1] or None}.
    """
    zb = zbuffer(scene.camera, world_pts, cfg)
    proj = np.isfinite(zb)
    M = scene.mask
    d = scene.depth
    valid = d > 0
    vis = proj & (M | (valid & (d >= zb - cfg.depth_eps)))
    holes = proj & ~M & ~valid
    out = {"vis_px": int(vis.sum()), "proj_px": int(proj.sum()), "hole_px": int(holes.sum())}
    if not vis.any():
        return {"frus_r": 1.0, "R_pred": None, **out}
    rows, cols = np.flatnonzero(vis.any(1)), np.flatnonzero(vis.any(0))
    v0, v1, u0, u1 = rows[0], rows[-1], cols[0], cols[-1]
    area = (v1 - v0 + 1) * (u1 - u0 + 1)
    in_m = int(M[v0:v1 + 1, u0:u1 + 1].sum())
    return {"frus_r": float((area - in_m) / area), "R_pred": [int(u0), int(v0), int(u1), int(v1)], **out}


# ----------------------------------------------------------------------------- beyond the paper
def object_penetration(world_pts: np.ndarray, objects: list) -> dict:
    """Furniture-furniture collision against the reference objects (oriented boxes).

    world_pts: (N, 3) posed furniture points; objects: reference dicts {category, center (3,) box centre,
    size (3,) extents along the box axes, yaw}. The penetration of a point inside a box is its distance to
    the nearest box face. Returns {"ff_pen": the deepest penetration over all points and boxes, metres
    (0 when none), "ff_frac": share of points inside any box, "ff_with": that box's category or None}.
    """
    if not objects:
        return {"ff_pen": 0.0, "ff_frac": 0.0, "ff_with": None}
    c = np.array([o["center"] for o in objects], float)          # (K, 3)
    half = np.array([o["size"] for o in objects], float) / 2.0   # (K, 3)
    R = rot_z(np.array([o["yaw"] for o in objects], float))     # (K, 3, 3)
    local = np.einsum("kji,knj->kni", R, world_pts[None] - c[:, None])  # R^T (p - c)
    depth = np.min(half[:, None] - np.abs(local), axis=-1)      # (K, N) > 0 inside
    pen = np.maximum(depth, 0.0)
    k, n = np.unravel_index(np.argmax(pen), pen.shape)
    best = float(pen[k, n])
    return {"ff_pen": best, "ff_frac": float((depth > 0).any(0).mean()),
            "ff_with": objects[k]["category"] if best > 0 else None}


# ----------------------------------------------------------------------------- measure / judge
def measure(pose, case, ref, cfg: MetricConfig = MetricConfig()) -> dict:
    """Measure one pose (a Pose or a Placement) on a Case against its Reference.

    Returns a JSON-ready dict: support ("floor" | "ceiling"), e_z (m), col_p95 / col_max (m), col_frac,
    frus_r, vis_px, hole_px, R_pred, trans_err (m, 3D distance of the object origins), yaw_err_deg (plain),
    yaw_err_sym_deg (modulo the category's symmetry), ff_pen (m), ff_frac, ff_with.
    """
    pose = as_pose(pose, "pose")
    f = case.furniture
    pts = pose.transform(object_points(f, cfg.max_points))
    m = {"support": f.support, "category": f.category, "e_z": support_error(pose, ref.pose)}
    m.update(wall_penetration(pts, ref.room_polygon, cfg))
    m.update(frustum_overflow(pts, case.scene, cfg))
    m["trans_err"] = float(np.linalg.norm(pose.t - ref.pose.t))
    m["yaw_err_deg"] = math.degrees(yaw_error(pose.yaw, ref.pose.yaw, 1))
    m["yaw_err_sym_deg"] = math.degrees(yaw_error(pose.yaw, ref.pose.yaw, symmetry_order(f.category)))
    m.update(object_penetration(pts, ref.objects))
    return m


def wilson_interval(successes: float, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The 95 % (z = 1.96) Wilson score interval (lo, hi) of a success rate, as fractions in [0, 1];
    (nan, nan) for n = 0. Honest near 0 and 1 and for small n, unlike the normal approximation."""
    if n <= 0:
        return float("nan"), float("nan")
    p = successes / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


FLAGS = ("support", "collision", "frustum", "overall", "trans", "yaw", "yaw_sym", "ff_collision", "overall_ff")


def judge(m: dict, th: Thresholds = MEDIUM) -> dict:
    """Pass flags for measured values ``m`` (from ``measure``) under one preset. A failed measurement
    (``m`` is None: the method crashed or timed out) fails everything."""
    if m is None:
        return {k: False for k in FLAGS}
    tz = th.z_ceiling if m["support"] == "ceiling" else th.z_floor
    s = m["e_z"] <= tz
    c = m["col_p95"] <= th.col
    fr = m["frus_r"] <= th.frus
    ff = m["ff_pen"] <= th.contact
    return {"support": s, "collision": c, "frustum": fr, "overall": s and c and fr,
            "trans": m["trans_err"] <= th.trans, "yaw": m["yaw_err_deg"] <= th.yaw_deg,
            "yaw_sym": m["yaw_err_sym_deg"] <= th.yaw_deg, "ff_collision": ff, "overall_ff": s and c and fr and ff}


def evaluate(pose, case, ref, th: Thresholds = MEDIUM, cfg: MetricConfig = MetricConfig()) -> dict:
    """``measure`` then ``judge``: the measured values plus a "pass" dict of flags for preset ``th``."""
    m = measure(pose, case, ref, cfg)
    return {**m, "pass": judge(m, th)}
