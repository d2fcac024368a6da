"""JSON reading with errors that name the file."""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import GopiInputError


def read_json(path) -> dict:
    """Read a JSON object from ``path``; missing, unreadable or malformed files raise GopiInputError."""
    path = Path(path)
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise GopiInputError(str(path), f"cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise GopiInputError(str(path), f"is not valid JSON (truncated or malformed: {exc})") from None
    if not isinstance(data, dict):
        raise GopiInputError(str(path), f"expected a JSON object, got {type(data).__name__}")
    return data


def write_json(obj: dict, path) -> None:
    """Write ``obj`` as indented JSON, creating parent folders."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2))


def require(d: dict, key: str, where: str):
    """d[key], or GopiInputError naming ``where.key`` when it is absent."""
    if key not in d:
        raise GopiInputError(f"{where}: {key}", "field is missing")
    return d[key]
