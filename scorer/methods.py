"""The learned ranking methods, registered in the ``gopi_geo.methods`` entry-point group
(pyproject.toml): "geo+scorer" (the shipped learned scorer) and "geo+gb" (the gradient-boosting
baseline ranker). ``weights`` selects a ranker you trained (``gopi-geo train ...``) instead of the
shipped one. Placers are cached per (method, weights, configuration): a process placing many cases
loads each model once."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from gopi_geo.config import PlacerConfig
from gopi_geo.placer import Placer
from gopi_geo.types import FurniturePrior, Placement, SceneObservation

from .ranker import load_default_ranker, load_ranker


@lru_cache(maxsize=8)
def _placer(method: str, weights: str | None, config: PlacerConfig | None) -> Placer:
    if weights is not None:
        ranker = load_ranker(weights)
    else:
        ranker = load_default_ranker("gb" if method == "geo+gb" else "default")
    return Placer(config, ranker=ranker, method=method)


def _key(weights) -> str | None:
    return None if weights is None else str(Path(weights).expanduser().resolve())


def geo_scorer(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
               config: PlacerConfig | None = None, weights=None) -> Placement:
    """Geometry-first placement ranked by the learned scorer: the shipped one, or the ranker saved at
    ``weights`` (a path written by ``gopi-geo train scorer / ensemble / blend``)."""
    return _placer("geo+scorer", _key(weights), config).place(scene, furniture, k, seed)


def geo_gb(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
           config: PlacerConfig | None = None, weights=None) -> Placement:
    """Geometry-first placement ranked by the gradient-boosting baseline ranker (shipped, or ``weights``)."""
    return _placer("geo+gb", _key(weights), config).place(scene, furniture, k, seed)
