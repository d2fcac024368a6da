"""Figures of the learned-only GOPI variants (docs/gopi.md), printed, never asserted.

    python bench/gopi_report.py variants [--runs runs/gopi]
        the trained-variants table from RUNS/VARIANT/history.json: epochs, best val loss, the
        training-time val inference (60 val cases: TransAcc@0.3 m / plain YawAcc@10 degrees) at
        epochs 6 and 9 (equal budgets) and at the last epoch, minutes per epoch
    python bench/gopi_report.py room-head --weights W --cache runs/gopi/cache_hard_tr_val.npz
        whether the room-axis head is informative: on fixed perturbed val states, the error of
        u_phi modulo 90 degrees against the true room axis (chance: median 22.5 degrees, 22 % under
        10 degrees), next to the yaw head's error
    python bench/gopi_report.py polish-options --weights W --data data/hard_val --limit 100 --out DIR
        the val choice of the polishing stage's options: geo+scorer and geo+scorer+refine with
        translation only <= 15 cm (the default), translation and yaw <= 15 cm, translation and yaw
        <= 30 cm, in one `bench compare` run (DIR/table.md)
    python bench/gopi_report.py table REPORT [--methods a,b,...]
        the side-by-side table of a `bench compare` report (README): Supp / Coll / Frus, Overall,
        TransAcc, YawAcc with their 95 % Wilson intervals, YawSym, median seconds a case
    python bench/gopi_report.py gopi-cue REPORT --data DATA
        an offline estimate (run it on val only) of GOPI's translation as a ranking cue, from the
        saved placements of a report with both geo+scorer and gopi: TransAcc@0.3 m of geo+scorer's
        pick, of gopi, and of keeping geo+scorer's pick unless it is more than r (xy) from GOPI's
        translation, then taking the nearest of its returned poses (the result and alternatives)
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_k, "1")

VARIANTS = ("dual", "single", "vanilla", "regression", "nofruloss", "nofrupts", "polish")


def variants_table(runs: Path) -> str:
    """The markdown table of the variants trained under ``runs``."""
    rows = ["| variant | epochs | best val loss | Trans / Yaw @ ep 6 | @ ep 9 | @ last epoch | min / epoch |",
            "|---|---|---|---|---|---|---|"]
    for v in VARIANTS:
        p = runs / v / "history.json"
        if not p.is_file():
            continue
        h = json.loads(p.read_text())
        best = min(h, key=lambda r: r["val"]["total"])
        acc = {r["epoch"]: r["acc"] for r in h if r.get("acc")}

        def at(e):
            return f"{acc[e]['trans_acc']:.0f} / {acc[e]['yaw_acc']:.0f}" if e in acc else "-"

        # "seconds" restarts with each resumed process: the median epoch-to-epoch time instead
        d = [b["seconds"] - a["seconds"] for a, b in zip(h, h[1:]) if b["seconds"] > a["seconds"]]
        per = np.median(d) / 60 if d else h[0]["seconds"] / 60
        last = h[-1]["epoch"]
        rows.append(f"| {v} | {last} | {best['val']['total']:.3f} (ep {best['epoch']}) | {at(6)} | {at(9)} | "
                    f"{at(last)} | {per:.1f} |")
    return "\n".join(rows)


def room_head(weights: Path, cache_path: Path, n: int = 120, seed: int = 0) -> str:
    """The room-axis head's and the yaw head's errors on ``n`` perturbed states of the cache."""
    import torch

    from gopi_geo.scorer.gopi.inputs import InputCache
    from gopi_geo.scorer.gopi.states import training_batch
    from gopi_geo.scorer.gopi.weights import load_weights

    torch.set_num_threads(1)
    net = load_weights(weights)
    cache = InputCache.load(cache_path)
    rng = np.random.default_rng(seed)
    er, ey = [], []
    with torch.no_grad():
        for a in range(0, min(n, len(cache)), 8):
            s, tg = training_batch(cache, list(range(a, min(a + 8, len(cache)))), rng, net.cfg)
            o = net(s)
            phi = torch.atan2(o["u_phi"][:, 1], o["u_phi"][:, 0]).numpy()
            th = torch.atan2(o["u_theta"][:, 1], o["u_theta"][:, 0]).numpy()
            d = (phi - tg.room_yaw.numpy()) % (np.pi / 2)
            er += list(np.minimum(d, np.pi / 2 - d))
            d = (th - tg.dyaw.numpy()) % (2 * np.pi)
            ey += list(np.minimum(d, 2 * np.pi - d))
    er, ey = np.degrees(er), np.degrees(ey)
    return (f"{len(er)} states\nroom axis error mod 90: median {np.median(er):.1f} deg (chance 22.5), "
            f"under 10 deg {np.mean(er < 10) * 100:.0f} % (chance 22 %)\n"
            f"yaw head error: median {np.median(ey):.1f} deg, under 10 deg {np.mean(ey < 10) * 100:.0f} %")


POLISH_OPTIONS = {"refine-t15": {"refine_yaw": False, "max_move": 0.15},
                  "refine-ty15": {"refine_yaw": True, "max_move": 0.15},
                  "refine-ty30": {"refine_yaw": True, "max_move": 0.30}}


def polish_options(weights: Path, data: Path, split: str, limit: int, out: Path) -> str:
    """geo+scorer and the POLISH_OPTIONS settings of geo+scorer+refine (refiner ``weights``) on the
    first ``limit`` cases of ``data``'s ``split``; returns the report's table."""
    from functools import partial

    from gopi_geo import methods
    from gopi_geo.bench.compare import CompareConfig, compare
    from gopi_geo.scorer.gopi.polish import PolishConfig, geo_scorer_refine

    for name, kw in POLISH_OPTIONS.items():
        fn = partial(geo_scorer_refine, polish_config=PolishConfig(**kw))
        methods.register_method(name, lambda scene, furniture, *, seed=0, k=None, config=None, weights=None, _fn=fn:
                                _fn(scene, furniture, seed=seed, k=k, config=config, weights=str(weights)))
    compare(str(data), split, ["geo+scorer", *POLISH_OPTIONS], str(out), CompareConfig(workers=1, limit=limit),
            progress=True)
    return (out / "table.md").read_text()


def side_by_side(report: Path, methods: list[str] | None = None) -> str:
    """Markdown rows of ``report``/results.json, medium thresholds, in ``methods`` order (default: the run's)."""
    from gopi_geo.bench.compare import format_rate_ci as ci

    S = json.loads((report / "results.json").read_text())["summary"]
    rows = ["| method | Supp | Coll | Frus | Overall | Trans@0.3m | Yaw@10° | YawSym@10° | s / case |",
            "|---|---|---|---|---|---|---|---|---|"]

    missing = [m for m in methods or [] if m not in S]
    if missing:
        raise SystemExit(f"{report}: no method {', '.join(missing)} (it has {', '.join(S)})")
    for m in methods or list(S):
        r, n = S[m]["rates"]["medium"], S[m]["n"]
        lat = S[m]["latency_s"]["median"]
        rows.append(f"| {m} | {r['support']:.1f} | {r['collision']:.1f} | {r['frustum']:.1f} | {ci(r['overall'], n)} | "
                    f"{ci(r['trans'], n)} | {ci(r['yaw'], n)} | {r['yaw_sym']:.1f} | "
                    f"{'-' if not lat else f'{lat:.2f}'} |")
    return "\n".join(rows)


def gopi_cue(report: Path, data: Path, radii=(0.1, 0.2, 0.3, 0.5)) -> str:
    """The offline estimate of the module docstring on every case with both placements."""
    from gopi_geo.types import Placement

    hit = {"geo+scorer": 0, "gopi": 0, **{f"keep within {r} m": 0 for r in radii}}
    n = 0
    for f in sorted((report / "placements" / "geo+scorer").glob("*.json")):
        g = report / "placements" / "gopi" / f.name
        if not g.is_file():
            continue
        split, case = f.stem.split("__", 1)
        t_ref = np.asarray(json.loads((data / split / case / "reference.json").read_text())["pose"]["t"])
        P, G = Placement.load(f), Placement.load(g)
        poses = [np.asarray(P.pose.t)] + [np.asarray(a.pose.t) for a in P.alternatives]
        tg = np.asarray(G.pose.t)
        d = [float(np.linalg.norm((t - tg)[:2])) for t in poses]
        near = int(np.argmin(d))
        n += 1
        hit["geo+scorer"] += np.linalg.norm(poses[0] - t_ref) <= 0.3
        hit["gopi"] += np.linalg.norm(tg - t_ref) <= 0.3
        for r in radii:
            hit[f"keep within {r} m"] += np.linalg.norm(poses[0 if d[0] <= r else near] - t_ref) <= 0.3
    if not n:
        raise SystemExit(f"{report}: no case has both a geo+scorer and a gopi placement")
    return f"{n} cases, TransAcc@0.3m: " + ", ".join(f"{k} {100 * v / n:.1f}" for k, v in hit.items())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    v = sub.add_parser("variants")
    v.add_argument("--runs", type=Path, default=Path("runs/gopi"))
    r = sub.add_parser("room-head")
    r.add_argument("--weights", type=Path, default=Path("runs/gopi/dual/weights.pt"))
    r.add_argument("--cache", type=Path, default=Path("runs/gopi/cache_hard_tr_val.npz"))
    r.add_argument("--n", type=int, default=120)
    o = sub.add_parser("polish-options")
    o.add_argument("--weights", type=Path, default=Path("runs/gopi/polish/weights.pt"))
    o.add_argument("--data", type=Path, default=Path("data/hard_val"))
    o.add_argument("--split", default="val")
    o.add_argument("--limit", type=int, default=100)
    o.add_argument("--out", type=Path, default=Path("runs/gopi/val_polish_options"))
    t = sub.add_parser("table")
    t.add_argument("report", type=Path)
    t.add_argument("--methods", default=None)
    c = sub.add_parser("gopi-cue")
    c.add_argument("report", type=Path)
    c.add_argument("--data", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.what == "gopi-cue":
        print(gopi_cue(a.report, a.data))
    elif a.what == "table":
        print(side_by_side(a.report, a.methods.split(",") if a.methods else None))
    elif a.what == "variants":
        print(variants_table(a.runs))
    elif a.what == "room-head":
        print(room_head(a.weights, a.cache, a.n))
    else:
        print(polish_options(a.weights, a.data, a.split, a.limit, a.out))


if __name__ == "__main__":
    main()
