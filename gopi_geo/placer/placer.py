"""The geometry-first placer: it only orchestrates the stages, each its own module.

scene analysis (geometry.scene) -> candidates -> checks -> descriptors -> ranking -> report.
"""
from __future__ import annotations

import time

import numpy as np

from ..config import PlacerConfig
from ..errors import GopiInputError
from ..geometry.collision import prepare_furniture
from ..geometry.scene import analyze_scene
from ..types import FurniturePrior, Placement, SceneObservation
from ..validate import check_inputs, finish_placement
from . import candidates, checks, descriptors, ranking, report
from .records import CandidateSet


class Placer:
    """Reusable geometry-first placer. ``ranker`` is None for the heuristic (method "geo") or any
    object with ``score_candidates(CandidateSet, heuristic=(N,)) -> (N,)`` (the learned scorer,
    "geo+scorer"), which is handed the heuristic score to blend in if it wants."""

    def __init__(self, config: PlacerConfig | None = None, ranker=None, method: str | None = None):
        if config is not None and not isinstance(config, PlacerConfig):
            raise GopiInputError("config", f"expected a PlacerConfig, got {type(config).__name__}")
        self.config = config or PlacerConfig()
        self.ranker = ranker
        self.method = method or ("geo" if ranker is None else "geo+scorer")

    def candidates(self, scene: SceneObservation, furniture: FurniturePrior, seed: int = 0,
                   timings: dict | None = None) -> CandidateSet:
        """Analyse the scene, generate the candidates, check them and describe them (every stage up
        to the ranking). ``timings`` (optional dict) receives seconds per stage."""
        _check_inputs(scene, furniture)
        cfg = self.config
        tm = {} if timings is None else timings
        t0 = time.perf_counter()
        geom = analyze_scene(scene, cfg.scene, seed)
        furn = prepare_furniture(furniture, cfg.furniture)
        tm["scene_analysis"] = time.perf_counter() - t0
        fallbacks = list(geom.fallbacks)
        t0 = time.perf_counter()
        cands = candidates.generate(geom, furn, furniture.category, cfg, np.random.default_rng(seed), fallbacks)
        tm["candidates"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        chk = checks.run_checks(geom, furn, cands, cfg.checks, fallbacks)
        tm["checks"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        desc = descriptors.compute(geom, furn, cands, chk, cfg.descriptors)
        tm["descriptors"] = time.perf_counter() - t0
        return CandidateSet(cands, chk, desc, geom, furn, furniture, tuple(fallbacks))

    def heuristic(self, cs: CandidateSet) -> np.ndarray:
        """(N,) the ``geo`` heuristic score of the candidates under this placer's configuration."""
        return ranking.heuristic_score(cs.desc, cs.prior.category, self.config.ranking.weights)

    def rank(self, cs: CandidateSet) -> np.ndarray:
        """(N,) ranking scores, higher is better: the heuristic, or the ranker's."""
        return ranking.rank(cs, self.config.ranking.weights, self.ranker)

    def ranked(self, scene: SceneObservation, furniture: FurniturePrior, k: int | None, seed: int, timings: dict):
        """Every stage up to the selection: (CandidateSet, scores (N,), the kept indices: the best and
        ``k`` distinct alternatives, default ``config.ranking.k``). ``timings`` receives seconds per
        stage, "rank" included."""
        k = self.config.ranking.k if k is None else _check_k(k)
        cs = self.candidates(scene, furniture, seed, timings)
        t1 = time.perf_counter()
        score = self.rank(cs)
        keep = ranking.select(cs, score, k, self.config.ranking)
        timings["rank"] = time.perf_counter() - t1
        return cs, score, keep

    def place(self, scene: SceneObservation, furniture: FurniturePrior, k: int | None = None, seed: int = 0) -> Placement:
        """Place ``furniture`` in ``scene``: the best pose, its checks and ``k`` distinct alternatives
        (default ``config.ranking.k``). Never raises for an impossible request: if no candidate
        passes every check, the least violating is returned with ``feasible=False``."""
        if k is not None:
            _check_k(k)
        _check_inputs(scene, furniture)
        # the same plausibility checks as the method registry, so that a direct caller gets them too
        warns = check_inputs(scene, furniture)
        tm: dict = {}
        t0 = time.perf_counter()
        cs, score, keep = self.ranked(scene, furniture, k, seed, tm)
        tm["total"] = time.perf_counter() - t0
        out = report.make_placement(cs, score, keep, self.method, tm)
        return finish_placement(out, warns, self.config.scene.support, furniture.support)


def _check_inputs(scene, furniture) -> None:
    if not isinstance(scene, SceneObservation):
        raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
    if not isinstance(furniture, FurniturePrior):
        raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(furniture).__name__}")


def _check_k(k) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise GopiInputError("k", f"must be an integer >= 1, got {k!r}")
    return int(k)
