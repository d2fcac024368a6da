"""The public entry points: place furniture with a registered method, from arrays or a case folder."""
from __future__ import annotations

import time
from pathlib import Path

from .config import PlacerConfig
from .methods import run_method
from .types import FurniturePrior, Placement, SceneObservation


def place(scene: SceneObservation, furniture: FurniturePrior, method: str = "geo+scorer", k: int | None = None, seed: int = 0,
          config: PlacerConfig | None = None, weights=None, refine: bool = False) -> Placement:
    """Place ``furniture`` in ``scene`` with a registered method (``gopi_geo.available_methods()``):
    "geo" (heuristic ranking), "geo+scorer" (learned ranking, the default), "geo+gb", "trivial".
    ``k`` alternatives (None: ``config.ranking.k``, 5), ``seed`` for every random step, ``config`` a PlacerConfig, ``weights`` a path to
    trained weights for a learned method. Returns a Placement (pose, score, checks, alternatives,
    timings, fallbacks). ``refine=True`` polishes the result with the learned GOPI refiner: the
    method ``METHOD+refine`` ("geo+scorer+refine"; ``weights`` are then the refiner's)."""
    return run_method(refined_method(method) if refine else method, scene, furniture, seed=seed, k=k, config=config,
                      weights=weights)


def refined_method(method: str) -> str:
    """The registered polishing variant ``METHOD+refine`` of ``method``; a GopiInputError if there is none."""
    from .errors import GopiInputError
    from .methods import available_methods

    name = f"{method}+refine"
    if name not in available_methods():
        have = [m[: -len("+refine")] for m in available_methods() if m.endswith("+refine")]
        raise GopiInputError("refine", f"method {method!r} has no polishing stage (refine=True works with: {', '.join(have) or 'none'})")
    return name


def place_case(case_dir, method: str = "geo+scorer", k: int | None = None, seed: int = 0, config: PlacerConfig | None = None,
               weights=None, refine: bool = False) -> Placement:
    """``place`` on a case folder (the case format); loading time is added to ``timing_s["load"]``."""
    from .io import load_case

    t0 = time.perf_counter()
    case = load_case(Path(case_dir))
    t_load = time.perf_counter() - t0
    pl = place(case.scene, case.furniture, method, k, seed, config, weights, refine)
    pl.timing_s["load"] = t_load
    return pl
