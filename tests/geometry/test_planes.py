import numpy as np
import pytest

from gopi_geo.bench.boxroom import BoxRoom, look_at
from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.planes import fit_plane_lsq, fit_support_planes, plane_distance, plane_height_at, ransac_plane
from gopi_geo.geometry.pointcloud import backproject_valid
from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.types import SceneObservation


def test_lsq_plane_exact():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1, 1, (50, 2))
    P = np.c_[xy, 0.1 * xy[:, 0] - 0.2 * xy[:, 1] + 0.5]  # z = 0.1 x - 0.2 y + 0.5
    pl = fit_plane_lsq(P)
    if pl[2] < 0:
        pl = -pl
    n = np.array([-0.1, 0.2, 1.0]) / np.linalg.norm([-0.1, 0.2, 1.0])
    np.testing.assert_allclose(pl[:3], n, atol=1e-12)
    np.testing.assert_allclose(plane_height_at(pl, [[0.0, 0.0], [1.0, 1.0]]), [0.5, 0.4], atol=1e-12)
    with pytest.raises(GopiInputError):
        fit_plane_lsq(P[:2])


def test_ransac_horizontal_ignores_a_bigger_tilted_plane():
    rng = np.random.default_rng(1)
    floor = np.c_[rng.uniform(-2, 2, (400, 2)), np.full(400, -0.3)]
    ramp_xy = rng.uniform(-2, 2, (1200, 2))
    ramp = np.c_[ramp_xy, 0.5 * ramp_xy[:, 0] + 1.0]  # 26.6 degrees: rejected as not horizontal
    P = np.concatenate([floor, ramp])
    pl, inl = ransac_plane(P, rng, threshold=0.01, n_hyp=256, n_score=3000, kind="horizontal", max_tilt_deg=10.0)
    assert abs(abs(pl[2]) - 1.0) < 1e-12 and plane_distance(pl, [0, 0, -0.3]) == pytest.approx(0.0, abs=1e-12)
    assert inl[:400].all() and inl[400:].sum() < 30
    pl, _ = ransac_plane(P, rng, threshold=0.01, n_hyp=256, n_score=3000, kind="any", max_tilt_deg=90.0)
    assert abs(pl[2]) < 0.95  # unconstrained: the larger ramp wins


def test_floor_and_ceiling_of_the_box_room(scene, box_room):
    P, _, _ = backproject_valid(scene.depth, scene.camera)
    sp = fit_support_planes(P[::3], scene.camera.center)
    assert sp.floor_source == "ransac" and sp.ceiling_source == "ransac"
    xy = np.array([[0.0, 0.0], [3.0, -2.0]])
    np.testing.assert_allclose(sp.floor_z(xy), box_room.floor_z, atol=1e-5)   # 0.35 (float32 depth: ~1e-6 m)
    np.testing.assert_allclose(sp.ceiling_z(xy), box_room.ceiling_z, atol=1e-5)  # 3.05
    assert sp.floor[2] > 0.999 and sp.ceiling[2] < -0.999  # normals into the room


def test_noisy_rotated_room_floor_mostly_masked(noisy_room):
    room, scene, masked = noisy_room
    assert masked >= 0.3
    g = analyze_scene(scene)
    assert g.support.floor_source == "ransac" and g.support.ceiling_source == "ransac"
    assert abs(float(g.support.floor_z(np.zeros(2))) - room.floor_z) < 0.01
    assert abs(float(g.support.ceiling_z(np.zeros(2))) - room.ceiling_z) < 0.01


def _room_view(eye, target, fov):
    room = BoxRoom(size=(6.0, 5.0, 2.7), yaw=0.3, offset=(1.2, -0.7), floor_z=0.35)
    w = room.world_from_room
    cam = look_at(w.transform(eye), w.transform(target), 160, 120, fov)
    depth, _, rgb = room.render(cam)
    mask = np.zeros(depth.shape, bool)
    mask[50:70, 70:90] = True
    return room, SceneObservation(rgb, depth, mask, cam)


def test_fallbacks_when_floor_or_ceiling_unseen():
    room, sc = _room_view([0, 0, 1.6], [0.1, 0.0, 2.7], 50)  # only the ceiling in view
    g = analyze_scene(sc)
    assert g.support.floor_source == "camera_height" and "floor:camera_height" in g.fallbacks
    assert float(g.support.floor_z(np.zeros(2))) == pytest.approx(room.floor_z + 1.6 - 1.4)
    assert float(g.support.ceiling_z(np.zeros(2))) == pytest.approx(room.ceiling_z, abs=1e-6)
    room, sc = _room_view([0, 0, 1.4], [0.1, 0.0, 0.0], 50)  # only the floor in view
    g = analyze_scene(sc)
    assert g.support.ceiling_source == "floor_plus_default" and "ceiling:floor_plus_default" in g.fallbacks
    assert float(g.support.ceiling_z(np.zeros(2))) == pytest.approx(room.floor_z + 2.6, abs=1e-6)
    room, sc = _room_view([-1.0, 0, 1.4], [3.0, 0.0, 1.2], 30)  # a wall, no floor, no ceiling
    g = analyze_scene(sc)
    assert g.support.floor_source == "lowest_points"
    lowest = sc.camera.backproject_depth(sc.depth, sc.valid)[0][:, 2].min()
    assert lowest <= float(g.support.floor_z(np.zeros(2))) < lowest + 0.05


def test_horizontal_planes_peaks_not_walls():
    from gopi_geo.geometry.planes import horizontal_planes
    rng = np.random.default_rng(0)
    floor = np.full(800, 0.35) + rng.normal(0, 0.005, 800)
    table = np.full(300, 1.10) + rng.normal(0, 0.005, 300)
    wall = rng.uniform(0.35, 2.5, 2000)  # a vertical surface: no peak
    planes = horizontal_planes(np.r_[floor, table, wall], 0.03, 150, 0.01, 2.0)
    hs = [h for h, _ in planes]
    assert len(hs) == 2
    assert hs[0] == pytest.approx(0.35, abs=0.005) and hs[1] == pytest.approx(1.10, abs=0.01)
    assert horizontal_planes(wall, 0.03, 100, 0.01, 2.0) == []


def test_floor_of_a_tilt_free_fit_far_from_origin():
    # far from the world origin a tilted plane's height error grows with |xy|: the fit must be exact
    rng = np.random.default_rng(1)
    xy = rng.uniform([-40, 20], [-36, 24], (3000, 2))
    P = np.c_[xy, np.full(3000, -1.629) + rng.normal(0, 0.004, 3000)]
    wall = np.c_[np.full(1500, -36.0), rng.uniform(20, 24, 1500), rng.uniform(-1.6, 0.9, 1500)]
    sp = fit_support_planes(np.r_[P, wall], np.array([-38.0, 22.0, 0.1]))
    assert sp.floor_source == "ransac"
    np.testing.assert_allclose(sp.floor[:3], [0, 0, 1])
    assert float(sp.floor_z(np.array([-40.0, 24.0]))) == pytest.approx(-1.629, abs=0.003)


def _slab(rng, n, z, x, y, noise=0.004):
    """n points of a horizontal rectangle x = (x0, x1), y = (y0, y1) at height z, with height noise."""
    return np.c_[rng.uniform(*x, n), rng.uniform(*y, n), z + rng.normal(0, noise, n)]


def test_floor_is_the_lowest_plane_not_a_bed_or_table_top():
    # a bed top (0.55 m) and a table top (0.75 m) below a 1.5 m camera, each much larger than the
    # sliver of floor (z = 0) left visible around M: the floor is the lowest plane, never a top
    rng = np.random.default_rng(3)
    P = np.concatenate([_slab(rng, 300, 0.0, (2.5, 3.0), (-1, 1)), _slab(rng, 3000, 0.55, (1.0, 3.0), (-2, -0.4)),
                        _slab(rng, 1500, 0.75, (1.0, 2.2), (0.4, 1.6)), _slab(rng, 2000, 2.7, (0, 4), (-2, 2))])
    sp = fit_support_planes(P, np.array([0.0, 0.0, 1.5]))
    assert sp.floor_source == "ransac"
    assert float(sp.floor_z(np.zeros(2))) == pytest.approx(0.0, abs=0.002)
    assert float(sp.ceiling_z(np.zeros(2))) == pytest.approx(2.7, abs=0.002)


def test_furniture_tops_in_a_rendered_room_are_not_the_floor():
    from gopi_geo.bench.boxroom import Box
    from gopi_geo.types import Pose

    # a bed and a table fill most of the view below the camera; M hides the floor between them
    bed, table = Box(Pose([0.8, -1.0, 0.0], 0.0), (2.0, 1.6, 0.55)), Box(Pose([0.9, 1.1, 0.0], 0.0), (1.2, 0.8, 0.75))
    room = BoxRoom(size=(6.0, 5.0, 2.7), yaw=0.3, offset=(1.2, -0.7), floor_z=0.35, boxes=(bed, table))
    w = room.world_from_room
    cam = look_at(w.transform([-1.8, 0.0, 1.5]), w.transform([1.5, 0.0, 0.3]), 160, 120, 80)
    depth, _, rgb = room.render(cam)
    mask = np.zeros(depth.shape, bool)
    mask[60:, 40:120] = True
    g = analyze_scene(SceneObservation(rgb, depth, mask, cam))
    assert g.support.floor_source == "ransac"
    assert float(g.support.floor_z(np.zeros(2))) == pytest.approx(room.floor_z, abs=0.005)


def test_a_top_with_floor_points_below_it_is_not_the_floor():
    # a bed top (0.55 m) fills the view; 60 points of floor (z = 0) beside it, too few for a plane of
    # their own (min_inliers 100): the floor is theirs, not the bed top's
    rng = np.random.default_rng(4)
    P = np.concatenate([_slab(rng, 60, 0.0, (2.8, 3.0), (-1, 1)), _slab(rng, 4000, 0.55, (1.0, 3.0), (-2, 2)),
                        _slab(rng, 2000, 2.7, (0, 4), (-2, 2))])
    sp = fit_support_planes(P, np.array([0.0, 0.0, 1.5]))
    assert sp.floor_source == "floor_strip"
    assert float(sp.floor_z(np.zeros(2))) == pytest.approx(0.0, abs=0.003)
    # without them the bed top is the lowest thing seen, and 0.95 m under the camera: taken as floor
    sp = fit_support_planes(P[60:], np.array([0.0, 0.0, 1.5]))
    assert sp.floor_source == "ransac" and float(sp.floor_z(np.zeros(2))) == pytest.approx(0.55, abs=0.003)
    # a few stray points below (noise, 10 of 4,010) are no floor
    stray = np.c_[rng.uniform(1, 3, (10, 2)), rng.uniform(0.0, 0.4, 10)]
    sp = fit_support_planes(np.concatenate([stray, P[60:]]), np.array([0.0, 0.0, 1.5]))
    assert sp.floor_source == "ransac" and float(sp.floor_z(np.zeros(2))) == pytest.approx(0.55, abs=0.003)


def test_a_plane_just_under_the_camera_is_a_top_not_the_floor():
    # a table top 0.45 m under the camera and nothing lower: the floor is the camera-height default
    rng = np.random.default_rng(5)
    P = np.concatenate([_slab(rng, 3000, 1.05, (1.0, 2.0), (-1, 1)), _slab(rng, 2000, 2.7, (0, 4), (-2, 2))])
    sp = fit_support_planes(P, np.array([0.0, 0.0, 1.5]))
    assert sp.floor_source == "camera_height"
    assert float(sp.floor_z(np.zeros(2))) == pytest.approx(1.5 - 1.4)
