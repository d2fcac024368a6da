"""Fuzz suite (issue 19): malformed and extreme cases through the case reader and the placement entry
point. The outcome is a GopiInputError or a Placement, never another exception, and the placement
allocates a bounded amount of memory; plus the named faults of the issue as regression tests.

Deterministic (hypothesis derandomized, no example database), small images (a 160x120 scene, 64x64
furniture views), few examples, no deadline: about a minute on 2 cores.
"""
from __future__ import annotations

import json
import shutil
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gopi_geo
from gopi_geo import furniture as fur
from gopi_geo.errors import GopiInputError
from gopi_geo.io import Case, load_case, save_case
from gopi_geo.io.images import write_depth, write_mask
from gopi_geo.methods import run_method
from gopi_geo.types import Placement

FUZZ = settings(max_examples=30, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
MAX_TRACED_MB = 400.0  # peak NumPy / Python allocation of one placement of a fuzzed small case


@pytest.fixture(scope="module")
def base(tmp_path_factory, scene, box_views):
    """A valid small case on disk: the box room scene and a cabinet fused from three views."""
    d = tmp_path_factory.mktemp("fuzz") / "base"
    save_case(Case(scene, fur.from_views(box_views, "cabinet")), d)
    return d


@pytest.fixture()
def work(tmp_path_factory):
    """A fresh folder per example (hypothesis reuses function fixtures across examples)."""
    return lambda: tmp_path_factory.mktemp("ex")


def _copy(base: Path, work) -> Path:
    d = work() / "case"
    shutil.copytree(base, d)
    return d


def outcome(case_dir: Path) -> str:
    """'read error' / 'place error' (a GopiInputError) / 'feasible' / 'infeasible'; any other
    exception fails the test, and so does a placement allocating more than MAX_TRACED_MB."""
    try:
        case = load_case(case_dir)
    except GopiInputError as exc:
        assert str(exc) and exc.field
        return "read error"
    tracemalloc.start()
    try:
        pl = run_method("geo", case.scene, case.furniture, seed=0)
    except GopiInputError as exc:
        assert str(exc) and exc.field
        return "place error"
    finally:
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    assert peak < MAX_TRACED_MB, f"placement allocated {peak:.0f} MB"
    assert isinstance(pl, Placement) and np.all(np.isfinite(pl.pose.t))
    assert not (pl.warnings and pl.feasible)
    return "feasible" if pl.feasible else "infeasible"


def test_the_base_case_places(base):
    assert outcome(base) == "feasible"


# ----------------------------------------------------------------------------- strategies
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12),
                    st.sampled_from([0, 1, -1, 1e-9, 1e9, 1e308, -0.0, 65535, 2**31, 2**63]))
JSONISH = st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=4),
                    st.lists(NUMBERS, max_size=4), st.lists(st.lists(NUMBERS, min_size=3, max_size=4), min_size=3, max_size=4))


@FUZZ
@given(key=st.sampled_from(["width", "height", "K", "T_world_from_camera", "extra"]),
       value=JSONISH, entry=st.tuples(st.integers(0, 3), st.integers(0, 3), NUMBERS), mode=st.integers(0, 4),
       factor=st.floats(0.2, 5.0))
def test_fuzz_scene_camera(base, work, key, value, entry, mode, factor):
    d = _copy(base, work)
    p = d / "scene" / "camera.json"
    cam = json.loads(p.read_text())
    if mode == 0:
        cam[key] = value
    elif mode == 1:
        cam.pop(key, None)
    elif mode == 2:  # one matrix entry of K or T
        i, j, v = entry
        m = cam["K"] if key in ("K", "width") else cam["T_world_from_camera"]
        if i < len(m) and j < len(m[i]):
            m[i][j] = v
    elif mode == 3:
        p.write_text(json.dumps(value))
        cam = None
    else:  # a plausible-looking change of the intrinsics: one of fx, fy, cx, cy scaled
        i, j = [(0, 0), (1, 1), (0, 2), (1, 2)][entry[0]]
        cam["K"][i][j] *= factor
    if cam is not None:
        p.write_text(json.dumps(cam))
    outcome(d)


@FUZZ
@given(mode=st.sampled_from(["const_png", "noise_png", "scale", "npy_const", "npy_shape", "npy_dtype", "garbage",
                             "sparse"]),
       value=st.one_of(st.integers(0, 65535), st.sampled_from([float("nan"), float("inf"), -1.0, 1e-9, 1e9, 14.99, 15.01])),
       factor=st.floats(1e-4, 1e4), seed=st.integers(0, 2**16))
def test_fuzz_scene_depth(base, work, scene, mode, value, factor, seed):
    d = _copy(base, work)
    p = d / "scene" / "depth.png"
    rng = np.random.default_rng(seed)
    H, W = scene.depth.shape
    v = float(value)
    if mode == "const_png":
        write_depth(np.full((H, W), min(abs(v), 65.535) if np.isfinite(v) else 0.0), p)
    elif mode == "noise_png":
        write_depth(rng.uniform(0, 65.535, (H, W)), p)
    elif mode == "scale":
        write_depth(np.clip(scene.depth * factor, 0, 65.535), p)
    elif mode == "sparse":  # a few valid pixels only
        dd = np.zeros((H, W))
        idx = rng.integers(0, H * W, int(factor * 7) % 4000)
        dd.reshape(-1)[idx] = 2.0
        write_depth(dd, p)
    else:
        p.unlink()
        q = d / "scene" / "depth.npy"
        if mode == "npy_const":
            np.save(q, np.full((H, W), v, np.float32))
        elif mode == "npy_shape":
            np.save(q, np.full((H + seed % 3, W, 1 + seed % 2), 2.0, np.float32))
        elif mode == "npy_dtype":
            np.save(q, (scene.depth * 1000).astype([np.int32, np.uint16, bool, np.float16][seed % 4]))
        else:
            q.write_bytes(rng.bytes(seed % 200))
    outcome(d)


@FUZZ
@given(rect=st.tuples(st.integers(-5, 170), st.integers(-5, 130), st.integers(-5, 170), st.integers(-5, 130)),
       density=st.sampled_from([0.0, 0.001, 0.5, 0.999, 1.0]), seed=st.integers(0, 100), mode=st.integers(0, 3))
def test_fuzz_scene_mask(base, work, scene, rect, density, seed, mode):
    d = _copy(base, work)
    H, W = scene.mask.shape
    if mode == 0:
        m = np.zeros((H, W), bool)
        u0, v0, u1, v1 = rect
        m[max(v0, 0):max(v1, 0), max(u0, 0):max(u1, 0)] = True
    elif mode == 1:
        m = np.random.default_rng(seed).random((H, W)) < density
    elif mode == 2:
        m = np.ones((H + seed % 2, W), bool)
        m[seed % H, seed % W] = False  # all but one pixel (wrong size every other time)
    else:  # all but a band of rows or columns: just enough depth to pass validation, little to analyse
        m = np.ones((H, W), bool)
        w = 3 + seed % 10
        if seed % 2:
            m[:, rect[0] % (W - w):rect[0] % (W - w) + w] = False
        else:
            m[rect[1] % (H - w):rect[1] % (H - w) + w] = False
    write_mask(m, d / "scene" / "mask.png")
    outcome(d)


@FUZZ
@given(category=st.one_of(st.text(max_size=12), st.sampled_from(["Chair", "CHAIR", "ceiling lamp", "other", "sofa ",
                                                                 "spaceship", ""]), st.integers(), st.none()),
       support=st.one_of(st.sampled_from(["floor", "ceiling", "Floor", "wall"]), JSONISH), drop=st.booleans())
def test_fuzz_meta(base, work, category, support, drop):
    d = _copy(base, work)
    meta = {"category": category, "support": support}
    if drop:
        meta.pop("support")
    (d / "furniture" / "meta.json").write_text(json.dumps(meta))
    outcome(d)


@FUZZ
@given(n=st.integers(0, 80), log_scale=st.floats(-4, 3), offset=st.floats(-1e3, 1e3), seed=st.integers(0, 100),
       special=st.sampled_from([None, "nan", "inf", "flat", "line"]))
def test_fuzz_furniture_points(base, work, n, log_scale, offset, seed, special):
    d = _copy(base, work)
    f = d / "furniture"
    shutil.rmtree(f / "views")
    P = np.random.default_rng(seed).uniform(-0.5, 0.5, (n, 3)) * 10.0**log_scale + offset * (seed % 2)
    if special == "nan" and n:
        P[0, 0] = np.nan
    elif special == "inf" and n:
        P[:, 2] = np.inf
    elif special == "flat":
        P[:, 2] = 0.0
    elif special == "line":
        P[:, 1:] = 0.0
    header = f"ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    (f / "points.ply").write_text(header + "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in P.tolist()))
    outcome(d)


@FUZZ
@given(view=st.integers(0, 2), what=st.sampled_from(["depth_scale", "depth_zero", "delete", "garbage", "size",
                                                     "camera_K", "camera_T", "mask_empty", "npy_too"]),
       factor=st.floats(1e-3, 1e3), seed=st.integers(0, 100))
def test_fuzz_furniture_views(base, work, box_views, view, what, factor, seed):
    d = _copy(base, work)
    v = d / "furniture" / "views"
    src = box_views[view]
    name = {"depth_scale": "depth.png", "depth_zero": "depth.png", "delete": ["rgb.png", "depth.png", "mask.png",
            "camera.json"][seed % 4], "garbage": ["rgb.png", "depth.png", "mask.png", "camera.json"][seed % 4],
            "size": "depth.png", "camera_K": "camera.json", "camera_T": "camera.json", "mask_empty": "mask.png",
            "npy_too": "depth.npy"}[what]
    p = v / f"{view:02d}_{name}"
    if what == "depth_scale":
        write_depth(np.clip(src.depth * factor, 0, 65.535), p)
    elif what == "depth_zero":
        write_depth(np.zeros_like(src.depth), p)
    elif what == "delete":
        p.unlink()
    elif what == "garbage":
        p.write_bytes(np.random.default_rng(seed).bytes(seed))
    elif what == "size":
        write_depth(np.full((src.depth.shape[0] + 1 + seed % 5, src.depth.shape[1]), 2.0), p)
    elif what in ("camera_K", "camera_T"):
        cam = json.loads(p.read_text())
        key = "K" if what == "camera_K" else "T_object_from_camera"
        cam[key][seed % 3][seed % 3] = float(factor) * (-1) ** seed
        p.write_text(json.dumps(cam))
    elif what == "mask_empty":
        write_mask(np.zeros(src.depth.shape, bool), p)
    else:
        np.save(p, src.depth)
    outcome(d)


# ----------------------------------------------------------------------------- the issue's named faults
def _named():
    from gopi_geo.bench.perf_worst_inputs import INPUTS

    return INPUTS


EXPECTED = {  # input -> (outcome, what the error or the warning names)
    "example (valid)": ("feasible", ""),
    "uniform-noise depth": ("read error", "scene/depth.png (depth): median depth 32.76 m is beyond the 15 m indoor range"),
    "noise 0.1-15 m (passes validation)": ("place error", "depth: not a depth map: the median relative step between "
                                                          "neighbouring pixels is 0.97 (at most 0.2): noise?"),
    "all 65.535 m depth": ("read error", "scene/depth.png (depth): median depth 65.54 m is beyond the 15 m indoor range"),
    "mm saved as float32 m (.npy)": ("read error", "scene/depth.npy (depth): median depth 1855 m"),
    "constant 1 km (.npy)": ("read error", "scene/depth.npy (depth): median depth 1000 m"),
    "fy = 1e-9": ("read error", "scene/camera.json: K: fy = 1e-09 px gives a 180 degree field of view"),
    "fx = fy = 1e6": ("read error", "scene/camera.json: K: fx = 1e+06 px gives a 0.0367 degree field of view"),
    "principal point 50,000 px off": ("read error", "scene/camera.json: K: principal point (50000, 239.5) px lies outside"),
    "mask all but one pixel": ("place error", "depth: only 1 valid depth pixel outside the mask (at least 500 needed)"),
    "one valid depth pixel": ("place error", "depth: only 1 valid depth pixel outside the mask (at least 2654 needed)"),
    "camera rolled 90 deg": ("infeasible", "camera.T_world_from_camera: the image's up is 90 degrees from world +z"),
    "camera upside down": ("infeasible", "camera.T_world_from_camera: the image's up is 180 degrees from world +z"),
    "100 m chair": ("place error", "furniture.size: 57.5 x 54.7 x 89.1 m: does not fit in a room"),
    "1 mm chair": ("place error", "furniture.size: 0.000525 x 0.000496 x 0.000144 m: smaller than 0.05 m"),
    "single-point furniture": ("place error", "furniture.points: only 1 fused point (at least 30)"),
    "one view's depth x30": ("read error", "views/01_* (view.depth): median depth 37.08 m is beyond the 15 m indoor range"),
    "depth.png and depth.npy": ("read error", "scene/depth.npy: both depth.png and depth.npy exist"),
    "category 'spaceship'": ("read error", "furniture/meta.json: category: unknown category 'spaceship'"),
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_the_issue_s_named_faults(name, tmp_path):
    INPUTS = _named()
    d = tmp_path / "case"
    shutil.copytree(Path(gopi_geo.__file__).parent / "data" / "example_case", d)
    INPUTS[name](d)
    want, text = EXPECTED[name]
    try:
        case = load_case(d)
    except GopiInputError as exc:
        got, msg = "read error", str(exc)
    else:
        try:
            pl = run_method("geo", case.scene, case.furniture, seed=0)
            got, msg = ("feasible" if pl.feasible else "infeasible"), " | ".join(pl.warnings)
        except GopiInputError as exc:
            got, msg = "place error", str(exc)
    assert got == want and text in msg, (got, msg)


def test_writing_an_empty_point_cloud_is_an_error(tmp_path):
    # found by the fuzz suite: trimesh's PLY writer raised a broadcasting ValueError for 0 points
    from gopi_geo.io.meshio import write_points

    with pytest.raises(GopiInputError, match=r"^points: expected a non-empty Nx3 array to write, got shape \(0, 3\)$"):
        write_points(np.zeros((0, 3)), np.zeros((0, 3), np.uint8), tmp_path / "p.ply")
    with pytest.raises(GopiInputError, match=r"^colors: expected shape 2x3 \(one per point\), got \(3, 3\)$"):
        write_points(np.zeros((2, 3)), np.zeros((3, 3), np.uint8), tmp_path / "p.ply")
    assert not (tmp_path / "p.ply").exists()
