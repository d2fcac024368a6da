"""Building a FurniturePrior: fuse multi-view RGB-D captures, or sample a mesh, into one
object-frame point cloud with colours."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .config import FUSION_VOXEL
from .errors import GopiInputError
from .voxel import voxel_downsample
from .types import FurniturePrior, FurnitureView


def fuse_views(views: Sequence[FurnitureView], voxel_size: float = FUSION_VOXEL) -> tuple[np.ndarray, np.ndarray]:
    """Back-project every view's valid (masked) depth into the object frame and voxel-average.

    Returns points (N, 3) float64 metres and colours (N, 3) uint8. Raises GopiInputError when no
    view has a valid pixel.
    """
    pts, cols = [], []
    for v in views:
        p, c = v.points()
        pts.append(p)
        cols.append(c)
    if not pts or sum(len(p) for p in pts) == 0:
        raise GopiInputError("furniture.views", "the furniture has no valid points (no valid depth inside any view's mask)")
    return voxel_downsample(np.concatenate(pts), voxel_size, np.concatenate(cols))


def mesh_surface_points(mesh, voxel_size: float = FUSION_VOXEL, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Sample a trimesh.Trimesh's surface densely (about 4 samples per voxel face) and voxel-average.

    Returns points (N, 3) float64 and colours (N, 3) uint8 (the mesh's face colours, grey if none).
    """
    import trimesh

    if mesh is None or len(getattr(mesh, "faces", ())) == 0 or not mesh.area > 0:
        raise GopiInputError("furniture.mesh", "the furniture mesh has no faces (no valid points)")
    n = int(np.clip(4.0 * mesh.area / voxel_size**2, 2_000, 400_000))
    pts, face_idx = trimesh.sample.sample_surface(mesh, n, seed=seed)
    visual = mesh.visual
    if getattr(visual, "kind", None) == "texture":
        try:  # bake the texture to per-vertex colours
            visual = visual.to_color()
        except Exception:  # a texture that cannot be sampled: fall back to grey
            visual = None
    if visual is not None and getattr(visual, "kind", None) in ("face", "vertex"):
        fc = np.asarray(visual.face_colors)[:, :3]
    else:
        fc = np.full((len(mesh.faces), 3), 160, np.uint8)
    return voxel_downsample(np.asarray(pts), voxel_size, fc[face_idx].astype(np.uint8))


def from_views(views: Sequence[FurnitureView], category: str, support: str = "floor", voxel_size: float = FUSION_VOXEL,
               mesh=None, name: str = "") -> FurniturePrior:
    """FurniturePrior from V >= 1 RGB-D views (their cameras' world frame is the object frame)."""
    pts, cols = fuse_views(views, voxel_size)
    return FurniturePrior(pts, cols, category, support, tuple(views), mesh, name)


def from_mesh(mesh, category: str, support: str = "floor", voxel_size: float = FUSION_VOXEL, name: str = "",
              seed: int = 0) -> FurniturePrior:
    """FurniturePrior from a trimesh.Trimesh already in the object frame."""
    pts, cols = mesh_surface_points(mesh, voxel_size, seed)
    return FurniturePrior(pts, cols, category, support, (), mesh, name)


def from_points(points: np.ndarray, colors: np.ndarray | None, category: str, support: str = "floor",
                voxel_size: float | None = FUSION_VOXEL, name: str = "") -> FurniturePrior:
    """FurniturePrior from an object-frame point cloud (N, 3) with optional colours (N, 3) (grey
    when None), voxel-averaged on ``voxel_size`` metres (None: every point)."""
    P = np.asarray(points, dtype=np.float64)
    C = np.full(P.shape, 160, np.uint8) if colors is None else colors
    prior = FurniturePrior(P, C, category, support, (), None, name)  # validates, drops non-finite points
    if not voxel_size:
        return prior
    P, C = voxel_downsample(prior.points, voxel_size, prior.colors)
    return FurniturePrior(P, C, category, support, (), None, name)
