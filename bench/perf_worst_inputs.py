"""The worst inputs of issue 19, each placed by the real CLI in its own process: outcome, peak RSS, time.

Builds every input from a copy of the bundled example case (gopi_geo/data/example_case is never
modified) in a temporary folder, runs ``gopi-geo place CASE --out FILE`` per input in a subprocess
(one thread for BLAS / torch), watches its resident memory (killed above ``--kill-mb``) and
prints one row per input: the exit status, the first line of stderr or the placement's feasibility
and warnings, peak RSS (MB, from wait4) and wall time (s). The budget (config.RESOURCE_BUDGET) is
checked on every row.

    python bench/perf_worst_inputs.py [--method geo] [--only noise,max65] [--keep DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "gopi_geo" / "data" / "example_case"


# ----------------------------------------------------------------------------- the inputs
def _cam(case: Path) -> dict:
    return json.loads((case / "scene" / "camera.json").read_text())


def _set_cam(case: Path, cam: dict) -> None:
    (case / "scene" / "camera.json").write_text(json.dumps(cam))


def _depth_mm(case: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(case / "scene" / "depth.png"), dtype=np.uint16)


def _write_png16(a: np.ndarray, path: Path) -> None:
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(a, dtype=np.uint16)).save(path)


def _replace_depth_npy(case: Path, metres: np.ndarray) -> None:
    (case / "scene" / "depth.png").unlink()
    np.save(case / "scene" / "depth.npy", np.asarray(metres, np.float32))


def _rotate_camera(case: Path, R_cam: np.ndarray) -> None:
    """Rotate the camera about its own centre: T_world_from_camera <- T @ [[R_cam, 0], [0, 1]]."""
    cam = _cam(case)
    T = np.asarray(cam["T_world_from_camera"], float)
    T[:3, :3] = T[:3, :3] @ R_cam
    cam["T_world_from_camera"] = T.tolist()
    _set_cam(case, cam)


def _furniture_points(case: Path, scale: float = 1.0, n: int | None = None) -> None:
    """Replace the furniture's views and mesh by points.ply of its mesh vertices scaled by ``scale``
    (the first ``n`` points when given)."""
    import trimesh

    from gopi_geo.io.meshio import write_points

    f = case / "furniture"
    mesh = trimesh.load(f / "mesh.ply", force="mesh")
    pts = np.asarray(mesh.vertices, float) * scale
    if n is not None:
        pts = pts[:n]
    shutil.rmtree(f / "views")
    (f / "mesh.ply").unlink()
    write_points(pts, np.full((len(pts), 3), 160, np.uint8), f / "points.ply")


def _resize_1080(case: Path) -> None:
    """The example case at 1920x1080 (nearest-neighbour crop-and-scale, K scaled alike)."""
    from PIL import Image

    s = case / "scene"
    cam = _cam(case)
    W0, H0 = cam["width"], cam["height"]
    f = 1920 / W0  # 3.0: 640x480 -> 1920x1440, then the middle 1080 rows
    top = (int(H0 * f) - 1080) // 2
    for name in ("rgb.png", "mask.png", "depth.png"):
        im = Image.open(s / name)
        im = im.resize((1920, int(H0 * f)), Image.NEAREST).crop((0, top, 1920, top + 1080))
        im.save(s / name)
    K = np.asarray(cam["K"], float)
    K[0, 0] *= f
    K[1, 1] *= f
    K[0, 2] = (K[0, 2] + 0.5) * f - 0.5
    K[1, 2] = (K[1, 2] + 0.5) * f - 0.5 - top
    cam.update(width=1920, height=1080, K=K.tolist())
    _set_cam(case, cam)


def _noise(case: Path) -> None:
    rng = np.random.default_rng(0)
    d = _depth_mm(case)
    _write_png16(rng.integers(1, 65536, d.shape), case / "scene" / "depth.png")


def _mask_all_but_one(case: Path) -> None:
    from PIL import Image

    m = np.full(_depth_mm(case).shape, 255, np.uint8)
    m[10, 10] = 0
    Image.fromarray(m).save(case / "scene" / "mask.png")


def _one_valid_pixel(case: Path) -> None:
    d = _depth_mm(case)
    out = np.zeros_like(d)
    out[5, 5] = 2500
    _write_png16(out, case / "scene" / "depth.png")


def _roll(deg: float):
    a = np.radians(deg)
    R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])  # about optical z
    return lambda case: _rotate_camera(case, R)


def _set_K(i: int, j: int, value: float):
    def f(case: Path) -> None:
        cam = _cam(case)
        cam["K"][i][j] = value
        _set_cam(case, cam)
    return f


def _view_depth_x30(case: Path) -> None:
    from PIL import Image

    p = case / "furniture" / "views" / "01_depth.png"
    d = np.asarray(Image.open(p), dtype=np.uint16).astype(np.int64) * 30
    _write_png16(np.clip(d, 0, 65535), p)


def _both_depths(case: Path) -> None:
    np.save(case / "scene" / "depth.npy", _depth_mm(case).astype(np.float32) / 1000.0)


def _noise_in_range(case: Path) -> None:
    """Uniform noise over the indoor range (0.1-15 m): passes every depth check, the worst cloud."""
    rng = np.random.default_rng(1)
    _write_png16(rng.integers(100, 15001, _depth_mm(case).shape), case / "scene" / "depth.png")


def _far_share(share: float):
    def f(case: Path) -> None:
        d = _depth_mm(case).copy()
        far = np.random.default_rng(2).random(d.shape) < share
        d[far] = 65535
        _write_png16(d, case / "scene" / "depth.png")
    return f


def _wide_fov(case: Path) -> None:
    """A 150 degree field of view with noise over the indoor range: points up to 56 m to the side."""
    cam = _cam(case)
    f = cam["width"] / 2 / np.tan(np.radians(75.0))
    cam["K"][0][0] = cam["K"][1][1] = f
    _set_cam(case, cam)
    _noise_in_range(case)


def _floor_cut(case: Path) -> None:
    """The floor out of view: every pixel up to 0.3 m above the lowest 2 % of the scene made invalid."""
    cam = _cam(case)
    K, T = np.array(cam["K"]), np.array(cam["T_world_from_camera"])
    d = _depth_mm(case).astype(np.float64) / 1000.0
    v, u = np.mgrid[0:d.shape[0], 0:d.shape[1]]
    ray = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(d)], -1)
    z = (ray * d[..., None]) @ T[2, :3] + T[2, 3]
    cut = z < np.percentile(z[d > 0], 2) + 0.3
    _write_png16(np.where(cut, 0, _depth_mm(case)), case / "scene" / "depth.png")


INPUTS = {
    "example (valid)": lambda case: None,
    "example 1920x1080 (valid)": _resize_1080,
    "uniform-noise depth": _noise,
    "uniform-noise depth 1920x1080": lambda case: (_resize_1080(case), _noise(case)),
    "noise 0.1-15 m (passes validation)": _noise_in_range,
    "noise 0.1-15 m 1920x1080": lambda case: (_resize_1080(case), _noise_in_range(case)),
    "noise 0.1-15 m, 150 deg FOV, 1920x1080": lambda case: (_resize_1080(case), _wide_fov(case)),
    "45 % of pixels at 65.535 m": _far_share(0.45),
    "all 65.535 m depth": lambda case: _write_png16(np.full(_depth_mm(case).shape, 65535), case / "scene" / "depth.png"),
    "all 65.535 m 1920x1080": lambda case: (_resize_1080(case), _write_png16(
        np.full((1080, 1920), 65535), case / "scene" / "depth.png")),
    "mm saved as float32 m (.npy)": lambda case: _replace_depth_npy(case, _depth_mm(case).astype(np.float32)),
    "constant 1 km (.npy)": lambda case: _replace_depth_npy(case, np.full(_depth_mm(case).shape, 1000.0)),
    "fy = 1e-9": _set_K(1, 1, 1e-9),
    "fx = fy = 1e6": lambda case: (_set_K(0, 0, 1e6)(case), _set_K(1, 1, 1e6)(case)),
    "principal point 50,000 px off": _set_K(0, 2, 50000.0),
    "mask all but one pixel": _mask_all_but_one,
    "one valid depth pixel": _one_valid_pixel,
    "camera rolled 90 deg": _roll(90.0),
    "camera upside down": _roll(180.0),
    "floor not in view": _floor_cut,
    "100 m chair": lambda case: _furniture_points(case, 100.0 / 0.9),
    "1 mm chair": lambda case: _furniture_points(case, 0.001 / 0.9),
    "single-point furniture": lambda case: _furniture_points(case, 1.0, 1),
    "one view's depth x30": _view_depth_x30,
    "depth.png and depth.npy": _both_depths,
    "category 'spaceship'": lambda case: (case / "furniture" / "meta.json").write_text(
        json.dumps({"category": "spaceship", "support": "floor"})),
}


def build(name: str, root: Path) -> Path:
    case = root / f"case_{list(INPUTS).index(name):02d}"
    shutil.copytree(EXAMPLE, case)
    (case / "reference.json").unlink(missing_ok=True)
    INPUTS[name](case)
    return case


# ----------------------------------------------------------------------------- running
def run_one(case: Path, out: Path, method: str, timeout: float, kill_mb: float) -> dict:
    """Place ``case`` in a child process; returns rc, stderr's first line, peak RSS (MB) and seconds."""
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    cli = Path(sys.executable).with_name("gopi-geo")
    cmd = [str(cli), "place", str(case), "--out", str(out), "--method", method]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    killed = ""
    status_path = Path(f"/proc/{p.pid}/status")
    while True:  # watch the resident memory (the machine is shared: never let one input run away)
        pid, status, ru = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        try:
            rss_kb = next(int(line.split()[1]) for line in status_path.read_text().splitlines() if line.startswith("VmRSS"))
        except (OSError, StopIteration, ValueError):
            rss_kb = 0
        if not killed and rss_kb > kill_mb * 1024:
            killed = f"killed above {kill_mb:.0f} MB"
        elif not killed and time.perf_counter() - t0 > timeout:
            killed = f"killed after {timeout:.0f} s"
        if killed:
            p.kill()
        time.sleep(0.05)
    p.returncode = os.waitstatus_to_exitcode(status)
    dt = time.perf_counter() - t0
    stdout, stderr = p.stdout.read(), p.stderr.read()
    lines = [ln for ln in stderr.splitlines() if ln.strip() and "it/s" not in ln]
    if killed:
        outcome = killed
    elif p.returncode == 0 and out.is_file():
        d = json.loads(out.read_text())
        outcome = ("feasible" if d["feasible"] else "NOT feasible") + "".join(f"; {w}" for w in d.get("warnings", []))
    else:
        errs = [ln for ln in lines if ln.startswith("error:")]
        outcome = errs[0] if errs else (lines[-1] if lines else stdout.strip()[-200:])
    return {"rc": p.returncode, "outcome": outcome, "peak_mb": ru.ru_maxrss / 1024.0, "seconds": dt}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="geo")
    ap.add_argument("--only", default="", help="comma-separated substrings of input names")
    ap.add_argument("--timeout", type=float, default=60.0, help="s, a child running longer is killed")
    ap.add_argument("--kill-mb", type=float, default=4000.0, help="MB of RSS above which a child is killed")
    ap.add_argument("--keep", default=None, help="build the inputs in this folder and keep them")
    args = ap.parse_args(argv)
    from gopi_geo.config import RESOURCE_BUDGET

    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="worst_inputs_"))
    root.mkdir(parents=True, exist_ok=True)
    names = [n for n in INPUTS if not args.only or any(s in n for s in args.only.split(","))]
    print(f"method {args.method}; budget {RESOURCE_BUDGET.max_rss_mb:.0f} MB, {RESOURCE_BUDGET.max_seconds:.0f} s "
          "per case (start-up included)")
    print(f"| input | rc | outcome | peak MB | s |\n|---|---|---|---|---|")
    over = 0
    try:
        for name in names:
            case = build(name, root)
            r = run_one(case, root / f"{case.name}.json", args.method, args.timeout, args.kill_mb)
            bad = r["peak_mb"] > RESOURCE_BUDGET.max_rss_mb or r["seconds"] > RESOURCE_BUDGET.max_seconds
            over += bad
            print(f"| {name} | {r['rc']} | {r['outcome'][:160]} | {r['peak_mb']:.0f} | {r['seconds']:.1f}"
                  f"{' OVER BUDGET' if bad else ''} |", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)
    print(f"{over} of {len(names)} over budget")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
