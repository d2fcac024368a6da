import numpy as np
import pytest

from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.geometry.bev import FREE, OUTSIDE, WALL
from gopi_geo.geometry.walls import Wall, room_yaw, wall_penetration


def _axis(a):
    return (a + np.pi / 4) % (np.pi / 2) - np.pi / 4


def test_walls_of_the_box_room(scene, box_room):
    g = analyze_scene(scene)
    n_true, d_true = box_room.wall_planes()
    assert len(g.walls) == 2  # the camera sees two of the four walls; the cabinet faces are rejected
    for w in g.walls:
        j = int(np.argmax(n_true[:, :2] @ w.plane[:2]))
        assert np.degrees(np.arccos(min(1.0, n_true[j] @ w.plane[:3]))) < 0.01
        assert -w.plane[3] == pytest.approx(d_true[j], abs=1e-4)
    assert g.room_yaw_source == "walls"
    assert g.room_yaw == pytest.approx(_axis(box_room.yaw), abs=1e-5)


def test_room_yaw_of_noisy_rotated_room(noisy_room):
    room, scene, masked = noisy_room
    g = analyze_scene(scene)
    err = np.degrees(abs(_axis(g.room_yaw - room.yaw)))
    assert err < 1.0, err
    assert g.room_yaw_source == "walls"
    n_true, d_true = room.wall_planes()
    for w in g.walls:
        j = int(np.argmax(n_true[:, :2] @ w.plane[:2]))
        assert -w.plane[3] == pytest.approx(d_true[j], abs=0.01)


def test_room_yaw_from_normals_only():
    rng = np.random.default_rng(0)
    yaw = 0.4
    ang = yaw + rng.integers(0, 4, 500) * np.pi / 2 + rng.normal(0, 0.02, 500)
    N = np.c_[np.cos(ang), np.sin(ang), np.zeros(500)]
    N = np.concatenate([N, np.tile([0.0, 0.0, 1.0], (300, 1))])
    y, src = room_yaw([], N)
    assert src == "normals" and abs(np.degrees(_axis(y - yaw))) < 0.5
    assert room_yaw([], None) == (0.0, "none")
    # a big wall at 10 degrees beats scattered normals elsewhere
    w = Wall(np.array([np.cos(0.1745), np.sin(0.1745), 0.0, 1.0]), np.array([-1.0, 1.0]), np.array([0.0, 2.5]), 900)
    assert room_yaw([w], N[:20]) == (pytest.approx(0.1745), "walls")


def test_wall_penetration_exact():
    # wall x = 2 with inward normal -x, extent along (0, -1)... direction (-n_y, n_x) = (0, -1): s = -y
    w = Wall(np.array([-1.0, 0.0, 0.0, 2.0]), np.array([-1.0, 1.0]), np.array([0.0, 2.5]), 100)
    xy = np.array([[1.5, 0.0], [2.3, 0.5], [2.3, 1.2], [2.3, 1.4], [3.0, -0.9]])
    np.testing.assert_allclose(wall_penetration([w], xy, extent_margin=0.3), [0.0, 0.3, 0.3, 0.0, 1.0])


def test_bev_map_labels(scene, box_room):
    g = analyze_scene(scene)
    bev = g.bev
    w = box_room.world_from_room
    seen_floor = scene.camera.backproject(np.array([20.0, 115.0]), scene.depth[115, 20])  # pixel on the floor
    pts = np.stack([seen_floor[:2], w.transform([3.5, 0.0, 0.0])[:2]])
    i, j, ok = bev.cell_of(pts)
    assert ok[:2].all()
    assert bev.label[i[0], j[0]] == FREE            # seen floor in the room
    assert bev.label[i[1], j[1]] == OUTSIDE         # 0.5 m behind the +x wall
    assert bev.penetration[i[1], j[1]] == pytest.approx(0.5, abs=bev.cell)
    assert (bev.label == WALL).sum() > 50


def _grid(a, b, n, fix, axis):
    """Points of a vertical rectangle: along in a (lo, hi), z in b (lo, hi), the coordinate ``axis`` (0: x,
    1: y) fixed at ``fix``; n x n samples."""
    s, z = np.meshgrid(np.linspace(*a, n), np.linspace(*b, n))
    s, z = s.ravel(), z.ravel()
    xy = np.c_[np.full_like(s, fix), s] if axis == 0 else np.c_[s, np.full_like(s, fix)]
    return np.c_[xy, z]


def test_a_wall_with_an_open_doorway_is_a_wall_a_cabinet_face_is_not():
    from gopi_geo.config import WallConfig
    from gopi_geo.geometry.walls import detect_walls

    cam = np.array([0.0, 0.0, 1.5])
    rng = np.random.default_rng(0)
    # a wall x = 3 (y in [-2, 2], z in [0, 2.6]) with a doorway y in [-0.5, 0.4], z < 2.1, through
    # which the next room's wall x = 6 is seen: those points are 3 m behind the wall, inside its box
    wall = _grid((-2, 2), (0, 2.6), 60, 3.0, 0)
    wall = wall[~((wall[:, 1] > -0.5) & (wall[:, 1] < 0.4) & (wall[:, 2] < 2.1))]
    beyond = _grid((-1.0, 0.8), (0.0, 2.0), 30, 6.0, 0)  # seen through the doorway from the camera
    walls = detect_walls(np.concatenate([wall, beyond]), cam, rng, WallConfig())
    assert any(abs(w.plane[0]) > 0.99 and abs(abs(w.plane[3]) - 3.0) < 0.02 for w in walls)
    # the same plane as a cabinet face (x = 3, z < 1.2) in front of a wall 0.4 m behind it, seen above it
    face = _grid((-0.6, 0.6), (0.0, 1.2), 40, 3.0, 0)
    back = _grid((-2, 2), (1.25, 2.6), 60, 3.4, 0)
    walls = detect_walls(np.concatenate([face, back]), cam, rng, WallConfig(min_span=0.5))
    assert not any(abs(abs(w.plane[3]) - 3.0) < 0.02 for w in walls)  # the face is no wall
    assert any(abs(abs(w.plane[3]) - 3.4) < 0.02 for w in walls)  # the wall behind it is
