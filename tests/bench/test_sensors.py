"""The hard preset's models of real sensors, users and capture apps, on analytic inputs."""
from __future__ import annotations

import numpy as np
import pytest

from gopi_geo.bench.boxroom import look_at
from gopi_geo.bench.generator import sensors as S


def _plane(z=2.0, shape=(96, 128)):
    return np.full(shape, z, np.float32), np.ones(shape, np.float32)


def test_kinect_v1_quantises_disparity_and_drops_edges_and_range():
    d, inc = _plane(2.0)
    d[:, 64:] = 3.0  # a depth edge at column 64
    d[:5] = 6.0      # beyond the 4.5 m range
    out = S.sensor_depth(d, inc, "kinect_v1", np.random.default_rng(0))
    ok = out[10:, :60][out[10:, :60] > 0]
    steps = S.SensorModels().kinect1_fb / ok  # every reading is FB / integer
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    assert np.all(out[:5] == 0) and np.all(out[10:, 62:66] == 0)  # out of range, the edge's shadow
    assert 0.002 < np.std(ok) < 0.02 and abs(np.mean(ok) - 2.0) < 0.01


def test_kinect_v2_flying_pixels_lie_between_the_surfaces():
    d, inc = _plane(2.0)
    d[:, 64:] = 3.0
    out = S.sensor_depth(d, inc, "kinect_v2", np.random.default_rng(1))
    edge = out[:, 63][out[:, 63] > 0]  # the near side of the edge
    assert np.mean((edge > 2.05) & (edge < 2.95)) > 0.8  # mixed depths, neither surface
    assert np.all(np.abs(out[:, 65][out[:, 65] > 0] - 3.0) < 0.03)  # the far side keeps its own
    flat = out[:, :50][out[:, :50] > 0]
    assert np.std(flat) == pytest.approx(0.0015 + 0.0015 * 2.0, rel=0.15)


def test_phone_lidar_is_low_resolution_upsampled():
    d, inc = _plane(1.5, (480, 640))
    d += np.linspace(0, 1, 640, dtype=np.float32)[None]  # a slanted wall
    out = S.sensor_depth(d, inc, "phone_lidar", np.random.default_rng(2))
    rows = [len(np.unique(out[r][out[r] > 0])) for r in range(0, 480, 40)]
    assert max(rows) <= 256  # at most one value per LiDAR column
    blocks = out[:5, :5]  # 480 / 192 = 2.5 rows and 640 / 256 = 2.5 columns per LiDAR sample
    assert len(np.unique(blocks[blocks > 0])) <= 4


def test_realsense_has_hole_blobs_and_millimetre_steps():
    d, inc = _plane(2.5)
    out = S.sensor_depth(d, inc, "realsense", np.random.default_rng(3))
    ok = out[out > 0]
    np.testing.assert_allclose(ok * 1000, np.round(ok * 1000), atol=1e-3)
    assert 0.02 < np.mean(out == 0) < 0.4


def test_unknown_sensor_is_refused():
    d, inc = _plane()
    with pytest.raises(ValueError, match="unknown sensor"):
        S.sensor_depth(d, inc, "sonar", np.random.default_rng(0))


def test_rough_rect_pads_each_side_on_its_own_and_sometimes_cuts_in():
    rng = np.random.default_rng(4)
    box = (100, 80, 199, 179)  # 100 x 100 px
    pads, tight = [], 0
    for _ in range(400):
        u0, v0, u1, v1 = S.rough_rect(box, (640, 480), rng, (0.0, 0.3), 0.25, (0.02, 0.06))
        p = np.array([100 - u0, u1 - 199, 80 - v0, v1 - 179]) / 100.0
        pads.append(p)
        tight += bool((p < 0).any())
    P = np.array(pads)
    assert P.max() <= 0.31 and P.min() >= -0.07
    assert 0.18 < tight / 400 < 0.32  # a quarter too tight on one side
    assert np.std(P[:, 0] - P[:, 1]) > 0.05  # sides padded independently: M is offset
    clipped = np.array([S.rough_rect((0, 0, 60, 40), (64, 48), rng, (0.0, 0.3), 0.25, (0.02, 0.06)) for _ in range(50)])
    assert clipped.min() >= 0 and clipped[:, 2].max() <= 63 and clipped[:, 3].max() <= 47  # inside the image
    assert np.mean(clipped[:, 2] == 63) > 0.5  # a pad beyond the border is cut there


def test_tilted_camera_keeps_the_pivot_and_tilts_up_by_at_most_max_deg():
    cam = look_at([0.0, 0.0, 1.5], [3.0, 0.0, 0.5], 160, 120, 70.0)
    pivot = np.array([3.0, 0.0, 0.0])
    for seed in range(20):
        t = S.tilted_camera(cam, pivot, 2.0, np.random.default_rng(seed))
        # the pivot has the same camera-frame coordinates in both (the error rotates the world about it)
        np.testing.assert_allclose(t.world_to_camera(pivot), cam.world_to_camera(pivot), atol=1e-9)
        R = t.R_world_from_camera @ cam.R_world_from_camera.T
        angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
        assert angle <= 2.0 + 1e-9
        assert R[2, 2] == pytest.approx(np.cos(np.radians(angle)), abs=1e-12)  # about a horizontal axis: a tilt


def test_reported_intrinsics_are_off_by_at_most_the_limits():
    cam = look_at([0.0, 0.0, 1.5], [3.0, 0.0, 0.5], 160, 120, 70.0)
    r = S.reported_intrinsics(cam, 0.02, 3.0, np.random.default_rng(5))
    assert abs(r.fx / cam.fx - 1) <= 0.02 and r.fx / cam.fx == pytest.approx(r.fy / cam.fy)
    assert abs(r.cx - cam.cx) <= 3.0 and abs(r.cy - cam.cy) <= 3.0
    np.testing.assert_array_equal(r.T_world_from_camera, cam.T_world_from_camera)


def test_generator_config_refuses_unknown_models():
    from gopi_geo.bench.generator.generate import GeneratorConfig
    from gopi_geo.errors import GopiInputError

    with pytest.raises(GopiInputError, match="mask_model"):
        GeneratorConfig(mask_model="loose")
    with pytest.raises(GopiInputError, match="sensors"):
        GeneratorConfig(sensors=("sonar",))
