"""`bench compare --resume`: saved placements are reused (records rebuilt from them), missing, torn and
failed pairs are placed again, and an interrupted (SIGINT) run resumed gives the uninterrupted results."""
from __future__ import annotations

import json
import os
import signal

import pytest
from click.testing import CliRunner

from gopi_geo import methods
from gopi_geo.bench import compare as C
from gopi_geo.errors import GopiInputError
from gopi_geo.types import Placement, Pose

CALLS: list[str] = []  # (in-process runs) the cases each test method was called on
TIMING = ("latency_s", "load_s", "peak_rss_mb", "rss_delta_mb", "resumed")
KEYS = ["test__case_0", "test__case_1", "test__case_2"]


def _offset(scene, furniture, **options):
    """A fixed pose (not a real method)."""
    CALLS.append("offset")
    return Placement(Pose([1.0, 2.0, 0.25], 0.5), 0.3, "offset")


def _flaky(scene, furniture, **options):
    """Fails while FLAKY is set, then returns a fixed pose."""
    CALLS.append("flaky")
    if os.environ.get("GOPI_TEST_FLAKY"):
        raise RuntimeError("flaky")
    return Placement(Pose([0.5, 0.5, 0.0], 1.0), 0.1, "flaky")


def _sigint_third(scene, furniture, **options):
    """Sends this process SIGINT on its third call (an interrupted run), else a fixed pose."""
    CALLS.append("sig")
    if len([c for c in CALLS if c == "sig"]) == 3 and os.environ.get("GOPI_TEST_SIGINT"):
        os.kill(os.getpid(), signal.SIGINT)
    return Placement(Pose([1.5, 1.0, 0.0], -0.5), 0.2, "sig")


@pytest.fixture(scope="module")
def data(make_bench):
    return make_bench("bench_resume", 3)


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setattr(methods, "_REGISTERED", {})
    methods.register_method("offset", _offset)
    methods.register_method("flaky", _flaky)
    methods.register_method("sig", _sigint_third)
    CALLS.clear()
    yield


def _strip(res: dict) -> dict:
    """results.json without its timing fields (and the wall time)."""
    recs = [{k: v for k, v in r.items() if k not in TIMING} for r in res["records"]]
    summ = {m: {k: v for k, v in s.items() if k not in ("latency_s", "load_s", "peak_rss_mb", "rss_delta_mb", "resumed")}
            for m, s in res["summary"].items()}
    return {**{k: v for k, v in res.items() if k not in ("wall_s", "records", "summary")}, "records": recs, "summary": summ}


def _table(out) -> str:
    """table.md without its cost-per-sample section (latency and memory)."""
    t = (out / "table.md").read_text()
    head, cost = t.split("## Cost per sample")
    return head + cost[cost.index("\n## "):]


def _resumed(res) -> set[str]:
    return {f"{r['method']}/{r['case']}" for r in res["records"] if r.get("resumed")}


def _load(out) -> dict:
    return json.loads((out / "results.json").read_text())


CFG = C.CompareConfig(workers=0, timeout_s=30.0)


def test_resume_of_a_finished_run_places_nothing(data, tmp_path, registered):
    out = tmp_path / "rep"
    C.compare(data, "test", ["gt", "offset"], out, CFG, progress=False, plots=False)
    full, table = _load(out), _table(out)
    assert CALLS == ["offset"] * 3 and not _resumed(full)
    mtimes = {p: p.stat().st_mtime_ns for p in (out / "placements").rglob("*.json")}
    assert len(mtimes) == 6
    CALLS.clear()
    res = C.compare(data, "test", ["gt", "offset"], out, CFG, progress=False, plots=False, resume=True)
    assert CALLS == []  # nothing placed again
    assert _resumed(res) == {f"{m}/{k}" for m in ("gt", "offset") for k in KEYS}
    assert {p: p.stat().st_mtime_ns for p in (out / "placements").rglob("*.json")} == mtimes  # not rewritten
    assert _strip(_load(out)) == _strip(full) and _table(out) == table
    r = res["records"][0]
    assert r["latency_s"] is None and r["peak_rss_mb"] is None and r["load_s"] >= 0
    assert res["summary"]["offset"]["resumed"] == 3 and res["summary"]["offset"]["latency_s"]["median"] is None
    assert "resumed (rebuilt from saved placements, no latency or RSS): gt 3 of 3, offset 3 of 3." in (out / "table.md").read_text()


def test_resume_places_only_the_missing_torn_and_failed_pairs(data, tmp_path, registered, monkeypatch):
    full_out, out = tmp_path / "full", tmp_path / "rep"
    monkeypatch.setenv("GOPI_TEST_FLAKY", "1")
    C.compare(data, "test", ["gt", "offset", "flaky"], out, CFG, progress=False, plots=False)
    assert _load(out)["summary"]["flaky"]["error"] == 3 and not (out / "placements" / "flaky").exists()
    monkeypatch.delenv("GOPI_TEST_FLAKY")
    C.compare(data, "test", ["gt", "offset", "flaky"], full_out, CFG, progress=False, plots=False)
    full = _load(full_out)
    # an interrupted run, simulated: one placement gone, one torn, one not JSON at all
    (out / "placements" / "offset" / "test__case_1.json").unlink()
    p = out / "placements" / "gt" / "test__case_2.json"
    p.write_text(p.read_text()[:40])
    (out / "placements" / "offset" / "test__case_2.json").write_text("[1, 2]")
    CALLS.clear()
    res = C.compare(data, "test", ["gt", "offset", "flaky"], out, CFG, progress=False, plots=False, resume=True)
    assert sorted(CALLS) == ["flaky"] * 3 + ["offset"] * 2  # the failed pairs and the two offset ones
    placed = {f"{r['method']}/{r['case']}" for r in res["records"] if not r.get("resumed")}
    assert placed == {"gt/test__case_2", "offset/test__case_1", "offset/test__case_2"} | {f"flaky/{k}" for k in KEYS}
    assert len(res["records"]) == 9 and len({(r["method"], r["case"]) for r in res["records"]}) == 9
    assert Placement.load(p).method == "gt"  # the torn file rewritten whole
    assert _strip(_load(out)) == _strip(full) and _table(out) == _table(full_out)
    assert res["summary"]["flaky"]["ok"] == 3


def test_sigint_then_resume_gives_every_pair_once(data, tmp_path, registered, monkeypatch):
    full_out, out = tmp_path / "full", tmp_path / "rep"
    C.compare(data, "test", ["gt", "sig"], full_out, CFG, progress=False, plots=False)
    CALLS.clear()
    before = signal.getsignal(signal.SIGINT)  # Python's default, or SIG_IGN under nohup / a background job
    monkeypatch.setenv("GOPI_TEST_SIGINT", "1")
    with pytest.raises(C.CompareInterrupted, match="interrupted after 3 of 6") as exc:
        C.compare(data, "test", ["sig", "gt"], out, CFG, progress=False, plots=False)
    # the pair being placed when SIGINT came (the third) finished and was saved; nothing after it started
    assert (exc.value.done, exc.value.total) == (3, 6) and CALLS == ["sig"] * 3
    assert sorted(q.name for q in (out / "placements" / "sig").iterdir()) == [f"{k}.json" for k in KEYS]
    assert not (out / "placements" / "gt").exists() and not (out / "results.json").exists()
    assert signal.getsignal(signal.SIGINT) == before  # the handler restored
    CALLS.clear()
    res = C.compare(data, "test", ["gt", "sig"], out, CFG, progress=False, plots=False, resume=True)
    assert CALLS == [] and _resumed(res) == {f"sig/{k}" for k in KEYS}
    assert len({(r["method"], r["case"]) for r in res["records"]}) == len(res["records"]) == 6
    assert _strip(_load(out)) == _strip(_load(full_out)) and _table(out) == _table(full_out)


def test_resume_refuses_other_settings_and_cli(data, tmp_path, registered):
    out = tmp_path / "rep"
    C.compare(data, "test", ["gt"], out, C.CompareConfig(workers=0, limit=1), progress=False, plots=False)
    assert json.loads((out / "run.json").read_text())["seed"] == 0
    with pytest.raises(GopiInputError, match=r"seed: 0 then, 3 now"):
        C.compare(data, "test", ["gt"], out, C.CompareConfig(workers=0, seed=3), progress=False, plots=False, resume=True)
    # more cases and another method on resume: fine (results.json has what is asked now)
    from gopi_geo.cli import main

    r = CliRunner().invoke(main, ["bench", "compare", "--data", str(data), "--split", "test", "--methods", "gt,trivial",
                                  "--out", str(out), "--workers", "2", "--no-plots", "--resume"])
    assert r.exit_code == 0, r.output
    res = _load(out)
    assert res["methods"] == ["gt", "trivial"] and _resumed(res) == {"gt/test__case_0"} and len(res["records"]) == 6
