"""The geometry-first placer: candidates -> checks -> rank -> Placement."""
from .placer import (CandidateSet, HeuristicWeights, Placer, PlacerConfig, WALL_CATEGORIES, heuristic_score, place,
                     place_case)

__all__ = ["Placer", "PlacerConfig", "HeuristicWeights", "CandidateSet", "WALL_CATEGORIES", "heuristic_score", "place",
           "place_case"]
