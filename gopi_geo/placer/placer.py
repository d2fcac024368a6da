"""The geometry-first placer: candidates inside M's frustum on the support surface, coarse-to-fine
fitting of the projected object to M, the feasibility checks, then ranking (a documented heuristic,
or a learned scorer) and the top-k distinct alternatives.

load -> geometry (analyze_scene) -> candidates -> checks -> rank -> Placement
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import GopiInputError
from ..geometry.checks import check_all
from ..geometry.collision import FurnitureGeometry, pose_points, prepare_furniture
from ..geometry.projection import visible_rect, zbuffer_visibility
from ..geometry.scene import GeometryConfig, SceneGeometry, analyze_scene
from ..types import Candidate, FurniturePrior, Placement, Pose, SceneObservation, wrap_angle
from . import descriptors as D
from .candidates import axis_yaws, grid_in_polygon, local_grid, support_region

# furniture that normally stands with its back to a wall (the heuristic's back-to-wall term)
WALL_CATEGORIES = ("bed", "nightstand", "wardrobe", "dresser", "desk", "sofa", "tv_stand", "bookshelf", "cabinet",
                   "armchair")
# seats that face a table, desk or coffee table (the heuristic's faces-furniture term); an armchair is
# both: back to a wall or facing the coffee table of a seating group
SEAT_CATEGORIES = ("chair", "office_chair", "armchair")


@dataclass(frozen=True)
class HeuristicWeights:
    """Weights of the ``geo`` ranking score (see ``heuristic_score``)."""

    fit: float = 3.0
    feasible: float = 1.5
    per_failed_check: float = 0.5
    back_to_wall: float = 0.6
    faces_camera: float = 0.25
    axis: float = 1.0
    ahead_free: float = 0.2
    faces_furniture: float = 0.5
    furniture_front_back: float = 1.0


@dataclass(frozen=True)
class PlacerConfig:
    """Configuration of the Placer (all lengths metres, angles radians).

    geometry: the scene analysis' configuration; the placer analyses about 320 pixel columns
    whatever the resolution (``pixel_stride=None``) and keeps the scene points on a 2 cm grid.

    Coarse stage: translations on a ``coarse_spacing`` grid over the frustum's support region (at
    most ``max_translations``), times the 4 room-axis yaws and ``n_between_yaws`` directions
    between neighbouring axes; each scored by how well its z-buffered projection (``n_fit_points``
    furniture points) fits M's rectangle, shrunk by the margin users leave when they draw it
    (``mask_padding`` of the object's extent plus ``mask_padding_px`` pixels per side). Fine stage: ``refine_rounds`` rounds of a local grid
    (``refine_step`` x ``refine_n``, yaws ``refine_yaw_step`` x ``refine_n_yaw``) around the
    ``n_refine`` best of every coarse yaw direction. A ceiling object under an unseen ceiling also samples its top height from
    ``min_ceiling_height`` to ``max_ceiling_height`` above the floor (``ceiling_step``). The
    ``n_checked`` best (an equal share per coarse yaw direction) get the full checks; the ranking
    picks the result and ``k`` distinct alternatives (``alt_min_dist`` apart or ``alt_min_yaw``).
    With ``seat_bearing_yaws``, a seat (``seat_categories``) also gets, at every refined translation,
    the yaw facing the nearest furniture seen (``descriptors.furniture_bearing``: a chair at a round
    table faces its centre, off the room axes) with one local grid around it.
    Before the checks, candidate yaws within ``axis_snap`` of a room axis are set onto it (0 = off):
    furniture stands mostly axis-aligned, and a few degrees off the axis is what pushes a corner of
    a wall-backed sofa into the wall.
    ``weights``, ``wall_categories`` and ``seat_categories`` configure the ``geo`` heuristic ranking
    (the categories that get its back-to-wall and faces-furniture terms).
    """

    geometry: GeometryConfig = field(default_factory=lambda: GeometryConfig(pixel_stride=None, voxel_size=0.02))
    coarse_spacing: float = 0.12
    max_translations: int = 300
    n_between_yaws: int = 1
    n_fit_points: int = 160
    n_refine: int = 2
    refine_rounds: int = 2
    refine_step: float = 0.04
    refine_n: int = 2
    refine_yaw_step: float = np.radians(4.0)
    refine_n_yaw: int = 1
    n_checked: int = 96
    axis_snap: float = np.radians(5.0)
    seat_bearing_yaws: bool = True
    mask_padding: float = 0.05
    mask_padding_px: float = 1.0
    min_ceiling_height: float = 2.2
    max_ceiling_height: float = 3.6
    ceiling_step: float = 0.1
    k: int = 5
    alt_min_dist: float = 0.3
    alt_min_yaw: float = np.radians(30.0)
    weights: HeuristicWeights = field(default_factory=HeuristicWeights)
    wall_categories: tuple = WALL_CATEGORIES
    seat_categories: tuple = SEAT_CATEGORIES


def fit_points(furn: FurnitureGeometry, n: int, rng: np.random.Generator) -> np.ndarray:
    """(<= n, 3) furniture points for projection fitting: the convex-hull vertices (they decide the
    unoccluded rectangle) plus random others (for partly occluded views)."""
    P = np.asarray(furn.points)
    if len(P) <= n:
        return P
    try:
        from scipy.spatial import ConvexHull

        hv = ConvexHull(P).vertices
    except Exception:  # flat furniture: no hull
        hv = np.zeros(0, np.int64)
    hv = hv[:n]
    rest = np.setdiff1d(np.arange(len(P)), hv)
    extra = rng.choice(rest, min(n - len(hv), len(rest)), replace=False)
    return P[np.concatenate([hv, np.sort(extra)])]


def expected_object_rect(mask_rect, padding: float, padding_px: float, camera) -> np.ndarray:
    """Where the object's visible rectangle is expected inside M's rectangle (u0, v0, u1, v1): users
    draw M with a slight margin, so each side is moved in by ``padding`` times the object's extent
    plus ``padding_px`` pixels; sides on the image border stay (an open mask is cut by the border)."""
    u0, v0, u1, v1 = (float(x) for x in mask_rect)
    W, H = camera.width, camera.height
    du = ((u1 - u0) - 2 * padding_px) * padding / (1 + 2 * padding) + padding_px
    dv = ((v1 - v0) - 2 * padding_px) * padding / (1 + 2 * padding) + padding_px
    r = np.array([u0 + (du if u0 > 0 else 0), v0 + (dv if v0 > 0 else 0),
                  u1 - (du if u1 < W - 1 else 0), v1 - (dv if v1 < H - 1 else 0)])
    return np.round(r).astype(np.int64)


def support_heights(geom: SceneGeometry, furn: FurnitureGeometry, xy: np.ndarray) -> np.ndarray:
    """Object-origin z (N,) at world xy (N, 2) so that the bottom rests on the floor (or the top
    touches the ceiling for ceiling objects)."""
    if furn.support == "ceiling":
        return geom.support.ceiling_z(xy) - furn.bounds[1, 2]
    return geom.support.floor_z(xy) - furn.bounds[0, 2]


def projection_fit(geom: SceneGeometry, pts: np.ndarray, t: np.ndarray, yaw: np.ndarray, mask_rect: np.ndarray,
                   eps: float, chunk: int = 1024):
    """How well each pose's z-buffered projection fits M: (iou (N,), rect (N, 4)) of the visible
    bounding rectangle against M's rectangle."""
    ious, rects = [], []
    for a in range(0, len(t), chunk):
        W = pose_points(pts, t[a:a + chunk], yaw[a:a + chunk])
        vis, pix, _, _ = zbuffer_visibility(geom.camera, W, geom.depth, geom.mask, eps)
        r = visible_rect(pix, vis, geom.camera.width)
        rects.append(r)
        ious.append(D.rect_iou(r, mask_rect))
    return np.concatenate(ious), np.concatenate(rects)


def top_distinct(order: np.ndarray, t: np.ndarray, yaw: np.ndarray, k: int, min_dist: float, min_yaw: float) -> list:
    """Greedy non-maximum suppression: up to k indices from ``order`` (best first) whose poses differ
    from every kept one by >= min_dist metres in xy or >= min_yaw radians in yaw."""
    keep: list = []
    kt = np.zeros((0, 2))
    ky = np.zeros(0)
    for i in order:
        if len(keep):
            near = np.hypot(*(kt - t[i, :2]).T) < min_dist
            if np.any(near & (np.abs(wrap_angle(ky - yaw[i])) < min_yaw)):
                continue
        keep.append(int(i))
        kt = np.vstack([kt, t[i, :2]])
        ky = np.append(ky, yaw[i])
        if len(keep) >= k:
            break
    return keep


def snap_to_axes(yaw: np.ndarray, room_yaw: float, tol: float) -> np.ndarray:
    """Yaws (N,) within ``tol`` radians of a room axis (room_yaw + k pi/2) set exactly to it."""
    d = wrap_angle(4.0 * (np.asarray(yaw, float) - room_yaw)) / 4.0  # signed offset from the nearest axis
    return np.where(np.abs(d) < tol, yaw - d, yaw)


def yaw_bins(yaw: np.ndarray, room_yaw: float, n_between: int) -> np.ndarray:
    """Index (N,) of the nearest coarse yaw direction (``axis_yaws``) of each yaw."""
    k = 4 * (n_between + 1)
    return np.round(wrap_angle(np.asarray(yaw) - room_yaw) / (2 * np.pi / k)).astype(np.int64) % k


def dedupe(order: np.ndarray, t: np.ndarray, yaw: np.ndarray, k: int, cell: float, yaw_cell: float) -> np.ndarray:
    """Up to k indices from ``order`` (best first), at most one per (cell x cell m, yaw_cell rad) bin:
    a vectorised, grid-based version of ``top_distinct`` for large candidate sets."""
    key = np.stack([np.floor(t[order, 0] / cell), np.floor(t[order, 1] / cell),
                    np.floor(wrap_angle(yaw[order]) / yaw_cell)], 1).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return order[np.sort(first)[:k]]


def candidate_descriptors(geom: SceneGeometry, furn: FurnitureGeometry, prior: FurniturePrior, t, yaw, checks,
                          iou) -> dict:
    """Named per-candidate descriptors (N,) each, from the checks and the scene geometry."""
    half = 0.5 * (furn.bounds[1, :2] - furn.bounds[0, :2])
    wd = D.wall_distances(geom.walls, t, yaw, half)
    fr = checks["frustum"]
    u0, v0, u1, v1 = geom.frustum.corners_uv[0].tolist() + geom.frustum.corners_uv[2].tolist()
    mrect = np.array([u0 + 0.5, v0 + 0.5, u1 - 0.5, v1 - 0.5])
    edges = D.rect_edge_errors(fr.rect, mrect, max(mrect[2] - mrect[0], mrect[3] - mrect[1]) + 1)
    prof = D.bev_profile(geom.bev, t, yaw)
    out = {
        "fit_iou": iou, "overflow": fr.value, "coverage": fr.coverage, "inside_frustum": fr.inside,
        "edge_left": edges[:, 0], "edge_top": edges[:, 1], "edge_right": edges[:, 2], "edge_bottom": edges[:, 3],
        "wall_back": wd[:, 0], "wall_front": wd[:, 1], "wall_left": wd[:, 2], "wall_right": wd[:, 3],
        "axis_align": D.axis_alignment(yaw, geom.room_yaw), "faces_camera": D.faces_camera(t, yaw, geom.camera.center),
        "collision": checks["collision"].value, "collides": checks["collision"].collides * 1.0,
        "hidden": checks["free_space"].hidden, "behind_structure": checks["free_space"].behind_structure,
        "support_gap": checks["support"].value, "wall_pen": checks["walls"].value,
        "cam_dist": np.linalg.norm(t[:, :2] - geom.camera.center[:2], axis=1),
    }
    out.update(prof)
    out.update(D.furniture_front_back(geom.bev, t, yaw))
    out["faces_nearest_furniture"] = D.faces_nearest_furniture(geom.bev, t, yaw)
    out["n_failed"] = sum((~checks[c].passed) * 1.0 for c in ("collision", "free_space", "support", "frustum", "walls"))
    return out


def heuristic_score(desc: dict, category: str, weights: HeuristicWeights = HeuristicWeights(),
                    wall_categories=WALL_CATEGORIES, seat_categories=SEAT_CATEGORIES) -> np.ndarray:
    """The ``geo`` ranking score (N,), higher is better:
    fit * IoU(visible rectangle, M) + feasible * [all checks pass] - per_failed_check * #failed
    + back_to_wall * exp(-max(back gap, 0) / 0.15) (wall-type categories only)
    + faces_camera * max(cos(front, to camera), 0) + axis * cos(4 (yaw - room yaw)) + ahead_free * share
    of free floor in front (seats instead: faces_furniture * share of blocked floor in front +
    furniture_front_back * (share of furniture straight ahead - share straight behind): a seat faces
    its table or desk and does not turn its back on it)."""
    w = weights
    s = w.fit * desc["fit_iou"] + w.feasible * (desc["n_failed"] == 0) - w.per_failed_check * desc["n_failed"]
    if category in wall_categories:
        s = s + w.back_to_wall * np.exp(-np.maximum(desc["wall_back"], 0.0) / 0.15)
    s = s + w.faces_camera * np.maximum(desc["faces_camera"], 0.0) + w.axis * desc["axis_align"]
    if category in seat_categories:
        return (s + w.faces_furniture * desc["ahead_blocked"]
                + w.furniture_front_back * (desc["furniture_ahead"] - desc["furniture_behind"]))
    return s + w.ahead_free * desc["ahead_free"]


def _checks_json(checks: dict, i: int) -> dict:
    c = checks
    fr = c["frustum"]
    return {
        "support": {"pass": bool(c["support"].passed[i]), "gap_m": float(c["support"].value[i]),
                    "support_z": float(c["support"].support_z[i])},
        "collision": {"pass": bool(c["collision"].passed[i]), "occupied_share": float(c["collision"].value[i])},
        "free_space": {"pass": bool(c["free_space"].passed[i]), "hidden_share": float(c["free_space"].hidden[i]),
                       "behind_structure_share": float(c["free_space"].behind_structure[i])},
        "frustum": {"pass": bool(fr.passed[i]), "overflow_ratio": float(fr.value[i]),
                    "mask_coverage": float(fr.coverage[i]), "visible_rect": [int(x) for x in fr.rect[i]]},
        "wall": {"pass": bool(c["walls"].passed[i]), "penetration_p95_m": float(c["walls"].value[i])},
    }


@dataclass
class CandidateSet:
    """Everything the ranking sees about one case's checked candidates (N of them): t (N, 3), yaw (N,),
    checks (geometry.check_all output), desc (name -> (N,)), plus the analysed scene and furniture."""

    t: np.ndarray
    yaw: np.ndarray
    checks: dict
    desc: dict
    geom: SceneGeometry
    furn: FurnitureGeometry
    prior: FurniturePrior
    n_generated: int
    fallbacks: list


class Placer:
    """Reusable geometry-first placer. ``ranker`` is None for the heuristic (method "geo") or any
    object with ``score_candidates(CandidateSet, heuristic=(N,)) -> (N,)`` (the learned scorer,
    "geo+scorer"), which is handed this placer's heuristic score to blend in if it wants."""

    def __init__(self, config: PlacerConfig | None = None, ranker=None, method: str | None = None):
        self.config = config or PlacerConfig()
        self.ranker = ranker
        self.method = method or ("geo" if ranker is None else "geo+scorer")

    # -- stages
    def _coarse_poses(self, geom: SceneGeometry, furn: FurnitureGeometry, rng, fallbacks: list):
        """Coarse candidates: a translation grid over the support region times the axis yaws. For a
        ceiling object under an unseen ceiling, the top height is sampled too (``free_z``)."""
        cfg = self.config
        h = float(furn.bounds[1, 2] - furn.bounds[0, 2])
        radius = 0.5 * float(np.linalg.norm(furn.bounds[1, :2] - furn.bounds[0, :2]))
        cam_xy = geom.camera.center[None, :2]
        free_z = furn.support == "ceiling" and geom.support.ceiling_source != "ransac"
        if furn.support == "ceiling":
            if free_z:
                floor = float(geom.support.floor_z(cam_xy)[0])
                # the ceiling is at least as high as anything seen
                lo = max(geom.camera.center[2] + 0.2, floor + cfg.min_ceiling_height, float(geom.points[:, 2].max()))
                tops = np.arange(lo, max(lo, floor + cfg.max_ceiling_height) + 1e-9, cfg.ceiling_step)
            else:
                tops = geom.support.ceiling_z(cam_xy)
            slabs = [(float(z) - h, float(z)) for z in tops]
        else:
            z_lo = float(geom.support.floor_z(cam_xy)[0])
            slabs = [(z_lo, z_lo + h)]
        yaws = axis_yaws(geom.room_yaw, cfg.n_between_yaws)
        # the object stands in front of what is seen around M, but may be anywhere nearer than that
        # (a pendant hangs well in front of the walls around it): search from near_min to z_far
        fr = replace(geom.frustum, z_near=min(geom.frustum.z_near, cfg.geometry.frustum.near_min))
        T = []
        for z_lo, z_hi in slabs:
            region = support_region(fr, z_lo, z_hi, buffer=radius)
            if region.is_empty:
                continue
            xy = grid_in_polygon(region, cfg.coarse_spacing, max(cfg.max_translations // len(slabs), 16), rng)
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

    def candidates(self, scene: SceneObservation, furniture: FurniturePrior, seed: int = 0,
                   timings: dict | None = None) -> CandidateSet:
        """Analyse the scene, generate and fit candidates, run the checks on the best ones."""
        cfg = self.config
        tm = {} if timings is None else timings
        t0 = time.perf_counter()
        geom = analyze_scene(scene, replace(cfg.geometry, seed=seed))
        furn = prepare_furniture(furniture, cfg.geometry.contact_tol, cfg.geometry.sample_spacing)
        tm["scene_analysis"] = time.perf_counter() - t0
        rng = np.random.default_rng(seed)
        fallbacks = list(geom.fallbacks)

        t1 = time.perf_counter()
        pts = fit_points(furn, cfg.n_fit_points, rng)
        T, Y, free_z = self._coarse_poses(geom, furn, rng, fallbacks)
        mrect = expected_object_rect(scene.mask_rect, cfg.mask_padding, cfg.mask_padding_px, scene.camera)
        eps = cfg.geometry.zbuffer_eps
        iou, _ = projection_fit(geom, pts, T, Y, mrect, eps)
        tm["coarse"] = time.perf_counter() - t1
        n_generated = len(T)

        t1 = time.perf_counter()
        allT, allY, allI = [T], [Y], [iou]
        order = np.argsort(-iou, kind="stable")
        # the projection barely tells front from back (a box fits M equally well either way), so keep
        # the best of every coarse yaw direction: the ranking decides between them
        ybin = yaw_bins(Y, geom.room_yaw, cfg.n_between_yaws)
        seeds = np.concatenate([top_distinct(order[ybin[order] == b], T, Y, cfg.n_refine, cfg.coarse_spacing * 1.5,
                                             np.radians(20)) for b in np.unique(ybin)]).astype(np.int64)
        st, sy, siou = T[seeds], Y[seeds], iou[seeds]
        step = cfg.refine_step
        for _ in range(cfg.refine_rounds):
            rt, ry, parent = local_grid(st, sy, step, cfg.refine_n, cfg.refine_yaw_step, cfg.refine_n_yaw)
            if not free_z:  # otherwise each candidate keeps the height it was sampled at
                rt[:, 2] = support_heights(geom, furn, rt[:, :2])
            ri, _ = projection_fit(geom, pts, rt, ry, mrect, eps)
            allT.append(rt)
            allY.append(ry)
            allI.append(ri)
            n_g = len(rt) // max(len(st), 1)
            best = ri.reshape(len(st), n_g).argmax(1) + np.arange(len(st)) * n_g
            better = ri[best] > siou
            st = np.where(better[:, None], rt[best], st)
            sy = np.where(better, ry[best], sy)
            siou = np.maximum(siou, ri[best])
            step *= 0.5
        if cfg.seat_bearing_yaws and furniture.category in cfg.seat_categories:
            by, found = D.furniture_bearing(geom.bev, st)
            if found.any():
                bt, byw, _ = local_grid(st[found], by[found], cfg.refine_step, 1, cfg.refine_yaw_step,
                                        cfg.refine_n_yaw)
                if not free_z:
                    bt[:, 2] = support_heights(geom, furn, bt[:, :2])
                allT.append(bt)
                allY.append(byw)
                allI.append(projection_fit(geom, pts, bt, byw, mrect, eps)[0])
        T, Y, iou = np.concatenate(allT), np.concatenate(allY), np.concatenate(allI)
        n_generated += len(T) - n_generated
        tm["refine"] = time.perf_counter() - t1

        t1 = time.perf_counter()
        if cfg.axis_snap > 0:  # furniture a few degrees off the room axes stands on them
            Y = snap_to_axes(Y, geom.room_yaw, cfg.axis_snap)
        order = np.argsort(-iou, kind="stable")
        ybin = yaw_bins(Y, geom.room_yaw, cfg.n_between_yaws)
        n_dir = 4 * (cfg.n_between_yaws + 1)
        pick = np.concatenate([dedupe(order[ybin[order] == b], T, Y, -(-cfg.n_checked // n_dir), 0.02, np.radians(2))
                               for b in np.unique(ybin)])
        T, Y, iou = T[pick], wrap_angle(Y[pick]), iou[pick]
        checks = check_all(geom, furn, T, Y, cfg.geometry)
        if free_z:  # the ceiling was not seen: its height came from the projection fit, unverifiable
            sc = checks["support"]
            checks["support"] = type(sc)(np.ones(len(T), bool), np.zeros(len(T)), sc.support_z)
            fallbacks.append("support:ceiling_height_from_projection")
        tm["checks"] = time.perf_counter() - t1
        t1 = time.perf_counter()
        desc = candidate_descriptors(geom, furn, furniture, T, Y, checks, iou)
        tm["descriptors"] = time.perf_counter() - t1
        return CandidateSet(T, Y, checks, desc, geom, furn, furniture, n_generated, fallbacks)

    def heuristic(self, cs: CandidateSet) -> np.ndarray:
        """(N,) the ``geo`` heuristic score of the candidates under this placer's configuration."""
        c = self.config
        return heuristic_score(cs.desc, cs.prior.category, c.weights, c.wall_categories, c.seat_categories)

    def rank(self, cs: CandidateSet) -> np.ndarray:
        """(N,) ranking scores, higher is better: the heuristic, or the ranker (which may blend in
        this placer's heuristic)."""
        if self.ranker is None:
            return self.heuristic(cs)
        return np.asarray(self.ranker.score_candidates(cs, heuristic=self.heuristic(cs)), dtype=np.float64)

    def place(self, scene: SceneObservation, furniture: FurniturePrior, k: int | None = None, seed: int = 0) -> Placement:
        """Place ``furniture`` in ``scene``: the best pose, its checks and k distinct alternatives.

        Never raises for an impossible request: if no candidate passes every check, the least
        violating is returned with ``feasible=False``.
        """
        return self.place_with_candidates(scene, furniture, k, seed)[0]

    def place_with_candidates(self, scene: SceneObservation, furniture: FurniturePrior, k: int | None = None,
                              seed: int = 0):
        """``place``, also returning the checked CandidateSet and its ranking scores (N,) (for pictures
        and analysis)."""
        if not isinstance(scene, SceneObservation):
            raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
        if not isinstance(furniture, FurniturePrior):
            raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(furniture).__name__}")
        k = self.config.k if k is None else int(k)
        if k < 1:
            raise GopiInputError("k", f"must be >= 1, got {k}")
        tm: dict = {}
        t0 = time.perf_counter()
        cs = self.candidates(scene, furniture, seed, tm)
        t1 = time.perf_counter()
        score = self.rank(cs)
        feasible = cs.desc["n_failed"] == 0
        # feasible candidates first, then by score; among infeasible ones, fewest failed checks first
        key = np.where(feasible, score + 1e6, score - 1e3 * cs.desc["n_failed"])
        order = np.argsort(-key, kind="stable")
        keep = top_distinct(order, cs.t, cs.yaw, k + 1, self.config.alt_min_dist, self.config.alt_min_yaw)
        tm["rank"] = time.perf_counter() - t1
        tm["total"] = time.perf_counter() - t0
        best = keep[0]
        alts = [Candidate(Pose(cs.t[i], cs.yaw[i]), float(score[i]), _checks_json(cs.checks, i)) for i in keep[1:]]
        g = cs.geom
        return Placement(
            pose=Pose(cs.t[best], cs.yaw[best]), score=float(score[best]), method=self.method,
            checks=_checks_json(cs.checks, best), alternatives=alts, timing_s=tm, feasible=bool(feasible[best]),
            fallbacks=list(cs.fallbacks),
            extra={"n_candidates": int(cs.n_generated), "n_checked": int(len(cs.t)), "n_feasible": int(feasible.sum()),
                   "room_yaw": float(g.room_yaw), "room_yaw_source": g.room_yaw_source,
                   "floor_source": g.support.floor_source, "ceiling_source": g.support.ceiling_source,
                   "frustum_z": [float(g.frustum.z_near), float(g.frustum.z_far)]}), cs, score


def place(scene: SceneObservation, furniture: FurniturePrior, method: str = "geo+scorer", k: int = 5, seed: int = 0,
          config: PlacerConfig | None = None) -> Placement:
    """Place furniture in a scene with a registered method (``gopi_geo.methods``): "geo" (heuristic
    ranking), "geo+scorer" (learned ranking), ... Returns a Placement (pose, score, checks, top-k
    alternatives, timings)."""
    import inspect

    from ..methods import get_method

    fn = get_method(method)
    params = inspect.signature(fn).parameters
    kw = {name: v for name, v in (("k", k), ("config", config)) if name in params}
    return fn(scene, furniture, seed, **kw)


def place_case(case_dir, method: str = "geo+scorer", k: int = 5, seed: int = 0, config: PlacerConfig | None = None) -> Placement:
    """``place`` on a case folder (the case format); loading time is added to ``timing_s["load"]``."""
    from ..io import load_case

    t0 = time.perf_counter()
    case = load_case(Path(case_dir))
    t_load = time.perf_counter() - t0
    pl = place(case.scene, case.furniture, method, k, seed, config)
    pl.timing_s["load"] = t_load
    return pl
