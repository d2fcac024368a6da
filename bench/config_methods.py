"""Methods for experiments: ``geo`` / ``geo+scorer`` with ``PlacerConfig`` overrides read from the
environment variable ``GOPI_EXP`` (JSON, one object per config section; nested ``mask_prior`` and
``weights`` too), so that ``bench compare`` runs a variant without code changes:

    GOPI_EXP='{"candidates": {"mask": "iou", "wall_push": 0.0}}' \\
        gopi-geo bench compare --data data/hard_val --split val --methods gopi_geo.bench.config_methods:geo --out reports/x

(The variable reaches the worker processes; each reads it once.) ``GOPI_EXP_W`` names trained
weights for ``geo_scorer``.
"""
from __future__ import annotations

import json
import os
from dataclasses import replace
from functools import lru_cache

from gopi_geo import methods
from gopi_geo.config import PlacerConfig


@lru_cache(maxsize=1)
def config_from_env() -> PlacerConfig:
    """The PlacerConfig of ``$GOPI_EXP`` (the defaults with its overrides applied)."""
    c = PlacerConfig()
    for section, values in json.loads(os.environ.get("GOPI_EXP", "{}")).items():
        sub, values = getattr(c, section), dict(values)
        if section == "ranking" and "weights" in values:
            sub = replace(sub, weights=replace(sub.weights, **values.pop("weights")))
        if section == "candidates" and "mask_prior" in values:
            sub = replace(sub, mask_prior=replace(sub.mask_prior, **values.pop("mask_prior")))
        c = replace(c, **{section: replace(sub, **values)})
    return c


def geo(scene, furniture, *, seed=0, k=None, config=None, weights=None):
    """``geo`` under ``config_from_env()``."""
    return methods.run_method("geo", scene, furniture, seed=seed, k=k, config=config_from_env())


def geo_scorer(scene, furniture, *, seed=0, k=None, config=None, weights=None):
    """``geo+scorer`` under ``config_from_env()`` (weights: the argument, ``$GOPI_EXP_W``, or the shipped)."""
    return methods.run_method("geo+scorer", scene, furniture, seed=seed, k=k, config=config_from_env(),
                              weights=weights or os.environ.get("GOPI_EXP_W"))
