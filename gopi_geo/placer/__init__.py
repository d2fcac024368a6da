"""The geometry-first placer, one module per stage:

poses (pose-set helpers) · fit (projection fit to M) · candidates · checks · descriptors · ranking ·
report · placer (orchestration) · methods ("geo") · trivial (the baseline) · records (typed records).
"""
from .placer import Placer
from .ranking import heuristic_score, order_candidates
from .records import CandidateSet, Candidates, Checks, Descriptors

__all__ = ["Placer", "CandidateSet", "Candidates", "Checks", "Descriptors", "heuristic_score", "order_candidates"]
