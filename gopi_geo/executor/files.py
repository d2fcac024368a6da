"""Folders that travel as bytes: inputs shipped to workers that share no file system with the
driver, and outputs sent back for the driver, the one writer, to write atomically."""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path



@dataclass(frozen=True)
class Packed:
    """A folder as bytes: ``files`` {relative posix path: content}; ``origin``: the path it was read
    from (error messages name it, not the worker's temporary copy)."""

    origin: str
    files: dict

    @property
    def name(self) -> str:
        return Path(self.origin).name or "folder"


def pack_dir(path) -> Packed:
    """Every regular file under folder ``path`` (recursively) as bytes."""
    root = Path(path)
    files = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            files[p.relative_to(root).as_posix()] = p.read_bytes()
    return Packed(str(path), files)


def write_dir_atomic(final, files: dict) -> Path:
    """Write a whole folder: the files go to a hidden sibling, renamed to ``final`` when complete (a
    folder that exists is finished). Returns ``final``."""
    final = Path(final)
    tmp = final.parent / f".tmp_{final.name}_{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    try:
        for rel, data in files.items():
            p = tmp / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        os.replace(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return final


def read_dir(path) -> dict:
    """{relative posix path: bytes} of the files under ``path`` (``pack_dir`` without the origin)."""
    return pack_dir(path).files


def _memory_dir() -> str | None:
    """/dev/shm when it is a writable folder (memory-backed: unpacking a case there takes about 1 ms,
    on a disk about 18 ms), else None (the default temporary folder)."""
    shm = "/dev/shm"
    return shm if os.path.isdir(shm) and os.access(shm, os.W_OK) else None


@contextmanager
def local_dir(source):
    """A readable folder for ``source``: the path itself, or a ``Packed`` folder unpacked into a
    temporary folder of the same name in memory where possible (removed afterwards)."""
    if not isinstance(source, Packed):
        yield Path(source)
        return
    with tempfile.TemporaryDirectory(prefix="gopi_in_", dir=_memory_dir()) as tmp:
        d = Path(tmp) / source.name
        for rel, data in source.files.items():
            p = d / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        yield d


def origin_of(source) -> str:
    """The path a task's input names in its records: the folder, or where a ``Packed`` one came from."""
    return source.origin if isinstance(source, Packed) else str(source)


def name_origin(text: str, local: Path, source) -> str:
    """``text`` with a worker's temporary copy ``local`` of ``source`` named by its origin."""
    return text.replace(str(local), origin_of(source)) if isinstance(source, Packed) else text
