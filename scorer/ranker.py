"""Plugging a trained model into the placer: ``LearnedRanker.score_candidates(CandidateSet)``.

The shipped default lives in ``gopi_geo/scorer/weights/`` (a few hundred KB, loaded from the
package, never downloaded).
"""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError

from .features import FeatureConfig, candidate_features
from .model import CandidateScorer, GBRanker

WEIGHTS_DIR = Path(__file__).parent / "weights"
DEFAULT_MODEL = WEIGHTS_DIR / "scorer.pt"
GB_MODEL = WEIGHTS_DIR / "gb_ranker.pkl"


def group_standardise(s: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """(N,) scores standardised within each group (case): zero mean, unit standard deviation; a
    constant group becomes zeros."""
    s = np.asarray(s, dtype=np.float64)
    n = np.bincount(groups).astype(np.float64)
    mean = np.bincount(groups, s) / n
    sd = np.sqrt(np.bincount(groups, (s - mean[groups]) ** 2) / n)[groups]
    return np.where(sd > 1e-12, (s - mean[groups]) / np.maximum(sd, 1e-12), 0.0)


def standardise(s: np.ndarray) -> np.ndarray:
    """(N,) scores of one case standardised (``group_standardise`` with a single group)."""
    return group_standardise(s, np.zeros(len(s), dtype=np.int64))


class LearnedRanker:
    """A fitted CandidateScorer or GBRanker with the feature configuration it was trained with.

    ``heuristic_blend`` adds that multiple of the placer's heuristic score (0 = the model alone). Both
    scores are standardised within the case first (zero mean, unit spread over its candidates), so
    the blend weight means the same for any model and the model's ranking is unchanged at 0."""

    def __init__(self, model, features: FeatureConfig = FeatureConfig(), heuristic_blend: float = 0.0):
        self.model = model
        self.features = features
        self.heuristic_blend = heuristic_blend

    def model_scores(self, X: np.ndarray, P: np.ndarray) -> np.ndarray:
        """(N,) raw model scores of features X (N, D) and context points P (N, K, C) (``self.features``
        layout; ``features.context_view`` reads it out of a wider collection), no blend."""
        return self.model.score(X, P if isinstance(self.model, CandidateScorer) and self.model.use_points else None)

    def score_candidates(self, cs, heuristic: np.ndarray | None = None) -> np.ndarray:
        """(N,) scores of a placer CandidateSet, higher is better. ``heuristic`` (N,) is the placer's
        heuristic score to blend in (default: ``heuristic_score`` with its default configuration)."""
        s = self.model_scores(*candidate_features(cs, self.features))
        if self.heuristic_blend:
            if heuristic is None:
                from gopi_geo.placer.placer import heuristic_score

                heuristic = heuristic_score(cs.desc, cs.prior.category)
            s = standardise(s) + self.heuristic_blend * standardise(heuristic)
        return s

    def save(self, path) -> None:
        """Write the model (``path``) and its feature config (``path`` + ".json")."""
        path = Path(path)
        self.model.save(path)
        meta = {"model": type(self.model).__name__, "features": self.features.to_json(),
                "heuristic_blend": self.heuristic_blend}
        Path(str(path) + ".json").write_text(json.dumps(meta, indent=2))

    @classmethod
    def load(cls, path) -> "LearnedRanker":
        """Read a ranker written by ``save``."""
        path = Path(path)
        meta_path = Path(str(path) + ".json")
        if not path.is_file() or not meta_path.is_file():
            raise GopiInputError(str(path), "ranker weights (and their .json) are missing; train one with "
                                            "`gopi-geo train scorer`")
        meta = json.loads(meta_path.read_text())
        kind = {"CandidateScorer": CandidateScorer, "GBRanker": GBRanker}.get(meta.get("model"))
        if kind is None:
            raise GopiInputError(str(meta_path), f"unknown model kind {meta.get('model')!r}")
        fc = FeatureConfig.from_json(meta.get("features", {}))
        return cls(kind.load(path), fc, float(meta.get("heuristic_blend", 0.0)))


@lru_cache(maxsize=2)
def load_default_ranker(kind: str = "default") -> LearnedRanker:
    """A shipped ranker, loaded once per process: "default" (``weights/scorer.pt``, the better of the
    two on validation) or "gb" (``weights/gb_ranker.pkl``, the gradient-boosting baseline)."""
    return LearnedRanker.load(GB_MODEL if kind == "gb" else DEFAULT_MODEL)
