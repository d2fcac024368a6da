"""Training the candidate scorer: collect the placer's candidates on a benchmark split, label them by
their distance to the reference pose, fit the models, plot the curves, keep the better one.

Reference poses are read here (training labels) and nowhere in the placement path.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError

from .features import FeatureConfig, candidate_features, feature_names, label_distance
from .model import CandidateScorer, GBRanker
from .ranker import group_standardise


@dataclass
class CandidateData:
    """Candidates of many cases: X (N, D), P (N, K, 4), groups (N,), dist (N,), heur (N,) the
    heuristic score, feasible (N,) bool, cases (G,) case keys; optionally the candidates' errors
    against the reference: e_t (N,) metres, e_yaw and e_yaw_sym (N,) degrees (plain and modulo the
    category's symmetry), and n_failed (N,) failed checks (caches written before it was stored
    read 1 for every infeasible candidate)."""

    X: np.ndarray
    P: np.ndarray
    groups: np.ndarray
    dist: np.ndarray
    heur: np.ndarray
    feasible: np.ndarray
    cases: list
    e_t: np.ndarray | None = None
    e_yaw: np.ndarray | None = None
    e_yaw_sym: np.ndarray | None = None
    n_failed: np.ndarray | None = None

    _ARRAYS = ("X", "P", "groups", "dist", "heur", "feasible", "e_t", "e_yaw", "e_yaw_sym", "n_failed")

    @property
    def failed(self) -> np.ndarray:
        """(N,) failed checks per candidate (``n_failed``, or 0 / 1 from ``feasible`` when not stored)."""
        return self.n_failed if self.n_failed is not None else (~np.asarray(self.feasible, bool)) * 1.0

    def subset(self, keep: np.ndarray, cases: list) -> "CandidateData":
        """The candidates selected by ``keep`` (N,) bool, belonging to ``cases``."""
        from dataclasses import replace

        arrays = {k: getattr(self, k)[keep] for k in self._ARRAYS if getattr(self, k) is not None}
        return replace(self, cases=list(cases), **arrays)

    def save(self, path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in self._ARRAYS if getattr(self, k) is not None}
        np.savez_compressed(path, cases=np.array(self.cases), **arrays)

    def relabelled(self, yaw_weight: float = 0.3, plain_yaw_weight: float = 0.0) -> "CandidateData":
        """A copy whose labels ``dist`` are recomputed from the stored errors (``label_distance``)."""
        if self.e_t is None:
            raise GopiInputError("candidates", "no stored errors to relabel from (collected without references)")
        from dataclasses import replace

        d = label_distance(self.e_t, self.e_yaw, self.e_yaw_sym, yaw_weight, plain_yaw_weight).astype(np.float32)
        return replace(self, dist=d)

    @classmethod
    def load(cls, path) -> "CandidateData":
        z = np.load(path)
        return cls(**{k: (z[k] if k in z else None) for k in cls._ARRAYS}, cases=list(z["cases"]))


def case_candidates(case_dir, seed: int = 0, features: FeatureConfig = FeatureConfig()):
    """Candidates of one case with features and labels: (X, P, dist, heur, n_failed, errors)."""
    from gopi_geo.categories import symmetry_order, yaw_error
    from gopi_geo.io import load_case, load_reference
    from gopi_geo.placer import Placer, heuristic_score

    case, ref = load_case(case_dir), load_reference(case_dir)
    cs = Placer().candidates(case.scene, case.furniture, seed)
    X, P = candidate_features(cs, features)
    sym = symmetry_order(case.furniture.category)
    heur = heuristic_score(cs.desc, case.furniture.category)
    t, yaw = cs.world_poses()  # the reference is in the caller's world, not the levelled one
    errors = (np.linalg.norm(t - ref.pose.t, axis=1), np.degrees(yaw_error(yaw, ref.pose.yaw, 1)),
              np.degrees(yaw_error(yaw, ref.pose.yaw, sym)))
    dist = label_distance(*errors)
    return X, P, dist.astype(np.float32), heur.astype(np.float32), cs.n_failed.astype(np.float32), errors


def _job(payload, shared=None):
    """The executor's task: one case's candidates (``case_candidates``), or its GopiInputError."""
    from gopi_geo.executor import local_dir

    d, seed, fc = payload
    try:
        with local_dir(d) as local:
            return case_candidates(local, seed, fc)
    except GopiInputError as exc:
        return exc


def collect(case_dirs, seed: int = 0, features: FeatureConfig = FeatureConfig(), workers: int = 1,
            progress: bool = True, executor=None) -> CandidateData:
    """Run the placer's candidate stage on every case folder and stack the results (in the order of
    ``case_dirs``, whatever the schedule). Each case is a task of the batch executor (``executor``:
    an ExecutorConfig; default: ``workers`` local processes); a case with bad input, or whose task
    fails, is left out (the latter with a warning naming it)."""
    import warnings
    from dataclasses import replace

    from gopi_geo.config import ExecutorConfig
    from gopi_geo.executor import Task, execute, pack_dir

    ecfg = executor if executor is not None else replace(ExecutorConfig(), workers=workers, memory_mb=None)
    tasks = [Task(f"{i}:{d}", (d, seed, features)) for i, d in enumerate(case_dirs)]
    got = {o.key: o for o in execute(_job, tasks, ecfg, progress=progress, desc="candidates", unit="case",
                                     ship=lambda p: (pack_dir(p[0]),) + p[1:])}
    failed = {k: o.error for k, o in got.items() if not o.ok}
    if failed:
        warnings.warn(f"{len(failed)} cases left out of the candidates, their tasks failed: "
                      + "; ".join(f"{k}: {e}" for k, e in list(failed.items())[:5]), stacklevel=2)
    results = [(t.key.split(":", 1)[1], got[t.key].value) for t in tasks if t.key in got and got[t.key].ok]
    Xs, Ps, G, Ds, Hs, Fs, Es, cases = [], [], [], [], [], [], [], []
    for key, r in results:
        if isinstance(r, Exception):
            continue
        X, P, dist, heur, feas, err = r  # feas: the failed checks
        G.append(np.full(len(X), len(cases)))
        cases.append(key)
        Xs.append(X), Ps.append(P), Ds.append(dist), Hs.append(heur), Fs.append(feas), Es.append(err)
    if not cases:
        raise GopiInputError("data", "no usable case to collect candidates from")
    e_t, e_y, e_ys = (np.concatenate([e[i] for e in Es]).astype(np.float32) for i in range(3))
    n_failed = np.concatenate(Fs)
    return CandidateData(np.concatenate(Xs), np.concatenate(Ps), np.concatenate(G), np.concatenate(Ds),
                         np.concatenate(Hs), n_failed == 0, cases, e_t, e_y, e_ys, n_failed)


def selection_metrics(scores: np.ndarray, data: CandidateData) -> dict:
    """How good the selection of ``scores`` is on ``data``, as the placer selects
    (``gopi_geo.placer.order_candidates``: feasible first, then fewest failed checks): the
    paper-style TransAcc@0.3 m / YawAcc@10 deg of the picks (when the errors are known), the mean
    label distance of the pick, and the share of cases whose pick is within 0.3."""
    from gopi_geo.placer.ranking import best_per_group

    from .model import _segment_max

    sel = best_per_group(scores, data.failed, data.groups)
    dmin, _ = _segment_max(-data.dist.astype(np.float64), data.groups)
    picks = data.dist[sel]
    out = {}
    if data.e_t is not None:
        out = {"trans@0.3": float((data.e_t[sel] <= 0.3).mean()), "yaw@10": float((data.e_yaw[sel] <= 10).mean()),
               "yaw_sym@10": float((data.e_yaw_sym[sel] <= 10).mean()), "pick_feasible": float(data.feasible[sel].mean())}
    return out | {"mean_pick_dist": float(picks.mean()), "pick_within_0.3": float((picks <= 0.3).mean()),
                  "top1_hit": float(np.mean(picks <= -dmin[sel] + 1e-6)),
                  "oracle_within_0.3": float(np.mean(-dmin[sel] <= 0.3))}


BLENDS = (0.0, 0.25, 0.5, 1.0, 2.0)


def choose_blend(model_scores: np.ndarray, data: CandidateData, blends=BLENDS) -> tuple[float, dict]:
    """The heuristic blend (``LearnedRanker.heuristic_blend``) with the smallest mean distance of the
    pick on ``data`` (validation), and the selection metrics of every blend tried."""
    zm, zh = group_standardise(model_scores, data.groups), group_standardise(data.heur, data.groups)
    table = {float(b): selection_metrics(zm + b * zh, data) for b in blends}
    best = min(table, key=lambda b: (table[b]["mean_pick_dist"], b))
    return best, table


def plot_history(history, path) -> Path:
    """Training curve PNG: train / validation listwise loss and validation mean top-1 distance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    ax[0].plot(history.train_loss, label="train")
    if history.val_loss:
        ax[0].plot(history.val_loss, label="validation")
    ax[0].axvline(history.best_epoch, color="grey", ls=":", label="kept")
    ax[0].set_xlabel("epoch")
    ax[0].set_ylabel("listwise loss")
    ax[0].legend()
    if history.val_top1_dist:
        ax[1].plot(history.val_top1_dist, color="C2")
    ax[1].set_xlabel("epoch")
    ax[1].set_ylabel("val: distance of top-1 (m + 0.3 rad)")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def fit_models(train: CandidateData, val: CandidateData, out_dir, epochs: int = 40, seed: int = 0,
               features: FeatureConfig = FeatureConfig(), progress: bool = True,
               plain_yaw_weight: float = 0.1, hidden: int = 256, separate_wide: bool = False) -> dict:
    """Fit the neural scorer and the gradient-boosting ranker, choose each one's heuristic blend and
    evaluate both (and the heuristic) on val, save them under out_dir with a training curve and
    report.json; returns the report. ``plain_yaw_weight`` > 0 relabels both splits with that share
    of the plain (symmetry-ignoring) yaw error added (``label_distance``), before fitting and the
    blend choice. ``hidden`` is the neural scorer's layer width; ``separate_wide`` gives the wide
    room context (when ``features`` has one) its own point encoder (``CandidateScorer.wide_from``)."""
    from .ranker import LearnedRanker

    if plain_yaw_weight:
        train, val = train.relabelled(plain_yaw_weight=plain_yaw_weight), val.relabelled(plain_yaw_weight=plain_yaw_weight)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = feature_names(features)
    wide_from = features.k if separate_wide and features.wide_k else 0
    report = {"n_train_cases": len(np.unique(train.groups)), "n_val_cases": len(np.unique(val.groups)),
              "plain_yaw_weight": plain_yaw_weight, "hidden": hidden, "wide_from": wide_from, "features": list(names),
              "context": {k: v for k, v in features.to_json().items() if k != "descriptors"},
              "n_train_candidates": int(len(train.X)), "heuristic": selection_metrics(val.heur, val)}
    t0 = time.perf_counter()
    nn = CandidateScorer(hidden=hidden, epochs=epochs, seed=seed, feature_names=names, wide_from=wide_from).fit(
        train.X, train.P, train.groups, train.dist, val.X, val.P, val.groups, val.dist, progress=progress)
    fit_s = time.perf_counter() - t0
    blend, blends = choose_blend(nn.score(val.X, val.P), val)
    report["nn"] = blends[blend] | {"fit_s": fit_s, "best_epoch": nn.history_.best_epoch,
                                    "heuristic_blend": blend, "blends": blends}
    LearnedRanker(nn, features, blend).save(out / "scorer.pt")
    plot_history(nn.history_, out / "training_curve.png")
    t0 = time.perf_counter()
    gb = GBRanker(seed=seed, feature_names=names).fit(train.X, None, train.groups, train.dist)
    fit_s = time.perf_counter() - t0
    blend, blends = choose_blend(gb.score(val.X), val)
    report["gb"] = blends[blend] | {"fit_s": fit_s, "heuristic_blend": blend, "blends": blends}
    LearnedRanker(gb, features, blend).save(out / "gb_ranker.pkl")
    report["best"] = "nn" if report["nn"]["mean_pick_dist"] <= report["gb"]["mean_pick_dist"] else "gb"
    (out / "report.json").write_text(json.dumps(report, indent=2))
    return report
