"""Batches that survive (issue 19): `gopi-geo place` on several cases isolates each case, writes a
summary, exits 0 / 1 / 2 / 130, resumes, never collides or tears outputs, removes stale ones."""
from __future__ import annotations

import json
import os
import shutil
import signal
from pathlib import Path

import pytest
from click.testing import CliRunner

import gopi_geo
from gopi_geo.cli import main
from gopi_geo.cli import place as P
from gopi_geo.config import ExecutorConfig

EXAMPLE = Path(gopi_geo.__file__).parent / "data" / "example_case"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture()
def cases(tmp_path):
    """Three cases: good ones tmp/a/case and tmp/b/case (same folder name), a bad one tmp/bad."""
    out = []
    for rel in ("a/case", "b/case", "bad"):
        shutil.copytree(EXAMPLE, tmp_path / rel)
        out.append(tmp_path / rel)
    (tmp_path / "bad" / "scene" / "camera.json").write_text("{")
    return out


def test_one_bad_case_and_colliding_names(tmp_path, cases):
    res = run("place", *cases, "--method", "trivial", "--out-dir", tmp_path / "out")
    assert res.exit_code == 1, res.output  # some failed
    o = tmp_path / "out"
    assert (o / "a" / "case.json").is_file() and (o / "b" / "case.json").is_file()  # no collision
    assert not (o / "bad.json").exists() and json.loads((o / "bad.error.json").read_text())["status"] == "bad input"
    s = json.loads((o / "summary.json").read_text())
    assert s["counts"] == {"placed": 2, "infeasible": 0, "skipped": 0, "bad input": 1, "crashed": 0, "not run": 0}
    assert s["cases"]["bad input"] == [str(cases[2])]
    assert "summary: 2 placed, 0 infeasible, 0 skipped (complete), 1 bad input, 0 crashed, 0 not run, of 3" in res.output
    assert P.output_names([tmp_path / "x" / "c1", tmp_path / "y" / "c2"]) == ["c1", "c2"]
    assert P.output_names([Path(".")])[0] == Path.cwd().name  # a case path "." is named by its folder
    res = run("place", cases[2], "--method", "trivial", "--out-dir", tmp_path / "out2")
    assert res.exit_code == 2 and res.output.count("error:") == 1  # none placed


def test_resume_skips_complete_outputs_and_redoes_torn_ones(tmp_path, cases):
    o = tmp_path / "out"
    assert run("place", cases[0], tmp_path / "c2", "--method", "trivial", "--out-dir", o).exit_code == 1
    shutil.copytree(EXAMPLE, tmp_path / "c2")
    res = run("place", cases[0], tmp_path / "c2", "--method", "trivial", "--out-dir", o, "--resume")
    assert res.exit_code == 0 and "1 placed, 0 infeasible, 1 skipped (complete)" in res.output
    assert not (o / "c2.error.json").exists()  # the failure's record went with the success
    (o / "case.json").write_text('{"pose": {"t": [0, 0')  # torn by an older, non-atomic writer
    res = run("place", cases[0], tmp_path / "c2", "--method", "trivial", "--out-dir", o, "--resume")
    assert "1 placed, 0 infeasible, 1 skipped (complete)" in res.output
    assert json.loads((o / "case.json").read_text())["method"] == "trivial"
    assert not P.is_complete(o / "case.json", "geo", False, False)  # another method's output is not complete


def test_a_failing_rerun_removes_the_stale_placement(tmp_path):
    case = tmp_path / "case"
    shutil.copytree(EXAMPLE, case)
    out = tmp_path / "p.json"
    assert run("place", case, "--method", "trivial", "--out", out).exit_code == 0 and out.is_file()
    (case / "scene" / "mask.png").unlink()
    res = run("place", case, "--method", "trivial", "--out", out)
    assert res.exit_code == 2 and not out.exists()
    rec = json.loads((tmp_path / "p.error.json").read_text())
    assert rec["status"] == "bad input" and "mask.png: file is missing" in rec["error"]


def test_out_dir_a_file_and_out_a_directory_are_errors(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    res = run("place", EXAMPLE, "--method", "trivial", "--out-dir", f)
    assert res.exit_code == 2 and res.output.strip() == f"error: --out-dir: {f} is a file, not a directory"
    res = run("place", EXAMPLE, "--method", "trivial", "--out", tmp_path)
    assert res.exit_code == 2 and res.output.startswith(f"error: --out: {tmp_path} is a directory")
    res = run("place", EXAMPLE, "--method", "trivial", "--out-dir", f / "sub")
    assert res.exit_code == 2 and res.output.startswith("error: --out-dir: cannot create")


def test_a_full_disk_is_that_case_s_error_and_tears_nothing(tmp_path, monkeypatch):
    out = tmp_path / "p.json"
    out.write_text("old")

    def full(path, write):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(P, "atomic_write", full)
    monkeypatch.setattr(P, "atomic_write_text", lambda path, text: full(path, None))
    res = run("place", EXAMPLE, "--method", "trivial", "--out", out)
    assert res.exit_code == 2
    assert f"error: {EXAMPLE}: OSError: cannot write {out}: [Errno 28] No space left on device" in res.output


def test_an_exception_or_a_stuck_case_is_that_case_s_record(tmp_path, cases, monkeypatch):
    real = P._compute

    def flaky(job, shared=None):
        if Path(job[0]).parent.name == "a":
            return {}["boom"]  # a bug that some case meets: KeyError
        return real(job, shared)

    monkeypatch.setattr(P, "_compute", flaky)
    res = run("place", *cases[:2], "--method", "trivial", "--out-dir", tmp_path / "out")
    assert res.exit_code == 1 and f"error: {cases[0]}: KeyError: 'boom'" in res.output
    assert (tmp_path / "out" / "b" / "case.json").is_file()
    monkeypatch.setattr(P, "_compute", lambda job, shared=None: __import__("time").sleep(5))
    res = run("place", cases[1], "--method", "trivial", "--out", tmp_path / "t.json", "--timeout", "0.2")
    assert res.exit_code == 2 and res.output.strip() == f"error: {cases[1]}: exceeded the 0.2 s time limit"
    rec = json.loads((tmp_path / "t.error.json").read_text())
    assert rec["status"] == "crashed" and rec["error"] == f"{cases[1]}: exceeded the 0.2 s time limit"


class _DiesOnArrival:
    """Unpickling this in a worker kills the worker (as a segfault or the OOM killer would)."""

    def __reduce__(self):
        return (os._exit, (3,))


def test_a_dead_worker_is_that_case_s_record_and_the_batch_goes_on(tmp_path, cases):
    jobs = [(c, "trivial", None, 0, None, "auto", tmp_path / f"{i}.json", False, False) for i, c in enumerate(cases[:2])]
    jobs.insert(1, (cases[0], "trivial", _DiesOnArrival(), 0, None, "auto", tmp_path / "dead.json", False, False))
    got = {}
    P.run_batch(jobs, ExecutorConfig(workers=2, timeout_s=60.0), on_result=lambda i, r: got.__setitem__(i, r), progress=False)
    assert sorted(got) == [0, 1, 2]
    assert [got[i]["status"] for i in range(3)] == ["placed", "crashed", "placed"]
    assert got[1]["error"] == f"{cases[0]}: the worker process died (exit code 3)"
    assert (tmp_path / "0.json").is_file() and (tmp_path / "1.json").is_file()


def test_sigint_finishes_the_current_case_and_writes_the_summary(tmp_path, cases, monkeypatch):
    real = P._compute
    calls = []

    def interrupting(job, shared=None):
        calls.append(job[0])
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C during the first case
        return real(job, shared)

    monkeypatch.setattr(P, "_compute", interrupting)
    res = run("place", *cases[:2], "--method", "trivial", "--out-dir", tmp_path / "out")
    assert res.exit_code == 130 and calls == [cases[0]]
    assert (tmp_path / "out" / "a" / "case.json").is_file() and not (tmp_path / "out" / "b").exists()
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["counts"]["placed"] == 1 and s["cases"]["not run"] == [str(cases[1])]
