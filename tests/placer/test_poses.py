"""Coarse yaw directions: the room axes, and the walls off them."""
import numpy as np

from gopi_geo.geometry.walls import Wall
from gopi_geo.placer.poses import axis_yaws, direction_bins, wall_yaws, yaw_bins


def _wall(yaw_deg, n_inliers):
    a = np.radians(yaw_deg)
    return Wall(np.array([np.cos(a), np.sin(a), 0.0, 1.0]), np.array([-1.0, 1.0]), np.array([0.0, 2.5]), n_inliers)


def test_wall_yaws_keeps_the_largest_walls_off_the_room_axes():
    room = np.radians(10.0)
    walls = [_wall(100.0, 900), _wall(40.0, 300), _wall(-170.0, 800), _wall(44.0, 200), _wall(73.0, 100), _wall(14.0, 50)]
    # 100 and -170 are room axes (10 + k 90); 14 is 4 degrees off one; 40 is kept, 44 is within 8 of it; 73 next
    np.testing.assert_allclose(np.degrees(wall_yaws(walls, room, np.radians(8.0), 2)), [40.0, 73.0])
    np.testing.assert_allclose(np.degrees(wall_yaws(walls, room, np.radians(8.0), 1)), [40.0])
    assert wall_yaws(walls, room, np.radians(8.0), 0).size == 0 and wall_yaws([], room, 0.1, 2).size == 0


def test_direction_bins_give_extra_directions_their_own_bins():
    room = np.radians(10.0)
    y = np.radians(np.array([10.0, 52.0, 38.0, 41.0, -80.0, 190.0]))
    np.testing.assert_array_equal(direction_bins(y, room, 1), yaw_bins(y, room, 1))  # no extras: the axes' bins
    assert yaw_bins(y, room, 1).tolist() == [0, 1, 1, 1, 6, 4]
    # an extra direction at 40 degrees: bin 8, for the yaws nearer to it than to 55 (the diagonal)
    np.testing.assert_array_equal(direction_bins(y, room, 1, np.radians([40.0])), [0, 1, 8, 8, 6, 4])
    assert len(axis_yaws(room, 1)) == 8
