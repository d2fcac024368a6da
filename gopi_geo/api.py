"""The public entry points: place furniture with a registered method, from arrays or a case folder."""
from __future__ import annotations

import time
from pathlib import Path

from .config import PlacerConfig
from .methods import run_method
from .types import FurniturePrior, Placement, SceneObservation


def place(scene: SceneObservation, furniture: FurniturePrior, method: str = "geo+scorer", k: int | None = None, seed: int = 0,
          config: PlacerConfig | None = None, weights=None) -> Placement:
    """Place ``furniture`` in ``scene`` with a registered method (``gopi_geo.available_methods()``):
    "geo" (heuristic ranking), "geo+scorer" (learned ranking, the default), "geo+gb", "trivial".
    ``k`` alternatives (None: ``config.ranking.k``, 5), ``seed`` for every random step, ``config`` a PlacerConfig, ``weights`` a path to
    trained weights for a learned method. Returns a Placement (pose, score, checks, alternatives,
    timings, fallbacks)."""
    return run_method(method, scene, furniture, seed=seed, k=k, config=config, weights=weights)


def place_case(case_dir, method: str = "geo+scorer", k: int | None = None, seed: int = 0, config: PlacerConfig | None = None,
               weights=None) -> Placement:
    """``place`` on a case folder (the case format); loading time is added to ``timing_s["load"]``."""
    from .io import load_case

    t0 = time.perf_counter()
    case = load_case(Path(case_dir))
    t_load = time.perf_counter() - t0
    pl = place(case.scene, case.furniture, method, k, seed, config, weights)
    pl.timing_s["load"] = t_load
    return pl
