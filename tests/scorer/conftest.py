"""Fixtures of the learned-only GOPI tests: a tiny configuration (a network of a few thousand
parameters, a few hundred points) and a tiny input cache made from the shared box-room scene and
cube prior with known reference poses."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gopi_geo.scorer.gopi.config import GopiConfig, InputConfig, NetConfig, TrainConfig
from gopi_geo.scorer.gopi.inputs import InputCache, _stack, case_arrays


@pytest.fixture(scope="session")
def tiny_cfg() -> GopiConfig:
    """GOPI-Dual at toy size: 96 scene + 32 frustum + 64 furniture points, width 16."""
    inputs = InputConfig(cache_scene=256, cache_frustum=128, cache_furniture=128, n_scene=96, n_frustum=32,
                         n_furniture=64, depth_stride=4)
    net = NetConfig(width=16, stem=8, centres1=32, k1=8, centres2=8, k2=4, heads=2)
    return GopiConfig(name="dual", inputs=inputs, net=net,
                      train=TrainConfig(batch=2, accum=2, epochs=2, warmup_steps=2, checkpoint_every_s=1e9))


# reference positions of the four cases: on the box room's floor (z = 0.35); yaws: room axes (below)
REF_T = [(1.0, 0.2, 0.35), (0.6, 0.5, 0.35), (1.3, -0.1, 0.35), (0.9, 0.0, 0.35)]
REF_TURNS = [0, 1, -1, 2]  # yaw = room yaw + turns * pi / 2


@pytest.fixture(scope="session")
def tiny_cache(scene, cube_prior, tiny_cfg, box_room) -> InputCache:
    """Four cases of the box-room scene and the cube (different point samples and reference poses)."""
    items = [case_arrays(scene, cube_prior, tiny_cfg.inputs, seed=i) for i in range(len(REF_T))]
    arrays = _stack(items)
    arrays["ref_t"] = np.array(REF_T, np.float64)
    arrays["ref_yaw"] = np.array([box_room.yaw + k * np.pi / 2 for k in REF_TURNS], np.float64)
    arrays["room_yaw"] = np.full(len(REF_T), box_room.yaw)
    return InputCache(arrays, [f"box/{i}" for i in range(len(REF_T))], tiny_cfg.inputs)


@pytest.fixture
def tiny_gauss_cfg(tiny_cfg):
    """tiny_cfg with small perturbations (for tests that train a few steps)."""
    return replace(tiny_cfg, perturb=replace(tiny_cfg.perturb, sigma_t=0.2, sigma_yaw_deg=20.0))
