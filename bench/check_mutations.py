"""Do the tests notice real bugs? Apply each named mutation to the source, run the test suite, put the
source back, and print which tests failed (a mutation that fails no test is a hole in the suite).

    python bench/check_mutations.py            # all mutations, whole suite (about 30 s each on 2 cores)

The file is restored after each run, also on Ctrl-C. Run it on a clean working tree.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# (name, file, original text, mutated text)
MUTATIONS = [
    ("frustum overflow limit 0.1 -> 0.5", "gopi_geo/config.py",
     "    max_overflow: float = 0.1  #", "    max_overflow: float = 0.5  #"),
    ("metric occlusion tolerance 3 cm -> 50 cm", "bench/metrics.py",
     "    depth_eps: float = 0.03\n", "    depth_eps: float = 0.5\n"),
    ("highest horizontal plane below the camera as the floor", "gopi_geo/geometry/planes.py",
     "        h, fn = floors[0]  #", "        h, fn = floors[-1]  #"),
]


def main() -> int:
    holes = 0
    for name, rel, old, new in MUTATIONS:
        path = ROOT / rel
        src = path.read_text()
        if src.count(old) != 1:
            print(f"{name}: the original text is not found once in {rel}; update this script")
            return 2
        try:
            path.write_text(src.replace(old, new))
            proc = subprocess.run([sys.executable, "-m", "pytest", "tests", "-q", "-p", "no:cacheprovider"],
                                  cwd=ROOT, capture_output=True, text=True)
        finally:
            path.write_text(src)
        failed = [ln.split(" ", 1)[1] for ln in proc.stdout.splitlines() if ln.startswith("FAILED ")]
        print(f"{name}: {'caught by ' + ', '.join(failed) if failed else 'NOT CAUGHT'}")
        holes += not failed
    return 1 if holes else 0


if __name__ == "__main__":
    sys.exit(main())
