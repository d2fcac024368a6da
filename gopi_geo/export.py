"""Export a placed result as a GLB (observed scene points + posed furniture) for any 3D viewer."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .config import EXPORT_VOXEL
from .voxel import voxel_downsample
from .types import FurniturePrior, Pose, SceneObservation


def placement_scene(scene: SceneObservation, furniture: FurniturePrior, pose: Pose, voxel_size: float = EXPORT_VOXEL):
    """A trimesh.Scene in world coordinates: the observed points outside M (voxel-averaged, with their
    colours) and the furniture at ``pose`` (its mesh when it has one, else its coloured points)."""
    import trimesh

    pts, rows, cols = scene.camera.backproject_depth(scene.depth, scene.valid)
    pts, col = voxel_downsample(pts, voxel_size, scene.rgb[rows, cols])
    alpha = np.full((len(pts), 1), 255, np.uint8)
    out = trimesh.Scene()
    out.add_geometry(trimesh.PointCloud(pts, colors=np.concatenate([col, alpha], 1)), node_name="observed_scene")
    if furniture.mesh is not None:
        m = furniture.mesh.copy()
        m.apply_transform(pose.matrix)
        out.add_geometry(m, node_name=f"furniture_{furniture.category}")
    else:
        fa = np.full((len(furniture.points), 1), 255, np.uint8)
        out.add_geometry(trimesh.PointCloud(pose.transform(furniture.points),
                                            colors=np.concatenate([furniture.colors, fa], 1)),
                         node_name=f"furniture_{furniture.category}")
    return out


# glTF is y-up: world (x, y, z) -> glTF (x, z, -y), a -90 degree turn about x
_Z_UP_TO_Y_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])


def export_glb(scene: SceneObservation, furniture: FurniturePrior, pose: Pose, path, voxel_size: float = EXPORT_VOXEL,
               y_up: bool = True) -> Path:
    """Write ``placement_scene`` as a binary glTF (.glb) file; returns the path. ``y_up`` turns the
    z-up world into glTF's y-up convention so viewers show the floor as the floor."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sc = placement_scene(scene, furniture, pose, voxel_size)
    if y_up:
        sc.apply_transform(_Z_UP_TO_Y_UP)
    path.write_bytes(sc.export(file_type="glb"))
    return path
