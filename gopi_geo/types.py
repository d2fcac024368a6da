"""Core data types: Camera, Pose, SceneObservation, FurnitureView, FurniturePrior, Placement.

Frames and units (the case format): world right-handed, metres, z up (gravity -z); camera OpenCV
(x right, y down, z forward); depth in metres along the camera z axis; object frame with origin at
the bottom-centre of the object, z up, front along +x. All arrays are NumPy; shapes are documented
per field. Constructors validate their input and raise ``GopiInputError`` naming the field, and copy
what they keep, so nothing the caller passed is modified.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .camera import Camera, as_array, check_intrinsics, check_rigid  # noqa: F401  (re-exported)
from .config import MAX_DEPTH_M
from .validate import check_depth_unit
from .errors import GopiInputError
from .transforms import rot_z, wrap_angle  # noqa: F401  (re-exported)

SUPPORTS = ("floor", "ceiling")


# ----------------------------------------------------------------------------- Pose
@dataclass(frozen=True, eq=False)
class Pose:
    """An upright furniture pose: t (3,) world position of the object origin (metres) and yaw
    (radians about world +z, wrapped to [-pi, pi)). T_world_from_object = [[Rz(yaw), t], [0, 1]];
    the object's front (+x) points along (cos yaw, sin yaw, 0)."""

    t: np.ndarray
    yaw: float = 0.0

    def __post_init__(self):
        t = as_array(self.t, "pose.t", (3,))
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        y = float(self.yaw)
        if not math.isfinite(y):
            raise GopiInputError("pose.yaw", f"must be finite, got {self.yaw!r}")
        object.__setattr__(self, "yaw", wrap_angle(y))

    @property
    def matrix(self) -> np.ndarray:
        """(4, 4) T_world_from_object."""
        T = np.eye(4)
        T[:3, :3] = rot_z(self.yaw)
        T[:3, 3] = self.t
        return T

    @property
    def front(self) -> np.ndarray:
        """(3,) unit vector of the object's front in the world."""
        return np.array([math.cos(self.yaw), math.sin(self.yaw), 0.0])

    @classmethod
    def from_matrix(cls, T, tol: float = 1e-5) -> "Pose":
        """Pose from a (4, 4) rigid transform that only rotates about z."""
        T = check_rigid(T, "T_world_from_object", tol)
        R = T[:3, :3]
        if abs(R[2, 2] - 1.0) > tol:
            raise GopiInputError("T_world_from_object", "not upright: rotation is not about the z axis")
        return cls(T[:3, 3], math.atan2(R[1, 0], R[0, 0]))

    def compose(self, other: "Pose") -> "Pose":
        """self ∘ other: the pose whose matrix is self.matrix @ other.matrix."""
        return Pose(self.t + rot_z(self.yaw) @ other.t, self.yaw + other.yaw)

    def __matmul__(self, other: "Pose") -> "Pose":
        return self.compose(other)

    def inverse(self) -> "Pose":
        """The pose whose matrix is inv(self.matrix)."""
        return Pose(-(rot_z(-self.yaw) @ self.t), -self.yaw)

    def transform(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) object-frame points -> (..., 3) world points."""
        return np.asarray(points, dtype=np.float64) @ rot_z(self.yaw).T + self.t

    def to_json(self) -> dict:
        return {"t": [float(x) for x in self.t], "yaw": float(self.yaw)}

    @classmethod
    def from_json(cls, d: dict, name: str = "pose") -> "Pose":
        if not isinstance(d, dict) or "t" not in d or "yaw" not in d:
            raise GopiInputError(name, "expected an object {\"t\": [x, y, z], \"yaw\": rad}")
        return cls(as_array(d["t"], f"{name}.t", (3,)), d["yaw"])

    def __repr__(self) -> str:
        return f"Pose(t=[{self.t[0]:.3f}, {self.t[1]:.3f}, {self.t[2]:.3f}], yaw={self.yaw:.4f})"


# ----------------------------------------------------------------------------- scene
@dataclass(frozen=True, eq=False)
class SceneObservation:
    """One masked RGB-D frame.

    rgb: (H, W, 3) uint8; depth: (H, W) float32 metres along camera z, 0 = invalid; mask: (H, W)
    bool, True = the user's insertion region M; camera: the scene Camera (world frame).
    On construction NaN/inf depth and depth beyond ``config.MAX_DEPTH_M`` (15 m, the maximum indoor
    range) become 0 and RGB-D inside M is invalidated (rgb 0, depth 0): whatever the caller holds
    there is treated as unknown.
    """

    rgb: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    camera: Camera
    name: str = ""

    def __post_init__(self):
        cam = self.camera
        if not isinstance(cam, Camera):
            raise GopiInputError("camera", f"expected a Camera, got {type(cam).__name__}")
        H, W = cam.height, cam.width
        rgb = np.array(self.rgb)
        if rgb.ndim != 3 or rgb.shape[2] not in (3, 4) or rgb.shape[:2] != (H, W):
            raise GopiInputError("rgb", f"expected shape {H}x{W}x3 (camera size), got {'x'.join(map(str, rgb.shape))}")
        if rgb.dtype != np.uint8:
            raise GopiInputError("rgb", f"expected uint8, got {rgb.dtype}")
        rgb = np.ascontiguousarray(rgb[..., :3])
        depth = np.array(self.depth, dtype=np.float32)
        if depth.shape != (H, W):
            raise GopiInputError("depth", f"expected shape {H}x{W} (camera size), got {'x'.join(map(str, depth.shape))}")
        check_depth_unit(depth, "depth")
        mask = np.array(self.mask)
        if mask.shape != (H, W):
            raise GopiInputError("mask", f"expected shape {H}x{W} (camera size), got {'x'.join(map(str, mask.shape))}")
        mask = mask.astype(bool)
        n = int(mask.sum())
        if n == 0:
            raise GopiInputError("mask", "is empty: mark the insertion region with nonzero pixels")
        if n == mask.size:
            raise GopiInputError("mask", "covers the whole image: no observed scene is left")
        finite = np.isfinite(depth)
        if np.any(depth[finite] < 0):
            raise GopiInputError("depth", f"has negative values (min {float(depth[finite].min()):.4g} m)")
        depth[~finite | (depth > MAX_DEPTH_M)] = 0.0  # beyond the maximum indoor range: no reading
        depth[mask] = 0.0
        rgb[mask] = 0
        if not np.any(depth > 0):
            raise GopiInputError("depth", "no valid depth outside the mask")
        for a in (rgb, depth, mask):
            a.setflags(write=False)
        object.__setattr__(self, "rgb", rgb)
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "mask", mask)

    @property
    def valid(self) -> np.ndarray:
        """(H, W) bool: pixels with observed depth (outside M, depth > 0)."""
        return self.depth > 0

    @property
    def mask_rect(self) -> tuple[int, int, int, int]:
        """Bounding rectangle of M as (u0, v0, u1, v1), inclusive pixel indices."""
        rows = np.flatnonzero(self.mask.any(1))
        cols = np.flatnonzero(self.mask.any(0))
        return int(cols[0]), int(rows[0]), int(cols[-1]), int(rows[-1])

    @property
    def open_mask(self) -> bool:
        """True when M's rectangle touches the image border."""
        u0, v0, u1, v1 = self.mask_rect
        return u0 == 0 or v0 == 0 or u1 == self.camera.width - 1 or v1 == self.camera.height - 1


# ----------------------------------------------------------------------------- furniture
@dataclass(frozen=True, eq=False)
class FurnitureView:
    """One RGB-D capture of the furniture. rgb (h, w, 3) uint8; depth (h, w) float32 metres, 0 =
    invalid (NaN, inf and depth beyond ``config.MAX_DEPTH_M`` become 0); mask (h, w) bool or None (None: every valid depth pixel is the object); camera: a Camera
    whose world frame is the object frame (its T is T_object_from_camera)."""

    rgb: np.ndarray
    depth: np.ndarray
    mask: np.ndarray | None
    camera: Camera

    def __post_init__(self):
        H, W = self.camera.height, self.camera.width
        rgb = np.array(self.rgb)
        if rgb.ndim != 3 or rgb.shape[:2] != (H, W) or rgb.dtype != np.uint8:
            raise GopiInputError("view.rgb", f"expected {H}x{W}x3 uint8, got {rgb.shape} {rgb.dtype}")
        depth = np.array(self.depth, dtype=np.float32)
        if depth.shape != (H, W):
            raise GopiInputError("view.depth", f"expected shape {H}x{W}, got {depth.shape}")
        check_depth_unit(depth, "view.depth")
        finite = np.isfinite(depth)
        if np.any(depth[finite] < 0):
            raise GopiInputError("view.depth", "has negative values")
        depth[~finite | (depth > MAX_DEPTH_M)] = 0.0
        mask = None
        if self.mask is not None:
            mask = np.array(self.mask).astype(bool)
            if mask.shape != (H, W):
                raise GopiInputError("view.mask", f"expected shape {H}x{W}, got {mask.shape}")
        object.__setattr__(self, "rgb", np.ascontiguousarray(rgb[..., :3]))
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "mask", mask)

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Object-frame points (N, 3) and colours (N, 3) uint8 of the valid (masked) pixels."""
        pts, r, c = self.camera.backproject_depth(self.depth, self.mask)
        return pts, self.rgb[r, c]


@dataclass(frozen=True, eq=False)
class FurniturePrior:
    """The furniture to insert, in its object frame (origin bottom-centre, z up, front +x).

    points: (N, 3) float64 fused surface points, metres; colors: (N, 3) uint8; category: str;
    support: "floor" | "ceiling"; views: tuple of FurnitureView (may be empty); mesh: optional
    trimesh.Trimesh in the object frame. Build one with ``gopi_geo.furniture.from_views`` /
    ``from_mesh`` / ``from_points``, which fuse the points.
    """

    points: np.ndarray
    colors: np.ndarray
    category: str
    support: str = "floor"
    views: tuple = ()
    mesh: Any = None
    name: str = ""

    def __post_init__(self):
        if self.support not in SUPPORTS:
            raise GopiInputError("support", f"must be 'floor' or 'ceiling', got {self.support!r}")
        if not isinstance(self.category, str) or not self.category:
            raise GopiInputError("category", f"must be a non-empty string, got {self.category!r}")
        pts = np.array(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise GopiInputError("furniture.points", f"expected shape Nx3, got {pts.shape}")
        cols = np.array(self.colors)
        if cols.shape != pts.shape:
            raise GopiInputError("furniture.colors", f"expected shape {len(pts)}x3 (one per point), got {cols.shape}")
        keep = np.all(np.isfinite(pts), axis=1)
        pts, cols = pts[keep], cols[keep]
        if len(pts) == 0:
            raise GopiInputError("furniture.points", "the furniture has no valid points")
        if cols.dtype != np.uint8:
            c = cols.astype(np.float64)
            cols = np.clip(np.round(c * 255.0 if c.max(initial=0) <= 1.0 else c), 0, 255).astype(np.uint8)
        pts.setflags(write=False)
        cols.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "colors", cols)
        object.__setattr__(self, "views", tuple(self.views))

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) min and max corner of the points, object frame."""
        if self.mesh is not None:
            return np.asarray(self.mesh.bounds, dtype=np.float64)
        return np.stack([self.points.min(0), self.points.max(0)])

    @property
    def size(self) -> np.ndarray:
        """(3,) extent along object x (depth, front-back), y (width), z (height), metres."""
        b = self.bounds
        return b[1] - b[0]

    @property
    def height(self) -> float:
        return float(self.size[2])


# ----------------------------------------------------------------------------- placement
@dataclass
class Candidate:
    """One scored pose with the checks behind it. checks: {name: {"pass": bool, ...measured values}}."""

    pose: Pose
    score: float
    checks: dict = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return all(bool(c.get("pass", True)) for c in self.checks.values())

    def to_json(self) -> dict:
        return {"pose": self.pose.to_json(), "score": float(self.score), "checks": _jsonable(self.checks)}

    @classmethod
    def from_json(cls, d: dict) -> "Candidate":
        return cls(Pose.from_json(d["pose"]), float(d.get("score", 0.0)), dict(d.get("checks", {})))


@dataclass(frozen=True, eq=False)
class CandidateTrace:
    """The checked candidates behind a placement, for pictures and analysis (never written to
    placement.json): t (N, 3) metres, yaw (N,) radians, score (N,) ranking score, feasible (N,) bool;
    geometry: the analysed scene they were checked against (a ``geometry.scene.SceneGeometry``: walls,
    frustum, support planes), or None."""

    t: np.ndarray
    yaw: np.ndarray
    score: np.ndarray
    feasible: np.ndarray
    geometry: Any = None


@dataclass
class Placement:
    """The result of a placement: best pose, score, its checks, top-k alternatives, timings.

    Serialises to and from the case format's ``placement.json``; ``warnings`` (written when there
    are any) name implausible inputs (``gopi_geo.validate``), and a placement with warnings is never
    feasible; ``trace`` (the checked candidates,
    a CandidateTrace or None) is kept in memory only, for pictures.
    """

    pose: Pose
    score: float
    method: str
    checks: dict = field(default_factory=dict)
    alternatives: list = field(default_factory=list)  # list[Candidate]
    timing_s: dict = field(default_factory=dict)
    feasible: bool = True
    fallbacks: list = field(default_factory=list)
    extra: dict = field(default_factory=dict)
    trace: CandidateTrace | None = None
    warnings: list = field(default_factory=list)  # "FIELD: problem" of inputs that make the result untrustworthy

    def to_json(self) -> dict:
        d = {
            "pose": self.pose.to_json(),
            "T_world_from_object": self.pose.matrix.tolist(),
            "score": float(self.score),
            "method": self.method,
            "checks": _jsonable(self.checks),
            "alternatives": [a.to_json() for a in self.alternatives],
            "timing_s": {k: float(v) for k, v in self.timing_s.items()},
            "feasible": bool(self.feasible),
            "fallbacks": list(self.fallbacks),
        }
        if self.warnings:
            d["warnings"] = [str(w) for w in self.warnings]
        if self.extra:
            d["extra"] = _jsonable(self.extra)
        return d

    @classmethod
    def from_json(cls, d: dict) -> "Placement":
        if not isinstance(d, dict) or "pose" not in d:
            raise GopiInputError("placement", "expected an object with a 'pose' field")
        return cls(
            pose=Pose.from_json(d["pose"]),
            score=float(d.get("score", 0.0)),
            method=str(d.get("method", "")),
            checks=dict(d.get("checks", {})),
            alternatives=[Candidate.from_json(a) for a in d.get("alternatives", [])],
            timing_s={k: float(v) for k, v in d.get("timing_s", {}).items()},
            feasible=bool(d.get("feasible", True)),
            fallbacks=list(d.get("fallbacks", [])),
            extra=dict(d.get("extra", {})),
            warnings=[str(w) for w in d.get("warnings", [])],
        )

    def save(self, path) -> None:
        """Write ``placement.json`` to ``path`` atomically (temporary file, fsync, rename: never a torn file)."""
        from .io.atomic import atomic_write_text

        atomic_write_text(path, json.dumps(self.to_json(), indent=2))

    @classmethod
    def load(cls, path) -> "Placement":
        from .io.jsonio import read_json

        return cls.from_json(read_json(path))


def as_pose(p, field: str = "placement") -> Pose:
    """The Pose of a Placement, or the Pose itself; GopiInputError naming ``field`` for anything else."""
    if isinstance(p, Placement):
        return p.pose
    if isinstance(p, Pose):
        return p
    raise GopiInputError(field, f"expected a Placement or a Pose, got {type(p).__name__}")


def _jsonable(x):
    """Recursively convert NumPy scalars/arrays and dataclasses to JSON-ready Python values."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x)
    if isinstance(x, Pose):
        return x.to_json()
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _jsonable(dataclasses.asdict(x))
    return x
