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
