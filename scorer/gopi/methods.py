"""The learned-only GOPI methods, registered in the ``gopi_geo.methods`` entry-point group
(pyproject.toml): "gopi" (GOPI-Dual), "gopi-single", "vanilla", "regression", the inference
ablations "gopi-noiter" / "gopi-noraar" (GOPI-Dual's weights, a switch off) and the retrained
ablations "gopi-nofruloss" / "gopi-nofrupts"; and the polishing stage "geo+scorer+refine"
(``gopi.polish``).

A GOPI method reads only the scene and the furniture (never reference.json): it builds the inputs
(``inputs.case_arrays``), starts at the frustum centre with a yaw drawn from ``seed`` and runs the
variant's inference (``infer.refine``). It checks nothing: the pose comes back as the network left
it, with ``feasible`` False and ``extra["checked"]`` False (learned-only GOPI has no feasibility
test; the benchmark measures the checks). ``weights`` loads a file written by `gopi-geo train gopi`
instead of the shipped one; a variant with neither raises a GopiInputError saying how to train it.
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from gopi_geo.errors import GopiInputError
from gopi_geo.types import FurniturePrior, Placement, Pose, SceneObservation

from .config import METHODS, variant_config
from .infer import refine, start_pose
from .inputs import case_arrays
from .states import matrix_pose
from .weights import network_for


def check_k(k) -> None:
    """A GopiInputError unless ``k`` is None or an integer >= 1."""
    if k is not None and (isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1):
        raise GopiInputError("k", f"must be an integer >= 1, got {k!r}")


def run_gopi(method: str, scene: SceneObservation, furniture: FurniturePrior, seed: int = 0, weights=None) -> Placement:
    """Place with the learned-only GOPI method ``method`` (a key of ``config.METHODS``)."""
    if method not in METHODS:
        raise GopiInputError("method", f"unknown GOPI method {method!r}; known: {', '.join(METHODS)}")
    variant, switches = METHODS[method]
    net = network_for(variant, weights)
    cfg = net.cfg
    infer = replace(variant_config(variant).infer, **switches)  # the code's inference settings, not the file's
    t0 = time.perf_counter()
    arrays = case_arrays(scene, furniture, cfg.inputs, seed)
    t1 = time.perf_counter()
    r = refine(net, arrays, start_pose(arrays, np.random.default_rng(seed))[None], cfg.inputs, infer, seed)
    t2 = time.perf_counter()
    t, yaw = matrix_pose(r.poses[0])
    return Placement(Pose(t, yaw), 0.0, method, feasible=False,
                     timing_s={"inputs": t1 - t0, "inference": t2 - t1, "total": t2 - t0},
                     extra={"checked": False, "variant": variant, "steps": int(r.steps[0]),
                            "converged": bool(r.converged[0]), **{k: bool(v) for k, v in switches.items()}})


def _method(name: str):
    def fn(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None, config=None,
           weights=None) -> Placement:
        check_k(k)
        return run_gopi(name, scene, furniture, seed, weights)
    fn.__name__ = name.replace("-", "_")
    fn.__doc__ = (f"Learned-only GOPI method '{name}' (trained variant '{METHODS[name][0]}'; docs/gopi.md): one pose, "
                  "no alternatives, no checks; ``weights`` a file from `gopi-geo train gopi`.")
    return fn


gopi = _method("gopi")
gopi_single = _method("gopi-single")
vanilla = _method("vanilla")
regression = _method("regression")
gopi_noiter = _method("gopi-noiter")
gopi_noraar = _method("gopi-noraar")
gopi_nofruloss = _method("gopi-nofruloss")
gopi_nofrupts = _method("gopi-nofrupts")
