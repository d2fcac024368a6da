import json

import numpy as np

from gopi_geo.bench.trans_misses import case_rows, summary


def _case(root, name, category, target_xy, back_gap, placed_xy):
    """A benchmark case seen from the origin along +x, the target at ``target_xy`` facing -x (its
    back towards the wall x = 4), ``back_gap`` metres off the wall, placed at ``placed_xy``."""
    d = root / "data" / "val" / name
    (d / "scene").mkdir(parents=True)
    size = [0.4, 1.0, 1.8]
    cx = 4.0 - back_gap - size[0] / 2
    ref = {"category": category, "pose": {"t": [cx, target_xy[1], 0.0], "yaw": np.pi},
           "target_box": {"center": [cx, target_xy[1], 0.9], "size": size, "yaw": np.pi},
           "room_polygon": [[-1, -3], [4, -3], [4, 3], [-1, 3]]}
    (d / "reference.json").write_text(json.dumps(ref))
    (d / "scene" / "camera.json").write_text(json.dumps({"T_world_from_camera": np.eye(4).tolist()}))
    p = root / "report" / "placements" / "geo+scorer"
    p.mkdir(parents=True, exist_ok=True)
    (p / f"val__{name}.json").write_text(json.dumps({"pose": {"t": [*placed_xy, 0.0], "yaw": np.pi}}))


def test_misses_are_split_along_and_across_the_ray_and_by_wall_contact(tmp_path):
    # a bookshelf 2 cm off the wall placed 0.5 m nearer the camera; a cabinet 1 m off the wall placed
    # 0.1 m across the ray (a hit)
    _case(tmp_path, "val_000000", "bookshelf", (3.78, 0.0), 0.02, (3.28, 0.0))
    _case(tmp_path, "val_000001", "cabinet", (2.8, 0.0), 1.0, (2.8, 0.1))
    rows = case_rows(tmp_path / "report", tmp_path / "data", "val", "geo+scorer")
    a, b = rows
    assert a["against_wall"] and not b["against_wall"]
    np.testing.assert_allclose([a["err"], a["along"], a["across"], a["back_to_wall"]], [0.5, -0.5, 0.0, 0.02], atol=1e-9)
    np.testing.assert_allclose([b["err"], b["along"], b["across"], b["back_to_wall"]], [0.1, 0.0, 0.1, 1.0], atol=1e-9)
    assert [r["ok"] for r in rows] == [False, True]
    text = summary(rows)
    assert "2 cases, 1 translation misses" in text
    assert "against a wall 100.0 % of 1; the others 0.0 % of 1" in text
    assert "median |error along the ray| 0.50 m, across 0.00 m; placed nearer than the target: 100 %" in text
