"""Timings of the image stage (median of repeats after one warm-up), printed, never asserted.

Run on ONE core:
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 .venv/bin/python bench/perf_render.py

Cases (640x480): the bundled example case (a chair with a mesh of 176 faces and 7,690 points) and the
first cases of a benchmark split with the image truth (points only, 4k-45k points; ``--data``). Per
case: the projection by points (depth-sized splats) and by mesh (rasterized) at the reference pose,
the fill of M, the whole composite. Target: the projection at 640x480 well under 50 ms on one core. Figures are CPU time (the process
is single-threaded), so a loaded machine does not inflate them.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_k, "1")


def _median_ms(fn, repeats: int) -> float:
    """Median milliseconds of ``fn()``: CPU time of this (single-threaded) process, which on a shared
    machine is what the wall time would be on an idle core (the wall time is printed at the end)."""
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    return 1000.0 * float(np.median(ts))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="data/hard_val/val", help="folder of cases (default: data/hard_val/val)")
    ap.add_argument("--n", type=int, default=5, help="benchmark cases to time")
    ap.add_argument("--repeats", type=int, default=9)
    a = ap.parse_args(argv)

    from gopi_geo.generate.composite import composite
    from gopi_geo.generate.fill import harmonic_fill
    from gopi_geo.geometry.render import RenderConfig, render_furniture
    from gopi_geo.io import load_case, load_reference

    root = Path(__file__).resolve().parents[1]
    cases = [root / "gopi_geo/data/example_case"]
    d = Path(a.data)
    if d.is_dir():
        cases += sorted(p for p in d.iterdir() if (p / "reference.json").is_file())[: a.n]
    pts_only = RenderConfig(use_mesh=False)
    print(f"{'case':<24} {'points':>7} {'faces':>6} {'visible px':>10} {'splats ms':>9} {'mesh ms':>8} {'fill ms':>8} {'composite ms':>12}")
    rows = []
    w0 = time.perf_counter()
    c0 = time.process_time()
    for c in cases:
        case, ref = load_case(c), load_reference(c)
        s, f = case.scene, case.furniture
        splat = _median_ms(lambda: render_furniture(s.camera, f, ref.pose, s.depth, s.mask, config=pts_only), a.repeats)
        mesh = _median_ms(lambda: render_furniture(s.camera, f, ref.pose, s.depth, s.mask), a.repeats) if f.mesh is not None else None
        fill = _median_ms(lambda: harmonic_fill(s.rgb, s.mask), a.repeats)
        comp = _median_ms(lambda: composite(s, ref.pose, f), a.repeats)
        vis = int(render_furniture(s.camera, f, ref.pose, s.depth, s.mask).mask.sum())
        nf = len(f.mesh.faces) if f.mesh is not None else 0
        rows.append(splat)
        print(f"{c.name:<24} {len(f.points):>7} {nf:>6} {vis:>10} {splat:>9.1f} {'—' if mesh is None else f'{mesh:.1f}':>8} "
              f"{fill:>8.1f} {comp:>12.1f}")
    print(f"projection by splats: median {np.median(rows):.1f} ms, max {np.max(rows):.1f} ms over {len(rows)} cases "
          f"({s.camera.width}x{s.camera.height}, one core; CPU time)")
    w, cpu = time.perf_counter() - w0, time.process_time() - c0
    print(f"this run: {cpu:.1f} s CPU in {w:.1f} s wall ({100 * cpu / w:.0f} % of a core: the machine's load)")


if __name__ == "__main__":
    main()
