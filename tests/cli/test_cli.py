"""Every `gopi-geo` subcommand, run the way a user runs it (click's runner in-process, and the
installed executable once)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import gopi_geo
from gopi_geo.cli import main

EXAMPLE = Path(gopi_geo.__file__).parent / "data" / "example_case"
TINY = Path(__file__).parents[1] / "data" / "tiny"


def run(*args, env=None):
    return CliRunner().invoke(main, [str(a) for a in args], env=env)


def test_place_every_method_writes_a_placement_with_k_alternatives(tmp_path):
    from gopi_geo.scorer.gopi.config import METHODS as ONE_POSE  # learned-only GOPI: one pose
    from gopi_geo.scorer.gopi.weights import untrained_methods

    for method in gopi_geo.available_methods():
        out = tmp_path / f"{method}.json"
        res = run("place", EXAMPLE, "--method", method, "--out", out, "--k", 3)
        if method in untrained_methods():  # no shipped weights yet: a one-line error saying how to train them
            assert res.exit_code == 2 and "no trained weights yet" in res.output and "gopi-geo train gopi" in res.output
            continue
        assert res.exit_code == 0, res.output  # `--method trivial --out x.json` used to crash after writing
        d = json.loads(out.read_text())
        assert d["method"] == method and len(d["alternatives"]) == (0 if method in ("trivial", *ONE_POSE) else 3)
        assert f"-> {out}" in res.output and "total" in d["timing_s"]


def test_place_viz_glb_and_out_dir(tmp_path):
    other = tmp_path / "other_case"
    shutil.copytree(EXAMPLE, other)
    res = run("place", EXAMPLE, other, "--method", "geo", "--out-dir", tmp_path / "out", "--viz", "--glb")
    assert res.exit_code == 0, res.output
    for name in ("example_case", "other_case"):
        for ext in (".json", ".png", ".glb"):
            assert (tmp_path / "out" / f"{name}{ext}").stat().st_size > 0


def test_place_errors_name_the_path_once(tmp_path):
    bad = tmp_path / "bad_case"
    shutil.copytree(EXAMPLE, bad)
    (bad / "scene" / "camera.json").write_text("{")
    res = run("place", bad, EXAMPLE, "--method", "geo", "--out-dir", tmp_path / "out")
    assert res.exit_code == 1  # one of two cases failed
    line = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(line) == 1 and line[0].count(str(bad)) == 1 and "camera.json" in line[0]
    assert (tmp_path / "out" / "example_case.json").is_file()
    res = run("place", tmp_path / "missing", "--method", "geo", "--out", tmp_path / "x.json")
    assert res.exit_code == 2 and res.output.count(str(tmp_path / "missing")) == 1


def test_place_usage_errors(tmp_path):
    res = run("place", EXAMPLE, "--method", "nope", "--out", tmp_path / "x.json")
    assert res.exit_code == 2 and "nope" in res.output and "geo+scorer" in res.output  # the choices
    res = run("place", EXAMPLE, EXAMPLE, "--out", tmp_path / "x.json")
    assert res.exit_code == 2 and "error: --out: is for a single case" in res.output
    res = run("place", EXAMPLE, "--method", "geo", "--out", tmp_path / "x.json", "--weights", tmp_path / "w.pt")
    assert res.exit_code == 2 and "method 'geo' has no learned weights" in res.output
    res = run("place", EXAMPLE, "--out", tmp_path / "x.json", env={"GOPI_GEO_WEIGHTS": str(tmp_path / "w.pt")})
    assert res.exit_code == 2 and str(tmp_path / "w.pt") in res.output  # the env variable reaches geo+scorer


def test_inspect(tmp_path):
    res = run("inspect", EXAMPLE, "--out", tmp_path / "case.png")
    assert res.exit_code == 0, res.output
    assert "example_case" in res.output and (tmp_path / "case.png").stat().st_size > 0


def test_bench_make_show_compare_merge(tmp_path):
    data = tmp_path / "data"
    res = run("bench", "make", "--out", data, "--n-train", 0, "--n-val", 0, "--n-test", 2, "--resolution", "160x120",
              "--object-resolution", 32, "--seed", 5)
    assert res.exit_code == 0, res.output
    cases = json.loads((data / "manifest.json").read_text())["splits"]["test"]
    assert len(cases) == 2
    res = run("bench", "show", data / cases[0], "--out", tmp_path / "show.png")
    assert res.exit_code == 0 and (tmp_path / "show.png").is_file(), res.output
    res = run("bench", "compare", "--data", data, "--methods", "gt,trivial", "--out", tmp_path / "a", "--workers", 0,
              "--no-plots")
    assert res.exit_code == 0, res.output
    assert "gt: Overall 100.0" in res.output.replace("  ", " ").replace("  ", " ").replace("  ", " ")
    res = run("bench", "compare", "--data", data, "--methods", "geo", "--out", tmp_path / "b", "--workers", 0,
              "--no-plots", "--k", 2)
    assert res.exit_code == 0, res.output
    placed = json.loads(next((tmp_path / "b" / "placements" / "geo").glob("*.json")).read_text())
    assert len(placed["alternatives"]) == 2  # --k reaches the method
    res = run("bench", "merge", tmp_path / "a", tmp_path / "b", "--out", tmp_path / "ab", "--no-plots")
    assert res.exit_code == 0 and "gt, trivial, geo" in res.output, res.output


def test_train_scorer_writes_to_out_and_place_uses_it(tmp_path):
    from gopi_geo.scorer.ranker import WEIGHTS_DIR as weights
    before = {p.name: p.read_bytes() for p in weights.iterdir()}
    out = tmp_path / "scorer"
    res = run("train", "scorer", "--data", TINY, "--out", out, "--epochs", 1, "--hidden", 8, "--wide-context", 0,
              "--n-train", 3, "--n-val", 2)
    assert res.exit_code == 0, res.output
    assert (out / "scorer.pt").is_file() and (out / "gb_ranker.pkl.json").is_file() and (out / "report.json").is_file()
    assert {p.name: p.read_bytes() for p in weights.iterdir()} == before  # never into the package
    for env, extra in ((None, ["--weights", out / "scorer.pt"]), ({"GOPI_GEO_WEIGHTS": str(out / "scorer.pt")}, [])):
        res = run("place", EXAMPLE, "--out", tmp_path / "p.json", *extra, env=env)
        assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "p.json").read_text())["method"] == "geo+scorer"


def test_the_installed_executable(tmp_path):
    exe = Path(sys.executable).with_name("gopi-geo")
    if not exe.is_file():
        pytest.skip("gopi-geo is not installed beside this interpreter")
    proc = subprocess.run([str(exe), "place", str(EXAMPLE), "--method", "geo", "--out", str(tmp_path / "p.json")],
                          capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "p.json").read_text())["feasible"] is True


def test_place_mask_option_reaches_the_placer(tmp_path):
    outs = {}
    for mask in ("iou", "rough"):
        out = tmp_path / f"{mask}.json"
        res = run("place", EXAMPLE, "--method", "geo", "--out", out, "--mask", mask)
        assert res.exit_code == 0, res.output
        outs[mask] = json.loads(out.read_text())
    # the rough prior reads M's margins differently: another candidate set, another best pose or score
    assert outs["iou"]["extra"]["n_checked"] != outs["rough"]["extra"]["n_checked"] or \
        outs["iou"]["pose"] != outs["rough"]["pose"] or outs["iou"]["score"] != outs["rough"]["score"]
    res = run("place", EXAMPLE, "--out", tmp_path / "x.json", "--mask", "loose")
    assert res.exit_code == 2 and "loose" in res.output


def test_training_and_selection_refuse_the_sealed_split(tmp_path):
    from gopi_geo.bench.generator.presets import SEALED

    (preset, seed), = SEALED
    data = tmp_path / "sealed"
    res = run("bench", "make", "--preset", preset, "--seed", seed, "--out", data, "--n-train", 0, "--n-val", 1,
              "--n-test", 0, "--resolution", "160x120", "--object-resolution", 32)
    assert res.exit_code == 0, res.output
    for cmd in (["train", "scorer", "--data", data, "--out", tmp_path / "s", "--epochs", 1],
                ["train", "blend", "--data", data, "--out", tmp_path / "b"]):
        res = run(*cmd)
        assert res.exit_code == 2 and "sealed test split" in res.output, res.output
    res = run("train", "blend", "--data", data / "val", "--out", tmp_path / "b3")  # its split folder, no manifest
    assert res.exit_code == 2 and "sealed test split" in res.output, res.output
    other = tmp_path / "other"  # any other seed of the same preset is fine to select on
    run("bench", "make", "--preset", preset, "--seed", seed + 1, "--out", other, "--n-train", 0, "--n-val", 1,
        "--n-test", 0, "--resolution", "160x120", "--object-resolution", 32)
    res = run("train", "blend", "--data", other, "--out", tmp_path / "b2", "--n-val", 1)
    assert res.exit_code == 0 and "sealed" not in res.output, res.output


def test_bench_make_offers_every_preset():
    from gopi_geo.bench.generator.presets import DEFAULT_PRESET, PRESETS
    from gopi_geo.cli.bench import make_cmd

    opt = next(p for p in make_cmd.params if p.name == "preset")
    assert set(opt.type.choices) == set(PRESETS) and opt.default == DEFAULT_PRESET


def test_inspect_bad_out_is_one_line_error_and_no_torn_png(tmp_path):
    res = run("inspect", EXAMPLE, "--out", tmp_path / "case.txt")
    assert res.exit_code == 2 and res.output.strip() == (
        f"error: --out: {tmp_path / 'case.txt'}: the picture is a PNG: give a path ending in .png")
    blocker = tmp_path / "file"
    blocker.write_text("a file where a folder should be")
    res = run("inspect", EXAMPLE, "--out", blocker / "x.png")
    assert res.exit_code == 2 and res.output.strip() == (
        f"error: --out: cannot write {blocker / 'x.png'}: {blocker} is a file, not a folder")
    res = run("inspect", EXAMPLE, "--out", tmp_path / "ok.png")
    assert res.exit_code == 0 and (tmp_path / "ok.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "ok.png"]  # no temporary file left
