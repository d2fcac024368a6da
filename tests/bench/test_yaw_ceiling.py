"""The yaw ceiling of a benchmark split: the yaw noise that no context reveals, recorded by the
layout (``Item.spread``) and replayed from a reference.json."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gopi_geo.bench.generator.generate import generate_scene
from gopi_geo.bench.generator.layout import furnish
from gopi_geo.bench.generator.presets import PRESETS, preset_config
from gopi_geo.bench.generator.rooms import ROOM_TYPES, sample_room
from gopi_geo.bench.yaw_ceiling import hit_probability, kind, target_spread


def test_hit_probability_exact_values():
    assert hit_probability(0.0, 1) == 1.0 and hit_probability(math.pi, 0) == 1.0  # fixed, or round
    assert hit_probability(math.pi, 1) == pytest.approx(20.0 / 360.0)  # any yaw: a 20 degree window
    assert hit_probability(math.pi, 2) == pytest.approx(40.0 / 360.0)  # symmetric: two windows
    assert hit_probability(0.45, 1) == pytest.approx(math.radians(10.0) / 0.45)  # +-25.8 degrees of jitter
    assert hit_probability(0.1, 1) == 1.0  # jitter within the window
    assert [kind(s) for s in (0.0, 0.45, math.pi)] == ["fixed", "jitter", "uniform"]


def test_layouts_record_the_spread_of_every_random_turn():
    seen = set()
    for i in range(60):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4], np.random.default_rng([i, 2]), PRESETS["hard"].reshape_p)
        for it in furnish(room, rng, angled=True).items:
            assert it.spread == 0.0 or it.free  # only a free orientation carries noise
            seen.add(round(it.spread, 6))
    # the hard preset's jitter amplitudes (chairs at tables 0.45 / 0.4, armchairs 0.7, desk chairs 0.8)
    # and the free-standing chairs' any-yaw
    assert seen <= {0.0, 0.4, 0.45, 0.7, 0.8, round(math.pi, 6)} and {0.0, 0.45, round(math.pi, 6)} <= seen


@pytest.mark.parametrize("scene,category,spread", [(0, "chair", math.pi), (2, "office_chair", 0.8), (4, "desk", 0.0)])
def test_a_generated_case_s_target_spread_is_replayed_from_its_reference(scene, category, spread):
    # seed 3, val: a chair standing free at any yaw, a desk chair turned by up to 0.8 rad, a desk at its wall
    cfg = preset_config("hard", width=160, height=120, object_resolution=32)
    (case, ref), = generate_scene(3, "val", scene, 1, cfg)
    d = dict(ref.extra, category=case.furniture.category, target_box={"yaw": ref.pose.yaw})
    assert case.furniture.category == category
    assert target_spread(d, PRESETS["hard"]) == spread  # the layout does not depend on the image size
    with pytest.raises(RuntimeError, match="does not match"):
        target_spread(dict(d, target_box={"yaw": ref.pose.yaw + 0.5}), PRESETS["hard"])
