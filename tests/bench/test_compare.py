"""The comparison runner and the method registry on hand-built cases written to disk."""
from __future__ import annotations

import json
import time

import numpy as np
import pytest

from gopi_geo import methods
from gopi_geo.bench import compare as C
from gopi_geo.errors import GopiInputError
from gopi_geo.types import Placement, Pose


def _crash(scene, furniture, **options):
    raise RuntimeError("boom")


def _slow(scene, furniture, **options):
    time.sleep(30)


def _offset(scene, furniture, **options):
    """Not a real method: a fixed pose (used to check that placements round-trip)."""
    return Placement(Pose([1.0, 2.0, 0.25], 0.5), 0.3, "offset")


@pytest.fixture(scope="module")
def data(make_bench):
    return make_bench("bench", 2)


def test_registry(monkeypatch):
    monkeypatch.setattr(methods, "_REGISTERED", {})
    from gopi_geo.placer.trivial import trivial

    # the core's own methods, and the learned ones from the package's entry points (named, not imported)
    from gopi_geo.scorer.gopi.config import METHODS as GOPI

    assert set(methods.available_methods()) == {"trivial", "geo", "geo+scorer", "geo+gb", "geo+scorer+refine", *GOPI}
    assert methods.CORE["geo"] == "gopi_geo.placer.methods:geo"
    assert methods._entry_points()["geo+scorer"] == "gopi_geo.scorer.methods:geo_scorer"
    assert methods.get_method("trivial") is trivial
    methods.register("mine")(_crash)
    assert methods.get_method("mine") is _crash and "mine" in methods.available_methods()
    assert methods.get_method("gopi_geo.placer.trivial:trivial") is trivial
    with pytest.raises(GopiInputError, match="unknown method"):
        methods.get_method("nope")
    with pytest.raises(GopiInputError, match="reserved"):
        methods.register_method("gt", _crash)
    with pytest.raises(GopiInputError, match="cannot import"):
        methods.get_method("no.such.module:fn")


def test_list_cases(data, tmp_path):
    assert [p.name for p in C.list_cases(data, "test")] == ["case_0", "case_1"]
    with pytest.raises(GopiInputError, match="no split"):
        C.list_cases(data, "val")
    (tmp_path / "x").mkdir()
    with pytest.raises(GopiInputError, match="no cases"):
        C.list_cases(tmp_path / "x", "test")


def test_compare_end_to_end(data, tmp_path, monkeypatch):
    monkeypatch.setattr(methods, "_REGISTERED", {})
    methods.register_method("crash", _crash)
    methods.register_method("slow", _slow)
    methods.register_method("offset", _offset)
    out = tmp_path / "rep"
    cfg = C.CompareConfig(workers=2, timeout_s=0.5)
    res = C.compare(data, "test", ["gt", "trivial", "crash", "slow", "offset"], out, cfg, progress=False)
    S = res["summary"]
    med = S["gt"]["rates"]["medium"]
    for k in ("support", "collision", "frustum", "overall", "trans", "yaw", "yaw_sym", "ff_collision"):
        assert med[k] == 100.0, k
    assert S["crash"]["error"] == 2 and S["crash"]["rates"]["loose"]["overall"] == 0.0
    assert S["slow"]["timeout"] == 2 and S["slow"]["rates"]["medium"]["support"] == 0.0
    assert S["trivial"]["error"] == 0 and S["trivial"]["ok"] == 2
    rec = next(r for r in res["records"] if r["method"] == "crash")
    assert "boom" in rec["error"] and rec["measured"] is None
    slow = [r for r in res["records"] if r["method"] == "slow"]
    assert all(r["status"] == "timeout" for r in slow)
    # placements written, and the one of 'offset' measured as that pose
    assert sorted(p.name for p in (out / "placements" / "gt").iterdir()) == ["test__case_0.json", "test__case_1.json"]
    assert not (out / "placements" / "crash").exists()
    p = Placement.load(out / "placements" / "offset" / "test__case_0.json")
    assert np.allclose(p.pose.t, [1.0, 2.0, 0.25])
    off = next(r for r in res["records"] if r["method"] == "offset")["measured"]
    ref_t = np.array(json.loads((data / "test" / "case_0" / "reference.json").read_text())["pose"]["t"])
    assert off["trans_err"] == pytest.approx(np.linalg.norm(ref_t - [1.0, 2.0, 0.25]))
    # the report files
    table = (out / "table.md").read_text()
    assert "| gt | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 | 100.0 |" in table
    # 2 of 2 cases: the Wilson interval's lower end is 2 / (2 + 1.96^2) = 34.2 %
    assert "| gt | 100.0 (34.2–100.0) | 100.0 (34.2–100.0) | 100.0 (34.2–100.0) | 100.0 (34.2–100.0) | 2 |" in table
    kinds = {r["orientation"] for r in res["records"] if r["method"] == "gt"}
    assert kinds <= {"fixed", "free", "symmetric", "symmetric_180", "unspecified"} and kinds
    assert "## Yaw by target orientation" in table and sum(g["n"] for g in S["gt"]["by_orientation"].values()) == 2
    for name in ("results.json", "curves.png", "collision_vs_threshold.png", "frustum_vs_threshold.png",
                 "translation_vs_threshold.png", "yaw_percentiles.png"):
        assert (out / name).is_file(), name
    r = json.loads((out / "results.json").read_text())
    assert r["n_cases"] == 2 and len(r["records"]) == 10
    assert all(x["latency_s"] is None or x["latency_s"] >= 0 for x in r["records"])
    assert S["trivial"]["peak_rss_mb"]["max"] > 10


def test_compare_in_process_and_unknown_method(data, tmp_path):
    res = C.compare(data, "test", ["gt"], tmp_path / "r", C.CompareConfig(workers=0, limit=1), progress=False, plots=False)
    assert res["n_cases"] == 1 and res["summary"]["gt"]["rates"]["strict"]["overall"] == 100.0
    with pytest.raises(GopiInputError, match="unknown method"):
        C.compare(data, "test", ["gt", "nope"], tmp_path / "r2", progress=False)


def test_success_curve():
    from gopi_geo.bench.plots import success_curve

    v = np.array([0.0, 0.1, 0.2, np.inf])
    assert np.allclose(success_curve(v, np.array([0.0, 0.1, 1.0])), [25, 50, 75])


def test_merge_two_reports(tmp_path):
    from gopi_geo.bench.compare import CompareConfig, compare, merge

    from pathlib import Path

    data = Path(__file__).parents[1] / "data" / "tiny"
    cfg = CompareConfig(workers=0, limit=2)
    compare(data, "test", ["gt"], tmp_path / "a", cfg, progress=False, plots=False)
    compare(data, "test", ["trivial"], tmp_path / "b", cfg, progress=False, plots=False)
    res = merge([tmp_path / "a", tmp_path / "b"], tmp_path / "ab", plots=False)
    assert res["methods"] == ["gt", "trivial"] and len(res["records"]) == 4
    assert res["summary"]["gt"]["rates"]["medium"]["overall"] == 100.0
    assert "trivial" in (tmp_path / "ab" / "table.md").read_text()
    with pytest.raises(GopiInputError, match="appears twice"):
        merge([tmp_path / "a", tmp_path / "a"], tmp_path / "aa", plots=False)
    # keeping a subset: "ab" holds trivial again, which is dropped with it
    kept = merge([tmp_path / "a", tmp_path / "ab"], tmp_path / "k", plots=False, methods=("trivial",))
    assert kept["methods"] == ["trivial"] and len(kept["records"]) == 2
    assert {r["method"] for r in kept["records"]} == {"trivial"}
    with pytest.raises(GopiInputError, match="methods"):
        merge([tmp_path / "a"], tmp_path / "n", plots=False, methods=("geo",))


def test_config_methods_read_placer_overrides_from_the_environment(monkeypatch):
    from gopi_geo.bench import config_methods
    from gopi_geo.config import PlacerConfig

    monkeypatch.setenv("GOPI_EXP", '{"candidates": {"mask": "iou", "wall_push": 0.0, "mask_prior": {"rough_any": 0.3}},'
                                   ' "ranking": {"k": 2, "weights": {"axis": 0.5}}}')
    config_methods.config_from_env.cache_clear()
    c = config_methods.config_from_env()
    assert (c.candidates.mask, c.candidates.wall_push, c.candidates.mask_prior.rough_any) == ("iou", 0.0, 0.3)
    assert (c.ranking.k, c.ranking.weights.axis) == (2, 0.5)
    assert c.checks == PlacerConfig().checks and c.ranking.weights.fit == PlacerConfig().ranking.weights.fit
    monkeypatch.delenv("GOPI_EXP")
    config_methods.config_from_env.cache_clear()
    assert config_methods.config_from_env() == PlacerConfig()
    config_methods.config_from_env.cache_clear()
