"""Training a GOPI variant: noise-perturbed states from the input caches, AdamW with warm-up and a
cosine decay, checkpoints every few minutes (resumable from the last one, bit-for-bit the same
sample order), the val loss on fixed perturbed states every epoch, pose accuracy of the iterative
inference on val cases every few epochs, training curves as PNG, the weights of the best val loss.

Files under OUT: last.pt (the checkpoint: model, optimiser, position, history), weights.pt (the
best model, small: what ``gopi_geo.place(..., method="gopi", weights=...)`` loads),
history.json, training_curve.png, train.log (via the CLI).

Reference poses are read here (training labels) and nowhere in the placement path.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from gopi_geo.errors import GopiInputError

from .config import GopiConfig, InferConfig
from .infer import refine, start_pose
from .inputs import InputCache
from .losses import gopi_loss
from .model import GopiNet, n_parameters
from .states import matrix_pose, training_batch
from .weights import save_weights

TERMS = ("total", "t", "yaw", "fru", "z", "room")


def _lr(cfg, step: int, total: int) -> float:
    """Linear warm-up then cosine decay to 5 % of ``cfg.lr``."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    x = min(1.0, (step - cfg.warmup_steps) / max(1, total - cfg.warmup_steps))
    return cfg.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * x)))


def step_loss(net, cache: InputCache, idx, rng, cfg: GopiConfig) -> dict:
    """The loss terms (tensors) of one batch of perturbed states of cases ``idx``."""
    state, tg = training_batch(cache, idx, rng, cfg)
    return gopi_loss(net(state), state.furn_xyz, state.normals, state.centre, tg, cfg.loss)


@torch.no_grad()
def val_loss(net, cache: InputCache, cfg: GopiConfig, seed: int = 12345, batch: int = 8) -> dict:
    """Mean loss terms over one fixed perturbed state per case of ``cache`` (the same states every call)."""
    net.eval()
    rng = np.random.default_rng(seed)
    sums = {k: 0.0 for k in TERMS}
    for i in range(0, len(cache), batch):
        idx = np.arange(i, min(i + batch, len(cache)))
        L = step_loss(net, cache, idx, rng, cfg)
        for k in TERMS:
            sums[k] += float(L[k]) * len(idx)
    net.train()
    return {k: v / len(cache) for k, v in sums.items()}


def pose_errors(poses: np.ndarray, cache: InputCache, idx) -> tuple[np.ndarray, np.ndarray]:
    """Translation errors (metres) and plain yaw errors (degrees, no symmetry) of world poses (N, 4, 4)
    against the references of cases ``idx``."""
    et, ey = [], []
    for P, i in zip(poses, idx):
        t, y = matrix_pose(P)
        a = cache.case(int(i))
        et.append(float(np.linalg.norm(t - a["ref_t"])))
        ey.append(abs(math.degrees((y - float(a["ref_yaw"]) + math.pi) % (2 * math.pi) - math.pi)))
    return np.array(et), np.array(ey)


@torch.no_grad()
def val_accuracy(net, cache: InputCache, cfg: GopiConfig, n: int, seed: int = 0, infer: InferConfig | None = None) -> dict:
    """The variant's inference on the first ``n`` cases of ``cache``: TransAcc@0.3m, YawAcc@10deg (%,
    plain yaw), median errors, mean steps."""
    net.eval()
    infer = infer or cfg.infer
    idx = np.arange(min(n, len(cache)))
    poses, steps = [], []
    for i in idx:
        a = cache.case(int(i))
        r = refine(net, a, start_pose(a, np.random.default_rng([seed, int(i)]))[None], cfg.inputs, infer, seed + int(i))
        poses.append(r.poses[0])
        steps.append(int(r.steps[0]))
    net.train()
    et, ey = pose_errors(np.stack(poses), cache, idx)
    return {"n": int(len(idx)), "trans_acc": float(100 * np.mean(et <= 0.3)), "yaw_acc": float(100 * np.mean(ey <= 10)),
            "median_t": float(np.median(et)), "median_yaw_deg": float(np.median(ey)), "mean_steps": float(np.mean(steps))}


def plot_history(history: list[dict], path) -> None:
    """Training curves (train / val loss terms per epoch, val accuracy) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not history:
        return
    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    for k in TERMS:
        ax[0].plot(ep, [h["train"][k] for h in history], label=k)
        ax[1].plot(ep, [h["val"][k] for h in history], label=k)
    for a, title in zip(ax[:2], ("train loss", "val loss (fixed perturbed states)")):
        a.set_title(title)
        a.set_xlabel("epoch")
        a.set_yscale("log")
        a.legend(fontsize=7)
    acc = [(h["epoch"], h["acc"]) for h in history if h.get("acc")]
    if acc:
        ax[2].plot([e for e, _ in acc], [a["trans_acc"] for _, a in acc], "o-", label="TransAcc@0.3m")
        ax[2].plot([e for e, _ in acc], [a["yaw_acc"] for _, a in acc], "s-", label="YawAcc@10deg")
        ax[2].legend(fontsize=7)
    ax[2].set_title("val inference accuracy (%)")
    ax[2].set_xlabel("epoch")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _training_part(config_json: dict) -> dict:
    """A configuration's fields that training depends on (all but the inference settings)."""
    return {k: v for k, v in config_json.items() if k != "infer"}


def _atomic_save(obj, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)


def init_network(net: GopiNet, init) -> None:
    """Start ``net`` from the weights file ``init`` (a fine-tune); its network and inputs must be
    ``net``'s (a GopiInputError otherwise)."""
    from .weights import load_weights

    src = load_weights(init)
    for part in ("net", "inputs"):
        if getattr(src.cfg, part) != getattr(net.cfg, part):
            raise GopiInputError("init", f"{init} has another {part} configuration than the variant {net.cfg.name!r}")
    net.load_state_dict(src.state_dict())


def train(cfg: GopiConfig, train_cache: InputCache, val_cache: InputCache, out, *, acc_every: int = 3,
          n_acc: int = 60, progress: bool = True, max_seconds: float | None = None, log=print, plot: bool = True,
          init=None) -> dict:
    """Train (or resume from OUT/last.pt) ``cfg``'s network; see the module docstring for the files.
    ``max_seconds`` stops (after a checkpoint) when reached; the same call resumes; ``plot`` False
    skips training_curve.png; ``init`` a weights file to start from (ignored when resuming: the
    checkpoint has it). Returns the history and where things are."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tc = cfg.train
    torch.manual_seed(tc.seed)
    net = GopiNet(cfg)
    opt = torch.optim.AdamW(net.parameters(), lr=tc.lr, weight_decay=tc.weight_decay)
    per_epoch = len(train_cache) // (tc.batch * tc.accum)
    if per_epoch < 1:
        raise GopiInputError("train cases", f"{len(train_cache)} cases are fewer than one update ({tc.batch} x {tc.accum})")
    total = per_epoch * tc.epochs
    epoch, pos, history, best = 0, 0, [], float("inf")
    ckpt = out / "last.pt"
    if ckpt.is_file():
        st = torch.load(ckpt, map_location="cpu", weights_only=False)
        if _training_part(st["config"]) != _training_part(cfg.to_json()):
            raise GopiInputError(str(ckpt), "was trained with another configuration: use another --out or delete it")
        net.load_state_dict(st["model"])
        opt.load_state_dict(st["opt"])
        epoch, pos, history, best = st["epoch"], st["pos"], st["history"], st["best"]
        log(f"resumed from {ckpt}: epoch {epoch}, update {pos}/{per_epoch}")
    elif init is not None:
        init_network(net, init)
        log(f"starting from {init}")
    log(f"{cfg.name}: {n_parameters(net)} parameters, {len(train_cache)} train / {len(val_cache)} val cases, "
        f"{per_epoch} updates of {tc.batch}x{tc.accum} per epoch, {tc.epochs} epochs")
    t_start = last_ckpt = time.perf_counter()

    def save_ckpt():
        _atomic_save({"config": cfg.to_json(), "model": net.state_dict(), "opt": opt.state_dict(), "epoch": epoch,
                      "pos": pos, "history": history, "best": best}, ckpt)

    stopped = False
    while epoch < tc.epochs and not stopped:
        order = np.random.default_rng([tc.seed, epoch]).permutation(len(train_cache))
        sums = {k: 0.0 for k in TERMS}
        n_seen = 0
        bar = tqdm(range(pos, per_epoch), desc=f"{cfg.name} epoch {epoch + 1}/{tc.epochs}", disable=not progress,
                   initial=pos, total=per_epoch, mininterval=10)
        for u in bar:
            step = epoch * per_epoch + u
            for g in opt.param_groups:
                g["lr"] = _lr(tc, step, total)
            for a in range(tc.accum):
                j = (u * tc.accum + a) * tc.batch
                L = step_loss(net, train_cache, order[j:j + tc.batch], np.random.default_rng([tc.seed, epoch, u, a]), cfg)
                (L["total"] / tc.accum).backward()
                for k in TERMS:
                    sums[k] += float(L[k].detach())
                n_seen += 1
            torch.nn.utils.clip_grad_norm_(net.parameters(), tc.grad_clip)
            opt.step()
            opt.zero_grad(set_to_none=True)
            pos = u + 1
            if n_seen and u % 50 == 0:
                bar.set_postfix(loss=f"{sums['total'] / n_seen:.3f}")
            now = time.perf_counter()
            if now - last_ckpt >= tc.checkpoint_every_s:
                save_ckpt()
                last_ckpt = now
            if max_seconds is not None and now - t_start >= max_seconds:
                stopped = True
                break
        if stopped and pos < per_epoch:
            save_ckpt()
            log(f"stopped after {max_seconds:.0f} s at epoch {epoch}, update {pos}/{per_epoch} (checkpoint saved)")
            break
        epoch += 1
        pos = 0
        rec = {"epoch": epoch, "train": {k: v / max(n_seen, 1) for k, v in sums.items()},
               "val": val_loss(net, val_cache, cfg), "lr": opt.param_groups[0]["lr"],
               "seconds": time.perf_counter() - t_start}
        if acc_every and (epoch % acc_every == 0 or epoch == tc.epochs):
            rec["acc"] = val_accuracy(net, val_cache, cfg, n_acc)
        history.append(rec)
        if rec["val"]["total"] < best:
            best = rec["val"]["total"]
            save_weights(net, out / "weights.pt", {"epoch": epoch, "val": rec["val"], "acc": rec.get("acc"),
                                                   "train_cases": len(train_cache),
                                                   **({"init": str(init)} if init is not None else {})})
        save_ckpt()
        last_ckpt = time.perf_counter()
        (out / "history.json").write_text(json.dumps(history, indent=1))
        if plot:
            plot_history(history, out / "training_curve.png")
        log(f"epoch {epoch}: train {rec['train']['total']:.4f} val {rec['val']['total']:.4f}"
            + (f" acc {rec['acc']}" if rec.get("acc") else ""))
    return {"history": history, "epoch": epoch, "best_val": best, "checkpoint": str(ckpt), "weights": str(out / "weights.pt")}


def sized(cfg: GopiConfig, **train_overrides) -> GopiConfig:
    """``cfg`` with TrainConfig fields replaced (epochs, lr, batch, accum, ...)."""
    return replace(cfg, train=replace(cfg.train, **train_overrides))


def run_training(variant: str, data, out, *, cache_dir="runs/gopi", epochs: int | None = None, n_train: int = 0,
                 n_val: int = 0, seed: int = 0, max_minutes: float | None = None, progress: bool = True, log=print,
                 executor=None, init=None) -> dict:
    """`gopi-geo train gopi`: build (or reuse) the input caches of DATA's train and val splits under
    ``cache_dir`` (on the batch executor ``executor``, an ExecutorConfig; default: in this process),
    then ``train`` the variant into ``out`` (resuming from OUT/last.pt). ``n_train`` / ``n_val``:
    the first cases only (0 = all); ``init`` a weights file to fine-tune from. One torch thread (the
    CPU is shared)."""
    from gopi_geo.io.cases import list_cases

    from .config import variant_config
    from .inputs import build_cache

    torch.set_num_threads(1)
    cfg = variant_config(variant)
    if epochs is not None or seed:
        cfg = sized(cfg, **({"epochs": epochs} if epochs is not None else {}), seed=seed)
    data = Path(data)
    caches = {}
    for split, n in (("train", n_train), ("val", n_val)):
        cases = list_cases(data, split)
        cases = cases[:n] if n else cases
        if not cases:
            raise GopiInputError("data", f"{data} has no cases in its {split} split")
        suffix = f"_{n}" if n else ""
        caches[split] = build_cache(cases, Path(cache_dir) / f"cache_{data.name}_{split}{suffix}.npz", cfg.inputs,
                                    seed=0, progress=progress, executor=executor)
    return train(cfg, caches["train"], caches["val"], out, progress=progress,
                 max_seconds=None if max_minutes is None else 60.0 * max_minutes, log=log, init=init)
