"""Collision of a posed furniture with the observed scene, and free-space reasoning from the depth.

World z up, metres, radians. Candidate poses are arrays t (N, 3) (object origin = bottom centre)
and yaw (N,) about +z.

Collision pipeline (``check_collision``):
1. The scene's *obstacle* points (the scene minus floor, ceiling and wall inliers, which the
   support and wall checks handle) occupy voxels of ``resolution`` metres on the octomap grid
   (voxel k = [k * res, (k + 1) * res)); they form a NumPy occupancy grid (dense within a bounded
   number of voxels, sparse sorted voxel keys beyond) and an FCL OcTree with exactly the same cells.
2. The furniture is shrunk by ``contact_tol`` on every face of its bounding box (anisotropic scaling
   about the box centre): touching a surface is not a collision. Its BVH (mesh, or convex hull of its
   fused points) and a set of sample points (its points on a ``sample_spacing`` grid) are built
   once per furniture (``prepare_furniture``) and reused for every pose.
3. NumPy prefilter: a pose with a sample point in an occupied voxel collides (the point is on or in
   the furniture, so this never contradicts FCL, and it also catches a voxel wholly inside the
   furniture, which a surface-vs-voxel test misses).
4. The survivors go to FCL (one furniture CollisionObject moved by ``setTransform``), which finds
   surface contacts between sample points.
Because an occupied voxel may stick out of the observed surface by up to ``resolution``, a
penetration deeper than ``contact_tol`` is always detected and a touching contact (gap >= 0) never
is when ``contact_tol >= resolution`` (the defaults: 0.03 m both).

Free space (``check_free_space``): observed points are surfaces. A posed furniture point that
projects outside M onto a pixel with valid depth and lies more than ``margin`` behind it along the
ray is inside or behind something (occupied or unknown). Behind a wall, floor or ceiling pixel it
is impossible; behind anything else it may be a legitimate occlusion, so only a large hidden share
fails.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import Camera
from ..config import CheckConfig, FurnitureConfig
from ..errors import GopiInputError
from ..transforms import rotate_xy
from ..types import FurniturePrior
from .octree import KEY_OFFSET, fcl_octree
from .projection import project_posed
from ..voxel import voxel_downsample


SAT_FACTOR = 2  # the summed-volume table works on 2x2x2 voxel blocks (8x less to build)


def check_poses(t, yaw) -> tuple[np.ndarray, np.ndarray]:
    """Validate candidate poses: t (N, 3) or (3,), yaw (N,) or scalar -> float64 (N, 3), (N,)."""
    T = np.array(t, dtype=np.float64)
    Y = np.array(yaw, dtype=np.float64)
    if T.ndim == 1:
        T = T[None]
    if T.ndim != 2 or T.shape[1] != 3:
        raise GopiInputError("t", f"expected shape Nx3, got {T.shape}")
    Y = np.broadcast_to(Y.reshape(-1) if Y.ndim else Y, (len(T),)).copy() if Y.size in (1, len(T)) else None
    if Y is None:
        raise GopiInputError("yaw", f"expected {len(T)} yaws, got shape {np.shape(yaw)}")
    if not (np.all(np.isfinite(T)) and np.all(np.isfinite(Y))):
        raise GopiInputError("t/yaw", "contain NaN or inf")
    return T, Y


# ----------------------------------------------------------------------------- furniture
@dataclass(frozen=True, eq=False)
class FurnitureGeometry:
    """Per-furniture data built once and reused across poses (object frame, metres).

    points (P, 3): sample points (the furniture's points on a ``sample_spacing`` grid, unshrunk);
    coll_points (P, 3): the same shrunk by ``contact_tol`` (for collision and free space);
    bounds (2, 3): bounding box of the furniture; footprint (F, 2): xy samples of the shrunk
    footprint rectangle (for the wall check); fcl_object: an ``fcl.CollisionObject`` of the shrunk
    BVH (mesh, or the convex hull of the points), moved by ``setTransform``; support "floor" |
    "ceiling"; contact_tol metres.
    """

    points: np.ndarray
    coll_points: np.ndarray
    bounds: np.ndarray
    footprint: np.ndarray
    fcl_object: Any
    support: str
    contact_tol: float


def _shrink(points: np.ndarray, bounds: np.ndarray, tol: float) -> np.ndarray:
    """Scale points about the bounding box centre so that each face moves in by ``tol`` metres
    (at most to half the box size)."""
    c = bounds.mean(0)
    size = bounds[1] - bounds[0]
    f = np.where(size > 0, np.maximum(size - 2 * tol, 0.5 * size) / np.where(size > 0, size, 1.0), 1.0)
    return c + (np.asarray(points, dtype=np.float64) - c) * f


def prepare_furniture(prior: FurniturePrior, config: FurnitureConfig = FurnitureConfig()) -> FurnitureGeometry:
    """Build the furniture's collision data once: sample points, shrunk BVH, footprint samples."""
    import fcl

    contact_tol, sample_spacing, footprint_n = config.contact_tol, config.sample_spacing, config.footprint_n

    if not isinstance(prior, FurniturePrior):
        raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(prior).__name__}")
    bounds = prior.bounds
    pts, _ = voxel_downsample(prior.points, sample_spacing)
    coll = _shrink(pts, bounds, contact_tol)
    mesh = prior.mesh if config.use_mesh else None
    if mesh is not None and len(getattr(mesh, "faces", ())):
        V, F = np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
    else:
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(prior.points)
            V, F = prior.points[hull.vertices], None
            remap = np.full(len(prior.points), -1)
            remap[hull.vertices] = np.arange(len(hull.vertices))
            F = remap[hull.simplices]
        except (QhullError, ValueError):  # flat or degenerate furniture: its box
            import trimesh

            box = trimesh.creation.box(extents=np.maximum(bounds[1] - bounds[0], 1e-3))
            V, F = np.asarray(box.vertices) + bounds.mean(0), np.asarray(box.faces)
    V = _shrink(V, bounds, contact_tol)
    bvh = fcl.BVHModel()
    bvh.beginModel(len(F), len(V))
    bvh.addSubModel(V, F)
    bvh.endModel()
    obj = fcl.CollisionObject(bvh, fcl.Transform())
    lo, hi = _shrink(bounds, bounds, contact_tol)[:, :2]
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], footprint_n), np.linspace(lo[1], hi[1], footprint_n))
    fp = np.stack([gx.ravel(), gy.ravel()], 1)
    for a in (pts, coll, fp):
        a.setflags(write=False)
    return FurnitureGeometry(pts, coll, bounds, fp, obj, prior.support, float(contact_tol))


# ----------------------------------------------------------------------------- scene occupancy
@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Occupancy of the obstacle voxels over the box ``shape`` (nx, ny, nz) voxels from ``origin``:
    voxel (i, j, k) is the world cube ``[(origin + ijk) * res, (origin + ijk + 1) * res)``.

    Dense (occ (nx, ny, nz) bool) while the box has at most ``SceneConfig.max_dense_cells`` voxels,
    else sparse: keys, the sorted int64 flat indices ``(i * ny + j) * nz + k`` of the occupied voxels
    (occ None); the same answers either way, memory bounded by the number of points. origin (3,)
    int64 voxel index of cell 0; res metres; n_occupied; fcl_object: ``fcl.CollisionObject`` of the
    FCL OcTree of the same cells (None when no voxel is occupied); sat int32 summed-volume table of
    the occupancy coarsened by ``sat_factor`` per axis (SAT_FACTOR, or more so that it stays within
    the dense budget; a cell is occupied when any of its voxels is), for the conservative box test."""

    occ: np.ndarray | None
    origin: np.ndarray
    res: float
    n_occupied: int
    fcl_object: Any = None
    sat: np.ndarray | None = None
    shape: tuple = (1, 1, 1)
    keys: np.ndarray | None = None
    sat_factor: int = SAT_FACTOR

    @property
    def sparse(self) -> bool:
        return self.occ is None

    def lookup(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) world points -> (...,) bool, True inside an occupied voxel."""
        P = np.asarray(points)
        return self._lookup_axes(P[..., 0], P[..., 1], P[..., 2])

    def lookup_posed(self, points: np.ndarray, t: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Object-frame points (P, 3) at poses t (N, 3), yaw (N,) -> (N, P) bool occupied; fused and
        in float32 (no (N, P, 3) float64 temporaries)."""
        P = np.asarray(points, dtype=np.float32)
        c = np.cos(yaw).astype(np.float32)[:, None]
        s = np.sin(yaw).astype(np.float32)[:, None]
        T = np.asarray(t, dtype=np.float32)
        x, y = rotate_xy(P[:, 0], P[:, 1], c, s)
        x, y, z = x + T[:, 0:1], y + T[:, 1:2], P[:, 2] + T[:, 2:3]
        return self._lookup_axes(x, y, z)

    def _lookup_axes(self, x, y, z) -> np.ndarray:
        if self.n_occupied == 0:
            return np.zeros(np.shape(x), bool)
        inv = np.float32(1.0 / self.res)
        nx, ny, nz = self.shape
        ok = None
        idx = []
        for a, o, n in ((x, self.origin[0], nx), (y, self.origin[1], ny), (z, self.origin[2], nz)):
            f = a * inv - np.float32(o)  # voxel coordinate relative to cell 0
            inside = (f >= 0) & (f < n)
            ok = inside if ok is None else ok & inside
            idx.append(f.astype(np.int32 if self.occ is not None else np.int64))  # truncation == floor where inside
        flat = (idx[0] * ny + idx[1]) * nz + idx[2]
        np.copyto(flat, 0, where=~ok)
        if self.occ is not None:
            return ok & self.occ.reshape(-1)[flat]
        pos = np.minimum(np.searchsorted(self.keys, flat), len(self.keys) - 1)
        return ok & (self.keys[pos] == flat)

    def count_in_boxes(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Occupied coarse cells (N,) int64 meeting the world boxes [lo, hi] (N, 3), via the
        summed-volume table (O(1) per box). Conservative: 0 means no occupied voxel in the box."""
        if self.n_occupied == 0 or self.sat is None:
            return np.zeros(len(lo), np.int64)
        f = self.sat_factor
        shape = np.array(self.sat.shape) - 1
        a = np.clip((np.floor(np.asarray(lo) / self.res).astype(np.int64) - self.origin) // f, 0, shape)
        b = np.clip((np.floor(np.asarray(hi) / self.res).astype(np.int64) - self.origin) // f + 1, 0, shape)
        S = self.sat
        x0, y0, z0 = a.T
        x1, y1, z1 = b.T
        tot = (S[x1, y1, z1] - S[x0, y1, z1] - S[x1, y0, z1] - S[x1, y1, z0]
               + S[x0, y0, z1] + S[x0, y1, z0] + S[x1, y0, z0] - S[x0, y0, z0])
        return np.where(np.all(b > a, axis=1), tot, 0)


def occupancy_grid(points: np.ndarray, res: float, build_fcl: bool = True, max_dense_cells: int = 1 << 25) -> OccupancyGrid:
    """Occupancy grid (and FCL OcTree) of the voxels of ``res`` metres holding at least one of the
    (N, 3) world points: dense up to ``max_dense_cells`` voxels in the points' bounding box, sparse
    beyond (memory O(N) whatever the extent; see OccupancyGrid)."""
    import fcl

    P = np.asarray(points, dtype=np.float64)
    if len(P) == 0:
        return OccupancyGrid(np.zeros((1, 1, 1), bool), np.zeros(3, np.int64), float(res), 0, None)
    cols = [np.floor(P[:, d] * (1.0 / res)).astype(np.int64) for d in range(3)]  # column-wise: fast
    lo = np.array([c.min() for c in cols])
    rel = [c - l for c, l in zip(cols, lo)]
    shape = tuple(int(r.max()) + 1 for r in rel)
    cells = shape[0] * shape[1] * shape[2]  # Python ints: no overflow
    factor = SAT_FACTOR
    if cells <= max_dense_cells:
        occ = np.zeros(shape, bool)
        occ[rel[0], rel[1], rel[2]] = True
        occ_idx = np.nonzero(occ)
        keys = None
    else:  # sparse: the sorted flat keys; the summed-volume table coarse enough for the dense budget
        occ = None
        keys = np.unique((rel[0] * shape[1] + rel[1]) * shape[2] + rel[2])
        occ_idx = (keys // (shape[1] * shape[2]), (keys // shape[2]) % shape[1], keys % shape[2])
        while (-(-shape[0] // factor)) * (-(-shape[1] // factor)) * (-(-shape[2] // factor)) > max_dense_cells // 8:
            factor *= 2
    cs = tuple(-(-n // factor) for n in shape)
    sat = np.zeros((cs[0] + 1, cs[1] + 1, cs[2] + 1), np.int32)
    sat[1 + occ_idx[0] // factor, 1 + occ_idx[1] // factor, 1 + occ_idx[2] // factor] = 1
    for ax in range(3):
        np.cumsum(sat, axis=ax, out=sat)
    obj = None
    if build_fcl:
        keys3 = np.stack(occ_idx, 1) + lo + KEY_OFFSET
        obj = fcl.CollisionObject(fcl_octree(keys3, res), fcl.Transform())
    n_occ = int(occ.sum()) if occ is not None else len(keys)
    return OccupancyGrid(occ, lo, float(res), n_occ, obj, sat, shape, keys, factor)


# ----------------------------------------------------------------------------- checks
@dataclass(frozen=True)
class CollisionCheck:
    """Per-pose results, each (N,): passed bool (no collision); collides bool; value float (share of
    sample points inside occupied voxels, a penetration proxy); prefilter bool (collision decided
    by the NumPy grid, FCL not asked); n_fcl int: how many poses FCL saw (poses whose world AABB
    holds no occupied voxel are free without FCL)."""

    passed: np.ndarray
    collides: np.ndarray
    value: np.ndarray
    prefilter: np.ndarray
    n_fcl: int


def check_collision(grid: OccupancyGrid, furniture: FurnitureGeometry, t, yaw, use_fcl: bool = True) -> CollisionCheck:
    """Collision of the furniture at N poses (t (N, 3), yaw (N,)) with the scene's obstacle voxels."""
    import fcl

    T, Y = check_poses(t, yaw)
    n = len(T)
    # surely free: no occupied voxel in the posed (shrunk) furniture's world AABB -> no point lookup, no FCL
    b = _shrink(furniture.bounds, furniture.bounds, furniture.contact_tol)
    half = 0.5 * (b[1] - b[0])
    mid = 0.5 * (b[1] + b[0])
    c, s = np.cos(Y), np.sin(Y)
    centre = T + np.stack([*rotate_xy(mid[0], mid[1], c, s), np.full(n, mid[2])], 1)
    ext = np.stack([np.abs(c) * half[0] + np.abs(s) * half[1], np.abs(s) * half[0] + np.abs(c) * half[1],
                    np.full(n, half[2])], 1)
    near = np.flatnonzero(grid.count_in_boxes(centre - ext, centre + ext) > 0)
    value = np.zeros(n)
    pre = np.zeros(n, bool)
    if len(near) and len(furniture.coll_points):
        hits = grid.lookup_posed(furniture.coll_points, T[near], Y[near])
        value[near] = hits.mean(1)
        pre[near] = hits.any(1)
    collides = pre.copy()
    todo = near[~pre[near]] if (use_fcl and grid.fcl_object is not None) else np.zeros(0, np.int64)
    if len(todo):
        obj, scene_obj = furniture.fcl_object, grid.fcl_object
        req = fcl.CollisionRequest()
        for i in todo:
            R = np.array([[c[i], -s[i], 0.0], [s[i], c[i], 0.0], [0.0, 0.0, 1.0]])
            obj.setTransform(fcl.Transform(R, T[i]))
            collides[i] = fcl.collide(obj, scene_obj, req, fcl.CollisionResult()) > 0
    return CollisionCheck(~collides, collides, value, pre, int(len(todo)))


@dataclass(frozen=True)
class FreeSpaceCheck:
    """Per-pose results, each (N,): passed bool; hidden float (share of the furniture's points lying
    behind observed depth outside M, occupied or unknown space); behind_structure float (share behind
    a wall / floor / ceiling pixel, impossible space); n_tested int (points that fell on a pixel
    with valid depth outside M)."""

    passed: np.ndarray
    hidden: np.ndarray
    behind_structure: np.ndarray
    n_tested: np.ndarray


def check_free_space(camera: Camera, depth: np.ndarray, structure: np.ndarray, furniture: FurnitureGeometry,
                     t, yaw, config: CheckConfig = CheckConfig()) -> FreeSpaceCheck:
    """Free-space test of N poses against the masked scene depth (H, W) (0 inside M and where invalid).

    structure (H, W) bool marks pixels whose observed point is a wall, floor or ceiling inlier. A pose
    fails when more than ``max_behind_structure`` of its (shrunk) points lie more than ``free_margin``
    behind a structure pixel, or more than ``max_hidden`` behind any observed pixel (``config``).
    """
    margin, max_hidden, max_behind_structure = config.free_margin, config.max_hidden, config.max_behind_structure
    T, Y = check_poses(t, yaw)
    W = furniture.coll_points
    pix, z, ok = project_posed(camera, W, T, Y)
    d = np.asarray(depth).reshape(-1)[pix]
    tested = ok & (d > 0)
    behind = tested & (z > d + margin)
    struct = behind & np.asarray(structure, bool).reshape(-1)[pix]
    n = max(len(W), 1)
    hidden = behind.sum(1) / n
    bstruct = struct.sum(1) / n
    passed = (bstruct <= max_behind_structure) & (hidden <= max_hidden)
    return FreeSpaceCheck(passed, hidden, bstruct, tested.sum(1))
