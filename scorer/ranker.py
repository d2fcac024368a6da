"""Plugging trained models into the placer: ``LearnedRanker.score_candidates(CandidateSet)`` (one
model) and ``RankerEnsemble`` (several, averaged); ``load_ranker`` reads either.

The shipped default lives in ``gopi_geo/scorer/weights/`` (a few hundred KB to a few MB, loaded
from the package, never downloaded).
"""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError

from .features import FeatureConfig, candidate_features, common_config, feature_view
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

    def model_scores(self, X: np.ndarray, P: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
        """(N,) raw model scores of features X (N, D) and context points P (N, K, C) (``self.features``
        layout; ``features.feature_view`` reads it out of a wider collection), no blend. ``groups``
        (N,) case ids are accepted for symmetry with ``RankerEnsemble`` and not needed."""
        return self.model.score(X, P if isinstance(self.model, CandidateScorer) and self.model.use_points else None)

    def score_candidates(self, cs, heuristic: np.ndarray | None = None) -> np.ndarray:
        """(N,) scores of a placer CandidateSet, higher is better. ``heuristic`` (N,) is the placer's
        heuristic score to blend in (default: ``heuristic_score`` with its default configuration)."""
        return _blend(self, cs, heuristic)

    def save(self, path) -> None:
        """Write the model (``path``) and its feature config (``path`` + ".json")."""
        self.model.save(path)
        _write_meta(path, {"model": type(self.model).__name__, "features": self.features.to_json(),
                           "heuristic_blend": self.heuristic_blend})

    @classmethod
    def load(cls, path) -> "LearnedRanker":
        """Read a ranker written by ``save``."""
        return cls._from_meta(path, _read_meta(path))

    @classmethod
    def _from_meta(cls, path, meta: dict) -> "LearnedRanker":
        if meta.get("model") == "RankerEnsemble":
            raise GopiInputError(str(path), "is a ranker ensemble: read it with load_ranker")
        kind = _model_kind(meta.get("model"), path)
        fc = FeatureConfig.from_json(meta.get("features", {}))
        return cls(kind.load(path), fc, float(meta.get("heuristic_blend", 0.0)))


def _meta_path(path) -> Path:
    return Path(str(path) + ".json")


def _write_meta(path, meta: dict) -> None:
    _meta_path(path).write_text(json.dumps(meta, indent=2))


def _read_meta(path) -> dict:
    """The .json beside a ranker's weights file ``path``; a GopiInputError when either is missing or
    the .json is not JSON."""
    meta_path = _meta_path(path)
    if not Path(path).is_file() or not meta_path.is_file():
        raise GopiInputError(str(path), "ranker weights (and their .json) are missing; train one with "
                                        "`gopi-geo train scorer`")
    try:
        return json.loads(meta_path.read_text())
    except json.JSONDecodeError as e:
        raise GopiInputError(str(meta_path), f"not valid JSON: {e}") from None


def _model_kind(name, path):
    """The model class saved under ``name`` in the .json of ``path``."""
    kind = _MODEL_KINDS.get(name)
    if kind is None:
        raise GopiInputError(str(_meta_path(path)), f"unknown model kind {name!r}")
    return kind


def _blend(ranker, cs, heuristic):
    """``score_candidates`` of a LearnedRanker or RankerEnsemble: its model scores on the candidates'
    features, plus ``heuristic_blend`` times the heuristic, both standardised over the candidates."""
    s = ranker.model_scores(*candidate_features(cs, ranker.features))
    if ranker.heuristic_blend:
        if heuristic is None:
            from gopi_geo.placer.ranking import heuristic_score

            heuristic = heuristic_score(cs.desc, cs.prior.category)
        s = standardise(s) + ranker.heuristic_blend * standardise(heuristic)
    return s


_MODEL_KINDS = {"CandidateScorer": CandidateScorer, "GBRanker": GBRanker}


class RankerEnsemble:
    """Several trained rankers whose scores are averaged: within each case every member's model score
    is standardised (zero mean, unit spread over the case's candidates) and the mean is the
    ensemble's model score; ``heuristic_blend`` then works as in LearnedRanker. Members keep their
    own feature configuration (say, one with the wide room context and one without): the candidates'
    features are extracted once, with ``features.common_config`` of theirs, and each member reads
    its own view (``features.feature_view``). The members' own heuristic blends are not used.
    ``weights`` (one per member, default equal; normalised to sum 1) weight the mean."""

    def __init__(self, members, heuristic_blend: float = 0.0, weights=None):
        self.members = list(members)
        if len(self.members) < 1 or not all(isinstance(m, LearnedRanker) for m in self.members):
            raise GopiInputError("members", "a ranker ensemble needs one or more LearnedRanker members")
        w = np.ones(len(self.members)) if weights is None else np.asarray(weights, dtype=np.float64)
        if w.shape != (len(self.members),) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise GopiInputError("weights", f"need {len(self.members)} non-negative member weights, got {weights!r}")
        self.weights = w / w.sum()
        self.features = common_config(m.features for m in self.members)
        self.heuristic_blend = heuristic_blend

    def model_scores(self, X: np.ndarray, P: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
        """(N,) mean over the members of their model scores standardised within each case: X (N, D)
        and P (N, K, C) in ``self.features`` layout, ``groups`` (N,) case ids (default: one case)."""
        groups = np.zeros(len(X), np.int64) if groups is None else np.asarray(groups)
        return np.average([group_standardise(m.model_scores(*feature_view(X, P, self.features, m.features)), groups)
                           for m in self.members], axis=0, weights=self.weights)

    def score_candidates(self, cs, heuristic: np.ndarray | None = None) -> np.ndarray:
        """(N,) scores of a placer CandidateSet, higher is better (``LearnedRanker.score_candidates``)."""
        return _blend(self, cs, heuristic)

    def save(self, path) -> None:
        """Write every member into one file (``path``, torch format) and the configuration to ``path``
        + ".json"."""
        import torch

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"kind": "RankerEnsemble", "members": [m.model.state() for m in self.members]}, path)
        _write_meta(path, {"model": "RankerEnsemble", "features": self.features.to_json(),
                           "heuristic_blend": self.heuristic_blend, "weights": self.weights.tolist(),
                           "members": [{"model": type(m.model).__name__, "features": m.features.to_json()}
                                       for m in self.members]})

    @classmethod
    def load(cls, path) -> "RankerEnsemble":
        """Read an ensemble written by ``save``."""
        return cls._from_meta(path, _read_meta(path))

    @classmethod
    def _from_meta(cls, path, meta: dict) -> "RankerEnsemble":
        import torch

        blob = torch.load(path, map_location="cpu", weights_only=False)
        if meta.get("model") != "RankerEnsemble" or not isinstance(blob, dict) or blob.get("kind") != "RankerEnsemble" \
                or len(blob.get("members", ())) != len(meta.get("members", ())):
            raise GopiInputError(str(path), "not a ranker ensemble file")
        members = [LearnedRanker(_model_kind(m.get("model"), path).from_state(state, str(path)),
                                 FeatureConfig.from_json(m["features"]))
                   for state, m in zip(blob["members"], meta["members"])]
        return cls(members, float(meta.get("heuristic_blend", 0.0)), meta.get("weights"))


def load_ranker(path):
    """A LearnedRanker or RankerEnsemble written by their ``save`` (the .json says which)."""
    meta = _read_meta(path)
    return (RankerEnsemble if meta.get("model") == "RankerEnsemble" else LearnedRanker)._from_meta(path, meta)


@lru_cache(maxsize=2)
def load_default_ranker(kind: str = "default"):
    """A shipped ranker, loaded once per process: "default" (``weights/scorer.pt``, the best on
    validation: a LearnedRanker or RankerEnsemble) or "gb" (``weights/gb_ranker.pkl``, the
    gradient-boosting baseline)."""
    return load_ranker(GB_MODEL if kind == "gb" else DEFAULT_MODEL)
