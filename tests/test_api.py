"""The public entry points end to end: ``gopi_geo.place`` / ``place_case`` with every registered
method on the bundled case, no method reading reference.json, and geo's accuracy on the committed
tiny split."""
from __future__ import annotations

import builtins
import io
import shutil
from pathlib import Path

import numpy as np
import pytest

import gopi_geo
from gopi_geo.io import load_case, load_reference

EXAMPLE = Path(gopi_geo.__file__).parent / "data" / "example_case"
TINY = Path(__file__).parent / "data" / "tiny"
GEOMETRY_FIRST = ("geo", "geo+scorer", "geo+gb")


@pytest.fixture(scope="module")
def example():
    return load_case(EXAMPLE), load_reference(EXAMPLE)


@pytest.mark.parametrize("method", GEOMETRY_FIRST)
def test_place_on_the_bundled_case(example, method):
    case, ref = example
    pl = gopi_geo.place(case.scene, case.furniture, method=method, k=3, seed=0)
    assert pl.method == method and pl.feasible
    assert len(pl.alternatives) == 3  # --k reaches the method
    assert pl.pose.t[2] == pytest.approx(ref.floor_z, abs=0.01)  # on the floor: a chair's bottom is its origin
    assert pl.checks["support"]["pass"] and pl.checks["frustum"]["overflow_ratio"] <= 0.1
    u0, v0, u1, v1 = case.scene.mask_rect  # the placed chair shows inside M
    ru0, rv0, ru1, rv1 = pl.checks["frustum"]["visible_rect"]
    assert u0 <= ru0 <= ru1 <= u1 and v0 <= rv0 <= rv1 <= v1
    assert np.linalg.norm(pl.pose.t - ref.pose.t) < 0.3
    assert pl.trace is not None and len(pl.trace.t) == pl.extra["n_checked"]


def test_every_registered_method_runs_and_k_reaches_it(example):
    from gopi_geo.scorer.gopi.config import METHODS as ONE_POSE  # learned-only GOPI: one pose
    from gopi_geo.scorer.gopi.weights import untrained_methods

    case, _ = example
    for method in gopi_geo.available_methods():
        if method in untrained_methods():  # no shipped weights yet: a clear error, never random weights
            with pytest.raises(gopi_geo.GopiInputError, match="no trained weights yet"):
                gopi_geo.place(case.scene, case.furniture, method=method, k=2, seed=0)
            continue
        pl = gopi_geo.place(case.scene, case.furniture, method=method, k=2, seed=0)
        assert pl.method == method and "total" in pl.timing_s
        assert len(pl.alternatives) == (0 if method == "trivial" or method in ONE_POSE else 2), method


def test_bad_options_are_input_errors(example):
    case, _ = example
    with pytest.raises(gopi_geo.GopiInputError, match="weights"):
        gopi_geo.place(case.scene, case.furniture, method="geo", weights="x.pt")
    with pytest.raises(gopi_geo.GopiInputError, match="x.pt"):
        gopi_geo.place(case.scene, case.furniture, method="geo+scorer", weights="x.pt")
    with pytest.raises(gopi_geo.GopiInputError, match="seed"):
        gopi_geo.place(case.scene, case.furniture, method="geo", seed=-5)
    with pytest.raises(gopi_geo.GopiInputError, match="unknown method"):
        gopi_geo.place(case.scene, case.furniture, method="nope")


def test_no_method_reads_the_reference(tmp_path, monkeypatch):
    # without reference.json every method still places ...
    case_dir = tmp_path / "case"
    shutil.copytree(EXAMPLE, case_dir)
    (case_dir / "reference.json").unlink()
    from gopi_geo.scorer.gopi.weights import untrained_methods

    runnable = [m for m in gopi_geo.available_methods() if m not in untrained_methods()]
    for method in runnable:
        assert isinstance(gopi_geo.place_case(case_dir, method=method), gopi_geo.Placement)
    # ... and with it present, opening it from inside a method raises (and is recorded)
    case = load_case(EXAMPLE)
    tried = []
    real_open = builtins.open

    def guarded(file, *a, **kw):
        if Path(str(file)).name == "reference.json":
            tried.append(str(file))
            raise PermissionError("a placement method opened reference.json")
        return real_open(file, *a, **kw)

    monkeypatch.setattr(builtins, "open", guarded)
    monkeypatch.setattr(io, "open", guarded)
    with pytest.raises(PermissionError):  # the guard works
        (EXAMPLE / "reference.json").read_text()
    tried.clear()
    for method in runnable:
        gopi_geo.place(case.scene, case.furniture, method=method)
    assert tried == []


def test_geo_accuracy_on_the_tiny_split_does_not_regress(tmp_path):
    from gopi_geo.bench.compare import CompareConfig, run_methods
    from gopi_geo.bench.metrics import MEDIUM, judge

    flags = []
    for split in ("train", "val", "test"):
        recs = run_methods(TINY, split, ["geo"], None, CompareConfig(workers=0), progress=False)
        flags += [judge(r["measured"], MEDIUM) for r in recs]
    assert len(flags) == 12
    # measured before the restructuring: Overall 12 / 12, Trans 12 / 12, YawSym 11 / 12; one case of slack
    assert sum(f["overall"] for f in flags) >= 11
    assert sum(f["trans"] for f in flags) >= 11
    assert sum(f["yaw_sym"] for f in flags) >= 10
