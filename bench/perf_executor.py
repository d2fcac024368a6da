"""Throughput of the batch executor: `gopi-geo place --method geo` on the same cases with the local
and the Ray backend, 1 and 2 workers, in one run (docs/scaling.md).

Each configuration runs the real `gopi-geo place` (one process per batch, its writer included) on
the first ``2 x workers`` cases (``startup_batch_s``: the process, imports, Ray's start-up and the
first cases), on the first N1 cases and on all N. The steady time per case is
``(wall_N - wall_N1) / (N - N1)`` (start-up cancels out); against the time a case spends in its
worker (``task_s``: case load + placement, from placement.json), the per-case overhead of the
executor is ``workers x steady time per case - task_s`` (scheduling, shipping the case and the
result, unpacking, the driver's atomic write, idle slots). On a machine shared with other work
these figures move with the load; the sleep-task micro-benchmark below isolates the executor's cost. Ray's overhead is also given as a share of the mean `geo`
placement of the local 1-worker run. Single-threaded BLAS everywhere (one CPU per worker).

    python bench/perf_executor.py --data data/hard_val --split val --n 40
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

CONFIGS = {  # name: (backend, workers, chunk size, ship inputs)
    "local-1": ("local", 1, 1, True), "local-2": ("local", 2, 1, True),
    "ray-1": ("ray", 1, 4, True), "ray-2-chunk1": ("ray", 2, 1, True), "ray-2": ("ray", 2, 4, True),
    "ray-2-sharedfs": ("ray", 2, 4, False),
}


def _batch(cases, cfg_args: list, d: Path, method: str) -> tuple[float, list]:
    """One `gopi-geo place` process on ``cases`` (its wall time, start-up included) and its records."""
    cli = Path(sys.executable).parent / "gopi-geo"
    t0 = time.perf_counter()
    subprocess.run([str(cli), "place", *cases, "--method", method, "--out-dir", str(d), *cfg_args],
                   check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    recs = json.loads((d / "summary.json").read_text())["records"] if len(cases) > 1 else []
    return wall, recs


def run_config(name, cases, out: Path, method: str, n1: int) -> dict:
    """One configuration: `gopi-geo place` on the first 2 x workers cases (start-up: process, imports,
    Ray), on the first ``n1`` and on all of them; the steady time per case is the difference of the
    last two over the extra cases (start-up cancels out)."""
    backend, workers, chunk, ship = CONFIGS[name]
    args = ["--workers", str(workers), "--backend", backend, "--chunk-size", str(chunk)] + ([] if ship else ["--shared-fs"])
    warm_s, _ = _batch(cases[: 2 * workers], args, out / f"{name}.warm", method)
    t1, _ = _batch(cases[:n1], args, out / f"{name}.n1", method)
    t2, recs = _batch(cases, args, out / name, method)
    ok = [r for r in recs if r["status"] in ("placed", "infeasible")]
    timing = [json.loads(Path(r["out"]).read_text())["timing_s"] for r in ok]
    per_case = (t2 - t1) / (len(cases) - n1)
    # the worker time of the extra cases (N1 .. N), those the steady time is measured on
    task_s = float(np.mean([json.loads(Path(r["out"]).read_text())["timing_s"]["with_load"] for r in recs[n1:]
                            if r["status"] in ("placed", "infeasible")]))
    return {"config": name, "backend": backend, "workers": workers, "chunk_size": chunk, "ship_inputs": ship,
            "n": len(cases), "n1": n1, "ok": len(ok), "startup_batch_s": warm_s, "wall_n1_s": t1, "wall_s": t2,
            "cases_per_s_wall": len(cases) / t2, "cases_per_s_steady": 1.0 / per_case, "task_s_mean": task_s,
            "placement_s_mean": float(np.mean([t["total"] for t in timing])),
            "overhead_s_per_case": workers * per_case - task_s}


def sleep_task(payload, shared=None) -> bytes:
    """A task of known length without CPU work: unpack its (shipped) case, sleep, send back a
    placement-sized result (the overhead micro-benchmark: CPU contention barely moves it)."""
    from gopi_geo.executor import local_dir

    case, seconds, result_bytes = payload
    with local_dir(case) as d:
        assert (d / "scene").is_dir()
    time.sleep(seconds)
    return b"x" * result_bytes


def overhead_config(name, cases, out: Path, n1: int, seconds: float) -> dict:
    """The executor's own cost per task: ``sleep_task`` s of ``seconds`` on the cases (shipped as for
    `place`), results written atomically by the driver; per-task overhead = workers x steady time
    per task - ``seconds``."""
    from gopi_geo.config import ExecutorConfig
    from gopi_geo.executor import Task, execute, pack_dir, ray_backend
    from gopi_geo.io.atomic import atomic_write

    backend, workers, chunk, ship = CONFIGS[name]
    cfg = replace(ExecutorConfig(), backend=backend, workers=workers, chunk_size=chunk, ship_inputs=ship, timeout_s=60.0)
    size = len(Path(next(iter((out / "local-1").glob("*.json")), Path(__file__))).read_bytes()) if (out / "local-1").is_dir() else 20000

    def batch(cs, tag):
        t0 = time.perf_counter()
        tasks = [Task(str(i), (c, seconds, size)) for i, c in enumerate(cs)]
        for o in execute(sleep_task, tasks, cfg, progress=False, ship=lambda p: (pack_dir(p[0]),) + p[1:]):
            atomic_write(out / f"{name}.{tag}" / f"{o.key}.json", lambda p, b=o.value: Path(p).write_bytes(b))
        return time.perf_counter() - t0

    ray = ray_backend.import_ray() if backend == "ray" else None
    started = ray is not None and ray_backend.start(cfg, ray)
    try:
        batch(cases[: 2 * workers], "warm")
        t1, t2 = batch(cases[:n1], "n1"), batch(cases, "n")
    finally:
        if started:
            ray.shutdown()
    per = (t2 - t1) / (len(cases) - n1)
    return {"config": name, "workers": workers, "chunk_size": chunk, "ship_inputs": ship, "task_s": seconds,
            "result_bytes": size, "steady_s_per_task": per, "overhead_s_per_task": workers * per - seconds}


def driver_costs(cases, out: Path, result_bytes: int = 20000) -> dict:
    """What the driver spends per case, alone: packing a case to ship it (reading its files) and
    writing one placement json atomically (temporary file, fsync, rename, folder fsync)."""
    from gopi_geo.executor import pack_dir
    from gopi_geo.io.atomic import atomic_write

    t0 = time.perf_counter()
    sizes = [sum(len(b) for b in pack_dir(c).files.values()) for c in cases]
    pack_s = (time.perf_counter() - t0) / len(cases)
    data = b"x" * result_bytes
    t0 = time.perf_counter()
    for i in range(len(cases)):
        atomic_write(out / "driver" / f"{i}.json", lambda p: Path(p).write_bytes(data))
    write_s = (time.perf_counter() - t0) / len(cases)
    return {"case_mb_mean": float(np.mean(sizes)) / 2**20, "pack_s_per_case": pack_s, "write_s_per_case": write_s,
            "result_bytes": result_bytes}


def identical(out: Path, a: str, b: str) -> bool:
    """The placement files of two configurations are the same, timing aside."""
    def load(d):
        res = {}
        for p in sorted((out / d).glob("*.json")):
            if p.name != "summary.json":
                j = json.loads(p.read_text())
                j.pop("timing_s", None)
                res[p.name] = j
        return res

    return load(a) == load(b)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="data/hard_val")
    ap.add_argument("--split", default="val")
    ap.add_argument("--n", type=int, default=48)
    ap.add_argument("--n1", type=int, default=16, help="the smaller batch (at least 2 x workers x chunk)")
    ap.add_argument("--method", default="geo")
    ap.add_argument("--configs", default=",".join(CONFIGS), help=f"comma-separated, of {', '.join(CONFIGS)}")
    ap.add_argument("--json", default="runs/issue20/perf_executor.json", help="where the figures go")
    ap.add_argument("--sleep", type=float, default=0.25, help="task length of the overhead micro-benchmark (s; 0 = skip it)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of the micro-benchmark (the median is reported)")
    ap.add_argument("--skip-place", action="store_true", help="only the micro-benchmark and the driver's costs")
    ap.add_argument("--geo-s", type=float, default=0.24, help="with --skip-place: the geo placement the shares are of (s)")
    args = ap.parse_args(argv)

    from gopi_geo.io.cases import list_cases

    cases = [str(c) for c in list_cases(args.data, args.split)[: args.n]]
    out = Path(tempfile.mkdtemp(prefix="perf_executor_"))
    rows = []
    try:
        for name in [] if args.skip_place else args.configs.split(","):
            rows.append(run_config(name, cases, out, args.method, args.n1))
            print(json.dumps(rows[-1]), flush=True)
        over = []
        if args.sleep:
            runs = {}
            for rep in range(args.repeat):  # the configurations interleaved, so a change of load hits them all
                for name in args.configs.split(","):
                    r = overhead_config(name, cases, out, args.n1, args.sleep)
                    runs.setdefault(name, []).append(r)
                    print(json.dumps(r), flush=True)
            for name, rs in runs.items():
                ov = [r["overhead_s_per_task"] for r in rs]
                over.append(dict(rs[0], overhead_s_per_task=float(np.median(ov)), overhead_s_min=min(ov), overhead_s_max=max(ov),
                                 steady_s_per_task=float(np.median([r["steady_s_per_task"] for r in rs])), repeats=len(rs)))
        driver = driver_costs(cases, out)
        print(json.dumps(driver), flush=True)
        base = next((r for r in rows if r["config"] == "local-1"), None)
        for r in rows:
            r["same_placements_as_local-1"] = bool(base) and identical(out, "local-1", r["config"])
            if base:
                r["overhead_share_of_geo"] = (r["overhead_s_per_case"] - base["overhead_s_per_case"]) / base["placement_s_mean"]
        driver["geo_s"] = base["placement_s_mean"] if base else args.geo_s
    finally:
        shutil.rmtree(out, ignore_errors=True)
    load = os.getloadavg()
    print(f"\n{len(cases)} cases of {args.data}/{args.split}, method {args.method}, {os.cpu_count()} CPUs, "
          f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}\n")
    print("| config | workers | chunk | first 2 x workers cases (s) | wall N (s) | cases/s (wall N) | cases/s (steady) | task (s) "
          "| overhead / case (ms) | over local-1, share of a geo placement | same placements |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        share = r.get("overhead_share_of_geo")
        print(f"| {r['config']} | {r['workers']} | {r['chunk_size']} | {r['startup_batch_s']:.1f} | "
              f"{r['wall_s']:.1f} | {r['cases_per_s_wall']:.2f} | "
              f"{r['cases_per_s_steady']:.2f} | {r['task_s_mean']:.3f} | {1000 * r['overhead_s_per_case']:.0f} | "
              f"{'-' if share is None else f'{100 * share:.1f} %'} | {r['same_placements_as_local-1']} |")
    if over:
        geo = base["placement_s_mean"] if base else args.geo_s
        print(f"\nThe executor's own cost per task ({args.sleep:g} s tasks that only sleep; the case shipped as for place, a "
              f"placement-sized result written by the driver); share of a geo placement ({geo:.3f} s, local-1 above):\n")
        print("| config | workers | chunk | ships the case | steady s / task | overhead / task, median (min - max) of "
              f"{args.repeat} (ms) | share of a geo placement |")
        print("|---|---|---|---|---|---|---|")
        for r in over:
            print(f"| {r['config']} | {r['workers']} | {r['chunk_size']} | {r['ship_inputs'] and r['config'].startswith('ray')} | "
                  f"{r['steady_s_per_task']:.3f} | {1000 * r['overhead_s_per_task']:.1f} ({1000 * r['overhead_s_min']:.1f} - "
                  f"{1000 * r['overhead_s_max']:.1f}) | {100 * r['overhead_s_per_task'] / geo:.1f} % |")
    print(f"\nThe driver alone, per case: packing (reading) a {driver['case_mb_mean']:.2f} MB case "
          f"{1000 * driver['pack_s_per_case']:.1f} ms, an atomic write of a {driver['result_bytes'] // 1000} kB placement "
          f"{1000 * driver['write_s_per_case']:.1f} ms")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps({"data": args.data, "split": args.split, "n": len(cases), "method": args.method,
                                           "cpus": os.cpu_count(), "load_average": load, "rows": rows, "overhead": over,
                                           "driver": driver},
                                          indent=2))


if __name__ == "__main__":
    main()
