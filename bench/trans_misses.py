"""Where a method's translation misses come from: per case of a ``bench compare`` report, the
error of the placement split along and across the camera's viewing ray, and whether the target
stands with its back against a wall of the room (its back face within ``--wall`` metres of the
reference room polygon). Prints the miss rate of wall-backed targets against a wall and of the
others, the median error along / across the ray, the share placed too near the camera, and the
misses per category.

    python bench/trans_misses.py reports/s5_final_hard_val --data data/hard_val --split val --method geo+scorer
"""
from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np


def case_rows(report: Path, data: Path, split: str, method: str, wall: float = 0.1, radius: float = 0.3) -> list[dict]:
    """One dict per placed case: category, trans error (m), along / across the viewing ray (m, along
    > 0: farther than the target), camera distance (m), back-to-wall distance (m), against_wall, ok."""
    from shapely.geometry import Point, Polygon

    from gopi_geo.categories import is_wall_backed

    rows = []
    for f in sorted((report / "placements" / method).glob("*.json")):
        case = f.stem.split("__", 1)[1]
        ref = json.loads((data / split / case / "reference.json").read_text())
        cam = json.loads((data / split / case / "scene" / "camera.json").read_text())
        t = np.asarray(json.loads(f.read_text())["pose"]["t"], float)
        tg = np.asarray(ref["pose"]["t"], float)
        ray = tg[:2] - np.asarray(cam["T_world_from_camera"], float)[:2, 3]
        dist = float(np.linalg.norm(ray))
        ray /= max(dist, 1e-9)
        e = t[:2] - tg[:2]
        box = ref["target_box"]
        back = np.asarray(box["center"][:2]) - box["size"][0] / 2 * np.array([np.cos(box["yaw"]), np.sin(box["yaw"])])
        d_wall = float(Polygon(ref["room_polygon"]).exterior.distance(Point(back)))
        rows.append(dict(case=case, category=ref["category"], err=float(np.linalg.norm(t - tg)), along=float(e @ ray),
                         across=float(abs(e[0] * ray[1] - e[1] * ray[0])), cam_dist=dist, back_to_wall=d_wall,
                         against_wall=bool(is_wall_backed(ref["category"]) and d_wall < wall),
                         ok=bool(np.linalg.norm(t - tg) <= radius)))
    return rows


def summary(rows: list[dict]) -> str:
    """The text ``main`` prints for ``case_rows``."""
    if not rows:
        return "no placements"
    miss = [r for r in rows if not r["ok"]]
    aw = [r for r in rows if r["against_wall"]]
    rest = [r for r in rows if not r["against_wall"]]

    def rate(rs):
        return f"{100 * np.mean([not r['ok'] for r in rs]):.1f} % of {len(rs)}" if rs else "-"

    lines = [f"{len(rows)} cases, {len(miss)} translation misses (> 0.3 m)",
             f"miss rate: wall-backed targets against a wall {rate(aw)}; the others {rate(rest)}",
             f"misses that are wall-backed targets against a wall: {sum(r['against_wall'] for r in miss)}"]
    if miss:
        lines += [f"misses: median |error along the ray| {np.median([abs(r['along']) for r in miss]):.2f} m, "
                  f"across {np.median([r['across'] for r in miss]):.2f} m; placed nearer than the target: "
                  f"{100 * np.mean([r['along'] < 0 for r in miss]):.0f} %",
                  "misses per category: " + ", ".join(f"{c} {n}" for c, n in Counter(r["category"] for r in miss).most_common())]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--method", default="geo+scorer")
    ap.add_argument("--wall", type=float, default=0.1, help="m: a back face this near the room polygon is against a wall")
    a = ap.parse_args(argv)
    print(summary(case_rows(a.report, a.data, a.split, a.method, a.wall)))


if __name__ == "__main__":
    main()
