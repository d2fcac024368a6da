"""GOPI training (scorer/gopi/states.py, train.py): the perturbed states are consistent with the
targets, one training step lowers the loss on a fixed batch, an interrupted run resumes to the same
weights as an uninterrupted one."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from gopi_geo.scorer.gopi.inputs import InputCache
from gopi_geo.scorer.gopi.model import GopiNet
from gopi_geo.scorer.gopi.states import inverse, pose_matrix, training_batch
from gopi_geo.scorer.gopi.infer import one_thread
from gopi_geo.scorer.gopi.train import plot_history, step_loss, train


@pytest.fixture(autouse=True)
def _one_thread():
    with one_thread():  # tiny tensors: more threads only wait for each other on a shared machine
        yield


def test_perturbed_state_is_the_reference_environment_moved_by_the_target_update(tiny_cache, tiny_cfg):
    s, tg = training_batch(tiny_cache, [0, 1], np.random.default_rng(3), tiny_cfg)
    a = tiny_cache.case(0)
    # the frustum centre (the camera centre) in the state = D applied to it in the reference frame
    ref = pose_matrix(a["ref_t"], float(a["ref_yaw"]))
    c_ref = (inverse(ref) @ np.append(a["centre"], 1.0))[:3]
    D = pose_matrix(tg.dt[0].double().numpy(), float(tg.dyaw[0]))
    assert np.allclose((D @ np.append(c_ref, 1.0))[:3], s.centre[0].numpy(), atol=1e-4)
    # the room axis in the current frame: world room yaw - reference yaw + dyaw
    assert math.isclose(float(tg.room_yaw[0]), float(a["room_yaw"] - a["ref_yaw"] + tg.dyaw[0]), abs_tol=1e-5)
    # the camera maps the current frame to camera coordinates: the camera centre goes to 0
    cam0 = tg.T_cam_from_cur[0].double().numpy() @ np.append(s.centre[0].double().numpy(), 1.0)
    assert np.allclose(cam0[:3], 0.0, atol=1e-4)
    assert s.env_xyz.shape == (2, tiny_cfg.inputs.n_scene + tiny_cfg.inputs.n_frustum, 3)
    assert int((s.env_kind[0] == 1).sum()) == tiny_cfg.inputs.n_frustum


def test_the_true_update_scores_zero_regression_loss(tiny_cache, tiny_cfg):
    from gopi_geo.scorer.gopi.losses import gopi_loss

    s, tg = training_batch(tiny_cache, [0, 1, 2, 3], np.random.default_rng(0), tiny_cfg)
    out = {"t": tg.dt, "u_theta": torch.stack([torch.cos(tg.dyaw), torch.sin(tg.dyaw)], -1),
           "u_phi": torch.stack([torch.cos(tg.room_yaw), torch.sin(tg.room_yaw)], -1)}
    L = gopi_loss(out, s.furn_xyz, s.normals, s.centre, tg, tiny_cfg.loss)
    assert float(L["t"]) == 0 and float(L["z"]) == 0 and abs(float(L["yaw"])) < 1e-6
    assert float(L["room"]) < 0  # the soft minimum's floor: -tau log(1 + exp(-1 / tau))


def test_one_training_step_lowers_the_loss_on_a_fixed_batch(tiny_cache, tiny_cfg):
    torch.manual_seed(0)
    net = GopiNet(tiny_cfg)
    opt = torch.optim.SGD(net.parameters(), lr=1e-3)

    def loss():
        return step_loss(net, tiny_cache, [0, 1, 2, 3], np.random.default_rng(7), tiny_cfg)["total"]

    before = loss()
    before.backward()
    opt.step()
    with torch.no_grad():
        after = loss()
    assert float(after) < float(before.detach())


def _weights(path):
    return torch.load(path, weights_only=False)["model"]


def test_an_interrupted_run_resumes_to_the_weights_of_an_uninterrupted_one(tiny_cache, tiny_cfg, tmp_path):
    two = InputCache({k: v[:2] for k, v in tiny_cache.arrays.items()}, tiny_cache.cases[:2], tiny_cache.config)
    val = InputCache({k: v[2:3] for k, v in tiny_cache.arrays.items()}, tiny_cache.cases[2:3], tiny_cache.config)
    cfg = replace(tiny_cfg, train=replace(tiny_cfg.train, batch=1, accum=1, epochs=2))
    full = train(cfg, two, val, tmp_path / "a", acc_every=0, progress=False, log=lambda m: None, plot=False)
    assert full["epoch"] == 2 and len(full["history"]) == 2
    part = train(cfg, two, val, tmp_path / "b", acc_every=0, progress=False, max_seconds=0.0, log=lambda m: None,
                 plot=False)
    assert part["epoch"] == 0  # stopped after its first update, with a checkpoint
    msgs = []
    rest = train(cfg, two, val, tmp_path / "b", acc_every=0, progress=False, log=msgs.append, plot=False)
    assert rest["epoch"] == 2 and any("resumed" in m for m in msgs)
    a, b = _weights(tmp_path / "a" / "last.pt"), _weights(tmp_path / "b" / "last.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (tmp_path / "b" / "weights.pt").is_file() and len(rest["history"]) == 2
    plot_history(rest["history"], tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_a_fine_tune_starts_from_the_given_weights_and_refuses_another_network(tiny_cache, tiny_cfg, tmp_path):
    from gopi_geo.errors import GopiInputError
    from gopi_geo.scorer.gopi.train import init_network
    from gopi_geo.scorer.gopi.weights import save_weights

    torch.manual_seed(5)
    src = GopiNet(tiny_cfg)
    save_weights(src, tmp_path / "src.pt")
    # the polishing refiner's configuration differs in perturbation and schedule, not in the network
    fine = replace(tiny_cfg, name="polish", perturb=replace(tiny_cfg.perturb, sigma_t=0.1, sigma_yaw_deg=10.0))
    torch.manual_seed(6)
    net = GopiNet(fine)
    init_network(net, tmp_path / "src.pt")
    a, b = src.state_dict(), net.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    # training from it: the first epoch starts at the source weights (zero updates = the same network)
    two = InputCache({k: v[:2] for k, v in tiny_cache.arrays.items()}, tiny_cache.cases[:2], tiny_cache.config)
    cfg = replace(fine, train=replace(fine.train, batch=1, accum=1, epochs=1))
    msgs = []
    train(cfg, two, two, tmp_path / "ft", acc_every=0, progress=False, max_seconds=0.0, log=msgs.append, plot=False,
          init=tmp_path / "src.pt")
    assert any("starting from" in m for m in msgs)
    wider = replace(tiny_cfg, net=replace(tiny_cfg.net, width=24))
    with pytest.raises(GopiInputError, match="init"):
        init_network(GopiNet(wider), tmp_path / "src.pt")
