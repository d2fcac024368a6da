"""Timings of the geometric core (median of repeats, after one warm-up).

Run on ONE core:
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 .venv/bin/python bench/perf_geometry.py

Scene: a 6 x 5 x 2.7 m analytic box room rotated 17 degrees with 12 box obstacles, 90-degree camera,
2 cm depth noise, M a rectangle on the floor; furniture: a 0.5 x 0.5 x 0.9 m box prior (mesh). Cases
640x480 and 1920x1080 (``--sizes`` to choose). Targets at 640x480 on one core: scene analysis
(back-projection, downsampling, planes, axes) <= 60 ms, 1,000-pose collision <= 30 ms, 100-pose
frustum checks <= 30 ms.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _one_thread():
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(k, "1")
    try:
        import open3d as o3d

        o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    except Exception:  # open3d is not in the hot path
        pass
    try:
        import torch

        torch.set_num_threads(1)
    except Exception:
        pass


def make_case(width: int, height: int, seed: int = 0):
    from gopi_geo import furniture
    from gopi_geo.bench.boxroom import Box, BoxRoom, box_mesh, look_at
    from gopi_geo.types import Pose, SceneObservation

    rng = np.random.default_rng(seed)
    boxes = []
    for _ in range(12):
        x, y = rng.uniform([-2.5, -2.0], [2.5, 2.0])
        if np.hypot(x + 2.2, y + 1.8) < 1.2:
            continue
        boxes.append(Box(Pose([x, y, 0.0], rng.uniform(-np.pi, np.pi)), tuple(rng.uniform([0.3, 0.3, 0.4], [1.0, 1.0, 1.6]))))
    room = BoxRoom(size=(6.0, 5.0, 2.7), yaw=np.radians(17.0), offset=(0.4, -0.3), floor_z=0.0, boxes=tuple(boxes))
    w = room.world_from_room
    cam = look_at(w.transform([-2.4, -1.9, 1.4]), w.transform([1.5, 1.2, 0.4]), width, height, 90.0)
    depth, _, rgb = room.render(cam)
    depth = np.maximum(depth + rng.normal(0, 0.02, depth.shape).astype(np.float32), 0)
    mask = np.zeros(depth.shape, bool)
    mask[int(0.55 * height):int(0.85 * height), int(0.4 * width):int(0.6 * width)] = True
    scene = SceneObservation(rgb, depth, mask, cam)
    prior = furniture.from_mesh(box_mesh((0.5, 0.5, 0.9)), "cabinet", "floor", voxel_size=0.02)
    return room, scene, prior


def median_ms(fn, repeats: int) -> float:
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def run(width: int, height: int, repeats: int) -> dict:
    from gopi_geo.geometry import checks
    from gopi_geo.geometry.collision import check_collision, prepare_furniture
    from gopi_geo.geometry.scene import GeometryConfig, analyze_scene

    room, scene, prior = make_case(width, height)
    cfg = GeometryConfig()
    geoms = []
    stages = {}
    for _ in range(repeats + 1):
        g = analyze_scene(scene, cfg)
        geoms.append(g.timings_s)
    for k in geoms[0]:
        stages[k] = 1e3 * float(np.median([t[k] for t in geoms[1:]]))
    g = analyze_scene(scene, cfg)
    furn = prepare_furniture(prior)
    rng = np.random.default_rng(1)
    n = 1000
    # candidates spread over the observed floor, like the placer's sampling
    P = g.points[g.points[:, 2] < g.support.floor_z(g.points[:, :2]) + 0.05]
    sel = P[rng.integers(0, len(P), n)]
    t = np.c_[sel[:, :2], g.support.floor_z(sel[:, :2])]
    yaw = rng.uniform(-np.pi, np.pi, n)
    res = check_collision(g.grid, furn, t, yaw)
    out = {
        "stages": stages,
        "analysis_core": sum(stages[k] for k in ("backproject", "downsample", "normals", "support_planes", "walls_axes")),
        "analysis_total": stages["total"],
        "prepare_furniture": median_ms(lambda: prepare_furniture(prior), repeats),
        "collision_1000": median_ms(lambda: check_collision(g.grid, furn, t, yaw), repeats),
        "collision_fcl_seen": res.n_fcl,
        "collision_rate": float(res.collides.mean()),
        "free_space_1000": median_ms(lambda: checks.check_free_space(g.camera, g.depth, g.structure, furn, t, yaw), repeats),
        "frustum_100": median_ms(lambda: checks.check_frustum(g, furn, t[:100], yaw[:100]), repeats),
        "support_walls_1000": median_ms(lambda: (checks.check_support(g, furn, t, yaw), checks.check_walls(g, furn, t, yaw)), repeats),
        "n_points": len(g.points),
        "n_occupied": g.grid.n_occupied,
        "walls": len(g.walls),
        "room_yaw_err_deg": float(np.degrees(abs((g.room_yaw - room.yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4))),
        "floor_err_m": float(abs(g.support.floor_z(np.zeros(2)) - room.floor_z)),
    }
    return out


def main():
    _one_thread()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="640x480,1920x1080")
    ap.add_argument("--repeats", type=int, default=9)
    a = ap.parse_args()
    for s in a.sizes.split(","):
        w, h = (int(x) for x in s.split("x"))
        r = run(w, h, a.repeats)
        print(f"== {w}x{h}  (median of {a.repeats}, ms; OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')})")
        print("  scene analysis stages: " + ", ".join(f"{k} {v:.1f}" for k, v in r["stages"].items()))
        print(f"  scene analysis (back-projection + downsampling + planes + axes): {r['analysis_core']:.1f} ms"
              f"   [all of analyze_scene incl. structure/occupancy+octree/BEV/frustum: {r['analysis_total']:.1f} ms]")
        print(f"  collision, 1,000 poses (AABB + grid prefilter + FCL): {r['collision_1000']:.1f} ms"
              f"   (FCL saw {r['collision_fcl_seen']}, collision rate {r['collision_rate']:.2f})")
        print(f"  frustum checks, 100 poses: {r['frustum_100']:.1f} ms")
        print(f"  free space, 1,000 poses: {r['free_space_1000']:.1f} ms; support + walls, 1,000 poses: "
              f"{r['support_walls_1000']:.1f} ms; prepare_furniture: {r['prepare_furniture']:.1f} ms")
        print(f"  points {r['n_points']}, occupied voxels {r['n_occupied']}, walls {r['walls']}, "
              f"room yaw error {r['room_yaw_err_deg']:.3f} deg, floor error {1e3 * r['floor_err_m']:.1f} mm")


if __name__ == "__main__":
    main()
