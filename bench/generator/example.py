"""Write the bundled demo case: the first clearly visible floor seat (chair, armchair or sofa) with a
closed mask among the generator's scenes for seed 2026.

    python -m gopi_geo.bench.generator.example gopi_geo/data/example_case
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

from .generate import GeneratorConfig, generate_scene

SEATS = ("chair", "armchair", "sofa")


def make_example(out, seed: int = 2026, cfg: GeneratorConfig = GeneratorConfig(with_mesh=True), max_scenes: int = 200) -> Path:
    from gopi_geo.io import save_case

    for j in range(max_scenes):
        for case, ref in generate_scene(seed, "train", j, 3, cfg):
            e = ref.extra
            if (e["category"] in SEATS and not ref.open_mask and e["visible_ratio"] >= 0.9
                    and e["visible_pixels"] >= 0.04 * cfg.width * cfg.height):
                out = Path(out)
                if out.exists():
                    shutil.rmtree(out)
                ref.extra["case"] = "example_case"
                case.name = "example_case"
                return save_case(case, out, ref)
    raise RuntimeError("no suitable example found")


if __name__ == "__main__":
    print(make_example(sys.argv[1] if len(sys.argv) > 1 else "runs/example_case"))
