import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.frustum import (FrustumConfig, frustum_from_rect, frustum_signed_distances,
                                       insertion_frustum)


def test_signed_distances_of_known_points(axis_camera):
    # rect columns/rows 40..59: pixel edges 39.5 and 59.5 -> x/z = y/z = -0.105 .. 0.095
    fr = frustum_from_rect(axis_camera, (40, 40, 59, 59), 1.0, 4.0)
    lo, hi = -0.105, 0.095
    nl, nh = np.hypot(1, lo), np.hypot(1, hi)
    P = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, -2.0, 2.0], [0.095 * 3, 0.0, 3.0]])
    d = frustum_signed_distances(fr, P)
    # order: left (x/z = lo), top (y/z = lo), right (x/z = hi), bottom (y/z = hi)
    want = np.array([
        [(lo * 1 - 0.0) / nl, (lo * 1 - 0.0) / nl, (0.0 - hi * 1) / nh, (0.0 - hi * 1) / nh],
        [(lo - 1.0) / nl, lo / nl, (1.0 - hi) / nh, -hi / nh],
        [lo * 2 / nl, (lo * 2 + 2.0) / nl, -hi * 2 / nh, (-2.0 - hi * 2) / nh],
        [(lo * 3 - 0.285) / nl, lo * 3 / nl, 0.0, -hi * 3 / nh],
    ])
    np.testing.assert_allclose(d, want, atol=1e-12)
    assert (d[0] < 0).all() and d[1, 2] > 0 and d[2, 1] > 0
    assert fr.z_near == 1.0 and fr.z_far == 4.0 and fr.length == 3.0


def test_near_far_from_ring_depth(axis_camera):
    depth = np.full((100, 100), 3.0, np.float32)
    mask = np.zeros((100, 100), bool)
    mask[40:60, 40:60] = True
    fr = insertion_frustum(depth, mask, axis_camera, FrustumConfig(margin=0.3, min_length=1.0))
    assert fr.source == "ring"
    assert fr.z_near == pytest.approx(2.7) and fr.z_far == pytest.approx(3.7)
    depth[:] = 0.0
    fr = insertion_frustum(depth, mask, axis_camera, FrustumConfig(near_min=0.2, default_length=5.0))
    assert fr.source == "fixed" and fr.z_near == 0.2 and fr.z_far == pytest.approx(5.2)


def test_bad_input(axis_camera):
    with pytest.raises(GopiInputError):
        frustum_from_rect(axis_camera, (50, 40, 40, 59), 1.0, 4.0)
    with pytest.raises(GopiInputError):
        frustum_from_rect(axis_camera, (40, 40, 59, 59), 2.0, 1.0)
    with pytest.raises(GopiInputError):
        frustum_signed_distances(frustum_from_rect(axis_camera, (40, 40, 59, 59), 1.0, 2.0), np.zeros((3, 2)))
