"""Ablation of the scorer's descriptor groups, on cached candidate sets.

Trains the neural scorer once per dropped group (the group's columns zeroed in train, val and test;
"context" zeroes all the context points, "wide_context" only the wide room context's rows),
early-stopping on val, and reports the selection on the
test candidates: TransAcc@0.3 m, YawAcc@10 deg (plain and symmetry-aware) and the feasible share of
the picks, next to the heuristic (geo) and the full model. Candidate caches are written by
`gopi-geo train scorer` (train, val) and by `--collect` here (test).

    python -m gopi_geo.bench.ablate_scorer --data data/f3d --cache runs/scorer --out reports/ablation \
        [--limit 500 --n-train 1500 --epochs 8]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _drop(data, group: str, features):
    from gopi_geo.scorer.features import DESCRIPTOR_GROUPS, feature_names

    names = feature_names()
    X, P = data.X.copy(), data.P
    if group in DESCRIPTOR_GROUPS:
        X[:, [names.index(c) for c in DESCRIPTOR_GROUPS[group]]] = 0.0
    elif group == "category":
        X[:, [i for i, c in enumerate(names) if c.startswith("cat_")]] = 0.0
    elif group == "size":
        X[:, [names.index(c) for c in ("size_x", "size_y", "size_z", "height_above_floor")]] = 0.0
    elif group == "context":
        P = np.zeros_like(P)
    elif group == "wide_context":
        P = P.copy()
        P[:, features.k:] = 0.0
    from dataclasses import replace

    return replace(data, X=X, P=P)


def main(argv=None):
    from gopi_geo.io.cases import list_cases
    from gopi_geo.scorer.features import DESCRIPTOR_GROUPS, FeatureConfig, feature_names
    from gopi_geo.scorer.model import CandidateScorer
    from gopi_geo.scorer.train import CandidateData, collect, selection_metrics

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--cache", default="runs/scorer")
    ap.add_argument("--split", default="test")
    ap.add_argument("--out", default="reports/ablation")
    ap.add_argument("--epochs", type=int, default=25)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=0, help="first N cases of the split (0 = all)")
    ap.add_argument("--n-train", type=int, default=0, help="train cases to use (0 = all cached)")
    ap.add_argument("--plain-yaw-weight", type=float, default=0.1, help="label tie-break (as `train scorer`)")
    ap.add_argument("--hidden", type=int, default=256, help="the neural scorer's width (as `train scorer`)")
    ap.add_argument("--wide-context", type=int, default=64, help="wide context points (as `train scorer`)")
    args = ap.parse_args(argv)
    cache = Path(args.cache)
    features = FeatureConfig(wide_k=args.wide_context)
    train = CandidateData.load(cache / "candidates_train.npz")
    if args.n_train:
        keep = train.groups < args.n_train
        train = train.subset(keep, train.cases[: args.n_train])
    val = CandidateData.load(cache / "candidates_val.npz")
    tpath = cache / f"candidates_{Path(args.data).name}_{args.split}{args.limit or ''}.npz"
    if tpath.is_file():
        test = CandidateData.load(tpath)
    else:
        cases = list_cases(args.data, args.split)
        test = collect(cases[: args.limit] if args.limit else cases, 0, features, workers=args.workers)
        test.save(tpath)
    # the labels the shipped scorer was trained with (the plain-yaw tie-break included)
    train, val, test = (d.relabelled(plain_yaw_weight=args.plain_yaw_weight) for d in (train, val, test))
    names = feature_names()
    if train.X.shape[1] != len(names) or test.X.shape[1] != len(names):
        raise SystemExit(f"cached candidates have {train.X.shape[1]} / {test.X.shape[1]} feature columns, "
                         f"the current feature set {len(names)}: collect them again")
    if any(d.P.shape[1:] != (features.n_points, features.channels) for d in (train, val, test)):
        raise SystemExit(f"cached context points are not {(features.n_points, features.channels)} "
                         f"(--wide-context {args.wide_context}): collect them again")
    groups = ("none",) + tuple(DESCRIPTOR_GROUPS) + ("category", "size", "context") + (
        ("wide_context",) if features.wide_k else ())
    rows = {"geo (heuristic)": selection_metrics(test.heur, test)}
    for group in groups:
        tr, va, te = (_drop(d, group, features) for d in (train, val, test))
        m = CandidateScorer(hidden=args.hidden, epochs=args.epochs, seed=0, feature_names=feature_names()).fit(
            tr.X, tr.P, tr.groups, tr.dist, va.X, va.P, va.groups, va.dist, progress=False)
        name = "full scorer" if group == "none" else f"without {group}"
        rows[name] = selection_metrics(m.score(te.X, te.P), te)
        print(name, {k: round(v, 3) for k, v in rows[name].items()}, flush=True)
    ok = (test.e_t <= 0.3) & (test.e_yaw <= 10)
    oracle = float(np.mean([ok[test.groups == g].any() for g in np.unique(test.groups)]))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ablation.json").write_text(json.dumps({"rows": rows, "oracle_trans_yaw": oracle,
                                                   "n_test_cases": len(test.cases)}, indent=2))
    lines = [f"Scorer ablation on {args.data}/{args.split} ({len(test.cases)} cases; models trained on "
             f"{len(train.cases)} train cases, {args.epochs} epochs at most; selection among the placer's "
             f"checked candidates; an oracle pick reaches Trans@0.3 and Yaw@10 together on {100 * oracle:.1f}%)", "",
             "| ranking | Trans@0.3m | Yaw@10° | YawSym@10° | pick feasible |", "|---|---|---|---|---|"]
    for name, r in rows.items():
        lines.append(f"| {name} | {100 * r['trans@0.3']:.1f} | {100 * r['yaw@10']:.1f} | {100 * r['yaw_sym@10']:.1f} | "
                     f"{100 * r['pick_feasible']:.1f} |")
    (out / "ablation.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
