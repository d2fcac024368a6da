"""How much of a benchmark split's yaw any method can get right: the yaw noise no context reveals.

The generator turns some items by a random amount that nothing else in the scene shows: a chair
pulled out from its table and turned by up to +-26 degrees, an armchair angled by up to +-40, a
chair standing free at any yaw (``layout.Item.spread``). Inside M the object is unseen, so even a
method that knew the noise-free yaw exactly would be within 10 degrees of such a target only with
probability min(1, 10 deg / spread) (a yaw uniform over the circle: 20 deg x symmetry order /
360 deg). This script replays each case's layout from its reference.json (same seeds, nothing
rendered), and prints the expected YawSym@10 deg ceiling of the split and, given a ``bench compare``
results.json, each method's YawSym on the cases whose yaw is fixed by context ("fixed"), jittered
("jitter") or uniform ("uniform"). Items turned with their whole group (a dining table at a random
yaw, a free-standing sofa group) count as fixed: their group shows the turn, when it is in view.

    python -m gopi_geo.bench.yaw_ceiling --data data/hard_val --preset hard [--results reports/X/results.json]
"""
from __future__ import annotations

import argparse
import glob
import json
import math
from collections import defaultdict

import numpy as np

from gopi_geo.categories import symmetry_order

from .generator import generate as gen
from .generator.layout import furnish
from .generator.presets import preset_config

WINDOW_DEG = 10.0


def hit_probability(spread: float, order: int, window_deg: float = WINDOW_DEG) -> float:
    """Chance that the noise-free yaw lies within ``window_deg`` of a yaw drawn uniformly within
    +-``spread`` radians of it (``spread`` >= pi: anywhere), for an object of symmetry ``order``
    (0: rotationally symmetric, always 1)."""
    if spread <= 0.0 or order == 0:
        return 1.0
    w = math.radians(window_deg)
    if spread >= math.pi:
        return min(1.0, 2.0 * w * max(order, 1) / (2.0 * math.pi))
    return min(1.0, w / spread)


def target_spread(ref: dict, cfg) -> float:
    """The target's yaw spread (radians) from its reference.json ``ref``: the case's layout replayed
    as ``generate.build_scene`` draws it (room, doorways, furniture; no clutter, nothing rendered)."""
    keys = (ref["seed"], gen.SPLITS.index(ref["split"]), ref["scene_index"], ref["scene_attempt"])
    rng = gen._rng(*keys, 0)
    room_type = gen.ROOM_TYPES[int(rng.integers(len(gen.ROOM_TYPES)))]
    room = gen.sample_room(rng, room_type, gen._rng(*keys, gen.RNG_SHAPE) if cfg.reshape_p else None, cfg.reshape_p)
    if cfg.open_door_p:
        gen.open_doorways(room, gen._rng(*keys, gen.RNG_DOORS), cfg.open_door_p, cfg.textures)
    it = furnish(room, rng, cfg.angled).items[ref["target_instance"]]
    d = (room.yaw + it.yaw - ref["target_box"]["yaw"] + math.pi) % (2 * math.pi) - math.pi
    if it.category != ref["category"] or abs(d) > 1e-6:
        raise RuntimeError(f"replayed layout does not match {ref['split']}/{ref['scene_id']} (other generator version?)")
    return float(it.spread)


def kind(spread: float) -> str:
    return "fixed" if spread == 0.0 else ("uniform" if spread >= math.pi else "jitter")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, help="benchmark folder (its SPLIT/CASE/reference.json)")
    ap.add_argument("--preset", required=True, help="the generator preset the folder was made with")
    ap.add_argument("--split", default=None, help="only this split")
    ap.add_argument("--results", default=None, help="a bench compare results.json on the same cases")
    a = ap.parse_args(argv)
    cfg = preset_config(a.preset)
    rows = {}
    for f in sorted(glob.glob(f"{a.data}/{a.split or '*'}/*/reference.json")):
        ref = json.load(open(f))
        split, case = f.split("/")[-3], f.split("/")[-2]
        sp = target_spread(ref, cfg)
        rows[f"{split}__{case}"] = (sp, hit_probability(sp, symmetry_order(ref["category"])))
    n = len(rows)
    kinds = defaultdict(int)
    for sp, _ in rows.values():
        kinds[kind(sp)] += 1
    ceiling = 100.0 * float(np.mean([p for _, p in rows.values()]))
    print(f"{a.data} ({a.preset}): {n} cases; target yaw {dict(kinds)}; "
          f"YawSym@{WINDOW_DEG:g} ceiling {ceiling:.1f} % (expected, a method knowing each noise-free yaw)")
    if a.results:
        R = json.load(open(a.results))
        for meth in R["methods"]:
            hit = defaultdict(list)
            for x in R["records"]:
                if x["method"] == meth and x["status"] == "ok" and x["case"] in rows:
                    hit[kind(rows[x["case"]][0])].append(x["measured"]["yaw_err_sym_deg"] < WINDOW_DEG)
            allh = [h for v in hit.values() for h in v]
            parts = ", ".join(f"{k} {100 * np.mean(v):.1f} % of {len(v)}" for k, v in sorted(hit.items()))
            print(f"  {meth}: YawSym {100 * np.mean(allh):.1f} % ({parts})")


if __name__ == "__main__":
    main()
