"""`gopi-geo train scorer`: collect candidates on a benchmark, train, compare, save."""
from __future__ import annotations

from pathlib import Path

import click


@click.command("scorer")
@click.option("--data", required=True, type=click.Path(path_type=Path, exists=True), help="benchmark folder")
@click.option("--out", default=Path("runs/scorer"), show_default=True, type=click.Path(path_type=Path))
@click.option("--n-train", default=0, show_default=True, type=click.IntRange(0), help="train cases to use (0 = all)")
@click.option("--n-val", default=0, show_default=True, type=click.IntRange(0), help="val cases to use (0 = all)")
@click.option("--epochs", default=40, show_default=True, type=click.IntRange(1))
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--install/--no-install", default=False,
              help="copy the better model into the package's shipped weights")
def train_scorer_cmd(data, out, n_train, n_val, epochs, workers, seed, install):
    """Train the candidate scorer (neural and gradient-boosting) on DATA's train split, early-stopping
    and selecting on its val split; writes models, training_curve.png and report.json to OUT."""
    import json
    import shutil

    from gopi_geo.bench.compare import list_cases

    from .ranker import DEFAULT_MODEL, GB_MODEL
    from .train import CandidateData, collect, fit_models

    out.mkdir(parents=True, exist_ok=True)
    sets = {}
    for split, n in (("train", n_train), ("val", n_val)):
        cache = out / f"candidates_{split}.npz"
        cases = list_cases(data, split)
        cases = cases[:n] if n else cases
        if cache.is_file() and len(CandidateData.load(cache).cases) == len(cases):
            sets[split] = CandidateData.load(cache)
        else:
            sets[split] = collect(cases, seed, workers=workers)
            sets[split].save(cache)
    rep = fit_models(sets["train"], sets["val"], out, epochs, seed)
    click.echo(json.dumps(rep, indent=2))
    if install:  # the better model becomes the default; the GB baseline is shipped too ("geo+gb")
        src = out / ("scorer.pt" if rep["best"] == "nn" else "gb_ranker.pkl")
        DEFAULT_MODEL.parent.mkdir(parents=True, exist_ok=True)
        for a, b in ((src, DEFAULT_MODEL), (out / "gb_ranker.pkl", GB_MODEL)):
            shutil.copy(a, b)
            shutil.copy(str(a) + ".json", str(b) + ".json")
            click.echo(f"installed {a} as {b}")


@click.command("blend")
@click.option("--data", required=True, type=click.Path(path_type=Path, exists=True), help="benchmark folder")
@click.option("--out", default=Path("runs/blend"), show_default=True, type=click.Path(path_type=Path))
@click.option("--n-val", default=0, show_default=True, type=click.IntRange(0), help="val cases to use (0 = all)")
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--install/--no-install", default=False,
              help="write the chosen blends into the shipped weights' .json files")
def train_blend_cmd(data, out, n_val, workers, seed, install):
    """Choose the heuristic blend of the shipped rankers on DATA's val split (no retraining): each
    model's scores and the geo heuristic, both standardised per case, are added with weights
    0, 0.25, 0.5, 1 and 2, and the weight with the smallest mean distance of the pick is kept."""
    import json

    from gopi_geo.bench.compare import list_cases

    from .model import CandidateScorer
    from .ranker import DEFAULT_MODEL, GB_MODEL, LearnedRanker
    from .train import CandidateData, choose_blend, collect

    rankers = {"default": (DEFAULT_MODEL, LearnedRanker.load(DEFAULT_MODEL)), "gb": (GB_MODEL, LearnedRanker.load(GB_MODEL))}
    features = rankers["default"][1].features
    if rankers["gb"][1].features != features:
        raise click.UsageError("the shipped rankers use different feature configurations")
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "candidates_val.npz"
    cases = list_cases(data, "val")
    cases = cases[:n_val] if n_val else cases
    if not cases:
        from gopi_geo.errors import GopiInputError

        raise GopiInputError("data", f"{data} has no cases in its val split (the blend is chosen on val)")
    if cache.is_file() and len(CandidateData.load(cache).cases) == len(cases):
        val = CandidateData.load(cache)
    else:
        val = collect(cases, seed, features, workers=workers)
        val.save(cache)
    report = {}
    for name, (path, r) in rankers.items():
        use_points = isinstance(r.model, CandidateScorer) and r.model.use_points
        blend, table = choose_blend(r.model.score(val.X, val.P if use_points else None), val)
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
