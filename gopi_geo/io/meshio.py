"""Mesh and point-cloud files (ply / obj / glb) via trimesh."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import GopiInputError


def read_mesh(path):
    """Read a triangle mesh (ply/obj/glb; scenes are concatenated) as a trimesh.Trimesh."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise GopiInputError(str(path), f"unreadable mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise GopiInputError(str(path), "mesh has no triangles (no valid points)")
    return mesh


def write_mesh(mesh, path) -> None:
    """Write a trimesh.Trimesh (format from the suffix)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    mesh.export(path)


def read_points(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read a point cloud .ply: (N, 3) float64 points and (N, 3) uint8 colours (None if absent)."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        obj = trimesh.load(path, process=False)
    except Exception as exc:
        raise GopiInputError(str(path), f"unreadable point cloud ({type(exc).__name__}: {exc})") from None
    pts = np.asarray(getattr(obj, "vertices", np.zeros((0, 3))), dtype=np.float64)
    if len(pts) == 0:
        raise GopiInputError(str(path), "point cloud has no points (no valid points)")
    cols = None
    c = getattr(obj, "colors", None)
    if c is None and hasattr(obj, "visual"):
        c = getattr(obj.visual, "vertex_colors", None)
    if c is not None and len(c) == len(pts):
        cols = np.asarray(c)[:, :3].astype(np.uint8)
    return pts, cols


def write_points(points: np.ndarray, colors: np.ndarray, path) -> None:
    """Write (N, 3) points (N >= 1) with (N, 3) uint8 colours as a binary .ply."""
    import trimesh

    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0:
        raise GopiInputError("points", f"expected a non-empty Nx3 array to write, got shape {P.shape}")
    if np.shape(colors) != P.shape:
        raise GopiInputError("colors", f"expected shape {len(P)}x3 (one per point), got {np.shape(colors)}")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    c = np.concatenate([np.asarray(colors, np.uint8), np.full((len(points), 1), 255, np.uint8)], 1)
    trimesh.PointCloud(np.asarray(points, dtype=np.float64), colors=c).export(path)
