"""The polishing stage "geo+scorer+refine": the geometry-first placer ranked by the learned scorer
("geo+scorer"), then the GOPI refiner (the "polish" variant: GOPI-Dual fine-tuned on poses 0.1 m /
10 degrees off) run for a few steps (no noise, no room-axis alignment;
by default the translation only: ``PolishConfig``) from each kept pose (the result and its
alternatives), every refined pose re-checked with the same geometric checks, and a refined pose
kept only if it fails no more checks than the pose it came from (a feasible pose stays feasible)
and moved at most ``max_move`` (15 cm). The ranking order is the scorer's; the refined poses
replace their candidates in place.

World z up, metres, radians. ``weights`` is the refiner's (a `gopi-geo train gopi --variant polish`
or ``--variant dual`` file); the scorer is the shipped one.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from gopi_geo.config import PlacerConfig
from gopi_geo.placer import checks as checks_stage
from gopi_geo.placer import report
from gopi_geo.types import FurniturePrior, Placement, SceneObservation
from gopi_geo.validate import check_inputs, finish_placement

from .config import POLISH_VARIANT, variant_config
from .infer import refine
from .inputs import case_arrays
from .methods import check_k
from .states import matrix_pose, pose_matrix
from .weights import network_for


@dataclass(frozen=True)
class PolishConfig:
    """How far the refiner polishes: ``steps`` noise-free steps of ``step_t`` / ``step_yaw`` times the
    predicted increment (decaying as in inference); ``refine_yaw`` False keeps each pose's yaw (the
    translation alone is polished); a refined pose that moved more than ``max_move`` metres is
    rejected (a polish is a small correction)."""

    steps: int = 5
    step_t: float = 0.3
    step_yaw: float = 0.3
    refine_yaw: bool = False  # chosen on val (docs/gopi.md): the refiner's yaw is worse than the scorer's
    max_move: float = 0.15  # m, chosen on val: larger corrections were more often wrong than right


def level_poses(t: np.ndarray, yaw: np.ndarray, R: np.ndarray, center: np.ndarray):
    """Poses t (N, 3), yaw (N,) of the reported world in the levelled one (the inverse of
    ``geometry.level.unlevel_poses``): positions rotated by R about ``center`` (3,), yaws of the
    rotated front direction."""
    t = np.asarray(t, dtype=np.float64)
    fwd = (t - center) @ R.T + center
    front = np.stack([np.cos(yaw), np.sin(yaw), np.zeros(len(yaw))], 1) @ R.T
    return fwd, np.arctan2(front[:, 1], front[:, 0])


def polish(cs, keep: list, arrays: dict, net, cfg: PolishConfig = PolishConfig(), seed: int = 0, check_config=None):
    """Refine the candidates ``keep`` (indices) of the CandidateSet ``cs`` with ``net`` and re-check
    them. Returns (the CandidateSet with accepted refined poses in place and every check re-run,
    accepted (len(keep),) bool, moves (len(keep),) metres each refined pose moved)."""
    from gopi_geo.placer.records import Candidates

    keep = list(keep)
    t_w, y_w = cs.world_poses()
    starts = np.stack([pose_matrix(t_w[i], float(y_w[i])) for i in keep])
    infer = replace(variant_config("dual").infer, step_t=cfg.step_t, step_yaw=cfg.step_yaw if cfg.refine_yaw else 0.0,
                    raar=False, iterative=True, stop_count=10 ** 9)
    r = refine(net, arrays, starts, net.cfg.inputs, infer, seed, max_steps=cfg.steps, noise=False)
    new = [matrix_pose(P) for P in r.poses]
    nt, ny = np.array([p[0] for p in new]), np.array([p[1] for p in new])
    if cs.geom.level_deg:
        nt, ny = level_poses(nt, ny, cs.geom.level, cs.geom.camera.center)
    c = cs.candidates
    idx = np.asarray(keep)
    trial = Candidates(nt, ny, c.fit_iou[idx], c.n_generated, c.free_z, c.mask_fit[idx])
    chk = checks_stage.run_checks(cs.geom, cs.furn, trial, check_config, [])
    moves = np.linalg.norm(nt - c.t[idx], axis=1)
    ok = (chk.n_failed <= cs.n_failed[idx]) & (moves <= cfg.max_move)
    t_all, y_all = c.t.copy(), c.yaw.copy()
    t_all[idx[ok]], y_all[idx[ok]] = nt[ok], ny[ok]
    cands = replace(c, t=t_all, yaw=y_all)
    all_checks = checks_stage.run_checks(cs.geom, cs.furn, cands, check_config, [])
    desc = replace(cs.desc, n_failed=all_checks.n_failed)
    return replace(cs, candidates=cands, checks=all_checks, desc=desc), ok, moves


def geo_scorer_refine(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
                      config: PlacerConfig | None = None, weights=None,
                      polish_config: PolishConfig = PolishConfig()) -> Placement:
    """"geo+scorer" polished by the GOPI refiner (module docstring); ``weights`` the refiner's (default: the
    shipped "polish" variant, GOPI-Dual fine-tuned on small perturbations)."""
    from ..methods import _placer

    net = network_for(POLISH_VARIANT, weights)  # first: a missing refiner is an error before any work
    placer = _placer("geo+scorer", None, config)
    cfg = placer.config
    check_k(k)
    warns = check_inputs(scene, furniture)
    tm: dict = {}
    t0 = time.perf_counter()
    cs, score, keep = placer.ranked(scene, furniture, k, seed, tm)
    t2 = time.perf_counter()
    arrays = case_arrays(scene, furniture, net.cfg.inputs, seed)
    cs2, ok, moves = polish(cs, keep, arrays, net, polish_config, seed, cfg.checks)
    tm["refine"] = time.perf_counter() - t2
    tm["total"] = time.perf_counter() - t0
    out = report.make_placement(cs2, score, keep, "geo+scorer+refine", tm)
    out.extra["refined"] = [bool(x) for x in ok]
    out.extra["refine_move_m"] = [float(x) for x in moves]
    return finish_placement(out, warns, cfg.scene.support, furniture.support)
