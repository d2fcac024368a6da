"""Atomic file writes: a crash, a full disk or SIGKILL leaves the old file or the new one, never a torn one."""
from __future__ import annotations

import os
from pathlib import Path


def atomic_write(path, write) -> Path:
    """Write ``path`` atomically: ``write(tmp)`` fills a temporary file next to it (a hidden name
    with the same suffix, so writers that choose the format by suffix work), which is fsynced and
    renamed over ``path`` (then the folder is fsynced). On any failure the temporary file is
    removed and ``path`` is as it was. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    try:
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:  # a folder that cannot be opened for sync (some file systems): the rename stands
        pass
    return path


def atomic_write_text(path, text: str) -> Path:
    """``atomic_write`` of a UTF-8 text."""
    return atomic_write(path, lambda p: Path(p).write_text(text, encoding="utf-8"))
