"""Compare two runs' placement files (``bench compare`` writes them under REPORT/placements/<method>/)
case by case, ignoring timing: used to show that a refactoring leaves every placement unchanged.

    python bench/diff_placements.py runs/base/val300 runs/new/val300 [--tol 1e-9]

Prints, per method, how many placements are identical (numbers equal within ``--tol``, everything
else exactly), and the first differences. Exit status 1 when any differs.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

IGNORED = {"timing_s"}


def diff(a, b, tol: float, path: str = "") -> list[str]:
    """Differences between two JSON values (numbers within ``tol`` relative / absolute count as equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k in IGNORED:
                continue
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'first' if k in a else 'second'}")
            else:
                out += diff(a[k], b[k], tol, f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} vs {len(b)}"]
        return [d for x, y in zip(a, b) for d in diff(x, y, tol, path)]
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) and not isinstance(b, bool):
        return [] if math.isclose(a, b, rel_tol=tol, abs_tol=tol) else [f"{path}: {a!r} vs {b!r}"]
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("first")
    ap.add_argument("second")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--show", type=int, default=5, help="differing cases to print per method")
    args = ap.parse_args(argv)
    A, B = Path(args.first) / "placements", Path(args.second) / "placements"
    bad = 0
    for m in sorted(p.name for p in A.iterdir() if p.is_dir()):
        fa = {p.name: p for p in (A / m).glob("*.json")}
        fb = {p.name: p for p in (B / m).glob("*.json")} if (B / m).is_dir() else {}
        same, diffs = 0, []
        for name in sorted(set(fa) | set(fb)):
            if name not in fa or name not in fb:
                diffs.append((name, ["missing in " + ("second" if name in fa else "first")]))
                continue
            d = diff(json.loads(fa[name].read_text()), json.loads(fb[name].read_text()), args.tol)
            if d:
                diffs.append((name, d))
            else:
                same += 1
        print(f"{m}: {same} of {len(set(fa) | set(fb))} identical")
        for name, d in diffs[: args.show]:
            print(f"  {name}: {len(d)} differences, e.g. {'; '.join(d[:3])}")
        bad += len(diffs)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
