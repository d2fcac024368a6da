"""Importing a real RGB-D capture as a case (what `gopi-geo import` does, as library functions).

The camera pose comes from SUN RGB-D extrinsics, a camera-to-world pose file, or, with neither,
from the depth (``geometry.gravity``: the largest up-facing plane, camera roughly upright). Every
source is checked against the up seen in the depth. Everything assumed goes to scene/import.json.
Reading the files is ``gopi_geo.io.importers``; the furniture comes from a furniture/ folder or
is given by the caller (the CLI builds one from the benchmark's catalogue).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

SOURCE_EXTRINSICS = "sunrgbd_extrinsics"
SOURCE_POSE = "pose_file"
SOURCE_SCENE = "scene_gravity"
POSE_NOTE = ("world frame taken as given, its z as up: 7-Scenes poses are NOT gravity-aligned (their world is "
             "a camera frame), TUM mocap worlds need not be either; see scene_up_angle_deg")


def capture_pose(frame, extrinsics=None, pose=None, seed: int = 0):
    """(T_world_from_camera (4, 4) world z up, provenance dict) of an imported ``frame``
    (``io.importers.read_frame``) from SUN RGB-D ``extrinsics`` (a file or folder), a camera-to-world
    ``pose`` file, or, with neither, the depth (``seed`` for its RANSAC); a given pose is compared
    with the up seen in the depth (provenance["scene_up_angle_deg"], degrees) as a check."""
    from .errors import GopiInputError
    from .geometry.gravity import angle_deg, estimate_gravity
    from .io.importers import pose_from_sunrgbd, read_pose, read_sunrgbd_extrinsics

    if extrinsics is not None and pose is not None:
        raise GopiInputError("--pose", "give at most one of --extrinsics and --pose")
    est = estimate_gravity(frame.depth, frame.K, seed=seed)
    if extrinsics is None and pose is None:
        return est.T_world_from_camera, est.provenance
    if extrinsics is not None:
        Rtilt, prov = read_sunrgbd_extrinsics(extrinsics)
        T = pose_from_sunrgbd(Rtilt)
        prov.update(source=SOURCE_EXTRINSICS, Rtilt=Rtilt.tolist(),
                    math="R_world_from_camera = Rtilt @ [[1,0,0],[0,0,1],[0,-1,0]] (OpenCV -> x right, y forward, "
                         "z up, then the annotated tilt); camera at the world origin (no position in the file)")
    else:
        T, prov = read_pose(pose)
        prov.update(source=SOURCE_POSE, note=POSE_NOTE)
    up_cam = T[:3, :3].T @ [0.0, 0.0, 1.0]
    prov["scene_up_angle_deg"] = round(angle_deg(up_cam, est.up_camera), 3)
    prov["scene_up_method"] = est.provenance["method"]
    return T, prov




def furniture_from_folder(category: str, furniture_dir):
    """(FurniturePrior, provenance) of a furniture/ folder used as ``category`` (an alias of one
    reads its rules): its support follows the category (a ceiling lamp hangs). GopiInputError for an
    unknown category."""
    from .categories import rule
    from .io import load_furniture
    from .validate import check_category

    category = check_category(category, "--category")  # the catalogue's spelling, case-insensitive
    prior = load_furniture(furniture_dir)
    prov = {"source": "folder", "dir": str(furniture_dir), "category_in_folder": prior.category,
            "support_in_folder": prior.support}
    if prior.category != category or prior.support != rule(category).support:
        prior = dataclasses.replace(prior, category=category, support=rule(category).support)
    return prior, prov


def write_capture(out, scene, prior, provenance: dict, force: bool = False) -> Path:
    """Write the case (``scene``, furniture ``prior``) to the folder ``out`` and ``provenance`` to
    scene/import.json. A non-empty ``out`` is refused unless ``force`` (then its old case files go:
    old views/, reference.json or placement.json would otherwise be read back with the new scene).

    The case is written into a hidden folder next to ``out`` first and moved in when complete, so
    that a failed write (a full disk, no permission) leaves no half case; a file-system error is a
    GopiInputError naming --out."""
    import os
    import shutil
    import tempfile

    from .errors import GopiInputError
    from .io import Case, save_case
    from .io.importers import write_import_record

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise GopiInputError("--out", f"{out} is a file, not a folder")
    if out.exists() and any(out.iterdir()) and not force:
        raise GopiInputError("--out", f"{out} is not empty (give --force to replace the case there)")
    tmp = None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp", dir=out.parent))
        save_case(Case(scene, prior, out.name), tmp)
        write_import_record(tmp, provenance)
        out.mkdir(exist_ok=True)
        for sub in ("scene", "furniture", "reference.json", "placement.json"):  # the old case's files go
            p = out / sub
            shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
        for item in sorted(tmp.iterdir()):
            os.replace(item, out / item.name)
    except OSError as exc:
        raise GopiInputError("--out", f"cannot write the case to {out}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None and tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return out
