"""`gopi-geo train scorer` (collect candidates on a benchmark, train, compare, save) and `gopi-geo
train blend` (choose the shipped rankers' heuristic blend on val)."""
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
        if len(cached.cases) == len(cases) and cached.X.shape[1] == len(feature_names(features)):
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
@click.option("--hidden", default=128, show_default=True, type=click.IntRange(8), help="the neural scorer's layer width")
@_workers_option
@_seed_option
@_plain_yaw_option
@click.option("--install/--no-install", default=False,
              help="copy the better model into the package's shipped weights")
def train_scorer_cmd(data, out, n_train, n_val, epochs, hidden, workers, seed, plain_yaw_weight, install):
    """Train the candidate scorer (neural and gradient-boosting) on DATA's train split, early-stopping
    and selecting on its val split; writes models, training_curve.png and report.json to OUT."""
    import json
    import shutil

    from .ranker import DEFAULT_MODEL, GB_MODEL
    from .train import fit_models

    out.mkdir(parents=True, exist_ok=True)
    sets = {split: _split_candidates(data, split, n, out / f"candidates_{split}.npz", seed, workers)
            for split, n in (("train", n_train), ("val", n_val))}
    rep = fit_models(sets["train"], sets["val"], out, epochs, seed, plain_yaw_weight=plain_yaw_weight, hidden=hidden)
    click.echo(json.dumps(rep, indent=2))
    if install:  # the better model becomes the default; the GB baseline is shipped too ("geo+gb")
        src = out / ("scorer.pt" if rep["best"] == "nn" else "gb_ranker.pkl")
        DEFAULT_MODEL.parent.mkdir(parents=True, exist_ok=True)
        for a, b in ((src, DEFAULT_MODEL), (out / "gb_ranker.pkl", GB_MODEL)):
            shutil.copy(a, b)
            shutil.copy(str(a) + ".json", str(b) + ".json")
            click.echo(f"installed {a} as {b}")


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
    from dataclasses import replace

    from .features import DESCRIPTORS, feature_names
    from .ranker import DEFAULT_MODEL, GB_MODEL, LearnedRanker
    from .train import choose_blend

    rankers = {"default": (DEFAULT_MODEL, LearnedRanker.load(DEFAULT_MODEL)), "gb": (GB_MODEL, LearnedRanker.load(GB_MODEL))}
    base = replace(rankers["default"][1].features, descriptors=DESCRIPTORS)
    if any(replace(r.features, descriptors=DESCRIPTORS) != base for _, r in rankers.values()):
        raise click.UsageError("the shipped rankers differ in their context or dropped groups")
    # one collection with every descriptor; each ranker reads the columns it was trained on
    out.mkdir(parents=True, exist_ok=True)
    val = _split_candidates(data, "val", n_val, out / "candidates_val.npz", seed, workers, base)
    if plain_yaw_weight:
        val = val.relabelled(plain_yaw_weight=plain_yaw_weight)
    names = feature_names(base)
    report = {}
    for name, (path, r) in rankers.items():
        cols = [names.index(c) for c in feature_names(r.features)]
        blend, table = choose_blend(r.model_scores(val.X[:, cols], val.P), val)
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
