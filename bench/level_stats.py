"""How far off the gravity is before and after the scene analysis levels it, on generated cases that
record their true camera (the hard preset writes ``true_camera`` into reference.json).

    python bench/level_stats.py --data data/hard_val --split val --n 100

Prints how many cases were levelled, the tilt left (median / p90 / max, degrees) before and after,
and the levelling's median time.
"""
from __future__ import annotations

import argparse
import json

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--n", type=int, default=100)
    args = ap.parse_args(argv)
    from gopi_geo.geometry.scene import analyze_scene
    from gopi_geo.io import load_case
    from gopi_geo.io.cases import list_cases

    before, after, ms, levelled = [], [], [], 0
    cases = list_cases(args.data, args.split)[: args.n]
    for d in cases:
        case, ref = load_case(d), json.loads((d / "reference.json").read_text())
        g = analyze_scene(case.scene)
        ms.append(1000 * g.timings_s["level"])
        levelled += g.level_deg > 0
        if "true_camera" not in ref:
            continue
        T_true = np.array(ref["true_camera"]["T_world_from_camera"])
        up = case.scene.camera.R_world_from_camera @ T_true[:3, :3].T @ [0.0, 0.0, 1.0]  # true up, reported world
        est = g.level.T @ [0.0, 0.0, 1.0]  # the up the analysis used, reported world
        before.append(np.degrees(np.arccos(np.clip(up[2], -1, 1))))
        after.append(np.degrees(np.arccos(np.clip(est @ up, -1, 1))))
    print(f"{len(cases)} cases, levelled {levelled}; levelling median {np.median(ms):.1f} ms")
    if before:
        for name, v in (("before", before), ("after", after)):
            print(f"tilt {name}: median {np.median(v):.2f}, p90 {np.percentile(v, 90):.2f}, max {np.max(v):.2f} deg")


if __name__ == "__main__":
    main()
