"""The report stage: the ranked candidates become a ``Placement`` (the case format's
placement.json, plus the in-memory trace of every checked candidate for pictures)."""
from __future__ import annotations

import numpy as np

from ..types import Candidate, CandidateTrace, Placement, Pose
from .records import CandidateSet


def make_placement(cs: CandidateSet, score: np.ndarray, keep: list, method: str, timings: dict) -> Placement:
    """The Placement of candidate ``keep[0]`` with ``keep[1:]`` as alternatives; ``score`` (N,) the
    ranking scores, ``timings`` seconds per stage. Poses are given in the caller's world: when the
    scene analysis levelled the reported gravity, they are rotated back (the checks' heights stay
    in the levelled world, where they were measured)."""
    best = keep[0]
    feasible = cs.feasible
    g = cs.geom
    t, yaw = cs.world_poses()
    alts = [Candidate(Pose(t[i], yaw[i]), float(score[i]), cs.checks.to_json(i)) for i in keep[1:]]
    extra = {"n_candidates": int(cs.candidates.n_generated), "n_checked": int(len(cs.t)),
             "n_feasible": int(feasible.sum()), "room_yaw": float(g.room_yaw), "room_yaw_source": g.room_yaw_source,
             "floor_source": g.support.floor_source, "ceiling_source": g.support.ceiling_source,
             "frustum_z": [float(g.frustum.z_near), float(g.frustum.z_far)]}
    if g.level_deg:
        extra["gravity_correction_deg"] = float(g.level_deg)
    return Placement(pose=Pose(t[best], yaw[best]), score=float(score[best]), method=method,
                     checks=cs.checks.to_json(best), alternatives=alts, timing_s=timings,
                     feasible=bool(feasible[best]), fallbacks=list(cs.fallbacks), extra=extra,
                     trace=CandidateTrace(t, yaw, np.asarray(score), feasible, cs.geom))
