"""Dataset planning and writing: splits, case numbering, workers, resumability, manifest.

Case ``i`` of split ``s`` is view ``v`` of scene ``j`` where scenes of split ``s`` are numbered
0, 1, ... and scene j has ``views_per_scene(seed, s, j)`` in {1, 2, 3} views (the split's last scene
is cut to fit). Scene ids are per split, so scenes never straddle splits. A case's content depends
only on (seed, split, i) — not on the number of workers, on the order of work or on resuming.
A case folder is written to a temporary name and renamed when complete, so a folder that exists
is finished; re-running skips it.
"""
from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from . import __version__
from .generate import SPLITS, GeneratorConfig, generate_scene
from .truth import write_truth

BLOCK = 4096


def views_per_scene(seed: int, split: str, scene: int) -> int:
    """Number of views (1-3) of scene ``scene`` of ``split``."""
    b, r = divmod(scene, BLOCK)
    draws = np.random.default_rng(np.random.SeedSequence([seed, SPLITS.index(split), 777, b])).integers(1, 4, BLOCK)
    return int(draws[r])


def plan_split(seed: int, split: str, n: int) -> list[tuple[int, int, int]]:
    """[(scene, first case index, n_views)] covering cases 0..n-1 of ``split``."""
    out, i, j = [], 0, 0
    while i < n:
        b, r = divmod(j, BLOCK)
        if r == 0:
            draws = np.random.default_rng(np.random.SeedSequence([seed, SPLITS.index(split), 777, b])).integers(1, 4, BLOCK)
        k = min(int(draws[r]), n - i)
        out.append((j, i, k))
        i += k
        j += 1
    return out


def case_name(split: str, i: int) -> str:
    return f"{split}/{split}_{i:06d}"


def write_scene(out: str, seed: int, split: str, scene: int, first: int, n_views: int, cfg: GeneratorConfig) -> int:
    """Generate one scene and write its cases (skipping finished ones). Returns the number written."""
    from gopi_geo.io import save_case

    out = Path(out)
    names = [case_name(split, first + v) for v in range(n_views)]
    if all((out / nm).is_dir() for nm in names):
        return 0
    cases = generate_scene(seed, split, scene, n_views, cfg, truth=True)
    written = 0
    for nm, (case, ref, truth) in zip(names, cases):
        final = out / nm
        if final.is_dir():
            continue
        ref.extra["case"] = nm
        tmp = final.parent / f".tmp_{final.name}_{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        case.name = final.name
        save_case(case, tmp, ref)
        write_truth(tmp, truth["rgb"], truth["object_mask"])  # benchmark-only files (truth.py), never read by load_case
        os.replace(tmp, final)
        written += 1
    return written


def _scene_task(payload, shared=None) -> list:
    """The executor's task: one scene generated and written into a temporary folder of this worker,
    sent back as bytes [(case name, {relative path: bytes})] for the driver, the one writer."""
    import tempfile

    from gopi_geo.executor import read_dir

    seed, split, scene, first, n_views, cfg = payload
    with tempfile.TemporaryDirectory(prefix="gopi_scene_") as tmp:
        (Path(tmp) / split).mkdir()
        write_scene(tmp, seed, split, scene, first, n_views, cfg)
        return [(case_name(split, first + v), read_dir(Path(tmp) / case_name(split, first + v))) for v in range(n_views)]


def config_json(cfg: GeneratorConfig) -> dict:
    """The generator settings as the manifest stores them (JSON types: lists, nested dicts), threads aside."""
    return json.loads(json.dumps({k: v for k, v in asdict(cfg).items() if k != "nthreads"}))


def make_dataset(out, n_train: int, n_val: int, n_test: int, seed: int = 0, workers: int = 1,
                 cfg: GeneratorConfig = GeneratorConfig(), progress: bool = True, executor=None) -> dict:
    """Generate (or finish) a dataset under ``out``; returns the manifest (also written to out/manifest.json).
    Each scene is a task of the batch executor (``executor``: an ExecutorConfig; default: ``workers``
    local processes); this process writes each case folder (complete, then renamed) as it comes back."""
    from gopi_geo.config import ExecutorConfig
    from gopi_geo.executor import Task, execute, write_dir_atomic
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    counts = {"train": n_train, "val": n_val, "test": n_test}
    plans = {s: plan_split(seed, s, n) for s, n in counts.items()}
    manifest = {
        "generator": "gopi_geo.bench.generator", "generator_version": __version__, "seed": seed,
        "config": config_json(cfg),
        "splits": {s: [case_name(s, i) for i in range(n)] for s, n in counts.items()},
        "scenes": {s: [{"scene_id": f"{s}_{j:06d}", "cases": [case_name(s, i0 + v) for v in range(k)]} for j, i0, k in plans[s]]
                   for s in SPLITS},
        "note": "tune methods on val, never on test; views of one scene stay in one split",
    }
    mpath = out / "manifest.json"
    if mpath.exists():
        old = json.loads(mpath.read_text())
        # settings added since an old manifest was written read as their (behaviour-preserving) defaults
        old_cfg = {**config_json(GeneratorConfig()), **old.get("config", {})}
        if old.get("seed") != seed or old_cfg != manifest["config"] or old.get("generator_version") != __version__:
            from gopi_geo.errors import GopiInputError

            raise GopiInputError(str(mpath), "exists with a different seed, configuration or generator version; use another --out")
    mpath.write_text(json.dumps(manifest, indent=1))
    for s in SPLITS:
        (out / s).mkdir(exist_ok=True)
    jobs = [(str(out), seed, s, j, i0, k) for s in SPLITS for j, i0, k in plans[s]
            if not all((out / case_name(s, i0 + v)).is_dir() for v in range(k))]
    total = sum(counts.values())
    todo = sum(j[-1] for j in jobs)
    ecfg = executor if executor is not None else replace(ExecutorConfig(), workers=workers, memory_mb=None)
    wcfg = cfg if ecfg.backend == "local" and ecfg.workers <= 1 else replace(cfg, nthreads=1)
    tasks = [Task(f"{s}/{j}", (sd, s, j, i0, k, wcfg), units=k) for _, sd, s, j, i0, k in jobs]
    t0 = time.time()
    failed = {}
    for o in execute(_scene_task, tasks, ecfg, progress=progress, unit="case", initial=total - todo, total=total):
        if not o.ok:  # that scene's cases are not written (a re-run tries them again); the others go on
            failed[o.key] = o.error
            continue
        for nm, files in o.value:
            if not (out / nm).is_dir():
                write_dir_atomic(out / nm, files)
    manifest["last_run"] = {"cases_generated": todo - sum(t.units for t in tasks if t.key in failed),
                            "seconds": round(time.time() - t0, 2), "workers": ecfg.workers, "backend": ecfg.backend,
                            "failed_scenes": failed}
    mpath.write_text(json.dumps(manifest, indent=1))
    return manifest
