"""`gopi-geo place`: one process places many cases (library and model loading paid once).

A batch survives its cases (docs/reliability.md): each case is isolated (bad input, an exception, a
crashed or timed-out worker becomes that case's record, never the batch's end); outputs are written
atomically (temporary file, fsync, rename), a failed case removes its stale outputs and leaves
``NAME.error.json``; output names cannot collide (the case folder's name, or its path relative to
the cases' common root when two names are alike); ``--resume`` skips cases whose placement is
complete; SIGINT finishes the cases being placed and writes the summary. Exit status: 0 every case
placed (feasible or not), 1 some failed, 2 none placed, 130 interrupted.
"""
from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import click

from ..config import MASK_MODES, RESOURCE_BUDGET, CandidateConfig, ExecutorConfig
from ..errors import GopiInputError
from ..executor import Task, execute, local_dir, name_origin, origin_of, pack_dir
from ..io.atomic import atomic_write, atomic_write_text
from ..methods import available_methods
from .batch_options import executor_config, executor_options

PLACED, INFEASIBLE, BAD_INPUT, CRASHED, SKIPPED, NOT_RUN = "placed", "infeasible", "bad input", "crashed", "skipped", "not run"
OK_STATUSES = (PLACED, INFEASIBLE, SKIPPED)
DEFAULT_TIMEOUT_S = 6 * RESOURCE_BUDGET.max_seconds  # s per case: well past the budget, a case is stuck


def _error_line(case_dir, err: str) -> str:
    """``case: problem``, naming the case path once (errors about a file in it already name it)."""
    return err if str(case_dir) in err else f"{case_dir}: {err}"


# ----------------------------------------------------------------------------- outputs
def outputs_of(out_path: Path, viz: bool, glb: bool) -> list[Path]:
    """The files a case writes: its placement json, and the picture / GLB when asked for."""
    out = Path(out_path)
    return [out] + ([out.with_suffix(".png")] if viz else []) + ([out.with_suffix(".glb")] if glb else [])


def error_path(out_path: Path) -> Path:
    return Path(out_path).with_suffix(".error.json")


def is_complete(out_path: Path, method: str, viz: bool, glb: bool) -> bool:
    """True when the case's outputs exist and its placement json is a whole placement by ``method``."""
    if not all(p.is_file() for p in outputs_of(out_path, viz, glb)):
        return False
    try:
        d = json.loads(Path(out_path).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(d, dict) and "pose" in d and d.get("method") == method


def output_names(cases: list[Path]) -> list[str]:
    """Output stems (relative paths without suffix) that cannot collide: the case folders' names when
    they are distinct, else every case's path relative to the common root of their parent folders."""
    res = [Path(os.path.abspath(c)) for c in cases]
    names = [r.name or "case" for r in res]
    if len(set(names)) == len(names):
        return names
    root = Path(os.path.commonpath([str(r.parent) for r in res]))
    return [str(r.relative_to(root)) for r in res]


# ----------------------------------------------------------------------------- one case
def _record(case_dir, status, out=None, error=None, pl=None, seconds=0.0) -> dict:
    r = {"case": str(case_dir), "status": status, "out": None if out is None else str(out), "error": error,
         "warnings": [] if pl is None else list(pl.warnings), "seconds": round(float(seconds), 3)}
    if pl is not None:
        t = pl.pose.t
        r["line"] = (f"{Path(case_dir).name}: t = [{t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}] m, yaw = {pl.pose.yaw:.3f} rad, "
                     f"score {pl.score:.3f}, {'feasible' if pl.feasible else 'NOT feasible'}, "
                     f"{len(pl.alternatives)} alternatives, {pl.timing_s['total'] * 1000:.0f} ms -> {out}")
    return r


def _remove_stale(out_path: Path, viz: bool, glb: bool) -> None:
    from ..generate.outputs import generated_paths

    g = generated_paths(out_path)
    for p in outputs_of(out_path, True, True) + [g["image"], g["mask"]]:  # whatever an earlier run wrote for this case
        try:
            p.unlink()
        except FileNotFoundError:
            pass
    if g["bundle"].is_dir():
        import shutil

        shutil.rmtree(g["bundle"], ignore_errors=True)


def _rendered(write, suffix: str) -> bytes:
    """The bytes ``write(path)`` writes to a ``suffix`` file (a picture or a GLB rendered in the
    worker, written by the driver)."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="gopi_out_") as tmp:
        p = Path(tmp) / f"out{suffix}"
        write(p)
        return p.read_bytes()


def _weights_file(weights, shared) -> str | None:
    """The weights path a worker uses: the caller's, or the shipped copy (``shared["weights"]``, the
    file and its .json, from the object store) written once per machine under a name of its content."""
    if not shared or not shared.get("weights"):
        return weights
    import hashlib
    import tempfile

    from ..io.atomic import atomic_write

    main, files = shared["weights"]["name"], shared["weights"]["files"]
    digest = hashlib.sha256(b"".join(files[n] for n in sorted(files))).hexdigest()[:16]
    d = Path(tempfile.gettempdir()) / "gopi_weights" / digest
    for n, data in files.items():
        if not (d / n).is_file():
            atomic_write(d / n, lambda p, b=data: Path(p).write_bytes(b))
    return str(d / main)


def _compute(job, shared=None) -> tuple[dict, list]:
    """Worker side: load the case, place it, render its outputs; returns its record and the files
    to write [(path, bytes)], the placement json last. Raises whatever goes wrong."""
    case_dir, method, k, seed, weights, mask, out_path, viz, glb = job[:9]
    from ..config import CandidateConfig, PlacerConfig
    from ..io import load_case
    from ..methods import run_method

    out_path = Path(out_path)
    with local_dir(case_dir) as local:  # a shipped case is unpacked before the clock starts
        t0 = time.perf_counter()
        try:
            case = load_case(local)
        except GopiInputError as exc:
            raise GopiInputError(name_origin(exc.field, local, case_dir), name_origin(exc.problem, local, case_dir)) from None
    t_load = time.perf_counter() - t0
    config = PlacerConfig(candidates=CandidateConfig(mask=mask))
    pl = run_method(method, case.scene, case.furniture, seed=seed, k=k, config=config,
                    weights=_weights_file(weights, shared))
    pl.timing_s["load"] = t_load
    pl.timing_s["with_load"] = time.perf_counter() - t0
    files = []
    if viz:
        from ..viz import plot_placement

        files.append((out_path.with_suffix(".png"), _rendered(lambda p: plot_placement(case.scene, case.furniture, pl, p), ".png")))
    if glb:
        from ..export import export_glb

        files.append((out_path.with_suffix(".glb"), _rendered(lambda p: export_glb(case.scene, case.furniture, pl.pose, p), ".glb")))
    if len(job) > 9 and job[9]:  # --generate: (generator, diffusion model folder)
        from ..generate.outputs import generated_files

        files += generated_files(case.scene, pl, case.furniture, out_path, *job[9], seed=seed)
    files.append((out_path, json.dumps(pl.to_json(), indent=2).encode("utf-8")))
    pl.trace = None
    rec = _record(origin_of(case_dir), PLACED if pl.feasible else INFEASIBLE, out_path, None, pl, time.perf_counter() - t0)
    return rec, files


def _write(job, rec: dict, files: list) -> dict:
    """Driver side, the one writer: the case's files, each atomically, the placement json last (its
    presence means complete); then its old error record goes. Returns the record."""
    out_path = Path(job[6])
    try:
        for path, data in files:
            atomic_write(path, lambda p, b=data: Path(p).write_bytes(b))
    except OSError as exc:
        raise OSError(f"cannot write {out_path}: {exc}") from None
    try:
        error_path(out_path).unlink()
    except FileNotFoundError:
        pass
    return rec


def _place_task(job, shared=None):
    """The executor's task: ("done", record, files), or ("failed", status, error) for bad input or an
    exception. A MemoryError goes up to the executor, which names the memory bound."""
    try:
        return ("done",) + _compute(job, shared)
    except GopiInputError as exc:
        return "failed", BAD_INPUT, _error_line(origin_of(job[0]), str(exc))
    except MemoryError:
        raise
    except Exception as exc:  # noqa: BLE001  (isolation: any failure is this case's record)
        return "failed", CRASHED, _error_line(origin_of(job[0]), f"{type(exc).__name__}: {exc}")


def _land(job, o) -> dict:
    """The record of one case from its outcome, its files written (or its failure recorded)."""
    case = origin_of(job[0])
    if o.ok and o.value[0] == "done":
        try:
            return _write(job, o.value[1], o.value[2])
        except OSError as exc:
            return _fail(job, CRASHED, _error_line(case, f"OSError: {exc}"), o.seconds)
    if o.ok:
        return _fail(job, o.value[1], o.value[2], o.seconds)
    return _fail(job, CRASHED, _error_line(case, o.error), o.seconds)


def _fail(args, status: str, err: str, seconds: float) -> dict:
    """The record of a failed case; its stale outputs go, an error record takes their place."""
    case_dir, method, out_path, viz, glb = origin_of(args[0]), args[1], Path(args[6]), args[7], args[8]
    rec = _record(case_dir, status, None, err, None, seconds)
    try:
        _remove_stale(out_path, viz, glb)
        atomic_write_text(error_path(out_path), json.dumps(dict(rec, method=method), indent=2))
    except OSError:
        pass  # an unwritable output folder: the record still reaches the summary
    return rec


def _ship_case(job) -> tuple:
    """The job as it travels to a Ray worker: its case folder as bytes."""
    return (pack_dir(job[0]),) + tuple(job[1:])


def run_batch(jobs: list, cfg: ExecutorConfig, stop=lambda: False, on_result=lambda i, rec: None,
              progress: bool = True, desc: str | None = None, fn=None) -> None:
    """Place ``jobs`` (tuples: case, method, k, seed, weights, mask, out path, viz, glb) on the
    executor; ``on_result(i, record)`` for each as its outputs are written (here, the one writer).
    With Ray, the case folders and custom weights travel through Ray (``cfg.ship_inputs``). ``fn``:
    the task function (default ``_place_task``; tests wrap it)."""
    shared = None
    ship = cfg.backend == "ray" and cfg.ship_inputs
    if ship and jobs and jobs[0][4]:
        w = Path(jobs[0][4])
        shared = {"weights": {"name": w.name,
                              "files": {p.name: p.read_bytes() for p in (w, Path(str(w) + ".json")) if p.is_file()}}}
    tasks = [Task(str(i), j) for i, j in enumerate(jobs)]
    for o in execute(fn or _place_task, tasks, cfg, shared=shared, stop=stop, progress=progress, desc=desc, unit="case",
                     ship=_ship_case):
        i = int(o.key)
        on_result(i, _land(jobs[i], o))


# ----------------------------------------------------------------------------- the command
def _summary(records: list[dict]) -> dict:
    by = {s: [r["case"] for r in records if r["status"] == s] for s in (PLACED, INFEASIBLE, SKIPPED, BAD_INPUT,
                                                                         CRASHED, NOT_RUN)}
    return {"counts": {s: len(v) for s, v in by.items()}, "cases": {s: v for s, v in by.items() if v},
            "records": records}


@click.command("place")
@click.argument("cases", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--method", default="geo+scorer", show_default=True, type=click.Choice(available_methods()),
              help="registered placement method")
@click.option("--out-dir", type=click.Path(path_type=Path), help="write DIR/<case-name>.json per case")
@click.option("--out", type=click.Path(path_type=Path), help="output file for a single case")
@click.option("--k", default=None, type=click.IntRange(1), help="alternatives to return (default: the method's, 5)")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0))
@click.option("--weights", type=click.Path(path_type=Path, dir_okay=False), envvar="GOPI_GEO_WEIGHTS",
              help="trained ranker weights for a learned method (default: the shipped ones; "
                   "env GOPI_GEO_WEIGHTS)")
@click.option("--mask", default=CandidateConfig().mask, show_default=True, type=click.Choice(MASK_MODES),
              help="how M was drawn: iou (the first wave's rule), tight, rough, auto (unknown); see docs/robustness.md")
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1),
              help="worker processes (1: this process), or with --backend ray the CPUs of the Ray instance it starts")
@click.option("--viz/--no-viz", default=False, help="also write a picture per case (.png next to the .json)")
@click.option("--glb/--no-glb", default=False, help="also write the placed scene as a GLB (.glb next to the .json)")
@click.option("--resume/--no-resume", default=False, help="skip cases whose outputs are complete (same method)")
@click.option("--timeout", default=DEFAULT_TIMEOUT_S, show_default=True, type=click.FloatRange(0),
              help="seconds per case before it is stopped and recorded as crashed (0: no limit)")
@click.option("--refine/--no-refine", default=False,
              help="polish the result with the learned GOPI refiner (METHOD+refine, e.g. geo+scorer+refine; "
                   "--weights are then the refiner's)")
@click.option("--generate", "generator", default=None, type=click.Choice(["composite", "diffusion"]),
              help="also write the picture of the furniture in the scene, its mask and the conditioning bundle "
                   "(OUT.generated.png, OUT.generated_mask.png, OUT.bundle/; docs/image_stage.md)")
@click.option("--diffusion-model", type=click.Path(path_type=Path, file_okay=False), envvar="GOPI_GEO_DIFFUSION_MODEL",
              help="diffusers inpainting pipeline folder for --generate diffusion (env GOPI_GEO_DIFFUSION_MODEL)")
@executor_options
def place_cmd(cases, method, out_dir, out, k, seed, weights, mask, workers, viz, glb, resume, timeout, refine, generator,
              diffusion_model, **executor):
    """Place the furniture of each case folder CASES; writes placement.json files.

    Exit status: 0 every case placed (feasible or not), 1 some failed, 2 none placed, 130 interrupted."""
    if refine:
        from ..api import refined_method

        method = refined_method(method)
    ecfg = executor_config(workers=workers, timeout_s=timeout, memory_mb=RESOURCE_BUDGET.max_rss_mb, **executor)
    if out is not None and (len(cases) != 1 or out_dir is not None):
        raise GopiInputError("--out", "is for a single case; use --out-dir for several")
    if out is None and out_dir is None:
        raise GopiInputError("--out-dir", "give --out-dir DIR (or --out FILE for one case)")
    if out is not None and out.is_dir():
        raise GopiInputError("--out", f"{out} is a directory: give a file name such as {out / 'placement.json'}")
    if out_dir is not None:
        if out_dir.exists() and not out_dir.is_dir():
            raise GopiInputError("--out-dir", f"{out_dir} is a file, not a directory")
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise GopiInputError("--out-dir", f"cannot create {out_dir} ({exc.strerror or exc})") from None
    w = None if weights is None else str(weights)
    uniq = list(dict.fromkeys(Path(os.path.abspath(c)) for c in cases))  # the same case twice: once
    cases = [next(c for c in cases if Path(os.path.abspath(c)) == u) for u in uniq]
    outs = [out] if out is not None else [out_dir / f"{n}.json" for n in output_names(cases)]
    jobs = [(c, method, k, seed, w, mask, o, viz, glb) for c, o in zip(cases, outs)]
    if generator:
        from ..generate.outputs import check_generator

        dm = None if diffusion_model is None else str(diffusion_model)
        check_generator(generator, dm)  # no model folder: an error now, before any case is placed
        jobs = [j + ((generator, dm),) for j in jobs]
    records: list = [None] * len(jobs)
    todo = []
    for i, job in enumerate(jobs):
        if resume and is_complete(job[6], method, viz, glb) and (not generator or _generated_complete(job[6])):
            records[i] = _record(job[0], SKIPPED, job[6])
        else:
            todo.append(i)

    interrupted = []

    def on_sigint(signum, frame):
        if not interrupted:
            click.echo("interrupted: finishing the cases being placed, then the summary (Ctrl-C again to abort)", err=True)
            interrupted.append(True)
        else:
            raise KeyboardInterrupt

    old = signal.signal(signal.SIGINT, on_sigint) if _main_thread() else None
    try:
        def on_result(i, rec):
            records[todo[i]] = rec

        run_batch([jobs[i] for i in todo], ecfg, lambda: bool(interrupted), on_result, progress=len(jobs) > 1, desc=method)
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)
    records = [r if r is not None else _record(j[0], NOT_RUN, error=f"{j[0]}: not run (interrupted)")
               for r, j in zip(records, jobs)]

    for r in records:
        if r["error"] and r["status"] != NOT_RUN:
            click.echo(f"error: {r['error']}", err=True)
        for wn in r["warnings"]:
            click.echo(f"warning: {r['case']}: {wn}", err=True)
        if len(jobs) == 1 and r.get("line"):
            click.echo(r["line"])
    summary = _summary(records)
    c = summary["counts"]
    if len(jobs) > 1 or interrupted:
        click.echo(f"summary: {c[PLACED]} placed, {c[INFEASIBLE]} infeasible, {c[SKIPPED]} skipped (complete), "
                   f"{c[BAD_INPUT]} bad input, {c[CRASHED]} crashed, {c[NOT_RUN]} not run, of {len(jobs)}", err=True)
        for s in (INFEASIBLE, BAD_INPUT, CRASHED, NOT_RUN):
            for case in summary["cases"].get(s, []):
                click.echo(f"  {s}: {case}", err=True)
    if out_dir is not None and len(jobs) > 1:
        try:
            atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
        except OSError as exc:
            click.echo(f"error: cannot write {out_dir / 'summary.json'}: {exc}", err=True)
    n_ok = sum(r["status"] in OK_STATUSES for r in records)
    if interrupted:
        raise SystemExit(130)
    if n_ok < len(records):
        raise SystemExit(1 if n_ok else 2)


def _generated_complete(out_path) -> bool:
    """--generate with --resume: the picture, its mask and the bundle's JSON are there too."""
    from ..generate.outputs import generated_paths

    p = generated_paths(out_path)
    return p["image"].is_file() and p["mask"].is_file() and (p["bundle"] / "bundle.json").is_file()


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
