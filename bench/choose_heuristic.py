"""Re-choose the ``geo`` heuristic's weights (``HeuristicWeights``) on val candidates: the rule the
learned rankers' blends are chosen by (the smallest mean label distance of the pick, as the placer
picks: feasible first), over a small grid around the shipped weights. Reads candidate caches written
by ``gopi-geo train scorer`` (``OUT/candidates_val.npz``) or collects them from ``--data`` val splits.

    python bench/choose_heuristic.py --cache runs/scorer_hard/candidates_val.npz [--cache ...]
"""
from __future__ import annotations

import argparse
import itertools
from dataclasses import asdict, replace
from types import SimpleNamespace

import numpy as np

from gopi_geo.config import HeuristicWeights
from gopi_geo.placer.ranking import heuristic_score
from gopi_geo.scorer.features import FeatureConfig, feature_names
from gopi_geo.scorer.train import CandidateData, selection_metrics

GRID = {"fit": (1.5, 2.0, 3.0, 4.0), "mask_fit_share": (0.5, 0.75), "axis": (0.25, 0.5, 1.0),
        "faces_camera": (0.0, 0.25, 0.5), "back_to_wall": (0.3, 0.6, 1.0, 1.5)}


def scores(data: CandidateData, names: list, w: HeuristicWeights) -> np.ndarray:
    """The heuristic score (N,) of every cached candidate under weights ``w`` (per case category)."""
    col = {n: data.X[:, i] for i, n in enumerate(names)}
    cats = [n[4:] for n in names if n.startswith("cat_")]
    onehot = np.stack([col["cat_" + c] for c in cats], 1)
    cat = np.asarray(cats)[onehot.argmax(1)]
    out = np.empty(len(data.X))
    for c in np.unique(cat):
        m = cat == c
        desc = SimpleNamespace(**{n: v[m] for n, v in col.items()})
        out[m] = heuristic_score(desc, str(c), w)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", action="append", required=True, help="candidates_val.npz (repeat for several splits)")
    args = ap.parse_args(argv)
    names = feature_names(FeatureConfig())
    sets = [CandidateData.load(p) for p in args.cache]
    base = HeuristicWeights()
    rows = []
    for values in itertools.product(*GRID.values()):
        w = replace(base, **dict(zip(GRID, values)))
        ms = [selection_metrics(scores(d, names, w), d) for d in sets]
        rows.append((float(np.mean([m["mean_pick_dist"] for m in ms])), w, ms))
    rows.sort(key=lambda r: r[0])
    ms = [selection_metrics(scores(d, names, base), d) for d in sets]
    shipped = (float(np.mean([m["mean_pick_dist"] for m in ms])), base, ms)
    for tag, (dist, w, ms) in (("shipped", shipped), ("best", rows[0])):
        print(f"{tag}: mean pick distance {dist:.4f}; " + "; ".join(
            f"{p}: trans {m['trans@0.3'] * 100:.1f} yaw_sym {m['yaw_sym@10'] * 100:.1f}" for p, m in zip(args.cache, ms)))
        print("   ", {k: v for k, v in asdict(w).items() if k in GRID})


if __name__ == "__main__":
    main()
