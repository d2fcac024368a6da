"""Run placement methods on a benchmark split and score them: ``gopi-geo bench compare``.

Each (method, case) is one task of the batch executor (``gopi_geo.executor``: forked worker processes
of this machine by default, or Ray): it loads the case, calls the method under a per-case timeout,
then (and only then) reads reference.json and measures the pose with ``gopi_geo.bench.metrics``;
this process writes ``placements/<method>/<case>.json`` as the results come back. ``gt``
scores the reference pose itself. A method that raises or times out on a case scores a failure there
(every metric fails) and is counted in the report.

Timing: ``latency_s`` is the method call only; ``load_s`` is reading the case (folder -> Case), reported
separately. Memory: ``peak_rss_mb`` is the worker's peak resident set size so far (``getrusage``; it includes the
interpreter, the imports and the loaded models; workers are forked and, by default, live for the whole
run, like one `gopi-geo place` process) and ``rss_delta_mb`` its growth over the RSS measured just
before loading the case.

Outputs in ``out/``: ``placements/``, ``run.json`` (the settings placements depend on), ``results.json``
(config, one record per (method, case), summary), ``table.md`` and the plots (``gopi_geo.bench.plots``).

Resume (``compare(..., resume=True)``, ``bench compare --resume``): a (method, case) whose
``placements/METHOD/CASE.json`` is a whole placement (the driver writes them atomically; a torn or
invalid file is placed again) is not placed again: its record is rebuilt by the same task from the saved
placement (the case loaded, the metrics measured against reference.json as in a first run), with
``resumed`` True and ``latency_s`` / ``peak_rss_mb`` / ``rss_delta_mb`` None (no method ran, so there is
nothing honest to report; the latency and memory figures of the summary are those of the pairs placed in
this run, and ``summary[m]["resumed"]`` counts the others). A pair that failed (no placement file) is run
again. SIGINT: the pairs being placed finish, no new one starts, ``CompareInterrupted`` is raised
(placements kept, no results.json written).
"""
from __future__ import annotations

import json
import math
import os
import resource
import signal
import threading
import time
import traceback
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from gopi_geo.config import ExecutorConfig
from gopi_geo.errors import GopiInputError
from gopi_geo.executor import Task, execute, local_dir, pack_dir
from gopi_geo.io.cases import list_cases
from gopi_geo.types import Placement

from . import metrics as M

GT = "gt"
RUN_KEYS = ("data", "split", "seed", "k", "weights", "mask")  # run.json: what a saved placement depends on


class CompareInterrupted(Exception):
    """SIGINT during ``compare``: ``done`` of ``total`` (method, case) pairs finished (their placements
    are saved); run again with ``resume=True`` to finish."""

    def __init__(self, done: int, total: int):
        super().__init__(f"interrupted after {done} of {total} (method, case) pairs")
        self.done, self.total = done, total


@dataclass(frozen=True)
class CompareConfig:
    """workers: parallel worker processes (0 = run in this process, no isolation); timeout_s: per-case
    limit on the method call; seed, k (alternatives; None = the method's default) and weights (a
    trained ranker's path, for a learned method; None = the shipped one), mask (how M is read,
    ``CandidateConfig.mask``; None = the default): passed to every method call; limit: at most this many cases (None =
    all); metric: how measurements are made; tasks_per_worker: cases a worker process runs before it is
    replaced (None = it lives for the whole run, so a method's models load once per worker, as in
    `gopi-geo place`; 1 = a fresh process per case); backend, ray_address, chunk_size, ship_inputs: the executor's
    (``ExecutorConfig``; with Ray, ``workers`` is the CPUs of the local instance it starts)."""

    workers: int = 2
    timeout_s: float = 120.0
    seed: int = 0
    k: int | None = None
    weights: str | None = None
    mask: str | None = None
    limit: int | None = None
    tasks_per_worker: int | None = None
    metric: M.MetricConfig = field(default_factory=M.MetricConfig)
    backend: str = "local"
    ray_address: str | None = None
    chunk_size: int = ExecutorConfig().chunk_size
    ship_inputs: bool = True

    def executor(self) -> ExecutorConfig:
        """The executor's configuration: workers <= 0 runs in this process; the per-case limit is
        enforced in the task (``run_one``), the executor's (twice it, plus 2 minutes) only stops a
        worker stuck in native code; workers are forked, so methods registered at run time reach them."""
        return replace(ExecutorConfig(), backend=self.backend, workers=max(1, self.workers), ray_address=self.ray_address,
                       chunk_size=self.chunk_size, ship_inputs=self.ship_inputs, timeout_s=self.timeout_s * 2 + 120.0, start_method="fork",
                       in_process=self.workers <= 0 and self.backend == "local", tasks_per_worker=self.tasks_per_worker)


def _case_key(case_dir: Path, data: Path) -> str:
    try:
        rel = case_dir.relative_to(data)
    except ValueError:
        rel = Path(case_dir.name)
    return "__".join(rel.parts)


# ----------------------------------------------------------------------------- one task
class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def _rss_mb() -> float:
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")


def run_one(method: str, case_dir, key: str, out_dir, cfg: CompareConfig) -> dict:
    """Run ``method`` on one case and measure the result; never raises (errors go into the record).
    Writes the placement to ``out_dir/placements/METHOD/KEY.json`` (``out_dir`` None: not written).

    Returns {method, case, status ("ok" | "error" | "timeout"), error, latency_s, load_s, peak_rss_mb,
    rss_delta_mb, category, support, room_type, open_mask, measured (metrics.measure dict or None)}.
    """
    rec, placement = measure_one(method, case_dir, key, cfg)
    if out_dir is not None and placement is not None:
        placement.save(placement_path(out_dir, method, key))
    return rec


def placement_path(out_dir, method: str, key: str) -> Path:
    return Path(out_dir) / "placements" / method / f"{key}.json"


def measure_one(method: str, case_dir, key: str, cfg: CompareConfig, saved: Placement | None = None) -> tuple[dict, Placement | None]:
    """``run_one`` without the writing: the record and the placement (None when it failed). The case
    is a folder, or a ``Packed`` one (shipped to a worker that shares no file system). ``saved``: a
    placement of an earlier run (resume): the method is not called, the record is rebuilt from it
    (``resumed`` True, no latency or memory figures)."""
    with local_dir(case_dir) as local:
        return _measure(method, local, key, cfg, saved)


def saved_placement(out_dir, method: str, key: str) -> Placement | None:
    """The placement an earlier run saved for (method, key), or None when there is none or it is not a
    whole placement (torn, not JSON, no pose): such a pair is placed again on resume."""
    p = placement_path(out_dir, method, key)
    if not p.is_file():
        return None
    try:
        return Placement.load(p)
    except Exception:  # noqa: BLE001  (any unreadable file: place it again)
        return None


def _measure(method: str, case_dir, key: str, cfg: CompareConfig, saved: Placement | None = None) -> tuple[dict, Placement | None]:
    from gopi_geo.io import load_case, load_reference
    from gopi_geo.methods import run_method

    rec = {"method": method, "case": key, "status": "ok", "error": None, "latency_s": None, "load_s": None,
           "category": None, "support": None, "room_type": None, "open_mask": None, "measured": None}
    rss0 = _rss_mb()
    placement = None
    try:
        t0 = time.perf_counter()
        case = load_case(case_dir)
        rec["load_s"] = time.perf_counter() - t0
        rec["category"], rec["support"] = case.furniture.category, case.furniture.support
        if saved is not None:
            placement = saved
            rec["resumed"] = True
        elif method == GT:
            ref = load_reference(case_dir)
            t0 = time.perf_counter()
            placement = Placement(ref.pose, 1.0, GT)
            rec["latency_s"] = time.perf_counter() - t0
        else:
            timed = threading.current_thread() is threading.main_thread()  # signals need the main thread
            if timed:
                old = signal.signal(signal.SIGALRM, _alarm)
                signal.setitimer(signal.ITIMER_REAL, cfg.timeout_s)
            try:
                t0 = time.perf_counter()
                config = None
                if cfg.mask is not None:
                    from gopi_geo.config import CandidateConfig, PlacerConfig

                    config = PlacerConfig(candidates=CandidateConfig(mask=cfg.mask))
                placement = run_method(method, case.scene, case.furniture, seed=cfg.seed, k=cfg.k, config=config,
                                       weights=cfg.weights)
                rec["latency_s"] = time.perf_counter() - t0
            finally:
                if timed:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                    signal.signal(signal.SIGALRM, old)
    except _Timeout:
        rec.update(status="timeout", error=f"timed out after {cfg.timeout_s:g} s")
        placement = None
    except Exception as exc:  # a crashing method scores a failure on this case
        rec.update(status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=4))
        placement = None
    if saved is None:
        rec["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        rec["rss_delta_mb"] = rec["peak_rss_mb"] - rss0
    else:  # no method ran here: no latency or memory of its own
        rec["peak_rss_mb"] = rec["rss_delta_mb"] = None
    # the reference is read only now, after the method has returned
    try:
        ref = load_reference(case_dir)
        rec["room_type"] = ref.extra.get("room_type")
        rec["open_mask"] = bool(ref.open_mask)
        free = ref.extra.get("free_orientation")
        rec["orientation"] = M.orientation_kind(case.furniture.category, None if free is None else bool(free))
        if placement is not None:
            rec["measured"] = M.measure(placement, case, ref, cfg.metric)
    except Exception as exc:
        rec.update(status="error", error=f"scoring failed: {type(exc).__name__}: {exc}", measured=None)
    if placement is not None:
        placement.trace = None  # not sent back between processes
    return rec, placement


def _task(payload, shared=None) -> tuple[dict, Placement | None]:
    return measure_one(*payload)


def _ship_case(payload) -> tuple:
    """The task as it travels to a Ray worker: its case folder as bytes."""
    m, case_dir, key, cfg, saved = payload
    return m, pack_dir(case_dir), key, cfg, saved


def _lost(method: str, key: str, o) -> dict:
    """The record of a (method, case) whose worker died or got stuck: a failure on that case."""
    status = "timeout" if o.status == "timeout" else "error"
    err = "worker did not return" if o.status == "timeout" else o.error
    return {"method": method, "case": key, "status": status, "measured": None, "error": err, "latency_s": None,
            "load_s": None}


# ----------------------------------------------------------------------------- the run
def run_methods(data, split: str, methods, out=None, cfg: CompareConfig = CompareConfig(), progress: bool = True,
                resume: bool = False, stop=lambda: False) -> list[dict]:
    """Run every method in ``methods`` (names; ``"gt"`` = the reference) on every case of ``split``
    on the executor (``cfg.executor()``); this process writes the placements as they come back.
    ``resume``: pairs with a whole saved placement under ``out`` are rebuilt from it, not placed again.
    ``stop()`` True: no new pair starts. Returns the records of the finished pairs (see ``run_one``),
    ordered by method then case."""
    from gopi_geo.methods import get_method

    data = Path(data)
    cases = list_cases(data, split)
    if cfg.limit is not None:
        cases = cases[: cfg.limit]
    methods = list(methods)
    if not methods:
        raise GopiInputError("methods", "give at least one method")
    for m in methods:  # fail fast on unknown names, in the parent
        if m != GT:
            get_method(m)
    pairs = [(m, c, _case_key(c, data)) for m in methods for c in cases]
    tasks = [Task(f"{m}/{key}", (m, c, key, cfg, saved_placement(out, m, key) if resume and out is not None else None))
             for m, c, key in pairs]
    by_task = {}
    for o in execute(_task, tasks, cfg.executor(), stop=stop, progress=progress, desc="compare", unit="case", ship=_ship_case):
        m, key = o.key.split("/", 1)
        if o.ok:
            rec, placement = o.value
            if out is not None and placement is not None and not rec.get("resumed"):
                placement.save(placement_path(out, m, key))
        else:
            rec = _lost(m, key, o)
        by_task[o.key] = rec
    return [by_task[t.key] for t in tasks if t.key in by_task]


# ----------------------------------------------------------------------------- summary
TABLE_FLAGS = [("support", "Supp"), ("collision", "Coll"), ("frustum", "Frus"), ("overall", "Overall"),
               ("trans", "Trans@0.3m"), ("yaw", "Yaw@10°")]
EXTRA_FLAGS = [("yaw_sym", "YawSym@10°"), ("ff_collision", "FF-coll"), ("overall_ff", "Overall+FF")]


def _rates(recs: list[dict], th: M.Thresholds) -> dict:
    flags = [M.judge(r.get("measured"), th) for r in recs]
    return {k: 100.0 * float(np.mean([f[k] for f in flags])) if flags else float("nan") for k in M.FLAGS}


def _pct(vals, q):
    v = [x for x in vals if x is not None]
    return float(np.percentile(v, q)) if v else None


def summarize(records: list[dict], presets=tuple(M.PRESETS.values())) -> dict:
    """Per method: counts (n, ok, error, timeout), success rates in percent per preset, breakdowns
    (medium preset) per category, per room type, open vs closed mask and target orientation kind
    (``metrics.orientation_kind``), latency and memory figures."""
    out = {}
    for m in dict.fromkeys(r["method"] for r in records):
        recs = [r for r in records if r["method"] == m]
        s = {"n": len(recs), "ok": sum(r["status"] == "ok" for r in recs),
             "error": sum(r["status"] == "error" for r in recs), "timeout": sum(r["status"] == "timeout" for r in recs),
             "resumed": sum(bool(r.get("resumed")) for r in recs),
             "rates": {th.name: _rates(recs, th) for th in presets},
             "latency_s": {"median": _pct([r.get("latency_s") for r in recs], 50), "p95": _pct([r.get("latency_s") for r in recs], 95)},
             "load_s": {"median": _pct([r.get("load_s") for r in recs], 50)},
             "peak_rss_mb": {"max": max([r.get("peak_rss_mb") or 0.0 for r in recs], default=None),
                             "median": _pct([r.get("peak_rss_mb") for r in recs], 50)},
             "rss_delta_mb": {"max": max([r.get("rss_delta_mb") or 0.0 for r in recs], default=None)}}
        for key, name in (("category", "by_category"), ("room_type", "by_room_type"), ("open_mask", "by_mask"),
                          ("orientation", "by_orientation")):
            groups = {}
            for r in recs:
                g = r.get(key)
                g = ("open" if g else "closed") if key == "open_mask" and g is not None else str(g)
                groups.setdefault(g, []).append(r)
            if key == "orientation":  # reports written before this field existed have none
                groups.pop("None", None)
            s[name] = {g: {"n": len(v), **_rates(v, M.MEDIUM)} for g, v in sorted(groups.items())}
        out[m] = s
    return out


CI_FLAGS = [("overall", "Overall"), ("trans", "Trans@0.3m"), ("yaw", "Yaw@10°"), ("yaw_sym", "YawSym@10°")]


def format_rate_ci(rate: float, n: int) -> str:
    """'rate (lo–hi)' in percent with the 95 % Wilson interval of a rate (%) over n cases."""
    if n <= 0 or rate is None or math.isnan(rate):
        return "-"
    lo, hi = M.wilson_interval(rate / 100.0 * n, n)
    return f"{rate:.1f} ({100 * lo:.1f}–{100 * hi:.1f})"


def _f(x, nd=1):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def table_md(summary: dict, preset: str = "medium", title: str = "") -> str:
    """Markdown: the paper's Table I columns plus ours, then the latency/memory table and the breakdowns."""
    L = []
    if title:
        L += [f"# {title}", ""]
    cols = TABLE_FLAGS + EXTRA_FLAGS
    L.append(f"## Success rates, {preset} thresholds (%)")
    L.append("")
    L.append("| method | " + " | ".join(c for _, c in cols) + " | failed | n |")
    L.append("|---|" + "---|" * (len(cols) + 2))
    for m, s in summary.items():
        r = s["rates"][preset]
        L.append(f"| {m} | " + " | ".join(_f(r[k]) for k, _ in cols) + f" | {s['error'] + s['timeout']} | {s['n']} |")
    L += ["", f"## 95 % Wilson score intervals, {preset} thresholds (%)", "",
          "| method | " + " | ".join(c for _, c in CI_FLAGS) + " | n |", "|---|" + "---|" * (len(CI_FLAGS) + 1)]
    for m, s in summary.items():
        r, n = s["rates"][preset], s["n"]
        L.append(f"| {m} | " + " | ".join(format_rate_ci(r[k], n) for k, _ in CI_FLAGS) + f" | {n} |")
    L += ["", "## Overall by preset (%)", "", "| method | " + " | ".join(s for s in next(iter(summary.values()))["rates"]) + " |",
          "|---|" + "---|" * len(next(iter(summary.values()))["rates"])]
    for m, s in summary.items():
        L.append(f"| {m} | " + " | ".join(_f(v["overall"]) for v in s["rates"].values()) + " |")
    L += ["", "## Cost per sample", "",
          "| method | latency median (s) | latency p95 (s) | load median (s) | peak RSS max (MB) | RSS growth max (MB) | errors | timeouts |",
          "|---|---|---|---|---|---|---|---|"]
    for m, s in summary.items():
        L.append(f"| {m} | {_f(s['latency_s']['median'], 4)} | {_f(s['latency_s']['p95'], 4)} | {_f(s['load_s']['median'], 3)} | "
                 f"{_f(s['peak_rss_mb']['max'], 0)} | {_f(s['rss_delta_mb']['max'], 0)} | {s['error']} | {s['timeout']} |")
    L.append("")
    L.append("latency = the method call only; load = reading the case folder; RSS = the worker process (interpreter and imports included).")
    resumed = {m: s["resumed"] for m, s in summary.items() if s.get("resumed")}
    if resumed:
        L.append("resumed (rebuilt from saved placements, no latency or RSS): "
                 + ", ".join(f"{m} {n} of {summary[m]['n']}" for m, n in resumed.items()) + ".")
    def overall_trans_yawsym(v):
        return f"{_f(v['overall'], 0)} / {_f(v['trans'], 0)} / {_f(v['yaw_sym'], 0)}"

    def yaw_yawsym(v):
        return f"{_f(v['yaw'], 1)} / {_f(v['yaw_sym'], 1)}"

    sections = [(n, f"{h} (medium; Overall / Trans@0.3m / YawSym@10°, %)", "group", overall_trans_yawsym, None)
                for n, h in (("by_mask", "Open vs closed mask"), ("by_room_type", "Per room type"),
                             ("by_category", "Per category"))]
    sections.append(("by_orientation", "Yaw by target orientation (medium; Yaw@10° / YawSym@10°, %)", "orientation",
                     yaw_yawsym, "symmetric: no yaw (round table, lamps); symmetric_180: rectangular tables; free: a "
                                 "random yaw or one jittered off its wall / group alignment; fixed: the rest."))
    for name, head, col, cell, note in sections:
        groups = sorted({g for s in summary.values() for g in s[name]})
        if not groups:
            continue
        L += ["", f"## {head}", ""] + ([note, ""] if note else [])
        L.append(f"| {col} | n | " + " | ".join(summary) + " |")
        L.append("|---|---|" + "---|" * len(summary))
        for g in groups:
            n = next((s[name][g]["n"] for s in summary.values() if g in s[name]), 0)
            L.append(f"| {g} | {n} | " + " | ".join("-" if s[name].get(g) is None else cell(s[name][g])
                                                    for s in summary.values()) + " |")
    return "\n".join(L) + "\n"


def _run_settings(data, split: str, cfg: CompareConfig) -> dict:
    """What the saved placements of a report depend on (``RUN_KEYS``): JSON-ready."""
    return {"data": os.path.abspath(data), "split": split, "seed": cfg.seed, "k": cfg.k,
            "weights": None if cfg.weights is None else os.path.abspath(cfg.weights), "mask": cfg.mask}


def _check_resume(out: Path, settings: dict) -> None:
    """GopiInputError when ``out`` holds placements made with other settings (``run.json``; a report
    written before run.json existed: its results.json, if any)."""
    if (out / "run.json").is_file():
        old = json.loads((out / "run.json").read_text())
    elif (out / "results.json").is_file():
        r = json.loads((out / "results.json").read_text())
        old = _run_settings(r["data"], r["split"], CompareConfig(**{k: r["config"].get(k) for k in ("seed", "k", "weights", "mask")}))
    else:
        return
    diff = [f"{k}: {old.get(k)!r} then, {settings[k]!r} now" for k in RUN_KEYS if old.get(k) != settings[k]]
    if diff:
        raise GopiInputError("--resume", f"{out} was run with other settings ({'; '.join(diff)}): its placements "
                                         "cannot be reused; use another --out or the same settings")


def compare(data, split: str, methods, out, cfg: CompareConfig = CompareConfig(), progress: bool = True,
            plots: bool = True, resume: bool = False) -> dict:
    """Run, score and report: writes out/placements/, out/run.json, out/results.json, out/table.md and
    the plots. ``resume``: reuse the whole placements already under out/placements/ (see the module
    docstring; GopiInputError when out/ was run with another data, split, seed, k, weights or mask;
    other methods or case counts are fine: results.json has the ones asked for now). SIGINT (in the main
    thread): the running pairs finish, then ``CompareInterrupted``. Returns the results dict (config,
    records, summary)."""
    from gopi_geo.io.atomic import atomic_write_text

    out, methods = Path(out), list(methods)
    settings = _run_settings(data, split, cfg)
    if resume:
        _check_resume(out, settings)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "run.json", json.dumps(settings, indent=1))
    t0 = time.perf_counter()
    interrupted = []

    def on_sigint(signum, frame):
        if interrupted:
            raise KeyboardInterrupt
        interrupted.append(True)

    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, on_sigint) if main else None
    try:
        records = run_methods(data, split, methods, out, cfg, progress, resume=resume, stop=lambda: bool(interrupted))
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
    total = len(list_cases(Path(data), split)[: cfg.limit]) * len(methods)
    if len(records) < total:  # stopped by SIGINT before every pair ran
        raise CompareInterrupted(len(records), total)
    summary = summarize(records)
    results = {"data": str(data), "split": split, "methods": list(methods), "n_cases": len(records) // max(len(methods), 1),
               "config": {**asdict(cfg)}, "thresholds": {k: asdict(v) for k, v in M.PRESETS.items()},
               "wall_s": time.perf_counter() - t0, "cpu_count": os.cpu_count(), "summary": summary, "records": records}
    (out / "results.json").write_text(json.dumps(results, indent=1, default=_json_default))
    (out / "table.md").write_text(table_md(summary, title=f"{Path(data).name} / {split}: {results['n_cases']} cases"))
    if plots:
        from .plots import plot_all

        plot_all(records, out)
    return results


def merge(reports, out, plots: bool = True, methods=None) -> dict:
    """Combine the results.json of several ``compare`` runs on the same split (different methods)
    into one report in ``out`` (results.json, table.md, plots); placements stay where they are.
    ``methods``: the method names to keep (None = all), e.g. to drop a run's superseded method."""
    reports = [Path(r) for r in reports]
    parts = [json.loads((r / "results.json").read_text()) for r in reports]
    if len({(p["data"], p["split"], p["n_cases"]) for p in parts}) != 1:
        raise GopiInputError("reports", "they were run on different data, splits or case counts")
    if methods is not None:
        found = {m for p in parts for m in p["methods"]}
        if set(methods) - found:
            raise GopiInputError("methods", f"{sorted(set(methods) - found)} are in none of the reports ({sorted(found)})")
        parts = [dict(p, methods=[m for m in p["methods"] if m in methods],
                      records=[r for r in p["records"] if r["method"] in methods]) for p in parts]
    records = [rec for p in parts for rec in p["records"]]
    methods = [m for p in parts for m in p["methods"]]
    if len(set(methods)) != len(methods):
        raise GopiInputError("reports", f"a method appears twice: {methods}")
    summary = summarize(records)
    res = dict(parts[0], methods=methods, merged_from=[str(r) for r in reports], summary=summary, records=records,
               wall_s=sum(p["wall_s"] for p in parts))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(res, indent=1, default=_json_default))
    (out / "table.md").write_text(table_md(summary, title=f"{Path(res['data']).name} / {res['split']}: "
                                                           f"{res['n_cases']} cases"))
    if plots:
        from .plots import plot_all

        plot_all(records, out)
    return res


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    return str(x)
