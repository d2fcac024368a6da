"""Build the real-capture set: import every frame of bench/real/spec.json with `gopi-geo import`.

    python bench/real/build_set.py --raw data/real_raw --out data/real

Each frame becomes data/real/<name>/ (a case folder with scene/import.json), through the same library
functions as `gopi-geo import` (``gopi_geo.io.importers`` to read, ``gopi_geo.capture`` for the pose
and the writing, the benchmark catalogue for the furniture). The raw files come from public
repositories (see docs/real_captures.md) and are not committed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

SPEC = Path(__file__).with_name("spec.json")


def _annotation_K(raw: Path, frame: dict) -> str:
    """fx,fy,cx,cy of the frame's entry in a Metric3D-style annotation file (files[].rgb, cam_in)."""
    ann = json.loads((raw / frame["K_annotation"]).read_text())
    rgb_name = Path(frame["rgb"]).name
    for entry in ann["files"]:
        if Path(entry["rgb"]).name == rgb_name:
            return ",".join(str(v) for v in entry["cam_in"])
    raise SystemExit(f"{frame['name']}: no entry for {rgb_name} in {frame['K_annotation']}")


def import_frame(raw: Path, out: Path, frame: dict, seed: int) -> Path:
    """Import one spec entry as the case out/<name>; returns its folder."""
    from importlib.metadata import version

    import numpy as np

    from gopi_geo.bench.generator import furniture_models
    from gopi_geo.camera import Camera
    from gopi_geo.capture import capture_pose, write_capture
    from gopi_geo.furniture import from_mesh
    from gopi_geo.io.importers import intrinsics_from_values, mask_from_rect, read_frame
    from gopi_geo.types import SceneObservation

    K = None
    if "K" in frame or "K_annotation" in frame:
        vals = frame["K"] if "K" in frame else [float(v) for v in _annotation_K(raw, frame).split(",")]
        K = intrinsics_from_values(*vals, name="K")
    f = read_frame(raw / frame["rgb"], raw / frame["depth"], frame["format"], K=K,
                   intrinsics_path=raw / frame["intrinsics"] if "intrinsics" in frame else None,
                   hfov_deg=frame.get("hfov"), k_for="auto")
    H, W = f.depth.shape
    M = mask_from_rect([int(v) for v in frame["mask"]], W, H)
    T, pose_prov = capture_pose(f, raw / frame["extrinsics"] if "extrinsics" in frame else None,
                                raw / frame["pose"] if "pose" in frame else None, seed)
    case_dir = out / frame["name"]
    scene = SceneObservation(f.rgb, f.depth, M, Camera(f.K, T, W, H), name=case_dir.name)
    cat = frame["category"]
    mesh = furniture_models.build(cat, np.random.default_rng(seed)).to_trimesh()
    prior = from_mesh(mesh, cat, furniture_models.SUPPORT[cat], name=f"catalogue {cat} seed {seed}")
    prov = dict(f.provenance, tool=f"gopi-geo {version('gopi-geo')} bench/real/build_set.py", pose=pose_prov,
                mask={"source": "rectangle (inclusive pixels)", "rect": [int(v) for v in frame["mask"]]},
                furniture={"source": "benchmark catalogue (gopi_geo.bench.generator.furniture_models.build)",
                           "seed": seed, "category": cat, "support": prior.support,
                           "size_m": [round(float(v), 4) for v in prior.size]})
    return write_capture(case_dir, scene, prior, prov, force=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--raw", type=Path, default=Path("data/real_raw"), help="raw frames (data/real_raw)")
    ap.add_argument("--out", type=Path, default=Path("data/real"), help="case folders to write")
    ap.add_argument("--spec", type=Path, default=SPEC)
    ap.add_argument("--only", action="append", help="import only these names (repeatable)")
    ap.add_argument("--seed", type=int, default=0, help="catalogue instance and RANSAC seed")
    a = ap.parse_args(argv)
    frames = json.loads(a.spec.read_text())["frames"]
    if a.only:
        frames = [f for f in frames if f["name"] in a.only]
    failed = 0
    for frame in frames:
        missing = [k for k in ("rgb", "depth") if not (a.raw / frame[k]).is_file()]
        if missing:
            print(f"{frame['name']}: raw {', '.join(missing)} missing under {a.raw} (see docs/real_captures.md)")
            failed += 1
            continue
        from gopi_geo.errors import GopiInputError

        try:
            case_dir = import_frame(a.raw, a.out, frame, a.seed)
            print(f"imported {frame['name']} -> {case_dir}")
        except GopiInputError as exc:
            print(f"{frame['name']}: error: {exc}")
            failed += 1
    print(f"{len(frames) - failed} of {len(frames)} frames imported into {a.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
