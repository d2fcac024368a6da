"""Frustum boundary points and planes in another frame (gopi_geo/geometry/frustum_points.py)."""
from __future__ import annotations

import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.frustum import frustum_from_rect, frustum_signed_distances
from gopi_geo.geometry.frustum_points import frustum_boundary_points, planes_in_frame
from gopi_geo.transforms import rot_z


@pytest.fixture
def frustum(camera):
    return frustum_from_rect(camera, (60, 70, 99, 109), 1.0, 3.0)


def _depth(camera, pts):
    return camera.world_to_camera(pts)[:, 2]


def test_points_lie_on_the_lateral_boundary_between_near_and_far(frustum, camera):
    P = frustum_boundary_points(frustum, 2000, seed=0)
    d = frustum_signed_distances(frustum, P)
    assert P.shape == (2000, 3)
    assert np.all(d.max(1) <= 1e-9)  # none outside
    assert np.all(np.abs(d).min(1) <= 1e-9)  # each on a lateral plane
    z = _depth(camera, P)
    assert z.min() >= 1.0 - 1e-9 and z.max() <= 3.0 + 1e-9
    # the edge share: points on two planes at once (corner rays) or at the near / far depth (rims)
    on_two = (np.abs(d) <= 1e-9).sum(1) >= 2
    rim = (np.abs(z - 1.0) < 1e-9) | (np.abs(z - 3.0) < 1e-9)
    assert int((on_two | rim).sum()) == 600


def test_face_points_are_uniform_in_area(frustum, camera):
    # the cross-section grows linearly with depth: the share of face points beyond the mid-area depth is 1/2
    P = frustum_boundary_points(frustum, 20000, seed=1, edge_share=0.0)
    z = _depth(camera, P)
    z_half = np.sqrt((1.0 + 9.0) / 2)
    assert abs(np.mean(z > z_half) - 0.5) < 0.02


def test_deterministic_for_a_seed_and_checked(frustum):
    assert np.array_equal(frustum_boundary_points(frustum, 50, 3), frustum_boundary_points(frustum, 50, 3))
    assert not np.array_equal(frustum_boundary_points(frustum, 50, 3), frustum_boundary_points(frustum, 50, 4))
    with pytest.raises(GopiInputError):
        frustum_boundary_points(frustum, 0)
    with pytest.raises(GopiInputError):
        frustum_boundary_points(frustum, 10, edge_share=1.5)


def test_planes_in_another_frame_keep_the_signed_distances(frustum):
    T = np.eye(4)
    T[:3, :3] = rot_z(0.8)
    T[:3, 3] = [1.0, -2.0, 0.5]
    n, c = planes_in_frame(frustum.normals, frustum.center, T)
    X = np.random.default_rng(0).normal(0, 2, (30, 3))
    Xf = X @ T[:3, :3].T + T[:3, 3]
    assert np.allclose((Xf - c) @ n.T, frustum_signed_distances(frustum, X))
