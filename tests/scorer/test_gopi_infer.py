"""Iterative inference (scorer/gopi/infer.py) with an oracle network that reads the exact remaining
update off the frustum planes of its input: the loop converges to the reference pose, the
environment moves as P <- R(-dtheta)(P - dt), the alignment and one-pass switches behave."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import torch

from gopi_geo.scorer.gopi.config import InferConfig
from gopi_geo.scorer.gopi.infer import nearest_axis, refine, start_pose
from gopi_geo.scorer.gopi.states import inverse, make_state, matrix_pose, pose_matrix, sample_points


class Oracle:
    """The exact forward update D (p* = p D) from a State: the frustum planes of the state are those
    of the reference frame moved by D (centre -> R_D c_ref + t_D, normals -> R_D n_ref); u_phi the
    room axis in the current frame. Optionally ``wrong_yaw`` is added to the yaw it reports."""

    def __init__(self, arrays, ref, room_yaw, wrong_yaw=0.0):
        Ti = inverse(ref)
        self.c_ref = Ti[:3, :3] @ arrays["centre"] + Ti[:3, 3]
        self.n_ref = arrays["normals"] @ Ti[:3, :3].T
        self.room_ref = room_yaw - matrix_pose(ref)[1]
        self.wrong = wrong_yaw
        self.calls = 0

    def __call__(self, s):
        self.calls += 1
        out_t, out_u, out_p = [], [], []
        for n, c in zip(s.normals.double().numpy(), s.centre.double().numpy()):
            j = int(np.argmax(np.linalg.norm(self.n_ref[:, :2], axis=1)))
            yaw = math.atan2(n[j, 1], n[j, 0]) - math.atan2(self.n_ref[j, 1], self.n_ref[j, 0])
            R = pose_matrix(np.zeros(3), yaw)[:3, :3]
            out_t.append(c - R @ self.c_ref)
            y = yaw + self.wrong
            out_u.append([math.cos(y), math.sin(y)])
            r = self.room_ref + yaw
            out_p.append([math.cos(r), math.sin(r)])
        f = lambda x: torch.tensor(np.array(x), dtype=torch.float32)  # noqa: E731
        return {"t": f(out_t), "u_theta": f(out_u), "u_phi": f(out_p)}


def _case(tiny_cache, i=0):
    a = tiny_cache.case(i)
    return a, pose_matrix(a["ref_t"], float(a["ref_yaw"])), float(a["room_yaw"])


def _errors(P, ref):
    t, y = matrix_pose(P)
    tr, yr = matrix_pose(ref)
    return float(np.linalg.norm(t - tr)), abs((y - yr + math.pi) % (2 * math.pi) - math.pi)


def test_the_loop_with_an_oracle_converges_to_the_reference_pose(tiny_cache, tiny_cfg):
    for i in range(4):
        a, ref, room = _case(tiny_cache, i)
        start = start_pose(a, np.random.default_rng(i))
        assert _errors(start, ref)[0] > 0.3  # the frustum centre is far from the reference
        r = refine(Oracle(a, ref, room), a, start[None], tiny_cfg.inputs, InferConfig(), seed=i)
        et, ey = _errors(r.poses[0], ref)
        assert et < 0.02 and ey < math.radians(1.0)
        assert r.converged[0] and r.steps[0] < 50


def test_one_pass_with_the_oracle_lands_exactly(tiny_cache, tiny_cfg):
    a, ref, room = _case(tiny_cache, 1)
    oracle = Oracle(a, ref, room)
    r = refine(oracle, a, start_pose(a, np.random.default_rng(0))[None], tiny_cfg.inputs,
               InferConfig(iterative=False), seed=0)
    et, ey = _errors(r.poses[0], ref)
    assert et < 1e-4 and ey < 1e-4 and oracle.calls == 1 and r.steps[0] == 1


def test_the_environment_moves_by_the_inverse_increment(tiny_cache, tiny_cfg):
    # state(p D) = R(-dtheta)(state(p) - dt) for the same points
    a, _, _ = _case(tiny_cache, 2)
    pts = sample_points(a, tiny_cfg.inputs, np.random.default_rng(0))
    p = start_pose(a, np.random.default_rng(1))
    dt, dth = np.array([0.3, -0.2, 0.1]), 0.7
    s0 = make_state([pts], [a], inverse(p)[None]).env_xyz[0].double().numpy()
    s1 = make_state([pts], [a], inverse(p @ pose_matrix(dt, dth))[None]).env_xyz[0].double().numpy()
    R = pose_matrix(np.zeros(3), -dth)[:3, :3]
    assert np.allclose(s1, (s0 - dt) @ R.T, atol=1e-4)


def test_room_axis_alignment_pulls_a_biased_yaw_onto_the_room_axis(tiny_cache, tiny_cfg):
    a, ref, room = _case(tiny_cache, 3)
    start = start_pose(a, np.random.default_rng(5))
    biased = dict(iterative=True, noise_t=0.0, noise_yaw=0.0)
    # the oracle's yaw is 4 degrees off: without alignment the loop settles off the axis ...
    r0 = refine(Oracle(a, ref, room, wrong_yaw=math.radians(4)), a, start[None], tiny_cfg.inputs,
                replace(InferConfig(**biased), raar=False, stop_yaw=0.1), seed=0)
    # ... with it, the last steps blend the yaw onto the nearest room axis (the reference's)
    r1 = refine(Oracle(a, ref, room, wrong_yaw=math.radians(4)), a, start[None], tiny_cfg.inputs,
                replace(InferConfig(**biased), raar=True, stop_yaw=0.1), seed=0)
    assert _errors(r0.poses[0], ref)[1] > math.radians(1)
    assert _errors(r1.poses[0], ref)[1] < _errors(r0.poses[0], ref)[1] / 2


def test_nearest_axis():
    assert np.allclose(nearest_axis(np.array([0.1, 1.5, -3.0]), np.array([0.0, 0.0, 0.2])),
                       [0.0, math.pi / 2, 0.2 - math.pi])
