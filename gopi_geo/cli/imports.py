"""`gopi-geo import`: one real RGB-D capture -> a case folder (scene/, furniture/, scene/import.json).

A thin layer over ``gopi_geo.capture`` (pose, furniture folder, writing) and ``gopi_geo.io.importers``
(reading). Without --furniture the furniture is a new instance of --category from the benchmark's
procedural catalogue (the only reason this needs the CLI layer, which may import gopi_geo.bench).
"""
from __future__ import annotations

from pathlib import Path

import click

from ..io.importers import DEPTH_FORMATS

def _frame(rgb, depth, depth_format, intrinsics, k_values, hfov, k_for):
    from ..io.importers import intrinsics_from_values, parse_numbers, read_frame

    K = None if k_values is None else intrinsics_from_values(*parse_numbers(k_values, 4, "--K"), name="--K")
    return read_frame(rgb, depth, depth_format, K=K, intrinsics_path=intrinsics, hfov_deg=hfov, k_for=k_for)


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
    from ..capture import furniture_from_folder
    from ..categories import ALIASES, OTHER
    from ..errors import GopiInputError
    from ..validate import check_category

    category = check_category(category, "--category")  # case-insensitive, as the case reader
    if furniture_dir is not None:
        return furniture_from_folder(category, furniture_dir)
    if category == OTHER:
        raise GopiInputError("--category", f"'{OTHER}' has no catalogue instance: give --furniture FOLDER")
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

    from ..capture import capture_pose, write_capture
    from ..errors import GopiInputError
    from ..types import Camera, SceneObservation

    if out.exists() and any(out.iterdir()) and not force:  # checked before the work, and again when writing
        raise GopiInputError("--out", f"{out} is not empty (give --force to replace the case there)")
    frame = _frame(rgb, depth, depth_format, intrinsics, k_values, hfov, k_for)
    H, W = frame.depth.shape
    M, mask_prov = _mask(mask, mask_png, W, H)
    T, pose_prov = capture_pose(frame, extrinsics, pose, seed)
    try:
        scene = SceneObservation(frame.rgb, frame.depth, M, Camera(frame.K, T, W, H), name=out.name)
    except GopiInputError as exc:
        where = {"mask": "--mask" if mask is not None else str(mask_png), "depth": str(depth)}.get(exc.field, exc.field)
        raise GopiInputError(where, exc.problem) from None
    prior, fur_prov = _furniture(category, furniture_dir, seed)
    category = prior.category
    prov = dict(frame.provenance, tool=f"gopi-geo {version('gopi-geo')} import", pose=pose_prov, mask=mask_prov,
                furniture=dict(fur_prov, category=category, support=prior.support))
    write_capture(out, scene, prior, prov, force)
    click.echo(f"imported {rgb.name} -> {out} ({W}x{H}, pose: {pose_prov['source']}, "
               f"intrinsics: {frame.provenance['intrinsics']['source']}, {category})")
