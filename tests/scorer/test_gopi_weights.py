"""GOPI weights files (scorer/gopi/weights.py) and the registered methods (scorer/gopi/methods.py,
polish.py): save / load round trip, clear errors for missing or foreign files and for variants
without shipped weights, the methods on the shared box-room scene with tiny weights."""
from __future__ import annotations


import numpy as np
import pytest
import torch

import gopi_geo
from gopi_geo.errors import GopiInputError
from gopi_geo.scorer.gopi import weights as W
from gopi_geo.scorer.gopi.config import METHODS, POLISH_VARIANT, VARIANTS
from gopi_geo.scorer.gopi.model import GopiNet
from gopi_geo.scorer.gopi.states import training_batch


@pytest.fixture(scope="module")
def tiny_weights(tiny_cfg, tmp_path_factory):
    torch.manual_seed(1)
    net = GopiNet(tiny_cfg)
    path = tmp_path_factory.mktemp("w") / "weights.pt"
    W.save_weights(net, path, {"epoch": 3})
    return net, path


def test_save_load_round_trip_gives_the_same_network(tiny_weights, tiny_cache, tiny_cfg):
    net, path = tiny_weights
    back = W.load_weights(path)
    assert back.cfg == tiny_cfg and back.meta == {"epoch": 3} and not back.training
    s, _ = training_batch(tiny_cache, [0, 1], np.random.default_rng(0), tiny_cfg)
    net.eval()
    with torch.no_grad():
        a, b = net(s), back(s)
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_missing_and_foreign_weights_are_input_errors(tmp_path):
    with pytest.raises(GopiInputError, match="does not exist"):
        W.load_weights(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(GopiInputError, match="not a GOPI weights file"):
        W.load_weights(bad)
    torch.save({"state": {}}, tmp_path / "other.pt")
    with pytest.raises(GopiInputError, match="not a GOPI weights file"):
        W.load_weights(tmp_path / "other.pt")


def test_a_variant_without_shipped_weights_says_how_to_train_them(monkeypatch, tmp_path):
    monkeypatch.setattr(W, "SHIPPED", tmp_path)  # an empty weights folder
    with pytest.raises(GopiInputError, match="gopi-geo train gopi --variant single"):
        W.network_for("single")


def test_every_method_is_registered_with_a_trained_variant():
    names = set(gopi_geo.available_methods())
    assert set(METHODS) | {"geo+scorer+refine"} <= names
    # every trained variant serves a method; "polish" serves the polishing stage
    assert {v for v, _ in METHODS.values()} | {POLISH_VARIANT} == set(VARIANTS)


def test_gopi_method_places_deterministically_and_checks_nothing(scene, cube_prior, tiny_weights):
    _, path = tiny_weights
    a = gopi_geo.place(scene, cube_prior, method="gopi", weights=path, seed=3)
    b = gopi_geo.place(scene, cube_prior, method="gopi", weights=path, seed=3)
    assert np.array_equal(a.pose.t, b.pose.t) and a.pose.yaw == b.pose.yaw
    assert a.method == "gopi" and not a.feasible and a.extra["checked"] is False
    assert 1 <= a.extra["steps"] <= 50 and np.all(np.isfinite(a.pose.t))
    one = gopi_geo.place(scene, cube_prior, method="gopi-noiter", weights=path, seed=3)
    assert one.extra["steps"] == 1
    with pytest.raises(GopiInputError, match="k"):
        gopi_geo.place(scene, cube_prior, method="gopi", weights=path, k=0)


class _Push:
    """A refiner that always predicts the same update (t (3,) metres, yaw 0)."""

    def __init__(self, cfg, t):
        self.cfg, self.t = cfg, torch.tensor(t, dtype=torch.float32)

    def __call__(self, s):
        B = s.env_xyz.shape[0]
        return {"t": self.t.expand(B, 3), "u_theta": torch.tensor([[1.0, 0.0]]).expand(B, 2),
                "u_phi": torch.tensor([[1.0, 0.0]]).expand(B, 2)}


def test_polishing_keeps_only_refined_poses_that_stay_feasible(scene, cube_prior, tiny_cfg):
    from gopi_geo.scorer.gopi.inputs import case_arrays
    from gopi_geo.scorer.gopi.polish import PolishConfig, polish
    from gopi_geo.placer import ranking
    from gopi_geo.scorer.methods import _placer

    placer = _placer("geo+scorer", None, None)
    cs = placer.candidates(scene, cube_prior, 0)
    score = placer.rank(cs)
    keep = ranking.select(cs, score, 3, placer.config.ranking)
    arrays = case_arrays(scene, cube_prior, tiny_cfg.inputs, 0)
    # lifting every pose by 1 m breaks support: nothing feasible is replaced
    up, ok, moves = polish(cs, keep, arrays, _Push(tiny_cfg, [0.0, 0.0, 1.0]), PolishConfig(), 0, placer.config.checks)
    feas = cs.feasible[np.array(keep)]
    assert not ok[feas].any() and np.all(moves > 0.5)
    assert np.array_equal(up.t[np.array(keep)[feas]], cs.t[np.array(keep)[feas]])
    # a zero update keeps every pose where it was, accepted
    same, ok0, moves0 = polish(cs, keep, arrays, _Push(tiny_cfg, [0.0, 0.0, 0.0]), PolishConfig(), 0, placer.config.checks)
    assert ok0.all() and np.allclose(moves0, 0, atol=1e-6)
    assert np.array_equal(same.checks.passed, cs.checks.passed)


def test_refine_method_and_the_api_switch(scene, cube_prior, tiny_weights):
    _, path = tiny_weights
    base = gopi_geo.place(scene, cube_prior, method="geo+scorer", seed=0)
    pl = gopi_geo.place(scene, cube_prior, method="geo+scorer+refine", weights=path, seed=0)
    assert pl.method == "geo+scorer+refine" and len(pl.extra["refined"]) == len(pl.alternatives) + 1
    if not pl.extra["refined"][0]:  # a rejected refinement leaves the scorer's pose
        assert np.allclose(pl.pose.t, base.pose.t) and pl.pose.yaw == pytest.approx(base.pose.yaw)
    assert pl.feasible or not base.feasible  # polishing never makes the result infeasible
    via = gopi_geo.place(scene, cube_prior, method="geo+scorer", refine=True, weights=path, seed=0)
    assert np.array_equal(via.pose.t, pl.pose.t)
    with pytest.raises(GopiInputError, match="refine"):
        gopi_geo.place(scene, cube_prior, method="geo", refine=True)


def test_untrained_methods_follow_the_shipped_files(monkeypatch, tmp_path, tiny_weights):
    monkeypatch.setattr(W, "SHIPPED", tmp_path)
    assert W.untrained_methods() == set(METHODS) | {"geo+scorer+refine"}
    (tmp_path / "gopi_dual.pt").write_bytes(tiny_weights[1].read_bytes())
    # the polishing stage needs its own refiner ("polish"), not the dual weights
    assert W.untrained_methods() == {"gopi-single", "vanilla", "regression", "gopi-nofruloss", "gopi-nofrupts",
                                     "geo+scorer+refine"}
    (tmp_path / "gopi_polish.pt").write_bytes(tiny_weights[1].read_bytes())
    assert W.untrained_methods() == {"gopi-single", "vanilla", "regression", "gopi-nofruloss", "gopi-nofrupts"}


def test_polishing_options_cap_the_move_and_keep_the_yaw(scene, cube_prior, tiny_cfg):
    from gopi_geo.placer import ranking
    from gopi_geo.scorer.gopi.inputs import case_arrays
    from gopi_geo.scorer.gopi.polish import PolishConfig, polish
    from gopi_geo.scorer.methods import _placer

    placer = _placer("geo+scorer", None, None)
    cs = placer.candidates(scene, cube_prior, 0)
    keep = ranking.select(cs, placer.rank(cs), 3, placer.config.ranking)
    arrays = case_arrays(scene, cube_prior, tiny_cfg.inputs, 0)

    class Turn(_Push):  # 5 cm along the object's front and a quarter turn every step
        def __call__(self, s):
            out = super().__call__(s)
            B = s.env_xyz.shape[0]
            return dict(out, u_theta=torch.tensor([[0.0, 1.0]]).expand(B, 2))

    net = Turn(tiny_cfg, [0.05, 0.0, 0.0])
    _, ok, moves = polish(cs, keep, arrays, net, PolishConfig(max_move=0.01), 0, placer.config.checks)
    assert not ok.any() and np.all(moves > 0.01)  # every pose moved more than allowed
    up, ok, _ = polish(cs, keep, arrays, net, PolishConfig(refine_yaw=False), 0, placer.config.checks)
    idx = np.array(keep)
    assert np.allclose(up.yaw[idx], cs.yaw[idx])  # accepted or not, no pose turned
