"""The placer's registered methods: "geo" (heuristic ranking), "geo+scorer" (the shipped learned
ranking) and "geo+gb" (the gradient-boosting baseline ranker).

Placers are cached per configuration so that a process placing many cases builds them (and loads
the scorer weights) once.
"""
from __future__ import annotations

from functools import lru_cache

from ..types import FurniturePrior, Placement, SceneObservation
from .placer import Placer, PlacerConfig


@lru_cache(maxsize=8)
def _placer(method: str, config: PlacerConfig | None) -> Placer:
    if method == "geo":
        return Placer(config)
    from ..scorer.ranker import load_default_ranker

    if method == "geo+gb":
        return Placer(config, ranker=load_default_ranker("gb"), method="geo+gb")
    return Placer(config, ranker=load_default_ranker(), method="geo+scorer")


def geo(scene: SceneObservation, furniture: FurniturePrior, seed: int = 0, k: int | None = None,
        config: PlacerConfig | None = None) -> Placement:
    """Geometry-first placement ranked by the documented heuristic (``placer.heuristic_score``)."""
    return _placer("geo", config).place(scene, furniture, k, seed)


def geo_scorer(scene: SceneObservation, furniture: FurniturePrior, seed: int = 0, k: int | None = None,
               config: PlacerConfig | None = None) -> Placement:
    """Geometry-first placement ranked by the shipped learned scorer (``gopi_geo.scorer``)."""
    return _placer("geo+scorer", config).place(scene, furniture, k, seed)


def geo_gb(scene: SceneObservation, furniture: FurniturePrior, seed: int = 0, k: int | None = None,
           config: PlacerConfig | None = None) -> Placement:
    """Geometry-first placement ranked by the shipped gradient-boosting baseline ranker."""
    return _placer("geo+gb", config).place(scene, furniture, k, seed)
