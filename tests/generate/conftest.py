"""A small generated benchmark case with its image truth (f3d-v1 settings, exact camera, 160 x 120)."""
from __future__ import annotations

import pytest

from gopi_geo.bench.generator.generate import GeneratorConfig, generate_scene

SMALL = GeneratorConfig(width=160, height=120, object_resolution=64)


@pytest.fixture(scope="session")
def small_case():
    """(Case, Reference, truth {"rgb", "object_mask"}) of val scene 1 of seed 0: a cabinet whose
    visible part fills most of M."""
    (case, ref, truth), = generate_scene(0, "val", 1, 1, SMALL, truth=True)
    return case, ref, truth
