"""GOPI loss terms on hand-computed examples (scorer/gopi/losses.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from gopi_geo.scorer.gopi.losses import (Targets, frustum_loss, frustum_violation, move_points, room_loss,
                                         translation_loss, visibility, yaw_loss)

T = torch.tensor


def test_translation_loss_is_smooth_l1_summed_over_components():
    # beta 0.05: |x| >= beta -> |x| - beta / 2; below -> x^2 / (2 beta)
    t = T([[0.1, 0.02, 0.0], [0.0, 0.0, -1.0]])
    got = translation_loss(t, torch.zeros(2, 3), 0.05)
    assert float(got) == pytest.approx(((0.1 - 0.025) + 0.02 ** 2 / 0.1 + (1.0 - 0.025)) / 2)


def test_yaw_loss_is_one_minus_cosine_of_the_normalised_direction():
    u = T([[0.0, 2.0], [1.0, 1.0], [3.0, 0.0]])
    assert float(yaw_loss(u[:1], T([0.0]))) == pytest.approx(1.0)
    assert float(yaw_loss(u[1:2], T([math.pi / 4]))) == pytest.approx(0.0, abs=1e-6)
    assert float(yaw_loss(u[2:], T([math.pi]))) == pytest.approx(2.0)


def test_room_loss_values_and_invariance_to_axis_swap_and_sign_flip():
    tau = 0.1
    on_axis = -tau * math.log(1 + math.exp(-1 / tau))  # d = 0 for one axis, 1 for the other
    between = -tau * math.log(2 * math.exp(-0.5 / tau))  # 45 degrees off both: d = 0.5 each
    u = T([[1.0, 0.0]])
    for room in (0.0, math.pi / 2, math.pi, -math.pi / 2):  # the same pair of axes, swapped and flipped
        assert float(room_loss(u, T([room]), tau)) == pytest.approx(on_axis, abs=1e-7)
        assert float(room_loss(-u, T([room]), tau)) == pytest.approx(on_axis, abs=1e-7)
    assert float(room_loss(T([[1.0, 1.0]]), T([0.0]), tau)) == pytest.approx(between, abs=1e-6)
    assert float(room_loss(T([[0.0, 5.0]]), T([0.0]), tau)) == pytest.approx(on_axis, abs=1e-7)  # scale-free
    # a rotated prediction and rotated axes give the same loss
    a = 0.37
    assert float(room_loss(T([[math.cos(a + 0.2), math.sin(a + 0.2)]]), T([a]), tau)) == pytest.approx(
        float(room_loss(T([[math.cos(0.2), math.sin(0.2)]]), T([0.0]), tau)), abs=1e-6)


def _square_frustum():
    # a 90-degree pyramid along +z with its apex at the origin: planes x = +-z, y = +-z
    s = 1 / math.sqrt(2)
    normals = T([[[s, 0.0, -s], [-s, 0.0, -s], [0.0, s, -s], [0.0, -s, -s]]])
    return normals, torch.zeros(1, 3)


def test_frustum_hinge_is_zero_inside_and_the_distance_minus_margin_outside():
    normals, centre = _square_frustum()
    pts = T([[[0.0, 0.0, 2.0], [1.9, -1.9, 2.0], [3.0, 0.0, 2.0], [0.0, -2.5, 2.0]]])
    v = frustum_violation(pts, normals, centre, margin=0.02)
    s = 1 / math.sqrt(2)
    assert v[0, 0] == 0 and v[0, 1] == 0  # inside (the second near a corner)
    assert float(v[0, 2]) == pytest.approx(s * (3.0 - 2.0) - 0.02, abs=1e-6)
    assert float(v[0, 3]) == pytest.approx(s * (2.5 - 2.0) - 0.02, abs=1e-6)
    # within the margin outside: still 0
    assert float(frustum_violation(T([[[2.01, 0.0, 2.0]]]), normals, centre, margin=0.02)[0, 0]) == 0


def test_frustum_loss_averages_each_group_and_weights_the_invisible_one_by_coverage():
    v = T([[0.0, 0.5, 0.3, 0.2]])
    vis = torch.tensor([[True, True, False, False]])
    got = frustum_loss(v, vis, T([0.5]), w_vis=1.0, w_invis=0.5)
    assert float(got) == pytest.approx(0.5 + 0.5 * (1 - 0.5) * 0.25)
    # empty groups add nothing; full coverage silences the invisible group
    assert float(frustum_loss(T([[0.0, 0.0]]), torch.tensor([[True, False]]), T([0.0]), 1.0, 0.5)) == 0.0
    assert float(frustum_loss(v, vis, T([1.0]), 1.0, 0.5)) == pytest.approx(0.5)
    assert float(frustum_loss(v, ~vis, T([0.0]), 1.0, 0.5)) == pytest.approx(0.25 + 0.5 * 0.5)


def test_visibility_on_a_known_depth_map_and_coverage_of_m():
    # camera = current frame, 4 x 4 image, f = 1 px, principal point (1.5, 1.5); M = the two left columns
    K = T([[[1.0, 0.0, 1.5], [0.0, 1.0, 1.5], [0.0, 0.0, 1.0]]])
    depth = torch.full((1, 4, 4), 2.0)
    mask = torch.zeros(1, 4, 4, dtype=torch.bool)
    mask[0, :, :2] = True
    depth[mask] = 0.0
    tg = Targets(dt=torch.zeros(1, 3), dyaw=torch.zeros(1), room_yaw=torch.zeros(1), T_cam_from_cur=torch.eye(4)[None],
                 K_lr=K, depth_lr=depth, mask_lr=mask)
    # pixel (u, v) = (x / z + 1.5, y / z + 1.5)
    pts = T([[[1.5, 0.0, 1.0],    # u 3, v 1.5 -> 2: depth 2 > 1: visible
              [1.5, 0.0, 3.0],    # u 2, v 2: behind the 2 m surface: occluded
              [-1.5, -1.5, 1.0],  # u 0, v 0: inside M: visible (unknown)
              [9.0, 0.0, 1.0],    # off the image
              [0.0, 0.0, -1.0]]])  # behind the camera
    vis, cov = visibility(pts, tg, eps=0.05)
    assert vis[0].tolist() == [True, False, True, False, False]
    assert float(cov[0]) == pytest.approx(1 / 8)  # one of M's 8 pixels holds a visible point


def test_move_points_rotates_then_translates():
    got = move_points(T([[[1.0, 0.0, 0.5]]]), T([[1.0, 2.0, 3.0]]), T([[0.0, 4.0]]))
    assert np.allclose(got.numpy(), [[[1.0, 3.0, 3.5]]], atol=1e-6)
