"""The executor's local backend (issue 20): isolation, the per-task memory bound, the time limit,
lost workers, seeds from a task's identity; and `gopi-geo place` keeping a case that blows the
memory bound as that case's record."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import gopi_geo
from gopi_geo.cli import main
from gopi_geo.cli import place as P
from gopi_geo.errors import GopiInputError
from gopi_geo.executor import ExecutorConfig, Task, execute, memory_bound, task_seed

EXAMPLE = Path(gopi_geo.__file__).parent / "data" / "example_case"
MB = 2**20


def work(payload, shared):
    """A test task: ("square", x) -> x * x + shared; ("alloc", mb) holds mb MB; ("die", code) ends
    its worker; ("sleep", s); ("raise", msg); ("pid", _) -> the worker's pid."""
    kind, x = payload
    if kind == "square":
        return x * x + (shared or 0)
    if kind == "alloc":
        block = bytearray(int(x * MB))  # zero-filled: every page touched
        return len(block) // MB
    if kind == "die":
        os._exit(x)
    if kind == "sleep":
        time.sleep(x)
        return x
    if kind == "raise":
        raise KeyError(x)
    return os.getpid()


def outcomes(tasks, **cfg):
    return {o.key: o for o in execute(work, tasks, ExecutorConfig(**cfg), shared=10, progress=False)}


def test_every_failure_is_its_task_s_outcome_on_worker_processes():
    tasks = [Task("a", ("square", 3)), Task("big", ("alloc", 400)), Task("b", ("square", 4)), Task("dead", ("die", 7)),
             Task("slow", ("sleep", 30)), Task("bug", ("raise", "boom")), Task("small", ("alloc", 20))]
    t0 = time.perf_counter()
    got = outcomes(tasks, workers=2, memory_mb=100, timeout_s=1.5)
    assert time.perf_counter() - t0 < 20
    assert sorted(got) == sorted(t.key for t in tasks)  # every task once
    assert (got["a"].status, got["a"].value, got["b"].value) == ("ok", 19, 26)  # the shared data reached them
    assert got["big"].status == "memory" and got["big"].error.startswith("MemoryError: over the per-task memory bound of 100 MB")
    assert (got["small"].status, got["small"].value) == ("ok", 20)  # under the bound, after the bound was met
    assert (got["dead"].status, got["dead"].error) == ("lost", "the worker process died (exit code 7)")
    assert (got["slow"].status, got["slow"].error) == ("timeout", "exceeded the 1.5 s time limit")
    assert (got["bug"].status, got["bug"].error, got["bug"].error_type) == ("error", "KeyError: 'boom'", "KeyError")


def test_in_this_process_the_bound_and_the_limit_hold_and_are_lifted():
    got = outcomes([Task("big", ("alloc", 400)), Task("slow", ("sleep", 5)), Task("me", ("pid", 0))],
                   workers=1, memory_mb=100, timeout_s=0.3)
    assert got["big"].status == "memory" and got["slow"].status == "timeout" and got["me"].value == os.getpid()
    big = bytearray(300 * MB)  # the limit is gone after the task
    assert len(big) == 300 * MB
    with memory_bound(50), pytest.raises(MemoryError):
        bytearray(200 * MB)


def test_stop_starts_no_new_task_and_keys_must_be_unique():
    tasks = [Task(str(i), ("square", i)) for i in range(6)]
    seen = []
    for o in execute(work, tasks, ExecutorConfig(workers=1), stop=lambda: len(seen) >= 2, progress=False):
        seen.append(o.key)
    assert seen == ["0", "1"]
    with pytest.raises(GopiInputError, match="same key"):
        list(execute(work, [Task("x", ("square", 1)), Task("x", ("square", 2))], progress=False))
    with pytest.raises(GopiInputError, match="unknown backend"):
        list(execute(work, tasks, ExecutorConfig(backend="spark"), progress=False))


def test_a_task_s_seed_comes_from_its_identity():
    assert task_seed(0, "test/test_000001") == task_seed(0, "test/test_000001")
    seeds = {task_seed(b, k) for b in (0, 1) for k in ("a", "b", "c")}
    assert len(seeds) == 6 and all(0 <= s < 2**63 for s in seeds)
    # a fixed value: the derivation never changes silently (blake2b of "0:a", 8 bytes little-endian, >> 1)
    import hashlib

    assert task_seed(0, "a") == int.from_bytes(hashlib.blake2b(b"0:a", digest_size=8).digest(), "little") >> 1


def test_a_case_past_the_memory_bound_is_its_record_and_the_batch_completes(tmp_path, monkeypatch):
    import shutil

    for n in ("big", "ok"):
        shutil.copytree(EXAMPLE, tmp_path / n)
    real = P._compute

    def hungry(job, shared=None):
        if Path(job[0]).name == "big":
            bytearray(int(P.RESOURCE_BUDGET.max_rss_mb * 2 * MB))  # twice the per-case budget
        return real(job, shared)

    monkeypatch.setattr(P, "_compute", hungry)
    res = CliRunner().invoke(main, ["place", str(tmp_path / "big"), str(tmp_path / "ok"), "--method", "trivial",
                                    "--out-dir", str(tmp_path / "out")])
    assert res.exit_code == 1, res.output
    rec = json.loads((tmp_path / "out" / "big.error.json").read_text())
    assert rec["status"] == "crashed"
    assert rec["error"].startswith(f"{tmp_path / 'big'}: MemoryError: over the per-task memory bound of 1500 MB")
    assert (tmp_path / "out" / "ok.json").is_file()
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["counts"]["placed"] == 1 and s["counts"]["crashed"] == 1


def test_ray_missing_is_an_error_naming_the_extra(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed: `import ray` raises ImportError
    r = CliRunner()
    for args in (["place", str(EXAMPLE), "--out-dir", str(tmp_path / "o")],
                 ["bench", "compare", "--data", str(tmp_path), "--out", str(tmp_path / "r")],
                 ["bench", "make", "--out", str(tmp_path / "d"), "--n-train", "1", "--n-val", "0", "--n-test", "0"]):
        res = r.invoke(main, args + ["--backend", "ray"])
        assert res.exit_code == 2 and res.output.strip() == "error: --backend: ray is not installed: pip install 'gopi-geo[ray]'"
    res = r.invoke(main, ["place", str(EXAMPLE), "--out-dir", str(tmp_path / "o"), "--ray-address", "auto"])
    assert res.exit_code == 2 and res.output.strip() == "error: --ray-address: is for --backend ray"
    assert not (tmp_path / "o").exists() and not (tmp_path / "d").exists()
