"""`gopi-geo train scorer` (collect candidates on a benchmark, train, compare, save), `gopi-geo
train blend` (choose the shipped rankers' heuristic blend on val) and `gopi-geo train select`
(compare trained rankers on one or more val splits)."""
from __future__ import annotations

from pathlib import Path

import click


def _split_candidates(data: Path, split: str, n: int, cache: Path, seed: int, workers: int, features=None):
    """The placer's candidates on the first ``n`` cases (0 = all) of ``split``, from ``cache`` when it
    holds exactly those cases, else collected and written there."""
    from gopi_geo.bench.compare import list_cases
    from gopi_geo.errors import GopiInputError

    from .features import FeatureConfig, feature_names
    from .train import CandidateData, collect

    cases = list_cases(data, split)
    cases = cases[:n] if n else cases
    if not cases:
        raise GopiInputError("data", f"{data} has no cases in its {split} split")
    features = features or FeatureConfig()
    if cache.is_file():
        cached = CandidateData.load(cache)
        if len(cached.cases) == len(cases) and cached.X.shape[1] == len(feature_names(features)) \
                and cached.P.shape[1:] == (features.n_points, features.channels):
            return cached
    out = collect(cases, seed, features, workers=workers)
    out.save(cache)
    return out


# options that `train scorer` and `train blend` share
_data_option = click.option("--data", required=True, type=click.Path(path_type=Path, exists=True), help="benchmark folder")
_n_val_option = click.option("--n-val", default=0, show_default=True, type=click.IntRange(0),
                             help="val cases to use (0 = all)")
_workers_option = click.option("--workers", default=1, show_default=True, type=click.IntRange(1))
_seed_option = click.option("--seed", default=0, show_default=True, type=int)
_plain_yaw_option = click.option("--plain-yaw-weight", default=0.1, show_default=True, type=click.FloatRange(0.0),
                                 help="label share (per radian) of the yaw error that ignores the object's symmetry")


@click.command("scorer")
@_data_option
@click.option("--out", default=Path("runs/scorer"), show_default=True, type=click.Path(path_type=Path))
@click.option("--n-train", default=0, show_default=True, type=click.IntRange(0), help="train cases to use (0 = all)")
@_n_val_option
@click.option("--epochs", default=40, show_default=True, type=click.IntRange(1))
@click.option("--hidden", default=256, show_default=True, type=click.IntRange(8),
              help="the neural scorer's layer width (the shipped one: 256)")
@click.option("--wide-context", default=64, show_default=True, type=click.IntRange(0),
              help="points of the wide room context (0 = the local context only; the shipped one: 64)")
@_workers_option
@_seed_option
@_plain_yaw_option
@click.option("--install/--no-install", default=False,
              help="copy the better model into the package's shipped weights")
def train_scorer_cmd(data, out, n_train, n_val, epochs, hidden, wide_context, workers, seed, plain_yaw_weight, install):
    """Train the candidate scorer (neural and gradient-boosting) on DATA's train split, early-stopping
    and selecting on its val split; writes models, training_curve.png and report.json to OUT."""
    import json
    import shutil

    from .features import FeatureConfig
    from .ranker import DEFAULT_MODEL, GB_MODEL
    from .train import fit_models

    features = FeatureConfig(wide_k=wide_context)
    out.mkdir(parents=True, exist_ok=True)
    sets = {split: _split_candidates(data, split, n, out / f"candidates_{split}.npz", seed, workers, features)
            for split, n in (("train", n_train), ("val", n_val))}
    rep = fit_models(sets["train"], sets["val"], out, epochs, seed, features, plain_yaw_weight=plain_yaw_weight,
                     hidden=hidden)
    click.echo(json.dumps(rep, indent=2))
    if install:  # the better model becomes the default; the GB baseline is shipped too ("geo+gb")
        src = out / ("scorer.pt" if rep["best"] == "nn" else "gb_ranker.pkl")
        DEFAULT_MODEL.parent.mkdir(parents=True, exist_ok=True)
        for a, b in ((src, DEFAULT_MODEL), (out / "gb_ranker.pkl", GB_MODEL)):
            shutil.copy(a, b)
            shutil.copy(str(a) + ".json", str(b) + ".json")
            click.echo(f"installed {a} as {b}")

def _common_features(rankers):
    """The one candidate collection (every descriptor, the wide context when a ranker has one) that
    serves all ``rankers`` (LearnedRanker list); a usage error when they differ in their local
    context or dropped groups, or have two different wide contexts."""
    from dataclasses import replace

    from .features import DESCRIPTORS, WIDE_FIELDS

    feats = [r.features for r in rankers]
    local = {(f.local, f.drop) for f in feats}
    wide = {f.wide for f in feats if f.wide_k}
    if len(local) > 1 or len(wide) > 1:
        raise click.UsageError("the rankers differ in their context or dropped groups")
    return replace(feats[0], descriptors=DESCRIPTORS, **(dict(zip(WIDE_FIELDS, wide.pop())) if wide else {}))


def _model_scores(ranker, data, base):
    """(N,) raw model scores of ``ranker`` on candidates collected with ``base`` features: each ranker
    reads the descriptor columns and context points it was trained on."""
    from .features import context_view, feature_names

    names = feature_names(base)
    cols = [names.index(c) for c in feature_names(ranker.features)]
    return ranker.model_scores(data.X[:, cols], context_view(data.P, base, ranker.features))


@click.command("blend")
@_data_option
@click.option("--out", default=Path("runs/blend"), show_default=True, type=click.Path(path_type=Path))
@_n_val_option
@_workers_option
@_seed_option
@_plain_yaw_option
@click.option("--install/--no-install", default=False,
              help="write the chosen blends into the shipped weights' .json files")
def train_blend_cmd(data, out, n_val, workers, seed, plain_yaw_weight, install):
    """Choose the heuristic blend of the shipped rankers on DATA's val split (no retraining): each
    model's scores and the geo heuristic, both standardised per case, are added with weights
    0, 0.25, 0.5, 1 and 2, and the weight with the smallest mean distance of the pick is kept."""
    import json

    from .ranker import DEFAULT_MODEL, GB_MODEL, LearnedRanker
    from .train import choose_blend

    rankers = {"default": (DEFAULT_MODEL, LearnedRanker.load(DEFAULT_MODEL)), "gb": (GB_MODEL, LearnedRanker.load(GB_MODEL))}
    base = _common_features([r for _, r in rankers.values()])
    out.mkdir(parents=True, exist_ok=True)
    val = _split_candidates(data, "val", n_val, out / "candidates_val.npz", seed, workers, base)
    if plain_yaw_weight:
        val = val.relabelled(plain_yaw_weight=plain_yaw_weight)
    report = {}
    for name, (path, r) in rankers.items():
        blend, table = choose_blend(_model_scores(r, val, base), val)
        report[name] = {"weights": str(path), "heuristic_blend": blend, "blends": table}
        click.echo(f"{name}: heuristic_blend {blend} " + ", ".join(
            f"{b}: dist {m['mean_pick_dist']:.3f} trans {100 * m['trans@0.3']:.1f} yaw {100 * m['yaw@10']:.1f} "
            f"yaw_sym {100 * m['yaw_sym@10']:.1f}" for b, m in table.items()))
        if install:
            meta_path = Path(str(path) + ".json")
            meta = json.loads(meta_path.read_text())
            meta["heuristic_blend"] = blend
            meta_path.write_text(json.dumps(meta, indent=2))
            click.echo(f"installed heuristic_blend {blend} in {meta_path}")
    (out / "report.json").write_text(json.dumps(report, indent=2))


@click.command("select")
@click.argument("rankers", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True, dir_okay=False))
@click.option("--data", "datas", multiple=True, required=True, type=click.Path(path_type=Path, exists=True),
              help="benchmark folder whose val split is used (repeat for several)")
@click.option("--out", default=Path("runs/select"), show_default=True, type=click.Path(path_type=Path))
@_n_val_option
@_workers_option
@_seed_option
@_plain_yaw_option
def train_select_cmd(rankers, datas, out, n_val, workers, seed, plain_yaw_weight):
    """Compare trained RANKERS (scorer.pt / gb_ranker.pkl files, each with its own heuristic blend) on
    the val splits of one or more benchmarks: Trans@0.3 m / Yaw@10 deg / YawSym@10 deg of the picks per
    split and the mean label distance of the pick over all their cases. The ranker with the smallest
    mean distance is the one to ship (the rule the shipped weights were chosen by)."""
    import json

    from .ranker import LearnedRanker
    from .train import choose_blend

    loaded = [LearnedRanker.load(p) for p in rankers]
    base = _common_features(loaded)
    out.mkdir(parents=True, exist_ok=True)
    vals = {}
    for i, d in enumerate(datas):
        v = _split_candidates(d, "val", n_val, out / f"candidates_val_{i}_{d.name}.npz", seed, workers, base)
        label = str(d) if datas.count(d) == 1 else f"{d} ({i})"
        vals[label] = v.relabelled(plain_yaw_weight=plain_yaw_weight) if plain_yaw_weight else v
    report = {"data": list(vals), "rankers": {}}
    for path, r in zip(rankers, loaded):
        per = {}
        for name, v in vals.items():  # the selection metrics at the ranker's own blend
            _, table = choose_blend(_model_scores(r, v, base), v, blends=(r.heuristic_blend,))
            per[name] = table[r.heuristic_blend] | {"n_cases": len(v.cases)}
        n = sum(m["n_cases"] for m in per.values())
        dist = sum(m["mean_pick_dist"] * m["n_cases"] for m in per.values()) / n
        report["rankers"][str(path)] = {"heuristic_blend": r.heuristic_blend, "mean_pick_dist": dist, "splits": per}
        click.echo(f"{path}: blend {r.heuristic_blend}, mean pick distance {dist:.4f} over {n} cases; " + "; ".join(
            f"{Path(k).name} {100 * m['trans@0.3']:.1f} / {100 * m['yaw@10']:.1f} / {100 * m['yaw_sym@10']:.1f}"
            for k, m in per.items()))
    report["best"] = min(report["rankers"], key=lambda k: report["rankers"][k]["mean_pick_dist"])
    click.echo(f"best: {report['best']}")
    (out / "report.json").write_text(json.dumps(report, indent=2))
