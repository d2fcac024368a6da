"""Reading and writing insertion cases (the on-disk case format; see the README's "Case format").

CASE/scene/{rgb.png, depth.png|depth.npy, mask.png, camera.json}
CASE/furniture/{meta.json, views/NN_*, mesh.(ply|obj|glb), points.ply}
CASE/reference.json   (ground truth; read only by load_reference)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import furniture as fur
from ..config import FUSION_VOXEL
from ..errors import GopiInputError
from ..types import SUPPORTS, Camera, FurniturePrior, FurnitureView, Pose, SceneObservation, as_array
from ..validate import check_category, check_intrinsics
from .images import read_depth, read_mask, read_rgb, write_depth, write_mask, write_rgb
from .jsonio import read_json, require, write_json
from .meshio import read_mesh, read_points, write_mesh, write_points

MESH_NAMES = ("mesh.ply", "mesh.obj", "mesh.glb")
VIEW_FILES = ("rgb.png", "depth.png", "depth.npy", "mask.png", "camera.json")  # NN_<one of these> in views/


@dataclass
class Case:
    """One insertion case: the masked scene, the furniture to insert, and a name (the folder name)."""

    scene: SceneObservation
    furniture: FurniturePrior
    name: str = ""


@dataclass
class Reference:
    """Benchmark ground truth (reference.json). A placement method must never read it.

    pose: the reference Pose; floor_z, ceiling_z: metres; room_polygon: (N, 2) floor outline in
    world xy, counter-clockwise, inner wall faces; room_axis_yaw: radians (modulo pi/2); objects:
    other furniture as dicts {category, center (3,), size (3,), yaw}, where center is the box centre
    in world and size the extent along the object's x, y, z; open_mask: M touches the image border;
    extra: any further top-level fields, written back unchanged.
    """

    pose: Pose
    floor_z: float
    ceiling_z: float
    room_polygon: np.ndarray
    room_axis_yaw: float
    objects: list = field(default_factory=list)
    source: str = ""
    open_mask: bool = False
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        d = dict(self.extra)
        d.update({
            "pose": self.pose.to_json(), "floor_z": float(self.floor_z), "ceiling_z": float(self.ceiling_z),
            "room_polygon": np.asarray(self.room_polygon, dtype=float).tolist(),
            "room_axis_yaw": float(self.room_axis_yaw),
            "objects": [{"category": str(o["category"]), "center": [float(x) for x in o["center"]],
                         "size": [float(x) for x in o["size"]], "yaw": float(o["yaw"])} for o in self.objects],
            "source": self.source, "open_mask": bool(self.open_mask),
        })
        return d


# ----------------------------------------------------------------------------- cameras
def _camera(d: dict, where: str, T_key: str) -> Camera:
    for k in ("width", "height", "K", T_key):
        require(d, k, where)
    try:
        cam = Camera(d["K"], d[T_key], d["width"], d["height"])
    except GopiInputError as exc:
        field_ = T_key if exc.field == "T_world_from_camera" else exc.field
        raise GopiInputError(f"{where}: {field_}", exc.problem) from None
    check_intrinsics(cam.K, cam.width, cam.height, f"{where}: K")  # plausible for the image size
    return cam


def _camera_json(cam: Camera, T_key: str) -> dict:
    return {"width": cam.width, "height": cam.height, "K": cam.K.tolist(), T_key: cam.T_world_from_camera.tolist()}


def _same_size(arr: np.ndarray, cam: Camera, path: Path) -> None:
    if arr.shape[:2] != (cam.height, cam.width):
        raise GopiInputError(str(path), f"image is {arr.shape[1]}x{arr.shape[0]}, but the camera says "
                                        f"{cam.width}x{cam.height} (mismatched image sizes)")


def _depth_path(folder: Path, stem: str) -> Path:
    found = [p for p in (folder / f"{stem}.png", folder / f"{stem}.npy") if p.is_file()]
    if len(found) == 2:  # no silent choice between two depth maps
        raise GopiInputError(str(folder / f"{stem}.npy"), f"both {stem}.png and {stem}.npy exist: keep one of them")
    if found:
        return found[0]
    raise GopiInputError(str(folder / f"{stem}.png"), f"file is missing (nor {stem}.npy)")


# ----------------------------------------------------------------------------- load
def load_scene(scene_dir) -> SceneObservation:
    """Read CASE/scene/ into a SceneObservation (RGB-D inside the mask invalidated)."""
    d = Path(scene_dir)
    cam = _camera(read_json(d / "camera.json"), str(d / "camera.json"), "T_world_from_camera")
    rgb, mask = read_rgb(d / "rgb.png"), read_mask(d / "mask.png")
    dpath = _depth_path(d, "depth")
    depth = read_depth(dpath)
    for arr, p in ((rgb, d / "rgb.png"), (depth, dpath), (mask, d / "mask.png")):
        _same_size(arr, cam, p)
    try:
        return SceneObservation(rgb, depth, mask, cam, name=d.parent.name)
    except GopiInputError as exc:
        where = {"mask": d / "mask.png", "depth": dpath, "rgb": d / "rgb.png"}.get(exc.field, d)
        raise GopiInputError(f"{where} ({exc.field})", exc.problem) from None


def load_views(views_dir) -> list[FurnitureView]:
    """Read furniture/views/NN_{rgb.png, depth.png|npy, mask.png (optional), camera.json}, NN = 00, 01, ..."""
    d = Path(views_dir)
    ids = sorted({p.name.split("_", 1)[0] for p in d.glob("*_camera.json")})
    orphans = sorted(p.name for p in d.glob("*_*") if p.is_file() and p.name.split("_", 1)[0] not in ids
                     and p.name.split("_", 1)[1] in VIEW_FILES)
    if orphans:  # a view without its camera would be skipped silently
        i = orphans[0].split("_", 1)[0]
        raise GopiInputError(str(d / f"{i}_camera.json"), f"file is missing (the view {i} has {', '.join(o for o in orphans if o.startswith(i + '_'))})")
    views = []
    for i in ids:
        cam = _camera(read_json(d / f"{i}_camera.json"), str(d / f"{i}_camera.json"), "T_object_from_camera")
        rgb = read_rgb(d / f"{i}_rgb.png")
        dpath = _depth_path(d, f"{i}_depth")
        depth = read_depth(dpath)
        mpath = d / f"{i}_mask.png"
        mask = read_mask(mpath) if mpath.exists() else None
        for arr, p in ((rgb, d / f"{i}_rgb.png"), (depth, dpath), (mask, mpath)):
            if arr is not None:
                _same_size(arr, cam, p)
        try:
            views.append(FurnitureView(rgb, depth, mask, cam))
        except GopiInputError as exc:
            raise GopiInputError(f"{d / i}_* ({exc.field})", exc.problem) from None
    return views


def load_furniture(furniture_dir, voxel_size: float = FUSION_VOXEL) -> FurniturePrior:
    """Read CASE/furniture/ into a FurniturePrior: points fused from views/ if present, else sampled
    from the mesh, else read from points.ply. A mesh, when present, is kept for collision tests."""
    d = Path(furniture_dir)
    meta_path = d / "meta.json"
    meta = read_json(meta_path)
    category = require(meta, "category", str(meta_path))
    support = meta.get("support", "floor")
    if support not in SUPPORTS:
        raise GopiInputError(f"{meta_path}: support", f"must be 'floor' or 'ceiling', got {support!r}")
    if not isinstance(category, str) or not category:
        raise GopiInputError(f"{meta_path}: category", f"must be a non-empty string, got {category!r}")
    category = check_category(category, f"{meta_path}: category")  # the catalogue's spelling, or "other"
    name = str(meta.get("name", ""))
    meshes = [d / n for n in MESH_NAMES if (d / n).is_file()]
    if len(meshes) > 1:
        raise GopiInputError(str(meshes[1]), f"several meshes ({', '.join(m.name for m in meshes)}): keep one of them")
    mesh_path = meshes[0] if meshes else None
    mesh = read_mesh(mesh_path) if mesh_path else None
    views = load_views(d / "views") if (d / "views").is_dir() else []
    if views:
        try:
            return fur.from_views(views, category, support, voxel_size, mesh, name)
        except GopiInputError as exc:
            raise GopiInputError(f"{d / 'views'} ({exc.field})", exc.problem) from None
    if mesh is not None:
        return fur.from_mesh(mesh, category, support, voxel_size, name)
    if (d / "points.ply").is_file():
        pts, cols = read_points(d / "points.ply")
        return fur.from_points(pts, cols, category, support, voxel_size, name)
    raise GopiInputError(str(d), "no furniture geometry: expected views/, mesh.(ply|obj|glb) or points.ply")


def load_case(case_dir, voxel_size: float = FUSION_VOXEL) -> Case:
    """Read an insertion case folder (never its reference.json)."""
    d = Path(case_dir)
    if not d.is_dir():
        raise GopiInputError(str(d), "case folder is missing")
    return Case(load_scene(d / "scene"), load_furniture(d / "furniture", voxel_size), d.name)


def load_reference(case_dir) -> Reference:
    """Read CASE/reference.json (benchmark ground truth)."""
    path = Path(case_dir) / "reference.json"
    d = read_json(path)
    where = str(path)
    pose = Pose.from_json(require(d, "pose", where), f"{where}: pose")
    poly = as_array(require(d, "room_polygon", where), f"{where}: room_polygon", (None, 2))
    known = {"pose", "floor_z", "ceiling_z", "room_polygon", "room_axis_yaw", "objects", "source", "open_mask"}
    objects = []
    for i, o in enumerate(d.get("objects", [])):
        w = f"{where}: objects[{i}]"
        objects.append({"category": str(require(o, "category", w)),
                        "center": as_array(require(o, "center", w), f"{w}.center", (3,)),
                        "size": as_array(require(o, "size", w), f"{w}.size", (3,)),
                        "yaw": float(require(o, "yaw", w))})
    return Reference(pose, float(require(d, "floor_z", where)), float(require(d, "ceiling_z", where)), poly,
                     float(require(d, "room_axis_yaw", where)), objects, str(d.get("source", "")),
                     bool(d.get("open_mask", False)), {k: v for k, v in d.items() if k not in known})


# ----------------------------------------------------------------------------- save
def save_case(case: Case, case_dir, reference: Reference | None = None, depth_format: str = "png") -> Path:
    """Write a Case (and optionally its Reference) to ``case_dir`` in the case format.

    depth_format: "png" (uint16 millimetres) or "npy" (float32 metres). Furniture views are written
    to views/, the mesh (if any) to mesh.ply, and points.ply only when there are neither.
    """
    if depth_format not in ("png", "npy"):
        raise GopiInputError("depth_format", f"must be 'png' or 'npy', got {depth_format!r}")
    d = Path(case_dir)
    s, f = case.scene, case.furniture
    write_rgb(s.rgb, d / "scene" / "rgb.png")
    write_depth(s.depth, d / "scene" / f"depth.{depth_format}")
    write_mask(s.mask, d / "scene" / "mask.png")
    write_json(_camera_json(s.camera, "T_world_from_camera"), d / "scene" / "camera.json")
    meta = {"category": f.category, "support": f.support}
    if f.name:
        meta["name"] = f.name
    write_json(meta, d / "furniture" / "meta.json")
    for i, v in enumerate(f.views):
        vd = d / "furniture" / "views"
        write_rgb(v.rgb, vd / f"{i:02d}_rgb.png")
        write_depth(v.depth, vd / f"{i:02d}_depth.{depth_format}")
        if v.mask is not None:
            write_mask(v.mask, vd / f"{i:02d}_mask.png")
        write_json(_camera_json(v.camera, "T_object_from_camera"), vd / f"{i:02d}_camera.json")
    if f.mesh is not None:
        write_mesh(f.mesh, d / "furniture" / "mesh.ply")
    if not f.views and f.mesh is None:
        write_points(f.points, f.colors, d / "furniture" / "points.ply")
    if reference is not None:
        save_reference(reference, d)
    return d


def save_reference(reference: Reference, case_dir) -> None:
    """Write CASE/reference.json."""
    write_json(reference.to_json(), Path(case_dir) / "reference.json")
