"""GOPI weights files: the network's state with its configuration and a note of how it was trained;
the shipped ones live in this package's weights/ folder as ``gopi_<variant>.pt``. Loaded with no
network access; a variant without shipped weights raises a GopiInputError saying how to train them.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import torch

from gopi_geo.errors import GopiInputError

from .config import GopiConfig, variant_config
from .model import GopiNet

SHIPPED = Path(__file__).parent / "weights"


def shipped_path(variant: str) -> Path:
    """Where the shipped weights of ``variant`` are (whether or not they exist)."""
    variant_config(variant)  # an unknown variant is an error
    return SHIPPED / f"gopi_{variant}.pt"


def save_weights(net: GopiNet, path, meta: dict | None = None) -> None:
    """Write ``net``'s weights, configuration and ``meta`` (JSON-able) to ``path`` (atomically)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    state = {k: v.detach().clone() for k, v in net.state_dict().items()}
    torch.save({"format": "gopi-weights-1", "config": net.cfg.to_json(), "state": state, "meta": meta or {}}, tmp)
    tmp.replace(path)


def load_weights(path) -> GopiNet:
    """The network saved at ``path`` (``save_weights``), in eval mode."""
    path = Path(path).expanduser()
    if not path.is_file():
        raise GopiInputError("weights", f"{path} does not exist")
    try:
        d = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # a truncated or foreign file
        raise GopiInputError("weights", f"{path} is not a GOPI weights file ({type(e).__name__})") from None
    if not isinstance(d, dict) or d.get("format") != "gopi-weights-1":
        raise GopiInputError("weights", f"{path} is not a GOPI weights file (written by `gopi-geo train gopi`)")
    net = GopiNet(GopiConfig.from_json(d["config"]))
    try:
        net.load_state_dict(d["state"])
    except RuntimeError as e:
        raise GopiInputError("weights", f"{path} does not match its configuration ({str(e)[:200]})") from None
    net.meta = d.get("meta", {})
    return net.eval()


@lru_cache(maxsize=8)
def _cached(path: str) -> GopiNet:
    return load_weights(path)


def network_for(variant: str, weights=None) -> GopiNet:
    """The network of ``variant``: loaded from ``weights`` when given, else the shipped file; a
    GopiInputError when neither exists (never random weights). Cached per path."""
    if weights is not None:
        return _cached(str(Path(weights).expanduser().resolve()))
    p = shipped_path(variant)
    if not p.is_file():
        raise GopiInputError(
            "weights", f"the GOPI variant '{variant}' has no trained weights yet ({p} is missing): train them with "
                       f"`gopi-geo train gopi --variant {variant} --data data/hard_tr --out runs/gopi/{variant}` and pass "
                       f"--weights runs/gopi/{variant}/weights.pt (or copy that file to {p})")
    return _cached(str(p))


def untrained_methods() -> set[str]:
    """The registered GOPI methods (and "geo+scorer+refine") whose variant has no shipped weights:
    they raise a GopiInputError unless given ``weights``."""
    from .config import METHODS, POLISH_VARIANT

    variants = {v for v, _ in METHODS.values()} | {POLISH_VARIANT}
    missing = {v for v in variants if not shipped_path(v).is_file()}
    out = {m for m, (v, _) in METHODS.items() if v in missing}
    return out | ({"geo+scorer+refine"} if POLISH_VARIANT in missing else set())
