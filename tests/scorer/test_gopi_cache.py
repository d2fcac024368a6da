"""The GOPI input caches are built on the batch executor: the same cache whatever the workers, a
broken case left out with a warning naming it, an existing cache reused."""
from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gopi_geo.config import ExecutorConfig
from gopi_geo.errors import GopiInputError
from gopi_geo.io import load_reference
from gopi_geo.io.cases import list_cases
from gopi_geo.scorer.gopi.inputs import InputCache, build_cache

TINY = Path(__file__).parents[1] / "data" / "tiny"


def _executor(workers):
    return replace(ExecutorConfig(), workers=workers, memory_mb=None)


def test_build_cache_is_the_same_on_one_or_two_workers_and_keeps_the_case_order(tiny_cfg, tmp_path):
    cases = list_cases(TINY, "train")[:3]
    one = build_cache(cases, tmp_path / "one.npz", tiny_cfg.inputs, seed=5, progress=False, executor=_executor(1))
    two = build_cache(cases, tmp_path / "two.npz", tiny_cfg.inputs, seed=5, progress=False, executor=_executor(2))
    assert one.cases == two.cases == [f"train/{c.name}" for c in cases]
    assert sorted(one.arrays) == sorted(two.arrays)
    for k in one.arrays:
        np.testing.assert_array_equal(one.arrays[k], two.arrays[k])
    np.testing.assert_allclose(one.arrays["ref_t"], [load_reference(c).pose.t for c in cases])
    back = InputCache.load(tmp_path / "one.npz")
    assert back.cases == one.cases
    np.testing.assert_array_equal(back.arrays["ref_yaw"], one.arrays["ref_yaw"])


def test_a_broken_case_is_left_out_with_a_warning_and_a_cache_is_reused(tiny_cfg, tmp_path, monkeypatch):
    cases = [tmp_path / "train" / c.name for c in list_cases(TINY, "train")[:2]]
    for src, dst in zip(list_cases(TINY, "train")[:2], cases):
        shutil.copytree(src, dst)
    (cases[1] / "scene" / "camera.json").write_text("{not json")
    with pytest.warns(UserWarning, match=r"1 cases left out of the GOPI inputs.*1:.*camera.json"):
        c = build_cache(cases, tmp_path / "c.npz", tiny_cfg.inputs, progress=False, executor=_executor(2))
    assert c.cases == [f"train/{cases[0].name}"] and len(c.arrays["ref_t"]) == 1
    good = build_cache(cases[:1], tmp_path / "g.npz", tiny_cfg.inputs, progress=False)
    import gopi_geo.scorer.gopi.inputs as inputs

    def no_work(*a, **k):
        raise AssertionError("the cache was rebuilt")

    monkeypatch.setattr(inputs, "_cache_job", no_work)
    again = inputs.build_cache(cases[:1], tmp_path / "g.npz", tiny_cfg.inputs, progress=False)  # reused
    assert again.cases == good.cases
    np.testing.assert_array_equal(again.arrays["ref_t"], good.arrays["ref_t"])
    # another input configuration is rebuilt (here every task fails: no case left, a clear error)
    with pytest.warns(UserWarning, match="the cache was rebuilt"), pytest.raises(GopiInputError, match="no usable case"):
        inputs.build_cache(cases[:1], tmp_path / "g.npz", replace(tiny_cfg.inputs, cache_scene=200), progress=False)
