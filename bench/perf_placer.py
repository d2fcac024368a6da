"""Latency and memory of `gopi-geo place` over many cases, measured with the real CLI.

Runs one `gopi-geo place` process on N cases of a split (one core: taskset + single-threaded BLAS /
torch), so start-up (imports, model loading) is paid once and excluded; the per-case figure is the
CLI's own `timing_s["with_load"]` (case loading + placement) from each placement.json. Prints the
median / p95 per case, the stage breakdown and the process's peak RSS.

    python bench/perf_placer.py --data data/f3d --split test --n 120 --method geo
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--n", type=int, default=120)
    ap.add_argument("--method", default="geo")
    ap.add_argument("--cores", default="0", help="taskset CPU list ('' = no pinning)")
    ap.add_argument("--mask", default=None, help="how M is read (gopi-geo place --mask; default: the placer's)")
    args = ap.parse_args(argv)

    from gopi_geo.io.cases import list_cases

    cases = [str(c) for c in list_cases(args.data, args.split)[: args.n]]
    out = Path(tempfile.mkdtemp(prefix="perf_placer_"))
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    exe = str(Path(sys.executable).with_name("gopi-geo"))
    cmd = ([] if not args.cores or not shutil.which("taskset") else ["taskset", "-c", args.cores])
    cmd += [exe, "place", *cases, "--method", args.method, "--out-dir", str(out)]
    cmd += ["--mask", args.mask] if args.mask else []
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, check=False, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode:
        print(proc.stderr[-2000:], file=sys.stderr)
    wall = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    recs = [r for r in (json.loads(p.read_text()) for p in sorted(out.glob("*.json"))) if "timing_s" in r]  # not summary.json
    shutil.rmtree(out, ignore_errors=True)
    if not recs:
        sys.exit("no placement was written")
    per = np.array([r["timing_s"]["with_load"] for r in recs])
    print(f"method {args.method}, mask {args.mask or 'default'}: {len(recs)} cases of {args.data}/{args.split}, one process, cores '{args.cores}'")
    print(f"per case (load + place): median {np.median(per) * 1000:.0f} ms, p95 {np.percentile(per, 95) * 1000:.0f} ms, "
          f"mean {per.mean() * 1000:.0f} ms; process wall {wall:.1f} s incl. start-up; peak RSS {peak_mb:.0f} MB")
    stages = sorted({k for r in recs for k in r["timing_s"]} - {"with_load", "total"})
    print("stage medians (ms): " + ", ".join(f"{k} {np.median([r['timing_s'].get(k, 0) for r in recs]) * 1000:.1f}"
                                            for k in stages))


if __name__ == "__main__":
    main()
