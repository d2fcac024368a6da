"""The ranking stage: a score per candidate (the ``geo`` heuristic, or a ranker such as the learned
scorer), one ordering rule, and the result with its distinct alternatives.

A ranker is any object with ``score_candidates(cs: CandidateSet, heuristic: (N,)) -> (N,)``,
higher is better; it is handed the heuristic score to blend in if it wants.
"""
from __future__ import annotations

import numpy as np

from ..categories import is_seat, is_wall_backed
from ..config import HeuristicWeights, RankConfig
from .poses import top_distinct
from .records import CandidateSet, Descriptors


def heuristic_score(desc: Descriptors, category: str, weights: HeuristicWeights = HeuristicWeights()) -> np.ndarray:
    """The ``geo`` ranking score (N,), higher is better:
    fit * ((1 - mask_fit_share) * IoU(visible rectangle, a careful user's M) + mask_fit_share * mask_fit (how
    typical M's margins are; = the IoU under mask="iou")) + feasible * [all checks pass] - per_failed_check * #failed
    + back_to_wall * exp(-max(back gap, 0) / back_to_wall_scale) (wall-backed categories only)
    + faces_camera * max(cos(front, to camera), 0) + axis * cos(4 (yaw - room yaw)) + ahead_free * share
    of free floor in front (seats instead: faces_furniture * share of blocked floor in front +
    furniture_front_back * (share of furniture straight ahead - share straight behind): a seat faces
    its table or desk and does not turn its back on it)."""
    w = weights
    fit = (1.0 - w.mask_fit_share) * desc.fit_iou + w.mask_fit_share * desc.mask_fit
    s = w.fit * fit + w.feasible * (desc.n_failed == 0) - w.per_failed_check * desc.n_failed
    if is_wall_backed(category):
        s = s + w.back_to_wall * np.exp(-np.maximum(desc.wall_back, 0.0) / w.back_to_wall_scale)
    s = s + w.faces_camera * np.maximum(desc.faces_camera, 0.0) + w.axis * desc.axis_align
    if is_seat(category):
        return (s + w.faces_furniture * desc.ahead_blocked
                + w.furniture_front_back * (desc.furniture_ahead - desc.furniture_behind))
    return s + w.ahead_free * desc.ahead_free


def order_candidates(score: np.ndarray, n_failed: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
    """Candidate indices, best first: feasible ones (no failed check) by score, then the infeasible
    ones by fewest failed checks, then by score; ties keep the input order. With ``groups`` (N,)
    (case ids of many cases' candidates) the order runs within each group, groups ascending. The one
    ordering rule of the placer and of the scorer's training and selection."""
    keys = (-np.asarray(score, np.float64), np.asarray(n_failed, np.float64))
    if groups is not None:
        keys = keys + (np.asarray(groups),)
    return np.lexsort(keys)


def best_per_group(score: np.ndarray, n_failed: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """(G,) index of each group's first candidate under ``order_candidates`` (groups 0 .. G - 1)."""
    order = order_candidates(score, n_failed, groups)
    g = np.asarray(groups)[order]
    first = np.r_[True, g[1:] != g[:-1]]
    return order[first]


def rank(cs: CandidateSet, weights: HeuristicWeights, ranker=None) -> np.ndarray:
    """(N,) ranking scores of the candidates: the heuristic, or ``ranker``'s (handed the heuristic)."""
    heur = heuristic_score(cs.desc, cs.prior.category, weights)
    if ranker is None:
        return heur
    return np.asarray(ranker.score_candidates(cs, heuristic=heur), dtype=np.float64)


def select(cs: CandidateSet, score: np.ndarray, k: int, config: RankConfig) -> list:
    """Indices of the result and up to ``k`` alternatives: ``order_candidates``, then greedy
    suppression of poses within ``alt_min_dist`` and ``alt_min_yaw`` of a kept one."""
    order = order_candidates(score, cs.n_failed)
    return top_distinct(order, cs.t, cs.yaw, k + 1, config.alt_min_dist, config.alt_min_yaw)
