"""Refining the reported gravity on an analytic room whose camera pose is reported tilted."""
import numpy as np
import pytest

from gopi_geo.bench.boxroom import BoxRoom, look_at
from gopi_geo.bench.generator.sensors import tilted_camera
from gopi_geo.geometry.level import direction_grid, estimate_up, rotation_to_z, unlevel_poses
from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.types import SceneObservation


def _scene(tilt_deg: float, seed: int = 0):
    room = BoxRoom(size=(6.0, 5.0, 2.7), yaw=0.3, offset=(1.2, -0.7), floor_z=0.35)
    w = room.world_from_room
    cam = look_at(w.transform([-2.0, -1.5, 1.5]), w.transform([1.5, 1.0, 0.5]), 160, 120, 90.0)
    depth, _, rgb = room.render(cam)
    mask = np.zeros(depth.shape, bool)
    mask[70:110, 60:100] = True
    pivot = w.transform([1.0, 0.5, 0.0])
    reported = tilted_camera(cam, pivot, tilt_deg, np.random.default_rng(seed)) if tilt_deg else cam
    return room, cam, reported, SceneObservation(rgb, depth, mask, reported)


def test_rotation_to_z_and_the_direction_grid():
    u = np.array([np.sin(0.03), 0.0, np.cos(0.03)])
    np.testing.assert_allclose(rotation_to_z(u) @ u, [0, 0, 1], atol=1e-12)
    D = direction_grid(1.0, 0.5, u)
    ang = np.degrees(np.arccos(np.clip(D @ u, -1, 1)))
    assert ang.min() < 1e-6 and ang.max() == pytest.approx(1.0)  # the centre and rings up to 1 degree


def test_a_tilted_report_is_levelled_and_poses_come_back_in_its_frame():
    levelled = 0
    for seed in (1, 4, 5, 7):
        room, true_cam, reported, scene = _scene(2.0, seed)
        R_err = reported.R_world_from_camera @ true_cam.R_world_from_camera.T
        true_up = R_err @ [0.0, 0.0, 1.0]  # the true up, in the reported world
        tilt = np.degrees(np.arccos(true_up[2]))
        g = analyze_scene(scene)
        if tilt < 0.6:  # too small to correct (the estimate's own error)
            assert g.level_deg == 0.0
            continue
        est_up = g.level.T @ [0.0, 0.0, 1.0]
        assert np.degrees(np.arccos(min(1.0, est_up @ true_up))) < 0.3, seed
        assert any(f.startswith("gravity:levelled") for f in g.fallbacks)
        assert g.support.floor_source == "ransac"  # a levelled floor is one horizontal plane again
        levelled += 1
    assert levelled == 4
    # poses found in the levelled world go back exactly
    t, yaw = np.array([[1.0, 2.0, 0.3], [-1.0, 0.5, 0.0]]), np.array([0.4, -2.0])
    c = np.array([0.5, -0.5, 1.5])
    R = rotation_to_z(np.array([0.02, -0.01, 1.0]) / np.linalg.norm([0.02, -0.01, 1.0]))
    t2, y2 = unlevel_poses((t - c) @ R.T + c, yaw, R, c)
    np.testing.assert_allclose(t2, t, atol=1e-12)
    # a yaw found in the levelled world is the same heading, up to the small tilt (< 0.01 rad here)
    np.testing.assert_allclose(y2, yaw, atol=0.01)
    assert not np.allclose(y2, yaw, atol=1e-9) or np.allclose(R, np.eye(3))


def test_placements_come_back_in_the_reported_world():
    from gopi_geo import furniture
    from gopi_geo.bench.boxroom import box_mesh
    from gopi_geo.placer import Placer

    room, true_cam, reported, scene = _scene(2.0, 1)
    prior = furniture.from_mesh(box_mesh((0.4, 0.4, 0.4)), "cabinet", "floor", voxel_size=0.02)
    pl = Placer().place(scene, prior, seed=0)
    assert pl.extra["gravity_correction_deg"] > 0.6
    # in the reported world the true floor is the plane through the tilt's pivot with the tilted
    # normal: the returned pose stands on it (left in the levelled world, rotated about the camera
    # 3 m away, it would be about 10 cm off)
    R_err = reported.R_world_from_camera @ true_cam.R_world_from_camera.T
    pivot = room.world_from_room.transform([1.0, 0.5, 0.0])
    assert abs((R_err @ [0.0, 0.0, 1.0]) @ (pl.pose.t - pivot)) < 0.02


def test_exact_gravity_is_kept():
    _, _, _, scene = _scene(0.0)
    g = analyze_scene(scene)
    assert g.level_deg == 0.0 and not any(f.startswith("gravity") for f in g.fallbacks)
    np.testing.assert_array_equal(g.level, np.eye(3))


def test_estimate_up_on_points_of_two_tilted_planes():
    rng = np.random.default_rng(0)
    up = np.array([np.sin(np.radians(1.5)), 0.0, np.cos(np.radians(1.5))])
    R = rotation_to_z(up).T  # levelled -> tilted
    floor = np.c_[rng.uniform(-2, 2, (1500, 2)), np.zeros(1500)]
    table = np.c_[rng.uniform(0, 1, (500, 2)), np.full(500, 0.75)]
    wall = np.c_[np.full(800, 2.0), rng.uniform(-2, 2, 800), rng.uniform(0, 2.5, 800)]
    P = np.concatenate([floor, table, wall]) @ R.T
    est, gain = estimate_up(P, np.random.default_rng(1))
    assert np.degrees(np.arccos(est @ up)) < 0.15 and gain > 0.5  # much flatter than the reported heights
