"""Scene analysis: one call per case that turns a SceneObservation into everything the batch checks
need (points, support planes, walls, room yaw, BEV map, occupancy grid + FCL OcTree, depth
free-space data, insertion frustum).

World z up (gravity -z), metres, radians; OpenCV camera.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import SceneConfig
from ..errors import GopiInputError
from ..types import SceneObservation
from .bev import BEVMap, bev_map
from .collision import OccupancyGrid, occupancy_grid
from .frustum import Frustum, insertion_frustum
from .level import level_camera, levelling
from .planes import SupportPlanes, fit_support_planes, plane_distance
from .pointcloud import backproject_valid, pixel_normals
from .projection import summed_area
from ..voxel import voxel_downsample
from .walls import Wall, detect_walls, room_yaw


@dataclass(frozen=True, eq=False)
class SceneGeometry:
    """The analysed scene.

    points (M, 3) world / colors (M, 3) uint8: P_s, valid depth outside M on the ``voxel_size`` grid.
    support: floor / ceiling planes and which fallback fired; walls: list of Wall; room_yaw (radians,
    modulo pi/2 in [-pi/4, pi/4)) and room_yaw_source; bev: BEVMap; grid: OccupancyGrid of the
    obstacle points with its FCL OcTree; depth (H, W) float32 masked depth (0 = unknown), mask (H, W)
    bool M, structure (H, W) bool (pixels seeing floor / ceiling / wall), mask_sat summed-area table
    of M; frustum: the insertion frustum; camera; fallbacks: human-readable list of the fallbacks
    used; timings_s: seconds per stage; frustum_rect: M's bounding rectangle (u0, v0, u1, v1);
    wall_extent_margin: metres a wall acts beyond its observed ends (``WallConfig.extent_margin``);
    level (3, 3): the rotation about the camera centre from the reported world into the levelled one
    everything here is expressed in (identity when the reported gravity was kept; ``geometry.level``),
    level_deg its angle.
    """

    points: np.ndarray
    colors: np.ndarray
    support: SupportPlanes
    walls: list
    room_yaw: float
    room_yaw_source: str
    bev: BEVMap
    grid: OccupancyGrid
    depth: np.ndarray
    mask: np.ndarray
    structure: np.ndarray
    mask_sat: np.ndarray
    frustum: Frustum
    camera: Any
    fallbacks: list
    timings_s: dict
    frustum_rect: tuple
    wall_extent_margin: float
    level: np.ndarray
    level_deg: float


def structure_masks(points: np.ndarray, support: SupportPlanes, walls: list[Wall], tol: float,
                    extent_margin: float):
    """Per-point masks (N,) bool of (N, 3) world points: (floor, ceiling, wall) = within ``tol`` of the
    plane or beyond it (below the floor, above the ceiling, behind or on a wall, within the wall's
    extent widened by ``extent_margin``)."""
    P = np.asarray(points, dtype=np.float64)
    floor = plane_distance(support.floor, P) <= tol
    ceil = plane_distance(support.ceiling, P) <= tol
    wall = np.zeros(len(P), bool)
    xy = np.ascontiguousarray(P[:, :2])
    for w in walls:
        wall |= (w.distance_xy(xy) <= tol) & w.spans(w.along(xy), extent_margin)
    return floor, ceil, wall


def pixel_stride(stride: int | None, width: int, target_columns: int) -> int:
    """The pixel stride of the scene analysis: ``stride``, or for None one that keeps about
    ``target_columns`` sampled columns whatever the resolution (320: 2 at 640x480, 6 at 1920x1080)."""
    if stride is None:
        return max(1, int(round(width / target_columns)))
    if int(stride) < 1:
        raise GopiInputError("pixel_stride", f"must be >= 1 or None, got {stride!r}")
    return int(stride)


def analyze_scene(scene: SceneObservation, config: SceneConfig = SceneConfig(), seed: int = 0) -> SceneGeometry:
    """Analyse one masked RGB-D scene (see SceneGeometry). Deterministic for a given ``seed``."""
    if not isinstance(scene, SceneObservation):
        raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
    cfg = config
    tm: dict = {}
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    cam = scene.camera
    depth = scene.depth
    stride = pixel_stride(cfg.pixel_stride, cam.width, cfg.target_columns)
    if stride > 1:
        sub = np.zeros(depth.shape, bool)
        sub[stride // 2::stride, stride // 2::stride] = True
        P, rows, cols = backproject_valid(depth, cam, sub)
    else:
        P, rows, cols = backproject_valid(depth, cam)
    if len(P) == 0:
        raise GopiInputError("depth", f"no valid depth outside the mask on the analysed pixels (every {stride}th)")
    # the working volume: only nonsense intrinsics put a point (depth <= MAX_DEPTH_M) this far from the
    # camera; dropping those bounds every grid below (BEV map, height bins, occupancy) whatever the input
    far = np.abs(P - cam.center).max(1) > cfg.working_half_size
    if far.any():
        P, rows, cols = P[~far], rows[~far], cols[~far]
        fallbacks_early = [f"working_volume:dropped {int(far.sum())} points beyond {cfg.working_half_size:g} m"]
    else:
        fallbacks_early = []
    if len(P) == 0:
        raise GopiInputError("depth", f"no valid depth within {cfg.working_half_size:g} m of the camera (check K)")
    C = scene.rgb[rows, cols]
    tm["backproject"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    sel = rng.choice(len(P), cfg.n_analysis, replace=False) if len(P) > cfg.n_analysis else np.arange(len(P))
    sel.sort()
    normals, n_ok = pixel_normals(depth, cam, rows[sel], cols[sel], cfg.normal_step, cfg.normal_max_jump)
    tm["normals"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    fallbacks = fallbacks_early
    # its own random stream: the rest of the analysis stays seeded as before
    R_level, level_deg, note = levelling(P[sel], np.random.default_rng(seed), cfg.level)
    if level_deg:
        c = cam.center
        P = (P - c) @ R_level.T + c
        normals = normals @ R_level.T
        cam = level_camera(cam, R_level)
    if note:
        fallbacks.append(note)
    S = P[sel]
    tm["level"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    pts, colors = voxel_downsample(P, cfg.voxel_size, C) if cfg.voxel_size else (P, C)
    tm["downsample"] = time.perf_counter() - t1

    t1 = time.perf_counter()
    support = fit_support_planes(S, cam.center, cfg.support)
    tm["support_planes"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    margin = cfg.walls.extent_margin
    f_m, c_m, _ = structure_masks(S, support, [], cfg.structure_tol, margin)
    walls = detect_walls(S[~f_m & ~c_m], cam.center, rng, cfg.walls)
    yaw, yaw_src = room_yaw(walls, normals[n_ok], cfg.walls)
    tm["walls_axes"] = time.perf_counter() - t1

    t1 = time.perf_counter()
    f_m, c_m, w_m = structure_masks(P, support, walls, cfg.structure_tol, margin)
    struct = f_m | c_m | w_m
    structure = np.zeros(depth.shape, bool)
    structure[rows, cols] = struct
    if stride > 1:  # every pixel takes the label of the sampled pixel of its stride x stride block
        blocks = structure[stride // 2::stride, stride // 2::stride]
        full = np.repeat(np.repeat(blocks, stride, 0), stride, 1)[: depth.shape[0], : depth.shape[1]]
        structure = np.zeros(depth.shape, bool)
        structure[: full.shape[0], : full.shape[1]] = full
        structure &= depth > 0
    obstacle = ~struct
    tm["structure"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    grid = occupancy_grid(P[obstacle], cfg.collision_res, build_fcl=cfg.build_fcl, max_dense_cells=cfg.max_dense_cells)
    tm["occupancy"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    bev = bev_map(P, f_m & ~c_m & ~w_m, w_m, obstacle, walls, cfg.bev_cell, cfg.bev_margin, margin)
    frustum = insertion_frustum(depth, scene.mask, cam, cfg.frustum)
    mask_sat = summed_area(scene.mask)
    tm["bev_frustum"] = time.perf_counter() - t1
    tm["total"] = time.perf_counter() - t0

    if support.floor_source != "ransac":
        fallbacks.append(f"floor:{support.floor_source}")
    if support.ceiling_source != "ransac":
        fallbacks.append(f"ceiling:{support.ceiling_source}")
    if yaw_src != "walls":
        fallbacks.append(f"room_yaw:{yaw_src}")
    if frustum.source != "ring":
        fallbacks.append(f"frustum_depth:{frustum.source}")
    for a in (pts, colors, structure, mask_sat):
        a.setflags(write=False)
    return SceneGeometry(pts, colors, support, walls, yaw, yaw_src, bev, grid, depth, scene.mask, structure,
                         mask_sat, frustum, cam, fallbacks, tm, scene.mask_rect, margin, R_level, level_deg)
