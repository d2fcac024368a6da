"""`gopi-geo place --refine`: the polishing stage is METHOD+refine; a method without one is a usage
error naming the methods that have one."""
from __future__ import annotations

import json
from pathlib import Path

import torch
from click.testing import CliRunner

from gopi_geo.cli import main
from gopi_geo.scorer.gopi.config import GopiConfig, InputConfig, NetConfig
from gopi_geo.scorer.gopi.model import GopiNet
from gopi_geo.scorer.gopi.weights import save_weights

EXAMPLE = Path(__file__).parents[2] / "gopi_geo" / "data" / "example_case"


def test_refine_of_a_method_without_a_polishing_stage_is_an_error(tmp_path):
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--method", "geo", "--refine", "--out", str(tmp_path / "p.json")])
    assert r.exit_code == 2 and "no polishing stage" in r.output and "geo+scorer" in r.output


def test_refine_runs_geo_scorer_refine_with_the_given_refiner(tmp_path):
    torch.manual_seed(0)
    cfg = GopiConfig(inputs=InputConfig(n_scene=64, n_frustum=16, n_furniture=32),
                     net=NetConfig(width=16, stem=8, centres1=16, k1=4, centres2=4, k2=4, heads=2))
    save_weights(GopiNet(cfg), tmp_path / "w.pt")
    out = tmp_path / "p.json"
    r = CliRunner().invoke(main, ["place", str(EXAMPLE), "--refine", "--weights", str(tmp_path / "w.pt"), "--k", "2",
                                  "--out", str(out)])
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert d["method"] == "geo+scorer+refine" and len(d["extra"]["refined"]) == len(d["alternatives"]) + 1
