"""Build the real-capture set: import every frame of bench/real/spec.json with `gopi-geo import`.

    python bench/real/build_set.py --raw data/real_raw --out data/real

Each frame becomes data/real/<name>/ (a case folder with scene/import.json). The importer runs as
the command a user runs (a subprocess), so this script stays below the CLI layer. The raw files come
from public repositories (see docs/real_captures.md) and are not committed.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

SPEC = Path(__file__).with_name("spec.json")
CLI = "from gopi_geo.cli import main; main()"  # the `gopi-geo` entry point, in this interpreter


def _annotation_K(raw: Path, frame: dict) -> str:
    """fx,fy,cx,cy of the frame's entry in a Metric3D-style annotation file (files[].rgb, cam_in)."""
    ann = json.loads((raw / frame["K_annotation"]).read_text())
    rgb_name = Path(frame["rgb"]).name
    for entry in ann["files"]:
        if Path(entry["rgb"]).name == rgb_name:
            return ",".join(str(v) for v in entry["cam_in"])
    raise SystemExit(f"{frame['name']}: no entry for {rgb_name} in {frame['K_annotation']}")


def import_args(raw: Path, out: Path, frame: dict, seed: int) -> list[str]:
    """The `gopi-geo import` arguments of one spec entry."""
    args = ["import", str(raw / frame["rgb"]), str(raw / frame["depth"]), "--depth-format", frame["format"],
            "--mask", ",".join(str(v) for v in frame["mask"]), "--category", frame["category"],
            "--out", str(out / frame["name"]), "--seed", str(seed)]
    if "intrinsics" in frame:
        args += ["--intrinsics", str(raw / frame["intrinsics"])]
    elif "K" in frame:
        args += ["--K", ",".join(str(v) for v in frame["K"])]
    elif "K_annotation" in frame:
        args += ["--K", _annotation_K(raw, frame)]
    else:
        args += ["--hfov", str(frame["hfov"])]
    if "extrinsics" in frame:
        args += ["--extrinsics", str(raw / frame["extrinsics"])]
    if "pose" in frame:
        args += ["--pose", str(raw / frame["pose"])]
    return args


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
        res = subprocess.run([sys.executable, "-c", CLI, *import_args(a.raw, a.out, frame, a.seed)],
                             capture_output=True, text=True, check=False)
        print((res.stdout + res.stderr).strip())
        failed += res.returncode != 0
    print(f"{len(frames) - failed} of {len(frames)} frames imported into {a.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
