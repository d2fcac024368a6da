"""Judge placements on the real-capture set, where no ground-truth pose exists.

    python bench/real/judge.py --data data/real --methods geo,geo+scorer --out reports/real

Per case and method: the placement's own collision and frustum checks; support on the OBSERVED
floor under the footprint (the sensor's full frame, read back through scene/import.json, since the
case has no depth inside M: are the points under the footprint at the pose's bottom height within
5 cm?); and whether the floor used was a furniture top (the bottom is more than 0.3 m above the lowest
horizontal surface observed outside M). Writes <out>/<case>.<method>.png (viz.plot_placement),
<out>/<case>.<method>.json (placement), <out>/table.md and <out>/results.json.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

SUPPORT_TOL = 0.05  # m, points this close to the pose's bottom height count as its support
MIN_SUPPORT_POINTS = 30  # floor points under the footprint needed to call support seen (a few cm^2 at 3 m)
RING = 0.3  # m, band around the footprint whose floor points seen outside M are counted too
FURNITURE_TOP_GAP = 0.3  # m, a bottom this far above the lowest observed horizontal surface stands on furniture
N_SURFACE_POINTS = 20000  # scene points (seeded subset) searched for the lowest horizontal surface
GALLERY_WIDTH = 1000  # px, gallery copies for docs/ (256-colour PNGs of ~100 KB, under the 300 KB limit)
GALLERY_COLORS = 256


def full_depth(case_dir: Path, scene) -> np.ndarray | None:
    """(H, W) metres of the raw frame the case was imported from (M included), or None if unavailable."""
    from gopi_geo.errors import GopiInputError
    from gopi_geo.io.importers import (
        IMPORT_RECORD,
        decode_depth,
        read_raw_depth,
        upsample_nearest,
    )

    rec_path = case_dir / "scene" / IMPORT_RECORD
    if not rec_path.is_file():
        return None
    d = json.loads(rec_path.read_text())["depth"]
    try:
        depth = decode_depth(read_raw_depth(d["file"], d["format"]), d["format"])
    except GopiInputError:
        return None
    H, W = scene.depth.shape
    return upsample_nearest(depth, H, W) if depth.shape != (H, W) else depth


def in_footprint(xy: np.ndarray, pose, bounds: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(N,) bool: world xy (N, 2) inside the posed bounding-box footprint grown by ``margin`` metres."""
    c, s = np.cos(pose.yaw), np.sin(pose.yaw)
    d = xy - pose.t[:2]
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1)
    return np.all((local >= bounds[0, :2] - margin) & (local <= bounds[1, :2] + margin), axis=1)


def lowest_surface(scene, seed: int = 0) -> float | None:
    """Height (m) of the lowest horizontal plane among the observed points (outside M), or None."""
    from gopi_geo.config import SupportConfig
    from gopi_geo.geometry.planes import horizontal_planes

    cfg = SupportConfig()
    P, _, _ = scene.camera.backproject_depth(scene.depth, scene.valid)
    if len(P) > N_SURFACE_POINTS:
        P = P[np.random.default_rng(seed).choice(len(P), N_SURFACE_POINTS, replace=False)]
    need = max(cfg.min_inliers, int(cfg.min_inlier_frac * len(P)))
    planes = horizontal_planes(P[:, 2], cfg.threshold, need, cfg.bin_size, cfg.prominence)
    return planes[0][0] if planes else None


def judge(scene, furniture, placement, full: np.ndarray | None, z_low: float | None) -> dict:
    """What can be judged without a reference pose (see the module docstring)."""
    pose, b = placement.pose, furniture.bounds
    bottom = float(pose.t[2] + b[0, 2])
    top = float(pose.t[2] + b[1, 2])
    ck = placement.checks
    out = {"feasible": bool(placement.feasible), "collision_pass": bool(ck.get("collision", {}).get("pass", False)),
           "frustum_pass": bool(ck.get("frustum", {}).get("pass", False)), "bottom_z": round(bottom, 3)}
    cam = scene.camera
    if full is not None:
        P, _, _ = cam.backproject_depth(full)
        P = P[in_footprint(P[:, :2], pose, b)]
        dz = P[:, 2] - bottom
        col = P[:, 2] < top  # the footprint's column up to the item's top
        out.update(under_at_bottom=int((np.abs(dz) <= SUPPORT_TOL).sum()), under_below=int((dz < -SUPPORT_TOL).sum()),
                   under_in_volume=int((col & (dz > SUPPORT_TOL)).sum()),
                   under_median_dz=round(float(np.median(dz[col])), 3) if col.any() else None)
    Q, _, _ = cam.backproject_depth(scene.depth, scene.valid)
    Q = Q[in_footprint(Q[:, :2], pose, b, RING)]
    out["ring_at_bottom"] = int((np.abs(Q[:, 2] - bottom) <= SUPPORT_TOL).sum())
    if full is not None:
        at, below, inside = out["under_at_bottom"], out["under_below"], out["under_in_volume"]
        # supported: the floor under the footprint is seen at the bottom, not lower (floating) nor inside
        # the item (sunk into the floor, or real clutter hidden by M)
        seen = at + below + inside
        ok = at >= MIN_SUPPORT_POINTS and at >= max(below, inside)
        out["support_observed"] = "unseen" if seen < MIN_SUPPORT_POINTS else ("yes" if ok else "no")
    else:  # only the ring outside M is observed
        out["support_observed"] = "yes" if out["ring_at_bottom"] >= MIN_SUPPORT_POINTS else "unseen"
    out["lowest_surface_z"] = None if z_low is None else round(z_low, 3)
    out["floor_from_furniture_top"] = bool(z_low is not None and bottom - z_low > FURNITURE_TOP_GAP)
    return out


def write_gallery(pictures, dest: Path) -> list[Path]:
    """Small copies of ``pictures`` (PNG paths) in ``dest`` ('+' in names becomes '_')."""
    from PIL import Image

    dest.mkdir(parents=True, exist_ok=True)
    out = []
    for p in pictures:
        im = Image.open(p).convert("RGB")
        im = im.resize((GALLERY_WIDTH, round(im.height * GALLERY_WIDTH / im.width)), Image.LANCZOS)
        q = dest / Path(p).name.replace("+", "_")
        im.quantize(colors=GALLERY_COLORS, method=Image.Quantize.MEDIANCUT).save(q, optimize=True)
        out.append(q)
    return out


def _row(name, category, source, method, r) -> str:
    yn = {True: "yes", False: "no"}
    under = (f"{r['under_at_bottom']} / {r['under_below']} / {r['under_in_volume']}" if "under_at_bottom" in r else "-")
    low = r["lowest_surface_z"]
    gap = "no surface found" if low is None else f"{r['bottom_z'] - low:+.2f} m"
    return (f"| {name} | {category} | {source} | {method} | {yn[r['feasible']]} | {yn[r['collision_pass']]} | "
            f"{yn[r['frustum_pass']]} | {r['support_observed']} ({under}) | {yn[r['floor_from_furniture_top']]} "
            f"({gap}) |")


HEADER = ("| case | category | pose from | method | feasible | collision-free | in frustum | "
          "support on observed floor (points at / below / above bottom) | "
          "floor from furniture top (bottom - lowest surface) |\n|---|---|---|---|---|---|---|---|---|")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("data/real"))
    ap.add_argument("--methods", default="geo,geo+scorer", help="comma-separated registered methods")
    ap.add_argument("--out", type=Path, default=Path("reports/real"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--k", type=int, default=5)
    ap.add_argument("--gallery", type=Path, help="also write small copies of --gallery-pictures here (docs/real)")
    ap.add_argument("--gallery-pictures", default="", help="comma-separated <case>.<method> names")
    a = ap.parse_args(argv)
    import gopi_geo
    from gopi_geo.io import load_case
    from gopi_geo.viz import plot_placement

    a.out.mkdir(parents=True, exist_ok=True)
    cases = sorted(p for p in a.data.iterdir() if (p / "scene").is_dir())
    if not cases:
        print(f"no case folders in {a.data}: run bench/real/build_set.py first")
        return 1
    rows, results = [], {}
    for cdir in cases:
        case = load_case(cdir)
        rec_path = cdir / "scene" / "import.json"
        source = json.loads(rec_path.read_text())["pose"]["source"] if rec_path.is_file() else "?"
        full, z_low = full_depth(cdir, case.scene), lowest_surface(case.scene, a.seed)
        for method in a.methods.split(","):
            pl = gopi_geo.place(case.scene, case.furniture, method=method, k=a.k, seed=a.seed)
            r = judge(case.scene, case.furniture, pl, full, z_low)
            r.update(pose=pl.pose.to_json(), fallbacks=list(pl.fallbacks), floor_source=pl.extra.get("floor_source"))
            plot_placement(case.scene, case.furniture, pl, a.out / f"{cdir.name}.{method}.png")
            pl.save(a.out / f"{cdir.name}.{method}.json")
            results[f"{cdir.name}.{method}"] = r
            rows.append(_row(cdir.name, case.furniture.category, source, method, r))
            print(rows[-1])
    table = HEADER + "\n" + "\n".join(rows) + "\n"
    (a.out / "table.md").write_text(table)
    (a.out / "results.json").write_text(json.dumps(results, indent=2))
    print(f"wrote {a.out / 'table.md'} and {len(rows)} pictures")
    if a.gallery is not None:
        names = [n for n in a.gallery_pictures.split(",") if n]
        for q in write_gallery([a.out / f"{n}.png" for n in names], a.gallery):
            print(f"gallery: {q} ({q.stat().st_size // 1024} KB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
