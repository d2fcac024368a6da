"""Finding the case folders of a benchmark split (or of any folder of cases)."""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import GopiInputError


def is_case(p: Path) -> bool:
    """True when folder ``p`` looks like a case (it has scene/ and furniture/)."""
    return (p / "scene").is_dir() and (p / "furniture").is_dir()


def list_cases(data, split: str) -> list[Path]:
    """Case folders of ``split`` under ``data``, sorted.

    Looks for, in order: ``data/manifest.json`` holding ``{"splits": {split: [case paths relative to
    data]}}`` (or ``{split: [...]}``); the case folders directly under ``data/split/``; the case folders
    directly under ``data`` (a folder of cases without splits).
    """
    d = Path(data)
    if not d.is_dir():
        raise GopiInputError(str(d), "data folder is missing")
    man = d / "manifest.json"
    if man.is_file():
        m = json.loads(man.read_text())
        splits = m.get("splits", m)
        if split not in splits:
            raise GopiInputError(str(man), f"no split {split!r}; has {', '.join(map(str, splits))}")
        entries = splits[split]
        if isinstance(entries, dict):  # {"cases": [...]} or {name: ...}
            entries = entries.get("cases", list(entries))
        cases = [d / str(e["path"] if isinstance(e, dict) else e) for e in entries]
        missing = [c for c in cases if not is_case(c)]
        if missing:
            raise GopiInputError(str(man), f"{len(missing)} listed cases are missing, e.g. {missing[0]}")
        return sorted(cases)
    for base in (d / split, d):
        if base.is_dir():
            cases = sorted(p for p in base.iterdir() if p.is_dir() and is_case(p))
            if cases:
                return cases
    raise GopiInputError(str(d), f"no cases for split {split!r} (no manifest.json, no case folders in {d / split} or {d})")


