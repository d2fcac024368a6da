"""One batch executor for `gopi-geo place`, `bench make`, `bench compare` and training-data collection.

A batch is a list of independent ``Task`` s (a case, a scene to generate, a (method, case) pair);
``execute(fn, tasks, cfg)`` runs ``fn(task.payload, shared)`` for each of them on a backend and
yields one ``Outcome`` per task as it finishes (any order; a task's result never depends on the
schedule: seeds come from the task's identity, ``task_seed``). Every failure (an exception, the
memory bound, the time limit, a lost worker) is that task's outcome, never the batch's end. The
caller, in the driver process, is the one writer: it writes each result atomically as it arrives.

Backends (``ExecutorConfig.backend``): ``local`` (this process for one worker, else worker
processes of this machine) and ``ray`` (Ray tasks on a local instance or a cluster; the [ray] extra).
docs/scaling.md has the measurements and the projection to a cluster.
"""
from __future__ import annotations

from contextlib import closing

from ..config import EXECUTOR_BACKENDS, ExecutorConfig
from ..errors import GopiInputError
from .files import Packed, local_dir, name_origin, origin_of, pack_dir, read_dir, write_dir_atomic
from .task import ERROR, LOST, MEMORY, OK, TIMEOUT, Outcome, Task, memory_bound, run_task, task_seed


def check_config(cfg: ExecutorConfig) -> None:
    """GopiInputError for an unknown backend, no workers, or Ray missing when it is asked for."""
    if cfg.backend not in EXECUTOR_BACKENDS:
        raise GopiInputError("--backend", f"unknown backend {cfg.backend!r}; choose from {', '.join(EXECUTOR_BACKENDS)}")
    if cfg.workers < 1:
        raise GopiInputError("--workers", f"need at least 1 worker, got {cfg.workers}")
    if cfg.chunk_size < 1:
        raise GopiInputError("--chunk-size", f"need at least 1 task per chunk, got {cfg.chunk_size}")
    if cfg.ray_address is not None and cfg.backend != "ray":
        raise GopiInputError("--ray-address", "is for --backend ray")
    if cfg.backend == "ray":
        from .ray_backend import check_available

        check_available()


def execute(fn, tasks, cfg: ExecutorConfig = ExecutorConfig(), shared=None, stop=lambda: False,
            progress: bool = True, desc: str | None = None, unit: str = "task", initial: int = 0, total: int | None = None,
            ship=None):
    """Run ``fn(task.payload, shared)`` for every task of ``tasks`` on ``cfg.backend``; yields an
    ``Outcome`` per task as it finishes. ``fn`` must be a module-level function (it is pickled by
    reference); ``shared``: read-only data every task gets (sent once per worker; with Ray, once into
    the object store). ``stop()`` True: no new task starts (the running ones finish; the rest yield
    nothing). A progress bar (tqdm) counts the tasks' ``units`` (``initial`` of ``total`` done before).
    ``ship(payload)``: with Ray and ``cfg.ship_inputs``, what a payload becomes just before its task
    is sent (e.g. its case folder packed into bytes, ``pack_dir``): only the tasks in flight are held
    in memory."""
    from tqdm import tqdm

    check_config(cfg)
    tasks = list(tasks)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise GopiInputError("tasks", "two tasks have the same key")
    if cfg.backend == "ray":
        from .ray_backend import run_ray as run
    elif not (cfg.workers == 1 or len(tasks) <= 1 if cfg.in_process is None else cfg.in_process):
        from .local import run_processes as run
    else:
        from .local import run_inline as run
    units = {t.key: t.units for t in tasks}
    n = sum(units.values()) + initial if total is None else total
    with tqdm(total=n, initial=initial, desc=desc, unit=unit, disable=not progress, smoothing=0.05) as bar, \
            closing(run(fn, tasks, cfg, shared, stop, **({"ship": ship} if cfg.backend == "ray" else {}))) as outcomes:
        for o in outcomes:
            bar.update(units[o.key])
            yield o


__all__ = ["ExecutorConfig", "EXECUTOR_BACKENDS", "Task", "Outcome", "execute", "check_config", "task_seed", "run_task",
           "memory_bound", "Packed", "pack_dir", "read_dir", "local_dir", "origin_of", "name_origin", "write_dir_atomic",
           "OK", "ERROR", "MEMORY", "TIMEOUT", "LOST"]
