"""The report stage: the ranked candidates become a ``Placement`` (the case format's
placement.json, plus the in-memory trace of every checked candidate for pictures)."""
from __future__ import annotations

import numpy as np

from ..types import Candidate, CandidateTrace, Placement, Pose
from .records import CandidateSet


def make_placement(cs: CandidateSet, score: np.ndarray, keep: list, method: str, timings: dict) -> Placement:
    """The Placement of candidate ``keep[0]`` with ``keep[1:]`` as alternatives; ``score`` (N,) the
    ranking scores, ``timings`` seconds per stage."""
    best = keep[0]
    feasible = cs.feasible
    alts = [Candidate(Pose(cs.t[i], cs.yaw[i]), float(score[i]), cs.checks.to_json(i)) for i in keep[1:]]
    g = cs.geom
    extra = {"n_candidates": int(cs.candidates.n_generated), "n_checked": int(len(cs.t)),
             "n_feasible": int(feasible.sum()), "room_yaw": float(g.room_yaw), "room_yaw_source": g.room_yaw_source,
             "floor_source": g.support.floor_source, "ceiling_source": g.support.ceiling_source,
             "frustum_z": [float(g.frustum.z_near), float(g.frustum.z_far)]}
    return Placement(pose=Pose(cs.t[best], cs.yaw[best]), score=float(score[best]), method=method,
                     checks=cs.checks.to_json(best), alternatives=alts, timing_s=timings,
                     feasible=bool(feasible[best]), fallbacks=list(cs.fallbacks), extra=extra,
                     trace=CandidateTrace(cs.t, cs.yaw, np.asarray(score), feasible, cs.geom))
