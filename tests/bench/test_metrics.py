"""Hand-built cases where each metric's pass/fail is known in advance."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench import metrics as M
from gopi_geo.bench.boxroom import Box, BoxRoom, box_mesh, look_at
from gopi_geo.io import Case, Reference
from gopi_geo.types import Placement, Pose, SceneObservation

CUBE = (0.5, 0.5, 0.5)
SQUARE = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]])  # CCW, 4 x 3 m


def box_points(size, pose: Pose, step=0.01):
    """Dense surface points of a box (object frame origin at its bottom centre), posed in the world."""
    sx, sy, sz = size
    gx, gy = np.meshgrid(*(np.arange(-s / 2, s / 2 + 1e-9, step) for s in (sx, sy)), indexing="ij")
    top = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, sz)], -1)
    bottom = top * [1, 1, 0]
    return pose.transform(np.concatenate([top, bottom]))


@pytest.fixture(scope="module")
def cube_prior():
    return furniture.from_mesh(box_mesh(CUBE), "cabinet", "floor", voxel_size=0.02)


def make_case(cube_prior, occluder=None, mask_from="visible", holes=None, pad=3, category=None):
    """A cube at the origin of a 6 x 5 x 2.7 room seen from (-2.5, 0, 1.5). Returns (Case, Reference).

    mask_from: "visible" (M = bounding rectangle of the cube's visible pixels + pad) or "left" (only the
    left half of that rectangle); occluder: an extra scene Box; holes: (v0, v1, u0, u1) pixels set to 0 depth.
    """
    target = Box(Pose([0.0, 0.0, 0.0], 0.0), CUBE)
    extra = (occluder,) if occluder is not None else ()
    room = BoxRoom((6.0, 5.0, 2.7), boxes=extra)
    with_cube = BoxRoom((6.0, 5.0, 2.7), boxes=extra + (target,))
    cam = look_at([-2.5, 0.0, 1.5], [0.0, 0.0, 0.3], 160, 120, 70.0)
    depth, _, rgb = room.render(cam)
    _, label, _ = with_cube.render(cam)
    rows, cols = np.nonzero(label == 10 + len(extra))
    v0, v1, u0, u1 = rows.min() - pad, rows.max() + pad, cols.min() - pad, cols.max() + pad
    if mask_from == "left":
        u1 = (u0 + u1) // 2
    mask = np.zeros(depth.shape, bool)
    mask[v0:v1 + 1, u0:u1 + 1] = True
    if holes is not None:
        a, b, c, d = holes
        depth = depth.copy()
        depth[a:b, c:d] = 0.0
    scene = SceneObservation(rgb, depth, mask, cam)
    prior = cube_prior if category is None else furniture.from_mesh(box_mesh(CUBE), category, "floor", voxel_size=0.02)
    ref = Reference(target.pose, 0.0, 2.7, room.polygon(), 0.0, [], "test", scene.open_mask)
    return Case(scene, prior, "t"), ref


# ----------------------------------------------------------------------------- support
def test_support_floor_and_ceiling_thresholds():
    ref = Pose([1.0, 1.0, 0.0], 0.0)
    base = {"trans_err": 0.0, "yaw_err_deg": 0.0, "yaw_err_sym_deg": 0.0, "col_p95": 0.0, "frus_r": 0.0, "ff_pen": 0.0}
    e = M.support_error(Pose([1.0, 1.0, 0.04], 0.0), ref)
    assert e == pytest.approx(0.04)
    m = {**base, "support": "floor", "e_z": e}
    assert not M.judge(m, M.STRICT)["support"] and M.judge(m, M.MEDIUM)["support"]
    m = {**base, "support": "ceiling", "e_z": 0.2}  # 0.2 m is fine for a ceiling object at medium, not at strict
    assert not M.judge(m, M.STRICT)["support"] and M.judge(m, M.MEDIUM)["support"] and M.judge(m, M.LOOSE)["support"]
    m = {**base, "support": "floor", "e_z": 0.2}
    assert not M.judge(m, M.LOOSE)["support"]


# ----------------------------------------------------------------------------- wall collision
def test_footprint_4cm_into_a_wall():
    # a 0.5 m box whose +x face is 4 cm beyond the x = 4 wall
    pts = box_points(CUBE, Pose([4.0 - 0.25 + 0.04, 1.5, 0.0], 0.0))
    r = M.wall_penetration(pts, SQUARE)
    assert 0.03 <= r["col_p95"] <= 0.045
    assert r["col_max"] == pytest.approx(0.04, abs=0.011)
    assert r["col_frac"] == pytest.approx(0.04 / 0.5, abs=0.03)
    assert r["footprint_m2"] == pytest.approx(0.25, rel=0.06)
    m = {"support": "floor", "e_z": 0, "frus_r": 0, "trans_err": 0, "yaw_err_deg": 0, "yaw_err_sym_deg": 0, "ff_pen": 0, **r}
    assert not M.judge(m, M.STRICT)["collision"]
    assert M.judge(m, M.MEDIUM)["collision"]


def test_footprint_clear_of_the_wall_and_deep_in_a_rotated_room():
    pts = box_points(CUBE, Pose([4.0 - 0.25 - 0.01, 1.5, 0.0], 0.0))
    assert M.wall_penetration(pts, SQUARE)["col_p95"] == 0.0
    # rotate room and box together: a box 8 cm into the wall, the room yawed by 0.5 rad
    rot = Pose([0.3, -0.2, 0.0], 0.5)
    poly = rot.transform(np.c_[SQUARE, np.zeros(4)])[:, :2]
    pts = rot.transform(box_points(CUBE, Pose([4.0 - 0.25 + 0.08, 1.5, 0.0], 0.0)))
    r = M.wall_penetration(pts, poly)
    assert 0.065 <= r["col_p95"] <= 0.085
    assert r["col_max"] == pytest.approx(0.08, abs=0.015)


def test_wall_penetration_rejects_a_bad_polygon():
    with pytest.raises(ValueError, match="room_polygon"):
        M.wall_penetration(np.zeros((3, 3)), np.zeros((2, 2)))


# ----------------------------------------------------------------------------- translation / yaw
def test_translation_029_passes_031_fails(cube_prior):
    case, ref = make_case(cube_prior)
    d = np.array([0.6, 0.8, 0.0])  # unit direction in the floor plane
    ok = M.evaluate(Pose(ref.pose.t + 0.29 * d, 0.0), case, ref)
    bad = M.evaluate(Placement(Pose(ref.pose.t + 0.31 * d, 0.0), 0.0, "x"), case, ref)
    assert ok["trans_err"] == pytest.approx(0.29) and ok["pass"]["trans"]
    assert bad["trans_err"] == pytest.approx(0.31) and not bad["pass"]["trans"]


def test_yaw_9_passes_11_fails_and_symmetry():
    r9, r11 = math.radians(9), math.radians(11)
    assert math.degrees(M.yaw_error(0.3 + r9, 0.3)) == pytest.approx(9)
    assert math.degrees(M.yaw_error(0.3 - r11, 0.3)) == pytest.approx(11)
    assert math.degrees(M.yaw_error(3.1, -3.1)) == pytest.approx(math.degrees(2 * math.pi - 6.2))  # across +-pi
    # 180 deg symmetry: a dining table turned by 189 deg is 9 deg off; a round table is never off
    assert M.symmetry_order("dining_table") == 2 and M.symmetry_order("round_table") == 0 and M.symmetry_order("chair") == 1
    assert math.degrees(M.yaw_error(math.pi + r9, 0.0, 2)) == pytest.approx(9)
    assert math.degrees(M.yaw_error(math.pi + r9, 0.0, 1)) == pytest.approx(171)
    assert M.yaw_error(1.234, 0.0, 0) == 0.0
    a = M.yaw_error(np.array([0.0, r9, -r11]), 0.0)
    assert np.allclose(np.degrees(a), [0, 9, 11])


def test_yaw_flags_through_evaluate(cube_prior):
    case, ref = make_case(cube_prior, category="dining_table")
    ok = M.evaluate(Pose(ref.pose.t, math.radians(9)), case, ref)
    bad = M.evaluate(Pose(ref.pose.t, math.radians(-11)), case, ref)
    flip = M.evaluate(Pose(ref.pose.t, math.radians(180 + 9)), case, ref)
    assert ok["pass"]["yaw"] and not bad["pass"]["yaw"]
    assert not flip["pass"]["yaw"] and flip["pass"]["yaw_sym"]


# ----------------------------------------------------------------------------- frustum
def test_frustum_reference_pose_inside_M(cube_prior):
    case, ref = make_case(cube_prior)
    m = M.evaluate(ref.pose, case, ref)
    assert m["frus_r"] == 0.0 and m["pass"]["frustum"]
    assert m["vis_px"] > 500 and m["hole_px"] == 0
    assert m["pass"]["overall"] and m["col_p95"] == 0.0 and m["e_z"] == 0.0


def test_frustum_object_half_outside_M(cube_prior):
    case, ref = make_case(cube_prior, mask_from="left")
    m = M.measure(ref.pose, case, ref)
    assert m["frus_r"] == pytest.approx(0.5, abs=0.06)
    assert not M.judge(m, M.LOOSE)["frustum"]


def test_frustum_occluded_part_does_not_count(cube_prior):
    # a tall box between the camera and the left part of the cube: M covers the visible part only, and the
    # hidden part, although it projects outside M, is behind the scene surface -> still r = 0
    occ = Box(Pose([-1.2, 0.25, 0.0], 0.0), (0.2, 0.4, 2.0))
    case, ref = make_case(cube_prior, occluder=occ)
    m = M.measure(ref.pose, case, ref)
    assert m["frus_r"] == 0.0
    assert m["proj_px"] > m["vis_px"] + 100  # part of the projection really is hidden
    # without the occluder in the scene the same M would be overflowed
    depth, _, rgb = BoxRoom((6.0, 5.0, 2.7)).render(case.scene.camera)
    scene_no_occ = SceneObservation(rgb, depth, case.scene.mask, case.scene.camera)
    m2 = M.measure(ref.pose, Case(scene_no_occ, cube_prior), ref)
    assert m2["frus_r"] > 0.1


def test_frustum_occluder_just_in_front_hides_at_the_3cm_tolerance(cube_prior):
    # a thin board 15 cm in front of the cube's left part: the part behind it is hidden at the metric's
    # 3 cm depth tolerance (r = 0); a tolerance wider than the gap would let it show outside M
    occ = Box(Pose([-0.45, 0.25, 0.0], 0.0), (0.1, 0.4, 2.0))
    case, ref = make_case(cube_prior, occluder=occ)
    m = M.measure(ref.pose, case, ref)
    assert m["frus_r"] == 0.0 and m["R_pred"] == [74, 48, 91, 76] and (m["vis_px"], m["proj_px"]) == (489, 642)
    wide = M.measure(ref.pose, case, ref, M.MetricConfig(depth_eps=0.5))
    assert wide["frus_r"] == 0.25 and wide["R_pred"] == [68, 48, 91, 76]


def test_frustum_sensor_holes_are_not_free_space(cube_prior):
    # M = left half; the right half of the object lands on pixels without a depth reading: not visible
    case, ref = make_case(cube_prior, mask_from="left")
    u0, v0, u1, v1 = case.scene.mask_rect
    w = u1 - u0
    case_h, _ = make_case(cube_prior, mask_from="left", holes=(0, 120, u1 + 1, min(u1 + 2 * w, 160)))
    m = M.measure(ref.pose, case_h, ref)
    assert m["hole_px"] > 100
    assert m["frus_r"] == 0.0


def test_frustum_nothing_visible_fails(cube_prior):
    case, ref = make_case(cube_prior)
    m = M.measure(Pose([0.0, 0.0, -5.0], 0.0), case, ref)  # far under the floor, behind the floor surface
    assert m["vis_px"] == 0 and m["frus_r"] == 1.0 and m["R_pred"] is None


# ----------------------------------------------------------------------------- furniture-furniture
def test_furniture_furniture_collision():
    obj = [{"category": "bed", "center": [1.0, 0.0, 0.3], "size": [1.0, 2.0, 0.6], "yaw": 0.0}]
    # cube whose +x face reaches 5 cm into the bed (bed spans x in [0.5, 1.5])
    pts = box_points(CUBE, Pose([0.5 - 0.25 + 0.05, 0.0, 0.0], 0.0))
    r = M.object_penetration(pts, obj)
    assert r["ff_pen"] == pytest.approx(0.05, abs=0.011) and r["ff_with"] == "bed"
    clear = M.object_penetration(box_points(CUBE, Pose([0.5 - 0.25 - 0.01, 0.0, 0.0], 0.0)), obj)
    assert clear["ff_pen"] == 0.0 and clear["ff_with"] is None
    # the bed turned by 90 deg spans x in [0, 2]: the whole cube is inside it, the deepest points 10 cm
    # under its top face
    rot = [{**obj[0], "yaw": math.pi / 2}]
    assert M.object_penetration(pts, rot)["ff_pen"] == pytest.approx(0.10, abs=0.011)
    assert M.object_penetration(pts, rot)["ff_frac"] == pytest.approx(0.5)  # bottom points lie on its face
    assert M.object_penetration(pts, [])["ff_pen"] == 0.0


def test_failed_case_fails_everything():
    assert not any(M.judge(None).values())


def test_measure_rejects_non_pose(cube_prior):
    case, ref = make_case(cube_prior)
    with pytest.raises(ValueError, match="pose"):
        M.measure([0, 0, 0], case, ref)


def test_orientation_kind():
    from gopi_geo.bench.metrics import orientation_kind

    assert orientation_kind("round_table", False) == "symmetric"
    assert orientation_kind("ceiling_lamp", None) == "symmetric"
    assert orientation_kind("dining_table", True) == "symmetric_180"
    assert orientation_kind("chair", True) == "free"
    assert orientation_kind("sofa", False) == "fixed"
    assert orientation_kind("sofa", None) == "unspecified"


def test_wilson_interval_matches_hand_computed_values():
    from gopi_geo.bench.metrics import wilson_interval

    # 0 of 10: the upper end is z^2 / (n + z^2); 10 of 10 mirrors it
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(3.841459 / 13.841459, abs=1e-6)
    lo, hi = wilson_interval(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(10 / 13.841459, abs=1e-6)
    # 5 of 10: the textbook (0.2366, 0.7634), symmetric about 0.5
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == (pytest.approx(0.23659, abs=1e-4), pytest.approx(0.76341, abs=1e-4))
    # the README's 92.7 % of 1,527: 91.3-93.9 %
    lo, hi = wilson_interval(0.927 * 1527, 1527)
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (91.3, 93.9)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
