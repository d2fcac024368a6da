import math

import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.types import Camera, Placement, Candidate, Pose, wrap_angle


def test_wrap_angle_scalar_and_array():
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    np.testing.assert_allclose(wrap_angle(np.array([0.0, 2 * math.pi + 0.1, -0.1])), [0.0, 0.1, -0.1], atol=1e-12)


def test_pose_matrix_and_front():
    p = Pose([1.0, 2.0, 0.5], math.pi / 2)
    T = p.matrix
    np.testing.assert_allclose(T @ [1, 0, 0, 1], [1.0, 3.0, 0.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(p.front, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(p.transform([[1, 0, 0]]), [[1.0, 3.0, 0.5]], atol=1e-12)


def test_pose_compose_inverse_match_matrices():
    a, b = Pose([1.0, -2.0, 0.3], 0.7), Pose([0.4, 0.1, -0.2], -2.9)
    np.testing.assert_allclose((a @ b).matrix, a.matrix @ b.matrix, atol=1e-12)
    np.testing.assert_allclose(a.inverse().matrix, np.linalg.inv(a.matrix), atol=1e-12)
    ident = a @ a.inverse()
    np.testing.assert_allclose(ident.t, 0, atol=1e-12)
    assert ident.yaw == pytest.approx(0.0, abs=1e-12)
    assert (a @ b).yaw == pytest.approx(wrap_angle(0.7 - 2.9))


def test_pose_from_matrix_roundtrip_and_not_upright():
    p = Pose([0.2, 0.3, 0.4], -1.2)
    q = Pose.from_matrix(p.matrix)
    np.testing.assert_allclose(q.t, p.t)
    assert q.yaw == pytest.approx(p.yaw)
    T = np.eye(4)
    T[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    with pytest.raises(GopiInputError, match="upright"):
        Pose.from_matrix(T)


def test_pose_does_not_alias_input():
    t = np.array([1.0, 2.0, 3.0])
    p = Pose(t, 0.0)
    t[0] = 99
    assert p.t[0] == 1.0


def test_camera_project_backproject_roundtrip(camera):
    rng = np.random.default_rng(0)
    uv = rng.uniform([0, 0], [camera.width - 1, camera.height - 1], size=(500, 2))
    depth = rng.uniform(0.5, 8.0, size=500)
    X = camera.backproject(uv, depth)
    uv2, z = camera.project(X)
    np.testing.assert_allclose(uv2, uv, atol=1e-6)
    np.testing.assert_allclose(z, depth, atol=1e-9)


def test_camera_known_pixel():
    K = [[100.0, 0, 50.0], [0, 200.0, 40.0], [0, 0, 1]]
    T = np.eye(4)
    T[:3, 3] = [1, 2, 3]
    cam = Camera(K, T, 100, 80)
    uv, z = cam.project([[1.2, 2.1, 5.0]])  # camera-frame (0.2, 0.1, 2.0)
    np.testing.assert_allclose(uv, [[60.0, 50.0]])
    np.testing.assert_allclose(z, [2.0])
    np.testing.assert_allclose(cam.rays(np.array([[50.0, 40.0]])), [[0, 0, 1]])
    assert np.isnan(cam.project([[1.0, 2.0, 1.0]])[0]).all()  # behind the camera


def test_backproject_depth_skips_invalid(camera):
    depth = np.full((camera.height, camera.width), 2.0, np.float32)
    depth[0, 0], depth[0, 1], depth[0, 2] = 0.0, np.nan, np.inf
    pts, rows, cols = camera.backproject_depth(depth)
    assert len(pts) == depth.size - 3
    _, z = camera.project(pts)
    np.testing.assert_allclose(z, 2.0, atol=1e-6)


def test_placement_json_roundtrip(tmp_path):
    pl = Placement(Pose([1, 2, 0.3], 0.5), 0.9, "geo", checks={"support": {"pass": True, "e_z": np.float32(0.01)}},
                   alternatives=[Candidate(Pose([1, 2.5, 0.3], 0.4), 0.8, {"support": {"pass": False}})],
                   timing_s={"total": 0.1}, feasible=True, fallbacks=["ceiling:not_visible"])
    pl.save(tmp_path / "p.json")
    q = Placement.load(tmp_path / "p.json")
    assert q.method == "geo" and q.score == pytest.approx(0.9)
    np.testing.assert_allclose(q.pose.matrix, pl.pose.matrix)
    assert q.checks["support"]["e_z"] == pytest.approx(0.01)
    assert q.alternatives[0].feasible is False
    assert q.fallbacks == ["ceiling:not_visible"]
    d = pl.to_json()
    np.testing.assert_allclose(d["T_world_from_object"], pl.pose.matrix)
