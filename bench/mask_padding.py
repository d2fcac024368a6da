"""How far a placement moves when M is drawn more loosely: an analytic free-standing cabinet in a
box room, M its visible box padded per side, placed under each way of reading M. Prints the
distance (m, xy) of each placement to the tight-mask one and to the truth.

    python bench/mask_padding.py [--size 320x240] [--masks auto,iou]
"""
from __future__ import annotations

import argparse

import numpy as np

from gopi_geo.types import Pose, SceneObservation

from .boxroom import Box, BoxRoom, look_at

SIZE = (0.5, 0.9, 0.8)  # the cabinet: depth, width, height (m)
PADS = {"tight 5%": (0.05,) * 4, "0%": (0.0,) * 4, "20%": (0.2,) * 4, "40%": (0.4,) * 4,
        "30/20/10/20% (sideways)": (0.3, 0.2, 0.1, 0.2), "20/10/20/30% (down)": (0.2, 0.1, 0.2, 0.3),
        "30/10/0/20%": (0.3, 0.1, 0.0, 0.2)}  # (left, top, right, bottom) shares of the visible box


def padded_case(pads, size_px=(320, 240)) -> tuple[SceneObservation, Pose]:
    """The cabinet (``SIZE``, yaw 90 degrees, 1.2 m from the room's origin) in a 6 x 5 x 2.7 m room,
    seen from 1.5 m high; M is its visible box padded by ``pads`` (left, top, right, bottom) shares
    of the box's width / height, the cabinet then removed. Returns (scene, true world pose)."""
    target = Pose([1.2, 0.4, 0.0], np.pi / 2)
    room = BoxRoom((6.0, 5.0, 2.7), 0.2, (1.0, -1.0), 0.3, (Box(target, SIZE),))
    w = room.world_from_room
    cam = look_at(w.transform([-1.5, -1.5, 1.5]), w.transform([1.2, 0.6, 0.4]), *size_px, 75.0)
    depth, label, _ = room.render(cam)
    rows, cols = np.nonzero(label == 10)
    u0, u1, v0, v1 = cols.min(), cols.max(), rows.min(), rows.max()
    wd, ht = u1 - u0 + 1, v1 - v0 + 1
    M = np.zeros(depth.shape, bool)
    M[max(int(v0 - pads[1] * ht), 0):int(v1 + pads[3] * ht) + 1,
      max(int(u0 - pads[0] * wd), 0):int(u1 + pads[2] * wd) + 1] = True
    d2, _, rgb = BoxRoom(room.size, room.yaw, room.offset, room.floor_z).render(cam)
    return SceneObservation(rgb, d2, M, cam), room.to_world(target)


def main(argv=None):
    from gopi_geo import furniture
    from gopi_geo.config import CandidateConfig, PlacerConfig
    from gopi_geo.placer import Placer

    from .boxroom import box_mesh

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--masks", default="auto,iou", help="ways of reading M (CandidateConfig.mask)")
    args = ap.parse_args(argv)
    size = tuple(int(x) for x in args.size.split("x"))
    prior = furniture.from_mesh(box_mesh(SIZE), "cabinet", "floor", voxel_size=0.02)
    print(f"{args.size}: distance to the tight-mask placement / to the truth (m)")
    for mode in args.masks.split(","):
        placer = Placer(PlacerConfig(candidates=CandidateConfig(mask=mode)))
        t = {}
        for name, pads in PADS.items():
            scene, truth = padded_case(pads, size)
            t[name] = np.asarray(placer.place(scene, prior, seed=0).pose.t)[:2]
        ref, true = t["tight 5%"], np.asarray(truth.t)[:2]
        print(f"  mask={mode}: " + ", ".join(f"{k} {np.linalg.norm(v - ref):.2f} / {np.linalg.norm(v - true):.2f}"
                                             for k, v in t.items()))


if __name__ == "__main__":
    main()
