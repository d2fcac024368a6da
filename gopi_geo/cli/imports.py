"""`gopi-geo import`: one real RGB-D capture -> a case folder (scene/, furniture/, scene/import.json).

The camera pose comes from SUN RGB-D extrinsics (--extrinsics), a camera-to-world pose file
(--pose), or, with neither, from the depth (``geometry.gravity``: the largest up-facing plane,
camera roughly upright). Without --furniture the furniture is a new instance of --category from the
benchmark's procedural catalogue. Everything assumed is written to scene/import.json.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import click

from ..io.importers import DEPTH_FORMATS

SOURCE_EXTRINSICS = "sunrgbd_extrinsics"
SOURCE_POSE = "pose_file"
SOURCE_SCENE = "scene_gravity"
POSE_NOTE = ("world frame taken as given, its z as up: 7-Scenes poses are NOT gravity-aligned (their world is "
             "a camera frame), TUM mocap worlds need not be either; see scene_up_angle_deg")


def _frame(rgb, depth, depth_format, intrinsics, k_values, hfov, k_for):
    from ..io.importers import intrinsics_from_values, parse_numbers, read_frame

    K = None if k_values is None else intrinsics_from_values(*parse_numbers(k_values, 4, "--K"), name="--K")
    return read_frame(rgb, depth, depth_format, K=K, intrinsics_path=intrinsics, hfov_deg=hfov, k_for=k_for)


def _pose(frame, extrinsics, pose, seed):
    """(T_world_from_camera (4, 4), provenance) from the chosen source; the other sources are compared
    with the up seen in the depth (scene_up_angle_deg) as a check."""
    from ..errors import GopiInputError
    from ..geometry.gravity import angle_deg, estimate_gravity
    from ..io.importers import pose_from_sunrgbd, read_pose, read_sunrgbd_extrinsics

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


def _mask(mask, mask_png, width, height):
    from ..errors import GopiInputError
    from ..io.importers import mask_from_rect, parse_numbers, read_mask_png

    if (mask is None) == (mask_png is None):
        raise GopiInputError("--mask", "give exactly one of --mask x0,y0,x1,y1 and --mask-png FILE")
    if mask is not None:
        rect = [int(v) for v in parse_numbers(mask, 4, "--mask")]
        return mask_from_rect(rect, width, height), {"source": "rectangle (inclusive pixels)", "rect": rect}
    return read_mask_png(mask_png, width, height), {"source": "png", "file": str(mask_png)}


def _furniture(category, furniture_dir, seed):
    from ..categories import ALIASES, CATEGORIES, UNKNOWN, rule
    from ..errors import GopiInputError

    if rule(category) is UNKNOWN:
        raise GopiInputError("--category", f"unknown category {category!r}; known: {', '.join(CATEGORIES)} "
                                           f"(and {', '.join(ALIASES)})")
    if furniture_dir is not None:
        from ..io import load_furniture

        prior = load_furniture(furniture_dir)
        prov = {"source": "folder", "dir": str(furniture_dir), "category_in_folder": prior.category,
                "support_in_folder": prior.support}
        # the category decides where it stands (a ceiling lamp hangs): the folder's support follows it
        if prior.category != category or prior.support != rule(category).support:
            prior = dataclasses.replace(prior, category=category, support=rule(category).support)
        return prior, prov
    import numpy as np

    from ..bench.generator import furniture_models
    from ..furniture import from_mesh

    category = ALIASES.get(category, category)
    mesh = furniture_models.build(category, np.random.default_rng(seed)).to_trimesh()
    prior = from_mesh(mesh, category, furniture_models.SUPPORT[category], name=f"catalogue {category} seed {seed}")
    return prior, {"source": "benchmark catalogue (gopi_geo.bench.generator.furniture_models.build)", "seed": seed,
                   "size_m": [round(float(v), 4) for v in prior.size]}


@click.command("import")
@click.argument("rgb", type=click.Path(path_type=Path, dir_okay=False))
@click.argument("depth", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--depth-format", required=True, type=click.Choice(DEPTH_FORMATS),
              help="mm: uint16 PNG millimetres; tum: uint16 PNG / 5000; sunrgbd: bit-rotated uint16 PNG; "
                   "arkit: low-resolution uint16 mm upsampled to the RGB; npy: float32 metres")
@click.option("--intrinsics", type=click.Path(path_type=Path),
              help="K file: SUN RGB-D intrinsics.txt (9 numbers), JSON {fx, fy, cx, cy} or .npy 3x3")
@click.option("--K", "k_values", metavar="FX,FY,CX,CY", help="intrinsics in pixels")
@click.option("--hfov", type=float, metavar="DEG", help="no intrinsics known: ASSUME this horizontal field of view")
@click.option("--k-for", type=click.Choice(["auto", "rgb", "depth"]), default="auto", show_default=True,
              help="arkit: which image the given K describes (auto: from its principal point)")
@click.option("--extrinsics", type=click.Path(path_type=Path),
              help="SUN RGB-D extrinsics file or extrinsics/ folder (gravity from the annotated tilt)")
@click.option("--pose", type=click.Path(path_type=Path, dir_okay=False),
              help="camera-to-world pose (4x4 text, TUM line or .npy) in a world with z up")
@click.option("--mask", metavar="X0,Y0,X1,Y1", help="insertion rectangle, inclusive pixels of the RGB")
@click.option("--mask-png", type=click.Path(path_type=Path, dir_okay=False), help="insertion mask PNG (nonzero = M)")
@click.option("--category", required=True, help="furniture category (gopi_geo.categories)")
@click.option("--furniture", "furniture_dir", type=click.Path(path_type=Path, file_okay=False),
              help="a furniture/ folder to use instead of a catalogue instance")
@click.option("--out", required=True, type=click.Path(path_type=Path, file_okay=False), help="case folder to write")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0), help="catalogue instance, RANSAC")
@click.option("--force", is_flag=True, help="write into a non-empty --out (its old case files are removed first)")
def import_cmd(rgb, depth, depth_format, intrinsics, k_values, hfov, k_for, extrinsics, pose, mask, mask_png,
               category, furniture_dir, out, seed, force):
    """Import one real RGB-D frame (RGB and DEPTH files) as a case folder --out."""
    from importlib.metadata import version

    from ..errors import GopiInputError
    from ..io import Case, save_case
    from ..io.importers import write_import_record
    from ..types import Camera, SceneObservation

    if out.exists() and any(out.iterdir()):
        if not force:  # old views/, reference.json or placement.json would survive and be read back
            raise GopiInputError("--out", f"{out} is not empty (give --force to replace the case there)")
    frame = _frame(rgb, depth, depth_format, intrinsics, k_values, hfov, k_for)
    H, W = frame.depth.shape
    M, mask_prov = _mask(mask, mask_png, W, H)
    T, pose_prov = _pose(frame, extrinsics, pose, seed)
    try:
        scene = SceneObservation(frame.rgb, frame.depth, M, Camera(frame.K, T, W, H), name=out.name)
    except GopiInputError as exc:
        where = {"mask": "--mask" if mask is not None else str(mask_png), "depth": str(depth)}.get(exc.field, exc.field)
        raise GopiInputError(where, exc.problem) from None
    prior, fur_prov = _furniture(category, furniture_dir, seed)
    if force and out.exists():
        import shutil

        for sub in ("scene", "furniture", "reference.json", "placement.json"):
            p = out / sub
            shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
    save_case(Case(scene, prior, out.name), out)
    prov = dict(frame.provenance, tool=f"gopi-geo {version('gopi-geo')} import", pose=pose_prov, mask=mask_prov,
                furniture=dict(fur_prov, category=category, support=prior.support))
    write_import_record(out, prov)
    click.echo(f"imported {rgb.name} -> {out} ({W}x{H}, pose: {pose_prov['source']}, "
               f"intrinsics: {frame.provenance['intrinsics']['source']}, {category})")
