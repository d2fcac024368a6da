"""`gopi-geo train scorer` (collect candidates on a benchmark, train, compare, save), `gopi-geo
train blend` (re-choose rankers' heuristic blend on val), `gopi-geo train ensemble` (average trained
rankers, blend chosen on val) and `gopi-geo train select` (compare trained rankers on one or more
val splits). Every command writes under its ``--out``, never into the installed package; use the
result with ``gopi-geo place --weights PATH`` (or ``GOPI_GEO_WEIGHTS``)."""
from __future__ import annotations

from pathlib import Path

import click

from .batch_options import executor_config, executor_options


@click.group()
def train():
    """Train the learned models (the candidate scorer); weights go to --out."""


def _split_candidates(data: Path, split: str, n: int, cache: Path, seed: int, workers: int, features=None, executor=None):
    """The placer's candidates on the first ``n`` cases (0 = all) of ``split``, from ``cache`` when it
    holds exactly those cases, else collected and written there."""
    from ..io.cases import list_cases
    from ..errors import GopiInputError

    from ..scorer.features import FeatureConfig, feature_names
    from ..scorer.train import CandidateData, collect

    _refuse_sealed(data)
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
    out = collect(cases, seed, features, workers=workers, executor=executor)
    out.save(cache)
    return out


def _val_candidates(data: Path, n_val: int, cache: Path, seed: int, workers: int, features, plain_yaw_weight: float):
    """``_split_candidates`` of the val split, relabelled with ``plain_yaw_weight`` when it is > 0 (the
    labels `train scorer` fits to)."""
    val = _split_candidates(data, "val", n_val, cache, seed, workers, features)
    return val.relabelled(plain_yaw_weight=plain_yaw_weight) if plain_yaw_weight else val


def _refuse_sealed(data: Path) -> None:
    """A GopiInputError when ``data`` is (or is inside) a sealed test split
    (``bench.generator.presets.SEALED``): it is run once per shipped model by `bench compare`, never
    trained or chosen on. Read from the manifest of ``data`` or of a folder above it, else from the
    reference.json of a case found there."""
    import json

    from ..bench.generator.presets import SEALED, preset_of
    from ..errors import GopiInputError

    def refuse(preset, seed):
        raise GopiInputError("--data", f"{data} is the sealed test split (preset {preset}, seed {seed}): "
                                       "it is never used for training or selection")

    for folder in [Path(data), *Path(data).resolve().parents[:2]]:
        man = folder / "manifest.json"
        if man.is_file():
            try:
                m = json.loads(man.read_text())
            except json.JSONDecodeError as e:
                raise GopiInputError(str(man), f"not valid JSON: {e}") from None
            if (preset_of(m.get("config", {})), m.get("seed")) in SEALED:
                refuse(preset_of(m.get("config", {})), m.get("seed"))
            return
    sealed_seeds = {seed for preset, seed in SEALED if preset == "hard"}
    for ref in list(Path(data).glob("*/reference.json"))[:1] + list(Path(data).glob("reference.json")):
        try:
            extra = json.loads(ref.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if extra.get("sensor") and extra.get("mask_model") == "rough" and extra.get("seed") in sealed_seeds:
            refuse("hard", extra.get("seed"))


# options that `train scorer` and `train blend` share
_data_option = click.option("--data", required=True, type=click.Path(path_type=Path, exists=True), help="benchmark folder")
_n_val_option = click.option("--n-val", default=0, show_default=True, type=click.IntRange(0),
                             help="val cases to use (0 = all)")
_workers_option = click.option("--workers", default=1, show_default=True, type=click.IntRange(1))
_seed_option = click.option("--seed", default=0, show_default=True, type=int)
_plain_yaw_option = click.option("--plain-yaw-weight", default=0.1, show_default=True, type=click.FloatRange(0.0),
                                 help="label share (per radian) of the yaw error that ignores the object's symmetry")


def _val_options(f):
    """--n-val, --workers, --seed and --plain-yaw-weight: what every command choosing on val takes."""
    for opt in (_plain_yaw_option, _seed_option, _workers_option, _n_val_option):
        f = opt(f)
    return f


@train.command("scorer")
@_data_option
@click.option("--out", default=Path("runs/scorer"), show_default=True, type=click.Path(path_type=Path))
@click.option("--n-train", default=0, show_default=True, type=click.IntRange(0), help="train cases to use (0 = all)")
@_n_val_option
@click.option("--epochs", default=40, show_default=True, type=click.IntRange(1))
@click.option("--hidden", default=256, show_default=True, type=click.IntRange(8),
              help="the neural scorer's layer width (the shipped one: 256)")
@click.option("--wide-context", default=64, show_default=True, type=click.IntRange(0),
              help="points of the wide room context (0 = the local context only; the shipped one: 64)")
@click.option("--separate-wide/--shared-wide", default=False, show_default=True,
              help="a point encoder of its own for the wide context rows, or one shared with the local rows")
@_workers_option
@_seed_option
@_plain_yaw_option
@executor_options
def train_scorer_cmd(data, out, n_train, n_val, epochs, hidden, wide_context, separate_wide, workers, seed,
                     plain_yaw_weight, **executor):
    """Train the candidate scorer (neural and gradient-boosting) on DATA's train split, early-stopping
    and selecting on its val split; writes scorer.pt, gb_ranker.pkl (each with its .json),
    training_curve.png and report.json to OUT. Use them with `gopi-geo place --weights OUT/scorer.pt`."""
    import json

    from ..scorer.features import FeatureConfig
    from ..scorer.train import fit_models

    ecfg = executor_config(workers=workers, memory_mb=None, **executor)  # the candidates are collected on it
    features = FeatureConfig(wide_k=wide_context)
    out.mkdir(parents=True, exist_ok=True)
    sets = {split: _split_candidates(data, split, n, out / f"candidates_{split}.npz", seed, workers, features, ecfg)
            for split, n in (("train", n_train), ("val", n_val))}
    rep = fit_models(sets["train"], sets["val"], out, epochs, seed, features, plain_yaw_weight=plain_yaw_weight,
                     hidden=hidden, separate_wide=separate_wide)
    click.echo(json.dumps(rep, indent=2))
    click.echo(f"wrote {out / 'scorer.pt'} and {out / 'gb_ranker.pkl'} (better on val: {rep['best']})")


def _common_features(rankers):
    """The one candidate collection (``features.common_config``) that serves all ``rankers``
    (LearnedRanker / RankerEnsemble list); a usage error when it cannot."""
    from ..errors import GopiInputError

    from ..scorer.features import common_config

    try:
        return common_config(r.features for r in rankers)
    except GopiInputError as e:
        raise click.UsageError(str(e)) from None


def _model_scores(ranker, data, base):
    """(N,) raw model scores of ``ranker`` on candidates collected with ``base`` features: each ranker
    reads the descriptor columns and context points it was trained on."""
    from ..scorer.features import feature_view

    return ranker.model_scores(*feature_view(data.X, data.P, base, ranker.features), groups=data.groups)


@train.command("blend")
@click.argument("rankers", nargs=-1, type=click.Path(path_type=Path, exists=True, dir_okay=False))
@_data_option
@click.option("--out", default=Path("runs/blend"), show_default=True, type=click.Path(path_type=Path, file_okay=False),
              help="folder for the re-blended copies (each ranker's weights and .json) and report.json")
@_val_options
def train_blend_cmd(rankers, data, out, n_val, workers, seed, plain_yaw_weight):
    """Re-choose the heuristic blend of RANKERS (default: the shipped scorer.pt and gb_ranker.pkl) on
    DATA's val split, no retraining: each model's scores and the geo heuristic, both standardised per
    case, are added with weights 0, 0.25, 0.5, 1 and 2, and the weight with the smallest mean distance
    of the pick is kept. Writes a copy of each ranker with its new blend to OUT."""
    import json
    import shutil

    from ..scorer.ranker import DEFAULT_MODEL, GB_MODEL, _read_meta, _write_meta, load_ranker
    from ..scorer.train import choose_blend

    paths = list(rankers) or [DEFAULT_MODEL, GB_MODEL]
    names = [p.name for p in paths]
    if len(set(names)) != len(names):
        raise click.UsageError("the rankers' file names must differ (their copies go into one --out folder)")
    loaded = [(p, load_ranker(p)) for p in paths]
    base = _common_features([r for _, r in loaded])
    out.mkdir(parents=True, exist_ok=True)
    val = _val_candidates(data, n_val, out / "candidates_val.npz", seed, workers, base, plain_yaw_weight)
    report = {}
    for path, r in loaded:
        blend, table = choose_blend(_model_scores(r, val, base), val)
        dst = out / path.name
        shutil.copy(path, dst)
        _write_meta(dst, _read_meta(path) | {"heuristic_blend": blend})
        report[path.name] = {"source": str(path), "weights": str(dst), "heuristic_blend": blend, "blends": table}
        click.echo(f"{path.name}: heuristic_blend {blend} -> {dst}; " + ", ".join(
            f"{b}: dist {m['mean_pick_dist']:.3f} trans {100 * m['trans@0.3']:.1f} yaw {100 * m['yaw@10']:.1f} "
            f"yaw_sym {100 * m['yaw_sym@10']:.1f}" for b, m in table.items()))
    (out / "report.json").write_text(json.dumps(report, indent=2))


@train.command("select")
@click.argument("rankers", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True, dir_okay=False))
@click.option("--data", "datas", multiple=True, required=True, type=click.Path(path_type=Path, exists=True),
              help="benchmark folder whose val split is used (repeat for several)")
@click.option("--out", default=Path("runs/select"), show_default=True, type=click.Path(path_type=Path))
@_val_options
def train_select_cmd(rankers, datas, out, n_val, workers, seed, plain_yaw_weight):
    """Compare trained RANKERS (scorer.pt / gb_ranker.pkl files, each with its own heuristic blend) on
    the val splits of one or more benchmarks: Trans@0.3 m / Yaw@10 deg / YawSym@10 deg of the picks per
    split and the mean label distance of the pick over all their cases. The ranker with the smallest
    mean distance is the one to ship (the rule the shipped weights were chosen by)."""
    import json

    from ..scorer.ranker import load_ranker
    from ..scorer.train import choose_blend

    loaded = [load_ranker(p) for p in rankers]
    base = _common_features(loaded)
    out.mkdir(parents=True, exist_ok=True)
    vals = {}
    for i, d in enumerate(datas):
        label = str(d) if datas.count(d) == 1 else f"{d} ({i})"
        vals[label] = _val_candidates(d, n_val, out / f"candidates_val_{i}_{d.name}.npz", seed, workers, base,
                                      plain_yaw_weight)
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


@train.command("ensemble")
@click.argument("members", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True, dir_okay=False))
@_data_option
@click.option("--out", default=Path("runs/ensemble/scorer.pt"), show_default=True, type=click.Path(path_type=Path),
              help="the ensemble's weights file (its .json is written beside it)")
@_val_options
def train_ensemble_cmd(members, data, out, n_val, workers, seed, plain_yaw_weight):
    """Average trained MEMBERS (scorer.pt / gb_ranker.pkl files; their scores standardised within each
    case) into one ranker and choose its heuristic blend on DATA's val split, as `train scorer`
    does for one model; the candidates are collected once (cached beside OUT) with the features
    all members can read. Each file weighs alike: an ensemble file's members share its weight."""
    import json

    from ..errors import GopiInputError

    from ..scorer.ranker import RankerEnsemble, load_ranker
    from ..scorer.train import choose_blend

    # each MEMBERS file counts alike; an ensemble's own members share its weight (by theirs)
    loaded, weights = [], []
    for r in (load_ranker(p) for p in members):
        parts = list(zip(r.members, r.weights)) if isinstance(r, RankerEnsemble) else [(r, 1.0)]
        loaded += [m for m, _ in parts]
        weights += [float(w) for _, w in parts]
    try:  # members that cannot share one candidate collection (``features.common_config``)
        ens = RankerEnsemble(loaded, weights=weights)
    except GopiInputError as e:
        raise click.UsageError(str(e)) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    val = _val_candidates(data, n_val, out.parent / "candidates_val.npz", seed, workers, ens.features, plain_yaw_weight)
    ens.heuristic_blend, table = choose_blend(_model_scores(ens, val, ens.features), val)
    ens.save(out)
    click.echo(f"ensemble of {len(loaded)}: heuristic_blend {ens.heuristic_blend} " + ", ".join(
        f"{b}: dist {m['mean_pick_dist']:.4f} yaw {100 * m['yaw@10']:.1f}" for b, m in table.items()))
    report = {"members": [str(p) for p in members], "weights": ens.weights.tolist(), "heuristic_blend": ens.heuristic_blend,
              "blends": table}
    Path(str(out.with_suffix("")) + "_report.json").write_text(json.dumps(report, indent=2))
    click.echo(f"wrote {out}")


@train.command("gopi")
@click.option("--variant", default="dual", show_default=True,
              type=click.Choice(["dual", "single", "vanilla", "regression", "nofruloss", "nofrupts", "polish"]),
              help="the learned-only GOPI variant, or polish: the polishing stage's refiner (docs/gopi.md)")
@_data_option
@click.option("--out", default=None, type=click.Path(path_type=Path, file_okay=False),
              help="checkpoints, weights.pt, curves [default: runs/gopi/VARIANT]")
@click.option("--cache-dir", default=Path("runs/gopi"), show_default=True, type=click.Path(path_type=Path, file_okay=False),
              help="where the per-case input caches go (shared by the variants)")
@click.option("--epochs", default=None, type=click.IntRange(1), help="[default: the variant's, 30]")
@click.option("--n-train", default=0, show_default=True, type=click.IntRange(0), help="train cases to use (0 = all)")
@_n_val_option
@click.option("--max-minutes", default=None, type=click.FloatRange(0.1), help="stop (with a checkpoint) after this long")
@click.option("--init", default=None, type=click.Path(path_type=Path, dir_okay=False),
              help="start from these weights (a fine-tune; polish: the dual weights)")
@_seed_option
@_workers_option
@executor_options
def train_gopi_cmd(variant, data, out, cache_dir, epochs, n_train, n_val, max_minutes, init, seed, workers, **executor):
    """Train a learned-only GOPI variant on DATA's train split (val: its val split); resumable: the same
    command continues from OUT/last.pt. Use the result with `gopi-geo place --method gopi --weights OUT/weights.pt`."""
    _refuse_sealed(data)
    from ..scorer.gopi.train import run_training

    out = out or Path("runs/gopi") / variant
    ecfg = executor_config(workers=workers, memory_mb=None, **executor)  # the input caches are built on it
    rep = run_training(variant, data, out, cache_dir=cache_dir, epochs=epochs, n_train=n_train, n_val=n_val, seed=seed,
                       max_minutes=max_minutes, log=click.echo, executor=ecfg, init=init)
    click.echo(f"epoch {rep['epoch']}, best val loss {rep['best_val']:.4f}: {rep['weights']} (checkpoint {rep['checkpoint']})")
