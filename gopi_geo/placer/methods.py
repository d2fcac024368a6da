"""The placer's registered method "geo": geometry-first placement ranked by the documented
heuristic (``ranking.heuristic_score``). Placers are cached per configuration so that a process
placing many cases builds each once."""
from __future__ import annotations

from functools import lru_cache

from ..config import PlacerConfig
from ..errors import GopiInputError
from ..types import FurniturePrior, Placement, SceneObservation
from .placer import Placer


@lru_cache(maxsize=8)
def _placer(config: PlacerConfig | None) -> Placer:
    return Placer(config)


def geo(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
        config: PlacerConfig | None = None, weights=None) -> Placement:
    """Geometry-first placement ranked by the heuristic; ``k`` alternatives (default
    ``config.ranking.k``). It has no learned weights: ``weights`` must be None."""
    if weights is not None:
        raise GopiInputError("weights", "method 'geo' has no learned weights (use geo+scorer or geo+gb)")
    return _placer(config).place(scene, furniture, k, seed)
