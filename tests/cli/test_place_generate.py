"""gopi-geo place --generate: the picture, its mask and the bundle next to the placement json;
gopi-geo bench scale and bench truth on a small generated dataset."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from gopi_geo.cli import main
from gopi_geo.generate.bundle import FILES
from gopi_geo.io.images import read_mask, read_rgb

EXAMPLE = Path(__file__).parents[2] / "gopi_geo" / "data" / "example_case"


def test_place_generate_composite_writes_the_picture_mask_and_bundle(tmp_path):
    out = tmp_path / "run" / "placement.json"
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--method", "trivial", "--out", str(out), "--generate", "composite"])
    assert r.exit_code == 0, r.output
    pl = json.loads(out.read_text())
    img, mask = read_rgb(tmp_path / "run/placement.generated.png"), read_mask(tmp_path / "run/placement.generated_mask.png")
    b = tmp_path / "run/placement.bundle"
    assert sorted(p.name for p in b.iterdir()) == sorted(FILES.values())
    meta = json.loads((b / "bundle.json").read_text())
    assert meta["pose"] == pl["pose"]  # the bundle describes the placement that was written
    assert np.array_equal(read_mask(b / "projection_mask.png"), mask)  # the composite's mask is the projection
    assert mask.any() and img.shape == mask.shape + (3,)


def test_resume_with_generate_places_the_cases_that_lack_their_picture(tmp_path):
    d = tmp_path / "out"
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--method", "trivial", "--out-dir", str(d)])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--method", "trivial", "--out-dir", str(d), "--resume", "--generate",
                                  "composite"])
    assert r.exit_code == 0, r.output
    assert (d / "example_case.generated.png").is_file()  # placed again: it had no picture
    stamp = (d / "example_case.generated.png").stat().st_mtime_ns
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--method", "trivial", "--out-dir", str(d), "--resume", "--generate",
                                  "composite"])
    assert r.exit_code == 0 and (d / "example_case.generated.png").stat().st_mtime_ns == stamp  # complete: skipped
    # a case that fails on a rerun loses its stale picture and bundle with its placement
    import shutil

    bad = tmp_path / "example_case"
    shutil.copytree(EXAMPLE, bad)
    (bad / "scene" / "camera.json").write_text("{}")
    r = CliRunner().invoke(main, ["place", str(bad), "--method", "trivial", "--out-dir", str(d), "--generate", "composite"])
    assert r.exit_code == 2
    assert not (d / "example_case.generated.png").exists() and not (d / "example_case.bundle").exists()
    assert (d / "example_case.error.json").is_file()


def test_place_generate_diffusion_without_a_model_is_an_error_before_placing(tmp_path, monkeypatch):
    monkeypatch.delenv("GOPI_GEO_DIFFUSION_MODEL", raising=False)
    out = tmp_path / "p.json"
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--out", str(out), "--generate", "diffusion"])
    assert r.exit_code == 2
    assert "diffusion.model_dir" in r.output and not out.exists()


def test_bench_truth_and_scale_on_a_small_dataset(tmp_path):
    from gopi_geo.bench.generator.dataset import make_dataset
    from gopi_geo.bench.generator.generate import GeneratorConfig
    from gopi_geo.bench.generator.truth import TRUTH_RGB

    d = tmp_path / "ds"
    make_dataset(d, 0, 2, 0, seed=4, cfg=GeneratorConfig(width=160, height=120, object_resolution=32), progress=False)
    (d / "val/val_000001" / TRUTH_RGB).unlink()
    r = CliRunner().invoke(main, ["bench", "scale", "--data", str(d), "--split", "val", "--methods", "gt,trivial",
                                  "--out", str(tmp_path / "rep"), "--workers", "0"])
    assert r.exit_code == 2 and "bench truth" in r.output  # a case without its truth is named, with the fix
    r = CliRunner().invoke(main, ["bench", "truth", "--data", str(d), "--split", "val"])
    assert r.exit_code == 0 and "of 1 cases" in r.output, r.output
    r = CliRunner().invoke(main, ["bench", "scale", "--data", str(d), "--split", "val", "--methods", "gt,trivial",
                                  "--scales", "1,1.3", "--out", str(tmp_path / "rep"), "--workers", "0"])
    assert r.exit_code == 0, r.output
    res = json.loads((tmp_path / "rep/results.json").read_text())
    assert len(res["records"]) == 2 * 2 * 2 and all(x["status"] == "ok" for x in res["records"])
    s = res["summary"]
    assert s["gt"]["1"]["proj_gen_iou"] == 1.0  # the composite's mask is the projection
    assert s["gt"]["1"]["proj_truth_iou"] > s["trivial"]["1"]["proj_truth_iou"]  # the true pose projects onto the object
    assert s["gt"]["1"]["proj_truth_iou"] > s["gt"]["1.3"]["proj_truth_iou"]  # the truth is the object at scale 1
    assert s["gt"]["1"]["psnr"] > s["gt"]["1"]["psnr_masked"] + 5
    for f in ("table.md", "scale.md", "scale.png"):
        assert (tmp_path / "rep" / f).is_file()
    r = CliRunner().invoke(main, ["bench", "scale", "--data", str(d), "--methods", "nope", "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "method" in r.output
    # another method run on its own (a learned one with its weights, later) merges into the same table
    r = CliRunner().invoke(main, ["bench", "scale", "--data", str(d), "--split", "val", "--methods", "geo", "--scales", "1",
                                  "--out", str(tmp_path / "rep_geo"), "--workers", "0", "--no-plots"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["bench", "scale-merge", str(tmp_path / "rep"), str(tmp_path / "rep_geo"), "--out",
                                  str(tmp_path / "merged")])
    assert r.exit_code == 0, r.output
    m = json.loads((tmp_path / "merged/results.json").read_text())
    assert sorted(m["summary"]) == ["geo", "gt", "trivial"] and len(m["records"]) == 8 + 2
    assert m["summary"]["gt"] == s["gt"]  # the merged rows are the runs' own
    assert "| geo | 2 |" in (tmp_path / "merged/table.md").read_text()
