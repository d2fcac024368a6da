"""The local backend: tasks in this process (one worker) or on worker processes of this machine.

Each worker gets the task function and the shared data once, at its start, then one task at a time.
A worker that dies (a segfault, the OOM killer, ``os._exit``) or runs past the time limit is killed
and replaced; its task's outcome is ``lost`` / ``timeout`` and the batch goes on. Each task runs
under the per-task memory bound (``task.memory_bound``) in its worker.
"""
from __future__ import annotations

import signal
import time
from collections import deque

from .task import LOST, TIMEOUT, Outcome, Task, run_task

READY = "ready"  # a worker's first message: its start-up (spawn, imports) does not count against a task's time


def run_inline(fn, tasks: list[Task], cfg, shared=None, stop=lambda: False):
    """The tasks one after the other in this process (the time limit by SIGALRM); yields outcomes."""
    for t in tasks:
        if stop():
            return
        yield run_task(fn, t, shared, cfg.memory_mb, cfg.timeout_s)


def _worker(conn, fn, shared, memory_mb) -> None:
    """A worker process: says it is ready (started, the function imported), then runs the tasks it
    is sent until it gets None. SIGINT is the parent's."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn.send(READY)
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        conn.send(run_task(fn, task, shared, memory_mb))


def run_processes(fn, tasks: list[Task], cfg, shared=None, stop=lambda: False):
    """The tasks on ``cfg.workers`` processes of this machine; yields outcomes as they finish."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context(cfg.start_method)
    pool: list[dict] = []

    def start():
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(child, fn, shared, cfg.memory_mb), daemon=True)
        p.start()
        child.close()
        return {"proc": p, "conn": parent, "task": None, "t0": 0.0, "done": 0, "ready": False}

    def retire(w):
        try:
            w["conn"].send(None)
        except (OSError, ValueError):
            pass
        w["proc"].join(timeout=5)
        if w["proc"].is_alive():
            w["proc"].kill()
            w["proc"].join()

    todo = deque(tasks)
    failed_starts: list = []

    def dispatch():
        for w in pool:
            if w["ready"] and w["task"] is None and todo and not stop():
                w["task"], w["t0"] = todo.popleft(), time.perf_counter()
                w["conn"].send(w["task"])

    try:
        for _ in range(min(cfg.workers, len(tasks))):
            pool.append(start())
        while True:
            dispatch()
            busy = [w for w in pool if w["task"] is not None]
            starting = [w for w in pool if not w["ready"]] if todo and not stop() else []
            if not busy and not starting:
                return
            ready = wait([w["conn"] for w in busy + starting] + [w["proc"].sentinel for w in busy + starting], timeout=0.2)
            results = []
            for i, w in enumerate(pool):
                if not w["ready"]:
                    if w["conn"] in ready:
                        try:
                            w["ready"] = w["conn"].recv() == READY
                        except (EOFError, OSError):
                            pass
                    if not w["ready"] and not w["proc"].is_alive():  # died starting: start another, a few times
                        w["proc"].join()
                        failed_starts.append(w["proc"].exitcode)
                        pool[i] = start()
                    continue
                t = w["task"]
                if t is None:
                    continue
                dt = time.perf_counter() - w["t0"]
                failure = None
                if w["conn"] in ready:
                    try:
                        results.append(w["conn"].recv())
                    except (EOFError, OSError):
                        w["proc"].join(timeout=5)
                        failure = (LOST, f"the worker process died (exit code {w['proc'].exitcode})")
                    else:
                        w["task"] = None
                        w["done"] += 1
                        if cfg.tasks_per_worker and w["done"] >= cfg.tasks_per_worker:
                            retire(w)
                            pool[i] = start()
                        continue
                elif not w["proc"].is_alive():
                    failure = (LOST, f"the worker process died (exit code {w['proc'].exitcode})")
                elif cfg.timeout_s and dt > cfg.timeout_s:
                    failure = (TIMEOUT, f"exceeded the {cfg.timeout_s:g} s time limit")
                if failure:
                    w["proc"].kill()
                    w["proc"].join()
                    pool[i] = start()
                    results.append(Outcome(t.key, failure[0], error=failure[1], seconds=dt))
            dispatch()  # the free workers get their next task before the caller handles (writes) these results
            yield from results
            if len(failed_starts) > 3 * cfg.workers and not any(w["ready"] for w in pool):
                err = f"worker processes cannot start (exit codes {sorted(set(failed_starts))})"
                while todo:
                    yield Outcome(todo.popleft().key, LOST, error=err)
    finally:
        for w in pool:
            try:
                w["conn"].send(None)
            except (OSError, ValueError):
                pass
        for w in pool:
            w["proc"].join(timeout=5)
            if w["proc"].is_alive():
                w["proc"].kill()
