"""The Ray backend (``pip install gopi-geo[ray]``): tasks as Ray tasks, in chunks.

The shared data (model weights, read-only tables) goes once into the object store; each Ray task
runs a chunk of tasks one after the other (each isolated, under the memory bound and time limit,
as in the local backend) and declares ``cpus_per_task`` CPUs and ``memory_mb`` of memory. A chunk
whose worker is lost is re-run by Ray up to ``max_retries`` times; after that its tasks are run
again one by one, and a task that still loses its worker is ``lost``. The driver keeps one outcome
per task key, so nothing is lost or duplicated, and results come back through Ray: the driver
writes them, so no file system is shared with the workers (inputs travel as bytes when the call
site packs them, ``files.Packed``).
"""
from __future__ import annotations

import logging
import math
import time
from collections import deque

from ..errors import GopiInputError
from .task import LOST, TIMEOUT, Outcome, run_task

EXTRA = "pip install 'gopi-geo[ray]'"


def import_ray():
    """The ``ray`` module, or GopiInputError naming the extra that installs it."""
    try:
        import ray
    except ImportError:
        raise GopiInputError("--backend", f"ray is not installed: {EXTRA}") from None
    return ray


def _run_chunk(fn, tasks, shared, memory_mb, timeout_s):
    """In a Ray worker: the chunk's tasks, each under the bounds; their outcomes (with the node id)."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    return [run_task(fn, t, shared, memory_mb, timeout_s, node=node) for t in tasks]


def chunks_of(n_tasks: int, chunk_size: int, slots: int) -> int:
    """Tasks per Ray task: ``chunk_size``, fewer when the tasks are too few to give every one of the
    ``slots`` concurrent Ray tasks two chunks."""
    return max(1, min(int(chunk_size), math.ceil(n_tasks / max(1, 2 * slots))))


def start(cfg, ray):
    """Connect to ``cfg.ray_address`` or start a local instance of ``cfg.workers`` CPUs; returns True
    when this call started (and must stop) it."""
    if ray.is_initialized():
        return False
    opts = dict(include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    try:
        if cfg.ray_address:
            ray.init(address=cfg.ray_address, **opts)
        else:
            ray.init(num_cpus=int(math.ceil(cfg.workers * cfg.cpus_per_task)),
                     object_store_memory=int(cfg.object_store_mb * 2**20), **opts)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise GopiInputError("--ray-address", f"cannot start or reach Ray ({cfg.ray_address or 'local'}): {exc}") from None
    return True


def run_ray(fn, tasks, cfg, shared=None, stop=lambda: False, ship=None):
    """The tasks as Ray tasks (chunks of ``chunks_of`` tasks); yields one outcome per task key. With
    ``cfg.ship_inputs``, ``ship(payload)`` makes each payload what travels, as its chunk is sent."""
    from dataclasses import replace

    def sent(chunk):
        if ship is None or not cfg.ship_inputs:
            return chunk
        return [replace(t, payload=ship(t.payload)) for t in chunk]

    ray = import_ray()
    started = start(cfg, ray)
    try:
        slots = max(1, int(ray.cluster_resources().get("CPU", cfg.workers) // cfg.cpus_per_task))
        if not cfg.ray_address and started:
            slots = min(slots, cfg.workers)
        size = chunks_of(len(tasks), cfg.chunk_size, slots)
        opts = dict(num_cpus=cfg.cpus_per_task, max_retries=cfg.max_retries, retry_exceptions=False)
        if cfg.memory_mb:
            opts["memory"] = int(cfg.memory_mb * 2**20)
        remote = ray.remote(_run_chunk).options(**opts)
        shared_ref = ray.put(shared)
        todo = deque(tasks[i:i + size] for i in range(0, len(tasks), size))
        inflight: dict = {}
        seen: set = set()
        while True:
            while todo and len(inflight) < 2 * slots and not stop():
                chunk = todo.popleft()
                ref = remote.remote(fn, sent(chunk), shared_ref, cfg.memory_mb, cfg.timeout_s)
                inflight[ref] = (chunk, time.monotonic())
            if not inflight:
                return
            done, _ = ray.wait(list(inflight), num_returns=1, timeout=0.5)
            for ref in done:
                chunk, _t = inflight.pop(ref)
                try:
                    outs = ray.get(ref)
                except ray.exceptions.RayError as exc:  # the worker was lost past its retries
                    if len(chunk) > 1:
                        todo.extendleft([t] for t in reversed(chunk))  # find the culprit task by task
                        continue
                    outs = [Outcome(chunk[0].key, LOST, error=f"its Ray worker was lost {cfg.max_retries + 1} times "
                                                              f"({type(exc).__name__})")]
                for o in outs:
                    if o.key not in seen:
                        seen.add(o.key)
                        yield o
            if cfg.timeout_s:  # a worker stuck in native code past every task's limit: cancelled
                now = time.monotonic()
                for ref, (chunk, t0) in list(inflight.items()):
                    if now - t0 > 2 * cfg.timeout_s * len(chunk) + 60:
                        ray.cancel(ref, force=True)
                        del inflight[ref]
                        for t in chunk:
                            if t.key not in seen:
                                seen.add(t.key)
                                yield Outcome(t.key, TIMEOUT, error=f"exceeded the {cfg.timeout_s:g} s time limit")
    finally:
        if started:
            ray.shutdown()


def check_available() -> None:
    """GopiInputError naming the extra when ray is not installed (checked before any work)."""
    import_ray()
