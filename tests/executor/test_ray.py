"""The executor on a real local Ray (issue 20): the same 20 cases placed with the local and the Ray
backend give identical placement files (timing aside); a task that kills its own worker once is
retried and every case lands exactly once; an emulated two-node cluster gets tasks on both nodes.
Each test starts and stops its own small Ray instance (1-2 CPUs, no dashboard)."""
from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from gopi_geo.cli import main
from gopi_geo.cli import place as P
from gopi_geo.executor import ExecutorConfig, Task, execute

ray = pytest.importorskip("ray")  # the dev extra installs it; CI has it
TINY = Path(__file__).parents[1] / "data" / "tiny"
RAY_OPTS = dict(include_dashboard=False, log_to_driver=False, object_store_memory=80 * 2**20)
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Ray's workers do not import the tests


@pytest.fixture(scope="module")
def twenty(tmp_path_factory):
    """20 case folders c00_NAME .. c19_NAME: the 12 of the tiny split, then 8 of them again."""
    root = tmp_path_factory.mktemp("twenty")
    cases = sorted(p for s in ("train", "val", "test") for p in (TINY / s).iterdir() if p.is_dir())
    assert len(cases) == 12
    for i in range(20):
        shutil.copytree(cases[i % 12], root / f"c{i:02d}_{cases[i % 12].name}")
    out = sorted(root.iterdir())
    assert len(out) == 20
    return out


def _placements(d: Path) -> dict:
    res = {}
    for p in sorted(d.glob("*.json")):
        if p.name != "summary.json":
            j = json.loads(p.read_text())
            j.pop("timing_s")
            res[p.name] = j
    return res


def test_local_and_ray_place_the_same_20_cases_identically(tmp_path, twenty):
    assert not ray.is_initialized()
    r = CliRunner()
    res = r.invoke(main, ["place", *map(str, twenty), "--method", "geo", "--out-dir", str(tmp_path / "local"), "--workers", "2"])
    assert res.exit_code == 0, res.output
    res = r.invoke(main, ["place", *map(str, twenty), "--method", "geo", "--out-dir", str(tmp_path / "ray"), "--workers", "2",
                          "--backend", "ray"])  # starts a local Ray instance, ships the cases through it, stops it
    assert res.exit_code == 0, res.output
    assert not ray.is_initialized()
    a, b = _placements(tmp_path / "local"), _placements(tmp_path / "ray")
    assert len(a) == 20 and a == b
    s = json.loads((tmp_path / "ray" / "summary.json").read_text())
    assert s["counts"]["placed"] + s["counts"]["infeasible"] == 20


def place_killing_once(job, shared):
    """The place task, but the first attempt at case c01_* kills its own worker process."""
    marker = Path(job[6]).with_suffix(".attempted")
    if Path(P.origin_of(job[0])).name.startswith("c01_") and not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(1)
    return P._place_task(job, shared)


@pytest.fixture()
def local_ray():
    ray.init(num_cpus=2, **RAY_OPTS)
    yield
    ray.shutdown()


def test_a_task_that_kills_its_worker_is_retried_and_every_case_lands_once(tmp_path, twenty, local_ray):
    cases = twenty[:8]  # c00 .. c07: one killer; chunk size 4 becomes 2 for 8 tasks on 2 CPUs (its neighbour is re-run too)
    jobs = [(c, "trivial", None, 0, None, "auto", tmp_path / f"{c.name}.json", False, False) for c in cases]
    landed = []
    P.run_batch(jobs, ExecutorConfig(backend="ray", workers=2, chunk_size=4), fn=place_killing_once,
                on_result=lambda i, rec: landed.append((i, rec["status"])), progress=False)
    killers = list(tmp_path.glob("*.attempted"))
    assert [k.stem for k in killers] == [cases[1].name]  # the worker was killed once ...
    assert sorted(i for i, _ in landed) == list(range(8))  # ... and every case landed exactly once
    assert {s for _, s in landed} <= {"placed", "infeasible"}
    for c in cases:
        assert json.loads((tmp_path / f"{c.name}.json").read_text())["method"] == "trivial"


def where(payload, shared):
    time.sleep(payload)
    return ray.get_runtime_context().get_node_id()


def test_an_emulated_two_node_cluster_gets_tasks_on_both_nodes():
    from ray.cluster_utils import Cluster

    node = dict(num_cpus=1, object_store_memory=80 * 2**20)
    cluster = Cluster(initialize_head=True, head_node_args=dict(node, include_dashboard=False))
    try:
        cluster.add_node(**node)
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, log_to_driver=False)
        cfg = ExecutorConfig(backend="ray", ray_address=cluster.address, chunk_size=1)
        outs = list(execute(where, [Task(str(i), 0.3) for i in range(8)], cfg, progress=False))
        assert sorted(o.key for o in outs) == [str(i) for i in range(8)] and all(o.ok for o in outs)
        nodes = {o.value for o in outs}
        assert len(nodes) == 2 and nodes == {o.node for o in outs}
        assert nodes == {n["NodeID"] for n in ray.nodes() if n["Alive"]}
    finally:
        ray.shutdown()
        cluster.shutdown()


def bounded(payload, shared):
    kind, x = payload
    if kind == "sleep":
        time.sleep(x)
    elif kind == "alloc":
        return len(bytearray(int(x * 2**20)))
    elif kind == "resources":
        return ray.get_runtime_context().get_assigned_resources()
    return ray.get_runtime_context().get_node_id()


def test_ray_tasks_keep_the_time_limit_and_the_memory_bound_and_declare_their_needs(local_ray):
    cfg = ExecutorConfig(backend="ray", workers=2, timeout_s=1.0, memory_mb=100, chunk_size=1)
    tasks = [Task("slow", ("sleep", 20)), Task("big", ("alloc", 400)), Task("small", ("alloc", 20)), Task("ok", ("id", 0)),
             Task("needs", ("resources", 0))]
    t0 = time.perf_counter()
    got = {o.key: o for o in execute(bounded, tasks, cfg, progress=False)}
    assert time.perf_counter() - t0 < 15
    assert (got["slow"].status, got["slow"].error) == ("timeout", "exceeded the 1 s time limit")
    assert got["big"].status == "memory" and got["big"].error.startswith("MemoryError: over the per-task memory bound of 100 MB")
    assert (got["small"].status, got["small"].value) == ("ok", 20 * 2**20)
    assert got["ok"].ok and got["ok"].value == got["ok"].node
    assert got["needs"].value == {"CPU": 1.0, "memory": 100.0 * 2**20}  # what each task declared to Ray


def test_bench_make_and_compare_on_ray_give_what_the_local_backend_gives(tmp_path, local_ray):
    r = CliRunner()
    make = ["bench", "make", "--n-train", "0", "--n-val", "0", "--n-test", "4", "--resolution", "160x120",
            "--object-resolution", "32", "--workers", "2"]
    assert r.invoke(main, make + ["--out", str(tmp_path / "dl")]).exit_code == 0
    res = r.invoke(main, make + ["--out", str(tmp_path / "dr"), "--backend", "ray"])
    assert res.exit_code == 0, res.output
    files = sorted(p.relative_to(tmp_path / "dl") for p in (tmp_path / "dl").rglob("*") if p.is_file())
    assert len(files) > 20 and files == sorted(p.relative_to(tmp_path / "dr") for p in (tmp_path / "dr").rglob("*") if p.is_file())
    for f in files:
        if f.name != "manifest.json":  # its last_run says how it was made
            assert (tmp_path / "dl" / f).read_bytes() == (tmp_path / "dr" / f).read_bytes(), f
    cmp = ["bench", "compare", "--data", str(tmp_path / "dl"), "--methods", "gt,trivial", "--no-plots", "--workers", "2"]
    assert r.invoke(main, cmp + ["--out", str(tmp_path / "rl")]).exit_code == 0
    res = r.invoke(main, cmp + ["--out", str(tmp_path / "rr"), "--backend", "ray", "--chunk-size", "2"])
    assert res.exit_code == 0, res.output
    keep = ("method", "case", "status", "measured", "category", "room_type")
    a, b = (json.loads((tmp_path / d / "results.json").read_text())["records"] for d in ("rl", "rr"))
    assert len(a) == 8 and [{k: x.get(k) for k in keep} for x in a] == [{k: x.get(k) for k in keep} for x in b]
    for p in (tmp_path / "rl" / "placements").rglob("*.json"):
        q = tmp_path / "rr" / p.relative_to(tmp_path / "rl")
        assert {**json.loads(p.read_text()), "timing_s": 0} == {**json.loads(q.read_text()), "timing_s": 0}
    # --resume on Ray: the saved placements travel with their tasks; only the missing one is placed again
    gone = sorted((tmp_path / "rr" / "placements" / "trivial").iterdir())[1]
    gone.unlink()
    res = r.invoke(main, cmp + ["--out", str(tmp_path / "rr"), "--backend", "ray", "--chunk-size", "2", "--resume"])
    assert res.exit_code == 0, res.output
    c = json.loads((tmp_path / "rr" / "results.json").read_text())["records"]
    assert [f"{x['method']}/{x['case']}" for x in c if not x.get("resumed")] == [f"trivial/{gone.stem}"]
    assert [{k: x.get(k) for k in keep} for x in a] == [{k: x.get(k) for k in keep} for x in c]


def test_gopi_input_caches_on_ray_equal_the_local_ones(tmp_path, local_ray):
    import numpy as np

    from gopi_geo.scorer.gopi.config import InputConfig
    from gopi_geo.scorer.gopi.inputs import build_cache

    cfg = InputConfig(cache_scene=256, cache_frustum=128, cache_furniture=128, n_scene=96, n_frustum=32,
                      n_furniture=64, depth_stride=4)
    cases = sorted((TINY / "train").iterdir())[:3]
    loc = build_cache(cases, tmp_path / "l.npz", cfg, progress=False)
    ray_cache = build_cache(cases, tmp_path / "r.npz", cfg, progress=False,
                            executor=ExecutorConfig(backend="ray", workers=2, chunk_size=1, memory_mb=None))
    assert loc.cases == ray_cache.cases and sorted(loc.arrays) == sorted(ray_cache.arrays)
    for k in loc.arrays:
        np.testing.assert_array_equal(loc.arrays[k], ray_cache.arrays[k])
