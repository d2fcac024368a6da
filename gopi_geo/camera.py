"""The OpenCV pinhole camera and the validators of the arrays it holds.

Frames and units (the case format): world right-handed, metres, z up; camera x right, y down,
z forward; pixel (u, v) = (column, row), integer coordinates are pixel centres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import GopiInputError

# OpenCV camera axes (x right, y down, z forward) -> x right, y forward, z up (a level camera's upright frame)
UPRIGHT_FROM_OPENCV = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def as_array(value, name: str, shape: tuple, dtype=np.float64) -> np.ndarray:
    """Convert ``value`` to a finite array of ``shape`` (None = any size) or raise GopiInputError."""
    try:
        arr = np.array(value, dtype=dtype)  # always a copy
    except (TypeError, ValueError) as exc:
        raise GopiInputError(name, f"cannot be read as a numeric array ({exc})") from None
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "x".join("N" if s is None else str(s) for s in shape)
        raise GopiInputError(name, f"expected shape {want}, got {'x'.join(map(str, arr.shape)) or 'scalar'}")
    if np.issubdtype(arr.dtype, np.floating) and not np.all(np.isfinite(arr)):
        raise GopiInputError(name, "contains NaN or inf")
    return arr


def check_intrinsics(K, name: str = "K") -> np.ndarray:
    """Validate a 3x3 OpenCV pinhole matrix (no skew, positive focal lengths); return a float64 copy."""
    K = as_array(K, name, (3, 3))
    if not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0.0 or K[0, 1] != 0.0:
        raise GopiInputError(name, f"not a pinhole matrix [[fx,0,cx],[0,fy,cy],[0,0,1]]: {K.tolist()}")
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise GopiInputError(name, f"focal lengths must be positive and K invertible (fx={K[0, 0]}, fy={K[1, 1]})")
    return K


def check_rigid(T, name: str, tol: float = 1e-5) -> np.ndarray:
    """Validate a 4x4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1); return a copy."""
    T = as_array(T, name, (4, 4))
    R = T[:3, :3]
    if not np.allclose(T[3], [0, 0, 0, 1], atol=tol):
        raise GopiInputError(name, f"last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    with np.errstate(over="ignore", invalid="ignore"):  # 1e308 entries: not a rotation, no RuntimeWarning
        rigid = np.allclose(R.T @ R, np.eye(3), atol=tol) and np.linalg.det(R) >= 0
    if not rigid:
        raise GopiInputError(name, "not a rigid transform: the 3x3 block is not a rotation (orthonormal, det +1)")
    return T


# ----------------------------------------------------------------------------- Camera
@dataclass(frozen=True, eq=False)
class Camera:
    """An OpenCV pinhole camera.

    K: (3, 3) intrinsics; T_world_from_camera: (4, 4) camera-to-world rigid transform (for a
    furniture view the "world" is the object frame); width, height: image size in pixels.
    Pixel (u, v) = (column, row); integer coordinates are pixel centres.
    """

    K: np.ndarray
    T_world_from_camera: np.ndarray
    width: int
    height: int

    def __post_init__(self):
        object.__setattr__(self, "K", check_intrinsics(self.K))
        object.__setattr__(self, "T_world_from_camera", check_rigid(self.T_world_from_camera, "T_world_from_camera"))
        for nm in ("width", "height"):
            v = getattr(self, nm)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v <= 0:
                raise GopiInputError(nm, f"must be a positive integer, got {v!r}")
            object.__setattr__(self, nm, int(v))
        self.K.setflags(write=False)
        self.T_world_from_camera.setflags(write=False)

    # -- derived
    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    @property
    def R_world_from_camera(self) -> np.ndarray:
        """(3, 3) rotation camera -> world."""
        return self.T_world_from_camera[:3, :3]

    @property
    def center(self) -> np.ndarray:
        """(3,) camera centre in world coordinates, metres."""
        return self.T_world_from_camera[:3, 3].copy()

    @property
    def T_camera_from_world(self) -> np.ndarray:
        """(4, 4) world-to-camera transform."""
        R, t = self.R_world_from_camera, self.T_world_from_camera[:3, 3]
        T = np.eye(4)
        T[:3, :3] = R.T
        T[:3, 3] = -R.T @ t
        return T

    # -- geometry
    def world_to_camera(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) world points -> (..., 3) camera-frame points."""
        P = np.asarray(points, dtype=np.float64)
        return (P - self.T_world_from_camera[:3, 3]) @ self.R_world_from_camera

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project (..., 3) world points. Returns uv (..., 2) pixels and z (...,) depth in metres.

        Points with z <= 0 (behind the camera) get uv = NaN.
        """
        Pc = self.world_to_camera(points)
        z = Pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * Pc[..., 0] / z + self.cx
            v = self.fy * Pc[..., 1] / z + self.cy
        uv = np.stack([u, v], -1)
        uv[z <= 0] = np.nan
        return uv, z

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) pixels -> (..., 3) world ray directions scaled so that camera z = 1.

        The point at depth d along pixel uv is ``center + d * rays(uv)``.
        """
        uv = np.asarray(uv, dtype=np.float64)
        d_cam = np.stack([(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy,
                          np.ones(uv.shape[:-1])], -1)
        return d_cam @ self.R_world_from_camera.T

    def backproject(self, uv: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """(..., 2) pixels and (...,) depths (metres along camera z) -> (..., 3) world points."""
        return self.center + np.asarray(depth, dtype=np.float64)[..., None] * self.rays(uv)

    def backproject_depth(self, depth: np.ndarray, valid: np.ndarray | None = None):
        """Back-project a depth map. depth: (H, W) metres; valid: optional (H, W) bool.

        Returns (points (N, 3) world, rows (N,), cols (N,)) for pixels with finite depth > 0 that
        are also ``valid``.
        """
        depth = np.asarray(depth)
        if depth.shape != (self.height, self.width):
            raise GopiInputError("depth", f"shape {depth.shape} does not match camera {self.height}x{self.width}")
        ok = np.isfinite(depth) & (depth > 0)
        if valid is not None:
            ok &= valid
        rows, cols = np.nonzero(ok)
        uv = np.stack([cols, rows], -1).astype(np.float64)
        return self.backproject(uv, depth[rows, cols]), rows, cols

    def to_json(self) -> dict:
        return {"width": self.width, "height": self.height, "K": self.K.tolist(),
                "T_world_from_camera": self.T_world_from_camera.tolist()}
