"""`gopi-geo place`: one process places many cases (library and model loading paid once)."""
from __future__ import annotations

import time
from pathlib import Path

import click

from ..config import MASK_MODES, CandidateConfig
from ..methods import available_methods


def _error_line(case_dir, err: str) -> str:
    """``case: problem``, naming the case path once (errors about a file in it already name it)."""
    return err if str(case_dir) in err else f"{case_dir}: {err}"


def _place_one(args):
    """Place one case; returns (case_dir, placement or None, error line or None)."""
    case_dir, method, k, seed, weights, mask, out_path, viz, glb = args
    from ..errors import GopiInputError
    from ..io import load_case
    from ..methods import run_method

    t0 = time.perf_counter()
    try:
        case = load_case(case_dir)
        t_load = time.perf_counter() - t0
        from ..config import CandidateConfig, PlacerConfig

        config = PlacerConfig(candidates=CandidateConfig(mask=mask))
        pl = run_method(method, case.scene, case.furniture, seed=seed, k=k, config=config, weights=weights)
        pl.timing_s["load"] = t_load
        pl.timing_s["with_load"] = time.perf_counter() - t0
        pl.save(out_path)
        if viz:
            from ..viz import plot_placement

            plot_placement(case.scene, case.furniture, pl, Path(out_path).with_suffix(".png"))
        if glb:
            from ..export import export_glb

            export_glb(case.scene, case.furniture, pl.pose, Path(out_path).with_suffix(".glb"))
        pl.trace = None  # not sent back between processes
        return str(case_dir), pl, None
    except GopiInputError as exc:
        return str(case_dir), None, _error_line(case_dir, str(exc))


@click.command("place")
@click.argument("cases", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--method", default="geo+scorer", show_default=True, type=click.Choice(available_methods()),
              help="registered placement method")
@click.option("--out-dir", type=click.Path(path_type=Path, file_okay=False), help="write DIR/<case-name>.json per case")
@click.option("--out", type=click.Path(path_type=Path, dir_okay=False), help="output file for a single case")
@click.option("--k", default=None, type=click.IntRange(1), help="alternatives to return (default: the method's, 5)")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0))
@click.option("--weights", type=click.Path(path_type=Path, dir_okay=False), envvar="GOPI_GEO_WEIGHTS",
              help="trained ranker weights for a learned method (default: the shipped ones; "
                   "env GOPI_GEO_WEIGHTS)")
@click.option("--mask", default=CandidateConfig().mask, show_default=True, type=click.Choice(MASK_MODES),
              help="how M was drawn: iou (the first wave's rule), tight, rough, auto (unknown); see docs/robustness.md")
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1), help="processes")
@click.option("--viz/--no-viz", default=False, help="also write a picture per case (.png next to the .json)")
@click.option("--glb/--no-glb", default=False, help="also write the placed scene as a GLB (.glb next to the .json)")
def place_cmd(cases, method, out_dir, out, k, seed, weights, mask, workers, viz, glb):
    """Place the furniture of each case folder CASES; writes placement.json files."""
    from ..errors import GopiInputError

    if out is not None and (len(cases) != 1 or out_dir is not None):
        raise GopiInputError("--out", "is for a single case; use --out-dir for several")
    if out is None and out_dir is None:
        raise GopiInputError("--out-dir", "give --out-dir DIR (or --out FILE for one case)")
    w = None if weights is None else str(weights)
    jobs = [(c, method, k, seed, w, mask, out if out is not None else Path(out_dir) / f"{Path(c).name}.json", viz, glb)
            for c in cases]
    from tqdm import tqdm

    if workers > 1 and len(jobs) > 1:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(workers) as pool:
            results = list(tqdm(pool.imap(_place_one, jobs), total=len(jobs), desc=method, disable=len(jobs) < 2))
    else:
        results = [_place_one(j) for j in tqdm(jobs, desc=method, disable=len(jobs) < 2)]
    failed = 0
    for (case_dir, pl, err), job in zip(results, jobs):
        if err:
            failed += 1
            click.echo(f"error: {err}", err=True)
            continue
        for w in pl.warnings:
            click.echo(f"warning: {case_dir}: {w}", err=True)
        if len(jobs) == 1:
            t = pl.pose.t
            click.echo(f"{Path(case_dir).name}: t = [{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}] m, yaw = {pl.pose.yaw:.3f} rad, "
                       f"score {pl.score:.3f}, {'feasible' if pl.feasible else 'NOT feasible'}, "
                       f"{len(pl.alternatives)} alternatives, {pl.timing_s['total'] * 1000:.0f} ms -> {job[6]}")
    if failed:
        raise SystemExit(1 if failed < len(jobs) else 2)
