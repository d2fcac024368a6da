"""One task and its outcome, and running one task inside a worker: isolation (any exception is the
task's outcome), the per-task memory bound (an address-space limit) and the per-task time limit."""
from __future__ import annotations

import hashlib
import os
import resource
import signal
import socket
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

OK, ERROR, MEMORY, TIMEOUT, LOST = "ok", "error", "memory", "timeout", "lost"


@dataclass
class Task:
    """``key``: the task's identity (unique in its batch; names its outcome and derives its seed);
    ``payload``: the picklable argument of the task function; ``units``: what it counts for on the
    progress bar (a scene of three cases: 3)."""

    key: str
    payload: Any
    units: int = 1


@dataclass
class Outcome:
    """What became of one task. ``status``: ok (``value`` is the function's return value), error (it
    raised: ``error`` is ``Type: message``, ``error_type`` the class name), memory (it went past the
    per-task memory bound), timeout (past the time limit), lost (its worker died: ``error`` says how).
    ``seconds``: wall time in the worker; ``node``: the host (local) or Ray node id that ran it."""

    key: str
    status: str
    value: Any = None
    error: str | None = None
    error_type: str | None = None
    seconds: float = 0.0
    node: str | None = None
    pid: int | None = None

    @property
    def ok(self) -> bool:
        return self.status == OK


def task_seed(base: int, key: str) -> int:
    """A 63-bit seed from a task's identity (never from its order): the same (base, key) gives the
    same seed on any backend, worker or schedule."""
    h = hashlib.blake2b(f"{int(base)}:{key}".encode(), digest_size=8).digest()
    return int.from_bytes(h, "little") >> 1


class TaskTimeout(BaseException):  # not an Exception: a task's own `except Exception` must not swallow it
    pass


def _address_space() -> int:
    """Bytes of address space this process holds now (Linux /proc; 0 when unknown)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


@contextmanager
def memory_bound(memory_mb: float | None):
    """Limit this process's address space to what it holds now plus ``memory_mb`` MB while the block
    runs (the soft RLIMIT_AS; the hard limit is untouched, so it is restored afterwards): an allocation
    past it raises MemoryError in the block (or, in native code that cannot fail cleanly, ends the
    process, which the executor records as the task's loss). ``None`` or 0: no bound."""
    held = _address_space()
    if not memory_mb or not held or not hasattr(resource, "RLIMIT_AS"):
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = held + int(memory_mb * 2**20)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextmanager
def time_limit(seconds: float):
    """Raise TaskTimeout in the block after ``seconds`` (SIGALRM; only in the main thread; 0: none)."""
    if not seconds or not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        yield
        return

    def _alarm(signum, frame):
        raise TaskTimeout()

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run_task(fn, task: Task, shared=None, memory_mb: float | None = None, timeout_s: float = 0.0,
             node: str | None = None) -> Outcome:
    """``fn(task.payload, shared)`` under the memory bound and the time limit; never raises an
    Exception: whatever goes wrong is the outcome's status and error."""
    t0 = time.perf_counter()
    node = node or socket.gethostname()
    try:
        with memory_bound(memory_mb), time_limit(timeout_s):
            value = fn(task.payload, shared)
        return Outcome(task.key, OK, value, seconds=time.perf_counter() - t0, node=node, pid=os.getpid())
    except MemoryError as exc:
        detail = f" ({exc})" if str(exc) else ""
        bound = f"over the per-task memory bound of {memory_mb:g} MB" if memory_mb else "out of memory"
        status, err, et = MEMORY, f"MemoryError: {bound}{detail}", "MemoryError"
    except TaskTimeout:
        status, err, et = TIMEOUT, f"exceeded the {timeout_s:g} s time limit", None
    except Exception as exc:  # noqa: BLE001  (isolation: any failure is this task's outcome)
        status, err, et = ERROR, f"{type(exc).__name__}: {exc}", type(exc).__name__
    return Outcome(task.key, status, None, err, et, time.perf_counter() - t0, node, os.getpid())
