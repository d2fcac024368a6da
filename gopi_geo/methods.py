"""The method registry: placement methods plug into the API, the CLI and the benchmark by name.

A method is a callable ``fn(scene, furniture, *, seed=0, k=None, config=None, weights=None) ->
Placement``: deterministic for a given seed, never reading the case's reference.json; ``k`` is the
number of alternatives (None: the method's default), ``config`` a ``PlacerConfig`` (None: the
defaults), ``weights`` a path to learned weights (a method without any refuses one).

Where methods come from, without importing any of them until asked for:
- the core's own, ``CORE`` ("module:function" strings): ``trivial`` and ``geo``;
- the entry-point group ``gopi_geo.methods`` of any installed package: the learned methods are
  registered there by the package that defines them (``geo+scorer``, ``geo+gb`` by gopi_geo.scorer
  in pyproject.toml), and a user's package can add its own the same way;
- ``register("name")(fn)`` / ``register_method("name", fn)`` at run time (overrides the others).

``gt`` (the reference pose) is not a method: the benchmark scores it from reference.json.
"""
from __future__ import annotations

import importlib
import time
from functools import lru_cache
from typing import Callable

from .errors import GopiInputError
from .config import SceneConfig
from .types import FurniturePrior, Placement, SceneObservation
from .validate import check_inputs, finish_placement

Method = Callable[..., Placement]
ENTRY_POINT_GROUP = "gopi_geo.methods"
CORE = {
    "trivial": "gopi_geo.placer.trivial:trivial",
    "geo": "gopi_geo.placer.methods:geo",
}
# the one piece of module-level mutable state the registry needs: explicit registrations
_REGISTERED: dict[str, Method] = {}


@lru_cache(maxsize=1)
def _entry_points() -> dict[str, str]:
    from importlib.metadata import entry_points

    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _specs() -> dict[str, str]:
    return {**_entry_points(), **CORE}


def register_method(name: str, fn: Method) -> Method:
    """Register ``fn`` under ``name`` (overrides a built-in of the same name). Returns ``fn``."""
    if not isinstance(name, str) or not name or "," in name:
        raise GopiInputError("method name", f"must be a non-empty string without commas, got {name!r}")
    if name == "gt":
        raise GopiInputError("method name", "'gt' is reserved for the reference poses")
    if not callable(fn):
        raise GopiInputError(f"method {name}", "is not callable")
    _REGISTERED[name] = fn
    return fn


def register(name: str):
    """Decorator form of ``register_method``: ``@register("mine") def mine(scene, furniture, *, seed=0, ...)``."""
    def deco(fn: Method) -> Method:
        return register_method(name, fn)
    return deco


def _import(spec: str, name: str) -> Method:
    mod, _, attr = spec.partition(":")
    try:
        fn = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as exc:
        raise GopiInputError(f"method {name}", f"cannot import {spec} ({exc})") from None
    if not callable(fn):
        raise GopiInputError(f"method {name}", f"{spec} is not callable")
    return fn


def get_method(name: str) -> Method:
    """The method registered under ``name``, or importable as ``"package.module:function"``."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    specs = _specs()
    if name in specs:
        return _import(specs[name], name)
    if isinstance(name, str) and ":" in name:
        return _import(name, name)
    raise GopiInputError("method", f"unknown method {name!r}; known: {', '.join(available_methods())} "
                                   "(or give 'package.module:function')")


def available_methods() -> list[str]:
    """Sorted names of every registered method (without importing any of them)."""
    return sorted(set(_specs()) | set(_REGISTERED))


def run_method(name: str, scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
               config=None, weights=None) -> Placement:
    """Run the method ``name`` with every option passed through (none is dropped)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise GopiInputError("seed", f"must be an integer >= 0, got {seed!r}")
    fn = get_method(name)
    if not isinstance(scene, SceneObservation):
        raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
    if not isinstance(furniture, FurniturePrior):
        raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(furniture).__name__}")
    warnings = check_inputs(scene, furniture)  # implausible input: an error here, or a warning on the result
    t0 = time.perf_counter()
    out = fn(scene, furniture, seed=seed, k=k, config=config, weights=weights)
    if not isinstance(out, Placement):
        raise GopiInputError(f"method {name}", f"returned {type(out).__name__}, not a Placement")
    out.timing_s.setdefault("total", time.perf_counter() - t0)  # every placement reports its time
    support_cfg = (getattr(config, "scene", None) or SceneConfig()).support
    return finish_placement(out, warnings, support_cfg, furniture.support)  # untrustworthy: never feasible
