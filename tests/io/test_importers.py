"""Real-capture importers: each depth format on tiny hand-made files with known metres, the
intrinsics and pose readers, the SUN RGB-D tilt math, gravity from an analytic floor, and
`gopi-geo import` end to end."""
from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from gopi_geo.cli import main
from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.gravity import angle_deg, estimate_gravity
from gopi_geo.io import importers as im
from gopi_geo.io import load_case
from gopi_geo.types import Camera

# 8 x 6 depth in millimetres with known values (1.0 .. 4.7 m, a zero = no reading)
MM = (1000 + 100 * np.arange(48)).reshape(6, 8).astype(np.uint16)
MM[0, 0] = 0


def _png16(a, path):
    Image.fromarray(np.asarray(a, np.uint16)).save(path)
    return path


def _rgb(path, w=8, h=6):
    Image.fromarray(np.full((h, w, 3), 90, np.uint8)).save(path)
    return path


def _frame(tmp_path, raw, fmt, K=None, w=8, h=6, **kw):
    name = "d.npy" if fmt == "npy" else "d.png"
    if fmt == "npy":
        np.save(tmp_path / name, raw)
    else:
        _png16(raw, tmp_path / name)
    K = im.intrinsics_from_values(4.0, 4.0, 3.5, 2.5) if K is None and not kw else K
    return im.read_frame(_rgb(tmp_path / "rgb.png", w, h), tmp_path / name, fmt, K=K, **kw)


def test_mm_depth_is_exact_metres(tmp_path):
    f = _frame(tmp_path, MM, "mm")
    np.testing.assert_array_equal(f.depth, (MM / 1000.0).astype(np.float32))
    assert f.depth.dtype == np.float32 and f.depth[0, 0] == 0 and f.depth[5, 7] == np.float32(5.7)
    assert f.rgb.shape == (6, 8, 3) and f.provenance["depth"]["format"] == "mm"


def test_tum_depth_is_value_over_5000(tmp_path):
    f = _frame(tmp_path, MM * 5, "tum")  # 5000 units per metre: 5 * mm
    np.testing.assert_array_equal(f.depth, (MM * 5 / 5000.0).astype(np.float32))
    assert f.depth[1, 0] == np.float32(1.8)


def test_sunrgbd_bit_rotation_known_values_and_round_trip(tmp_path):
    # stored = mm rotated left by 3 bits: 1 mm -> 8, 8193 mm -> 9 (its top bit wraps), 8191 mm -> 65528
    np.testing.assert_array_equal(im.sunrgbd_to_mm(np.array([8, 9, 65528, 0], np.uint16)), [1, 8193, 8191, 0])
    np.testing.assert_array_equal(im.mm_to_sunrgbd(np.array([1, 8193, 8191, 2723], np.uint16)), [8, 9, 65528, 21784])
    every = np.arange(65536, dtype=np.uint16)
    np.testing.assert_array_equal(im.mm_to_sunrgbd(im.sunrgbd_to_mm(every)), every)
    f = _frame(tmp_path, im.mm_to_sunrgbd(MM), "sunrgbd")
    np.testing.assert_array_equal(f.depth, (MM / 1000.0).astype(np.float32))
    assert f.depth[2, 3] == np.float32(2.9)


def test_arkit_4x3_upsampled_to_8x6_exactly_with_scaled_intrinsics(tmp_path):
    low = np.array([[1000, 1100, 1200, 1300], [2000, 2100, 2200, 2300], [3000, 3100, 3200, 0]], np.uint16)
    K_depth = im.intrinsics_from_values(3.0, 3.0, 1.5, 1.0)  # given for the 4x3 depth (auto-detected)
    f = _frame(tmp_path, low, "arkit", K=K_depth)
    expected = np.repeat(np.repeat(low / 1000.0, 2, 0), 2, 1).astype(np.float32)
    np.testing.assert_array_equal(f.depth, expected)
    assert f.depth.shape == (6, 8) and f.depth[5, 7] == 0 and f.depth[3, 2] == np.float32(2.1)
    np.testing.assert_array_equal(f.K, [[6.0, 0, 3.5], [0, 6.0, 2.5], [0, 0, 1]])  # (c + 0.5) * 2 - 0.5
    assert "scaled" in f.provenance["intrinsics"]
    # 7.5x (ARKit 256 -> 1920): output pixel centres map into the input; centre 7.5 / 7.5 goes right
    np.testing.assert_array_equal(im.upsample_nearest(np.array([[1, 2]]), 1, 15), [[1] * 7 + [2] * 8])
    np.testing.assert_array_equal(im.upsample_nearest(np.array([[1], [2]]), 15, 1)[:, 0], [1] * 7 + [2] * 8)
    f = _frame(tmp_path, low, "arkit", K=im.intrinsics_from_values(6.0, 6.0, 3.5, 2.5))  # given for the RGB
    np.testing.assert_array_equal(f.K, [[6.0, 0, 3.5], [0, 6.0, 2.5], [0, 0, 1]])
    with pytest.raises(GopiInputError, match="only --depth-format arkit"):
        _frame(tmp_path, low, "mm", K=K_depth)


def test_npy_and_out_of_range_readings_become_zero(tmp_path):
    d = (MM / 1000.0).astype(np.float32)
    d[1, 1], d[1, 2], d[1, 3], d[1, 4], d[1, 5] = np.nan, 20.0, 0.05, 0.1, 15.0
    f = _frame(tmp_path, d, "npy")
    assert (f.depth[1, 1], f.depth[1, 2], f.depth[1, 3]) == (0, 0, 0)  # NaN, beyond 15 m, nearer than 0.1 m
    assert (f.depth[1, 4], f.depth[1, 5]) == (np.float32(0.1), np.float32(15.0))  # the limits are readings
    mm = MM.copy()
    mm[2, :3] = [50, 16000, 99]
    f = _frame(tmp_path, mm, "mm")
    np.testing.assert_array_equal(f.depth[2, :4], [0, 0, 0, np.float32(mm[2, 3] / 1000.0)])
    assert f.provenance["depth"]["out_of_range_pixels"] == 3
    assert (im.MIN_DEPTH_M, im.MAX_DEPTH_M) == (0.1, 15.0)


def test_intrinsics_readers(tmp_path):
    want = [[529.5, 0, 365.0], [0, 529.5, 265.0], [0, 0, 1]]
    (tmp_path / "intrinsics.txt").write_text("529.500000 0.000000 365.000000\n0 529.5 265\n0 0 1\n")
    (tmp_path / "k.json").write_text(json.dumps({"fx": 529.5, "fy": 529.5, "cx": 365.0, "cy": 265.0}))
    np.save(tmp_path / "k.npy", np.array(want))
    for name in ("intrinsics.txt", "k.json", "k.npy"):
        K, prov = im.read_intrinsics(tmp_path / name)
        np.testing.assert_array_equal(K, want)
        assert prov["file"] == str(tmp_path / name)
    np.testing.assert_allclose(im.hfov_intrinsics(90.0, 8, 6), [[4.0, 0, 3.5], [0, 4.0, 2.5], [0, 0, 1]], atol=1e-12)
    (tmp_path / "bad.txt").write_text("1 2 3 4")
    with pytest.raises(GopiInputError, match="bad.txt: expected 9 numbers"):
        im.read_intrinsics(tmp_path / "bad.txt")
    (tmp_path / "bad.json").write_text(json.dumps({"fx": 1, "fy": 1}))
    with pytest.raises(GopiInputError, match="missing cx, cy"):
        im.read_intrinsics(tmp_path / "bad.json")
    assert im.parse_numbers("525,525,319.5,239.5", 4, "--K") == [525.0, 525.0, 319.5, 239.5]
    with pytest.raises(GopiInputError, match="--K"):
        im.parse_numbers("525,525", 4, "--K")


def _write_3x4(path, R):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(" ".join(f"{v:.9f}" for v in row) + " 0.0" for row in R))


def test_sunrgbd_extrinsics_pitch_down_30_gives_forward_30_below_horizontal(tmp_path):
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    Rtilt = np.array([[1.0, 0, 0], [0, c, s], [0, -s, c]])  # SUN axes (x right, y forward, z up) tilted
    _write_3x4(tmp_path / "extrinsics" / "20140101000000.txt", np.eye(3))  # an older annotation
    _write_3x4(tmp_path / "extrinsics" / "20150101000000.txt", Rtilt)  # the latest one is used
    R, prov = im.read_sunrgbd_extrinsics(tmp_path / "extrinsics")
    assert prov["file"].endswith("20150101000000.txt")
    T = im.pose_from_sunrgbd(R)
    fwd = T[:3, :3] @ [0, 0, 1.0]  # the optical axis in the world
    np.testing.assert_allclose(fwd, [0, c, -s], atol=1e-9)
    assert np.degrees(np.arcsin(fwd[2])) == pytest.approx(-30.0, abs=1e-6)
    np.testing.assert_allclose(T[:3, :3] @ [1.0, 0, 0], [1, 0, 0], atol=1e-9)  # image x stays horizontal
    np.testing.assert_allclose(T[:3, :3] @ [0, -1.0, 0], [0, s, c], atol=1e-9)  # image up leans forward
    np.testing.assert_array_equal(T[:3, 3], [0, 0, 0])
    cam = Camera(np.array([[4.0, 0, 3.5], [0, 4.0, 2.5], [0, 0, 1]]), T, 8, 6)
    # the centre ray at 3 m depth hits a floor 1.5 m below the camera
    assert cam.backproject(np.array([3.5, 2.5]), np.array(3.0))[2] == pytest.approx(-1.5, abs=1e-9)


def test_pose_files_4x4_and_tum_line_agree(tmp_path):
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 degrees about z
    T[:3, 3] = [1.0, 2.0, 1.5]
    (tmp_path / "frame-000000.pose.txt").write_text("\n".join(" ".join(f"{v:.6e}" for v in r) for r in T))
    h = np.sqrt(0.5)
    (tmp_path / "tum.txt").write_text(f"1305031102.175304 1.0 2.0 1.5 0 0 {h} {h}\n")
    for name in ("frame-000000.pose.txt", "tum.txt"):
        got, _ = im.read_pose(tmp_path / name)
        np.testing.assert_allclose(got, T, atol=1e-12)
    (tmp_path / "shear.txt").write_text("1 0.5 0 0  0 1 0 0  0 0 1 0  0 0 0 1")
    with pytest.raises(GopiInputError, match="shear.txt: the 3x3 block is not a rotation"):
        im.read_pose(tmp_path / "shear.txt")


def _render(K, T, W, H, wall_y=None, table=None):
    """Depth (H, W) along camera z of a floor z = 0, optionally a wall y = wall_y and a table top
    (z, x0, x1, y0, y1) seen by camera T, and (H, W) bool: the pixel sees the floor."""
    v, u = np.mgrid[0:H, 0:W].astype(float)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], -1) @ T[:3, :3].T
    c = T[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(rays[..., 2] < 0, -c[2] / rays[..., 2], np.inf)
        t_wall = np.where(rays[..., 1] > 0, (wall_y - c[1]) / rays[..., 1], np.inf) if wall_y else np.inf + t
        if table is not None:
            tt = np.where(rays[..., 2] < 0, (table[0] - c[2]) / rays[..., 2], np.inf)
            x, y = c[0] + tt * rays[..., 0], c[1] + tt * rays[..., 1]
            t_wall = np.minimum(t_wall, np.where((x > table[1]) & (x < table[2]) & (y > table[3]) & (y < table[4]),
                                                 tt, np.inf))
    floor = np.isfinite(t) & (t <= t_wall)
    t = np.minimum(t, t_wall)
    return np.where(np.isfinite(t), t, 0.0).astype(np.float32), floor


def _camera_T(pitch_deg, roll_deg, height):
    """Camera looking along +y, pitched down by pitch_deg, rolled by roll_deg, at (0, 0, height)."""
    p, r = np.radians(pitch_deg), np.radians(roll_deg)
    upright = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # camera x, y, z in the world
    Rx = np.array([[1, 0, 0], [0, np.cos(p), np.sin(p)], [0, -np.sin(p), np.cos(p)]])  # pitch down
    Rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])  # roll about the axis
    T = np.eye(4)
    T[:3, :3] = Rx @ upright @ Rz
    T[:3, 3] = [0, 0, height]
    return T


def test_gravity_from_an_analytic_floor_and_wall_within_1_degree():
    W, H = 160, 120
    K = np.array([[100.0, 0, 79.5], [0, 100.0, 59.5], [0, 0, 1]])
    T = _camera_T(25.0, 8.0, 1.3)
    depth, floor = _render(K, T, W, H, wall_y=4.0, table=(0.7, -0.8, 0.6, 1.6, 2.6))  # a large table top
    assert 0.3 < floor.mean() < 0.9 and (depth > 0).all()  # floor, wall and table are seen
    up_true = T[:3, :3].T @ [0, 0, 1.0]
    noisy = depth + np.random.default_rng(0).normal(0, 0.003, depth.shape).astype(np.float32) * (depth > 0)
    assert angle_deg(estimate_gravity(noisy, K).up_camera, up_true) < 1.0  # 3 mm sensor noise
    g = estimate_gravity(depth, K)
    assert angle_deg(g.up_camera, up_true) < 1.0
    assert g.camera_height == pytest.approx(1.3, abs=0.01)
    assert g.provenance["method"] == "ransac_plane" and g.provenance["floor_source"] == "lowest_plane"
    assert g.provenance["forward_elevation_deg"] == pytest.approx(-25.0, abs=0.2)  # roll keeps the optical axis
    roll = np.degrees(np.arcsin(-np.sin(np.radians(8.0)) * np.cos(np.radians(25.0))))  # camera x's elevation
    assert g.provenance["roll_deg"] == pytest.approx(roll, abs=0.2)
    cam = Camera(K, g.T_world_from_camera, W, H)
    P, _, _ = cam.backproject_depth(depth, floor)
    assert np.abs(P[:, 2]).max() < 0.03  # the floor lands on z = 0 (a 1 degree tilt at 1.7 m is 3 cm)
    assert g.T_world_from_camera[2, 3] == pytest.approx(1.3, abs=0.01)


def _run(*args):
    return CliRunner().invoke(main, ["import", *[str(a) for a in args]])


def test_import_cli_writes_a_loadable_case(tmp_path):
    W, H = 96, 72
    K = np.array([[60.0, 0, 47.5], [0, 60.0, 35.5], [0, 0, 1]])
    depth, _ = _render(K, _camera_T(20.0, 0.0, 1.4), W, H, wall_y=5.0)
    mm = np.round(depth * 1000).astype(np.uint16)
    _png16(mm, tmp_path / "d.png")
    _rgb(tmp_path / "c.png", W, H)
    out = tmp_path / "case"
    res = _run(tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm", "--K", "60,60,47.5,35.5",
               "--mask", "30,40,60,71", "--category", "chair", "--out", out)
    assert res.exit_code == 0, res.output
    case = load_case(out)
    np.testing.assert_array_equal(case.scene.camera.K, K)
    assert case.scene.mask_rect == (30, 40, 60, 71) and case.scene.mask.sum() == 31 * 32
    keep = ~case.scene.mask
    np.testing.assert_array_equal(case.scene.depth[keep], (mm / 1000.0).astype(np.float32)[keep])
    assert (case.furniture.category, case.furniture.support) == ("chair", "floor")
    assert case.furniture.mesh is not None
    rec = json.loads((out / "scene" / "import.json").read_text())
    assert rec["pose"]["source"] == "scene_gravity" and rec["pose"]["camera_height_m"] == pytest.approx(1.4, abs=0.01)
    assert rec["mask"]["rect"] == [30, 40, 60, 71] and rec["depth"]["format"] == "mm"
    assert case.scene.camera.center[2] == pytest.approx(1.4, abs=0.01)

    c, s = np.cos(np.radians(20)), np.sin(np.radians(20))
    _write_3x4(tmp_path / "extrinsics" / "1.txt", [[1, 0, 0], [0, c, s], [0, -s, c]])
    res = _run(tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm", "--K", "60,60,47.5,35.5",
               "--mask", "30,40,60,71", "--category", "nightstand", "--extrinsics", tmp_path / "extrinsics",
               "--furniture", out / "furniture", "--out", tmp_path / "case2")
    assert res.exit_code == 0, res.output
    rec = json.loads((tmp_path / "case2" / "scene" / "import.json").read_text())
    assert rec["pose"]["source"] == "sunrgbd_extrinsics" and rec["pose"]["scene_up_angle_deg"] < 1.0
    assert rec["furniture"]["source"] == "folder" and rec["furniture"]["category_in_folder"] == "chair"
    assert load_case(tmp_path / "case2").furniture.category == "nightstand"
    np.testing.assert_allclose(load_case(tmp_path / "case2").scene.camera.T_world_from_camera[:3, :3],
                               _camera_T(20.0, 0.0, 0.0)[:3, :3], atol=1e-9)


def test_import_cli_errors_exit_2_naming_the_path_once(tmp_path):
    _png16(MM, tmp_path / "d.png")
    _rgb(tmp_path / "c.png")
    base = ["--K", "4,4,3.5,2.5", "--mask", "2,2,4,4", "--category", "chair", "--out", tmp_path / "o"]
    res = _run(tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "kinect", *base)
    assert res.exit_code == 2 and "--depth-format" in res.output and "kinect" in res.output
    missing = tmp_path / "nope.png"
    res = _run(tmp_path / "c.png", missing, "--depth-format", "mm", *base)
    assert res.exit_code == 2 and res.output.count(str(missing)) == 1 and "file is missing" in res.output
    res = _run(tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm", *base[:2], "--mask", "2,2,9,4",
               *base[4:])
    assert res.exit_code == 2 and "error: --mask" in res.output
    res = _run(tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm", *base[:-4], "--category", "ufo",
               "--out", tmp_path / "o")
    assert res.exit_code == 2 and "error: --category" in res.output and not (tmp_path / "o").exists()


def test_import_cli_category_decides_support_and_out_must_be_empty(tmp_path):
    W, H = 96, 72
    depth, _ = _render(np.array([[60.0, 0, 47.5], [0, 60.0, 35.5], [0, 0, 1]]), _camera_T(20.0, 0.0, 1.4), W, H,
                       wall_y=5.0)
    _png16(np.round(depth * 1000).astype(np.uint16), tmp_path / "d.png")
    _rgb(tmp_path / "c.png", W, H)
    base = [tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm", "--K", "60,60,47.5,35.5",
            "--mask", "30,10,60,40"]
    assert _run(*base, "--category", "chair", "--out", tmp_path / "a").exit_code == 0
    # a chair's furniture folder imported as a ceiling lamp hangs from the ceiling
    res = _run(*base, "--category", "pendant_lamp", "--furniture", tmp_path / "a" / "furniture", "--out", tmp_path / "b")
    assert res.exit_code == 0, res.output
    f = load_case(tmp_path / "b").furniture
    assert (f.category, f.support) == ("pendant_lamp", "ceiling")
    res = _run(*base, "--category", "ufo", "--furniture", tmp_path / "a" / "furniture", "--out", tmp_path / "c")
    assert res.exit_code == 2 and "error: --category" in res.output
    # an old case in --out is never mixed with the new one
    res = _run(*base, "--category", "nightstand", "--out", tmp_path / "a")
    assert res.exit_code == 2 and "not empty" in res.output
    (tmp_path / "a" / "reference.json").write_text("{}")
    res = _run(*base, "--category", "nightstand", "--out", tmp_path / "a", "--force")
    assert res.exit_code == 0 and not (tmp_path / "a" / "reference.json").exists()
    assert load_case(tmp_path / "a").furniture.category == "nightstand"


def _scene_files(tmp_path):
    W, H = 96, 72
    depth, _ = _render(np.array([[60.0, 0, 47.5], [0, 60.0, 35.5], [0, 0, 1]]), _camera_T(20.0, 0.0, 1.4), W, H,
                       wall_y=5.0)
    _png16(np.round(depth * 1000).astype(np.uint16), tmp_path / "d.png")
    _rgb(tmp_path / "c.png", W, H)
    return [tmp_path / "c.png", tmp_path / "d.png", "--depth-format", "mm"]


def test_import_cli_refuses_what_the_case_reader_would_refuse(tmp_path):
    files = _scene_files(tmp_path)
    m = ["--mask", "30,10,60,40"]
    # a principal point 50,000 px off, a 1e-9 degree field of view: refused here, not at placement time
    res = _run(*files, "--K", "60,60,50000,35.5", *m, "--category", "chair", "--out", tmp_path / "a")
    assert res.exit_code == 2 and res.output.strip() == (
        "error: --K: principal point (50000, 35.5) px lies outside the 96x72 image")
    res = _run(*files, "--hfov", "1e-9", *m, "--category", "chair", "--out", tmp_path / "a")
    assert res.exit_code == 2 and res.output.startswith("error: --hfov: fx = ") and not (tmp_path / "a").exists()
    # categories are read as the case reader reads them: case-insensitive, 'other' only with a furniture
    res = _run(*files, "--K", "60,60,47.5,35.5", *m, "--category", "Chair", "--out", tmp_path / "a")
    assert res.exit_code == 0, res.output
    assert load_case(tmp_path / "a").furniture.category == "chair"
    res = _run(*files, "--K", "60,60,47.5,35.5", *m, "--category", "other", "--out", tmp_path / "b")
    assert res.exit_code == 2 and res.output.strip() == (
        "error: --category: 'other' has no catalogue instance: give --furniture FOLDER")
    res = _run(*files, "--K", "60,60,47.5,35.5", *m, "--category", "OTHER", "--furniture", tmp_path / "a" / "furniture",
               "--out", tmp_path / "b")
    assert res.exit_code == 0, res.output
    assert load_case(tmp_path / "b").furniture.category == "other"


def test_import_cli_a_failed_write_leaves_no_half_case_and_the_old_one_intact(tmp_path, monkeypatch):
    import errno

    import gopi_geo.io

    files = _scene_files(tmp_path) + ["--K", "60,60,47.5,35.5", "--mask", "30,10,60,40"]
    assert _run(*files, "--category", "chair", "--out", tmp_path / "old").exit_code == 0
    before = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    real = gopi_geo.io.save_case

    def full_disk(case, folder):  # writes part of the case, then the disk is full
        (folder / "scene").mkdir(parents=True)
        (folder / "scene" / "rgb.png").write_bytes(b"half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(gopi_geo.io, "save_case", full_disk)
    res = _run(*files, "--category", "nightstand", "--out", tmp_path / "new")
    assert res.exit_code == 2 and res.output.strip() == (
        f"error: --out: cannot write the case to {tmp_path / 'new'}: No space left on device")
    res = _run(*files, "--category", "nightstand", "--out", tmp_path / "old", "--force")
    assert res.exit_code == 2 and "No space left on device" in res.output
    # nothing new on disk (no half case, no hidden temporary folder), the old case untouched
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) == before
    assert load_case(tmp_path / "old").furniture.category == "chair"
    monkeypatch.setattr(gopi_geo.io, "save_case", real)
    assert _run(*files, "--category", "nightstand", "--out", tmp_path / "old", "--force").exit_code == 0
    assert load_case(tmp_path / "old").furniture.category == "nightstand"
