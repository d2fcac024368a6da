"""Iterative inference (the paper's): keep the furniture fixed, move the environment.

Start p_0 = (c_f, theta_0), c_f the centre of the frustum boundary points, theta_0 ~ U(-pi, pi)
(or given start poses, e.g. the geometry-first placer's candidates). Each step the network sees the
environment in the current furniture frame (x_cur = p^-1 x_world) and predicts (t, u_theta, u_phi);
theta = atan2(u_theta); in the room-axis alignment phase u_theta is blended toward the nearest axis
of u_phi with a weight rising to 1; the move is ``alpha(tau) (t, theta) + beta(tau) eps``; the pose
composes p <- p [[Rz(dtheta), dt], [0, 1]], which moves the environment by
``P <- R(-dtheta)(P - dt)``. Both predicted increments under the thresholds for ``stop_count``
consecutive steps: the noise stops and the final phase (``align_share`` of ``max_steps``, noise-free;
the room-axis alignment blended in when on) runs from then or from its scheduled start, whichever is
first, and the loop ends; at most ``max_steps`` steps.

Poses are (4, 4) world-from-object matrices [[Rz(yaw), t], [0, 1]]; metres, radians.
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch

from .config import InferConfig, InputConfig
from .states import inverse, make_state, pose_matrix, sample_points


@dataclass
class Refinement:
    """Result of ``refine`` for R start poses: poses (R, 4, 4) final world-from-object matrices; steps
    (R,) steps taken; converged (R,) bool; trace (list of (R, 4, 4), one per step, when kept)."""

    poses: np.ndarray
    steps: np.ndarray
    converged: np.ndarray
    trace: list = field(default_factory=list)


def start_pose(arrays: dict, rng) -> np.ndarray:
    """(4, 4) the paper's start: the centre of the frustum boundary points, a uniform random yaw."""
    return pose_matrix(np.asarray(arrays["frustum_xyz"], np.float64).mean(0), rng.uniform(-math.pi, math.pi))


def nearest_axis(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The angle among phi + k pi / 2 (k integer) nearest to theta, elementwise (radians)."""
    k = np.round((theta - phi) / (math.pi / 2))
    return phi + k * (math.pi / 2)


def _schedule(cfg: InferConfig, tau: int) -> tuple[float, float, float, float]:
    """(alpha_t, alpha_yaw, beta_t, beta_yaw) at step tau."""
    a = 1.0 / (1.0 + cfg.decay * tau)
    b = cfg.noise_decay ** (tau // 10)
    return cfg.step_t * a, cfg.step_yaw * a, cfg.noise_t * b, cfg.noise_yaw * b


@contextmanager
def one_thread():
    """Run torch on one intra-op thread inside the block, restoring the caller's setting after: the
    network's tensors are small, and on a shared machine more threads only wait for each other."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(n)


def refine(net, arrays: dict, starts: np.ndarray, inputs: InputConfig, cfg: InferConfig = InferConfig(), seed: int = 0,
           max_steps: int | None = None, noise: bool = True, keep_trace: bool = False) -> Refinement:
    """Refine R start poses ``starts`` (R, 4, 4) of one case (``inputs.case_arrays``) with ``net``
    (any callable State -> {"t", "u_theta", "u_phi"}), all in one batch. ``cfg.iterative`` False: one
    pass, the whole predicted update applied. ``max_steps`` overrides ``cfg.max_steps`` (the
    polishing stage runs a few); ``noise`` False: no exploration noise. Deterministic for ``seed``.
    Runs on one torch thread (``one_thread``)."""
    with one_thread(), torch.no_grad():
        return _refine(net, arrays, starts, inputs, cfg, seed, max_steps, noise, keep_trace)


def _refine(net, arrays, starts, inputs, cfg, seed, max_steps, noise, keep_trace) -> Refinement:
    rng = np.random.default_rng(seed)
    starts = np.asarray(starts, np.float64).reshape(-1, 4, 4)
    R = len(starts)
    pts = sample_points(arrays, inputs, np.random.default_rng([seed, 1]))  # one fixed cloud, moved rigidly
    P = starts.copy()
    T = 1 if not cfg.iterative else int(max_steps if max_steps is not None else cfg.max_steps)
    n_final = max(1, int(math.ceil(cfg.align_share * T))) if cfg.iterative else 0
    final_start = np.full(R, T - n_final)  # the last steps (room-axis alignment, when on)
    calm = np.zeros(R, np.int64)
    quiet = np.zeros(R, bool)  # converged: no noise, final phase running
    done = np.zeros(R, bool)
    steps = np.zeros(R, np.int64)
    trace = []
    for tau in range(T):
        if done.all():
            break
        out = net(make_state([pts] * R, [arrays] * R, np.stack([inverse(p) for p in P])))
        t = out["t"].double().numpy()
        u = out["u_theta"].double().numpy()
        theta = np.arctan2(u[:, 1], u[:, 0])
        if cfg.raar and n_final:
            phase = tau - final_start
            aligning = (phase >= 0) & ~done
            if aligning.any():
                ph = out["u_phi"].double().numpy()
                axis = nearest_axis(theta, np.arctan2(ph[:, 1], ph[:, 0]))
                w = np.clip((phase + 1) / n_final, 0.0, 1.0)
                un = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
                mix = (1 - w)[:, None] * un + w[:, None] * np.stack([np.cos(axis), np.sin(axis)], 1)
                theta = np.where(aligning, np.arctan2(mix[:, 1], mix[:, 0]), theta)
        if cfg.iterative:
            at, ay, bt, by = _schedule(cfg, tau)
            eps_t, eps_y = rng.normal(0.0, 1.0, (R, 3)), rng.normal(0.0, 1.0, R)
            on = noise & ~quiet & (tau < final_start)
            dt = at * t + np.where(on[:, None], bt * eps_t, 0.0)
            dy = ay * theta + np.where(on, by * eps_y, 0.0)
        else:
            dt, dy = t, theta
        for r in np.flatnonzero(~done):
            P[r] = P[r] @ pose_matrix(dt[r], dy[r])
        steps[~done] += 1
        if keep_trace:
            trace.append(P.copy())
        if not cfg.iterative:
            break
        small = (np.linalg.norm(t, axis=1) < cfg.stop_t) & (np.abs(theta) < cfg.stop_yaw)
        calm = np.where(small, calm + 1, 0)
        newly = (calm >= cfg.stop_count) & ~quiet & ~done
        quiet |= newly
        # converged before the final phase: it starts now; at its end the loop stops
        final_start = np.where(newly, np.minimum(final_start, tau + 1), final_start)
        done |= quiet & (tau + 1 - final_start >= n_final)
    converged = quiet if cfg.iterative else np.ones(R, bool)
    return Refinement(P, steps, converged, trace)
