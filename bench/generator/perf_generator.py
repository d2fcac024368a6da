"""Measure the generator: cases per second, size on disk, histograms, open/closed ratio, tries.

    .venv/bin/python -m gopi_geo.bench.generator.perf_generator --n 300 --workers 2 --resolution 640x480
    .venv/bin/python -m gopi_geo.bench.generator.perf_generator --preset hard --n 60 --workers 1
Writes to runs/perf_generator_<res>/ (git-ignored) and prints the figures as Markdown.
"""
from __future__ import annotations

import argparse
import os
import resource
import collections
import json
import shutil
import time
from pathlib import Path

from .dataset import make_dataset
from .presets import PRESETS, preset_config


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--resolution", default="640x480")
    ap.add_argument("--object-resolution", type=int, default=256)
    ap.add_argument("--noise", action="store_true")
    ap.add_argument("--preset", default="f3d-v1", choices=sorted(PRESETS))
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    w, h = (int(x) for x in a.resolution.split("x"))
    out = Path(a.out or f"runs/perf_generator_{a.resolution}")
    if out.exists():
        shutil.rmtree(out)
    cfg = preset_config(a.preset, width=w, height=h, object_resolution=a.object_resolution, noise=a.noise)
    load0 = os.getloadavg()[0]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.time()
    make_dataset(out, a.n, 0, 0, seed=123, workers=a.workers, cfg=cfg, progress=False)
    dt = time.time() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
    cpu = sum(b.ru_utime + b.ru_stime - (c.ru_utime + c.ru_stime) for b, c in zip(r1, r0))
    refs = [json.loads(p.read_text()) for p in sorted(out.glob("train/*/reference.json"))]
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    cats = collections.Counter(r["category"] for r in refs)
    rooms = collections.Counter(r["room_type"] for r in refs)
    n_open = sum(r["open_mask"] for r in refs)
    tries = [r["camera_tries"] for r in refs]
    print(f"## {a.preset}: {len(refs)} cases at {a.resolution} (objects {a.object_resolution}px), {a.workers} workers, noise={a.noise}")
    print(f"- wall time {dt:.1f} s (including worker start-up) = {len(refs) / dt:.2f} cases/s; "
          f"18,203 cases would take {18203 / (len(refs) / dt) / 3600:.2f} h")
    print(f"- CPU time {cpu / len(refs):.3f} s per case (all processes) -> {a.workers / (cpu / len(refs)):.2f} cases/s on "
          f"{a.workers} otherwise idle cores; load average before the run {load0:.2f}, after {os.getloadavg()[0]:.2f}")
    print(f"- size on disk {size / 1e6:.1f} MB = {size / len(refs) / 1e3:.0f} kB/case; 18,203 cases = {size / len(refs) * 18203 / 1e9:.1f} GB")
    print(f"- open masks {n_open}/{len(refs)} = {n_open / len(refs):.1%}")
    print(f"- camera tries per accepted sample: mean {sum(tries) / len(tries):.2f}, max {max(tries)}")
    print("- categories: " + ", ".join(f"{k} {v}" for k, v in cats.most_common()))
    print("- room types: " + ", ".join(f"{k} {v}" for k, v in rooms.most_common()))
    print(json.dumps({"cats": cats, "rooms": rooms}))


if __name__ == "__main__":
    main()
