"""Gallery figure of benchmark cases (matplotlib, Agg backend): per case one row with the RGB and
the mask M, the depth, a top-down plan (walls, openings, furniture boxes, the target, the camera)
and the furniture views."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _box_corners(center, size, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = size[0] / 2, size[1] / 2
    loc = np.array([[dx, dy], [-dx, dy], [-dx, -dy], [dx, -dy], [dx, dy]])
    return loc @ np.array([[c, -s], [s, c]]).T + np.asarray(center)[:2]


def gallery(case_dirs, out, dpi: int = 80) -> Path:
    """Write a PNG with one row per case in ``case_dirs``. Returns the output path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gopi_geo.io import load_reference, read_depth, read_json, read_mask, read_rgb

    case_dirs = [Path(c) for c in case_dirs]
    nv = max(len(list((c / "furniture" / "views").glob("*_camera.json"))) for c in case_dirs)
    fig, axes = plt.subplots(len(case_dirs), 3 + nv, figsize=(3.2 * (3 + nv) * 0.8, 2.6 * len(case_dirs)), squeeze=False,
                             gridspec_kw={"width_ratios": [1.33, 1.33, 1.1] + [0.8] * nv})
    for row, cdir in zip(axes, case_dirs):
        rgb = read_rgb(cdir / "scene" / "rgb.png")
        mask = read_mask(cdir / "scene" / "mask.png")
        depth = read_depth(next(p for p in (cdir / "scene" / "depth.png", cdir / "scene" / "depth.npy") if p.exists()))
        ref = load_reference(cdir)
        cam = read_json(cdir / "scene" / "camera.json")
        ov = rgb.astype(float)
        ov[mask] = ov[mask] * 0.5 + np.array([255, 60, 60]) * 0.5
        row[0].imshow(ov.astype(np.uint8))
        row[0].set_title(f"{cdir.name}: {ref.extra.get('category', '?')} ({'open' if ref.open_mask else 'closed'} M)", fontsize=8)
        d = np.where(depth > 0, depth, np.nan)
        row[1].imshow(d, cmap="viridis")
        row[1].set_title(f"depth {np.nanmin(d):.1f}-{np.nanmax(d):.1f} m", fontsize=8)
        ax = row[2]
        poly = np.vstack([ref.room_polygon, ref.room_polygon[:1]])
        ax.plot(poly[:, 0], poly[:, 1], "-", color="0.2", lw=3)
        for o in ref.extra.get("openings", []):
            p = np.array([o["p0"], o["p1"]])
            ax.plot(p[:, 0], p[:, 1], "-", color="tab:cyan" if o["kind"] == "window" else "tab:brown", lw=3)
        for o in ref.objects:
            b = _box_corners(o["center"], o["size"], o["yaw"])
            ax.fill(b[:, 0], b[:, 1], color="0.7" if o["category"] != "ceiling_lamp" else "gold", alpha=0.6, lw=0.5, ec="0.3")
        tb = ref.extra["target_box"]
        b = _box_corners(tb["center"], tb["size"], tb["yaw"])
        ax.fill(b[:, 0], b[:, 1], color="tab:red", alpha=0.8)
        t, yaw = ref.pose.t, ref.pose.yaw
        ax.arrow(t[0], t[1], 0.5 * np.cos(yaw), 0.5 * np.sin(yaw), color="tab:red", width=0.03)
        T = np.array(cam["T_world_from_camera"])
        K = np.array(cam["K"])
        c = T[:3, 3]
        hw = cam["width"] / 2 / K[0, 0]
        for sx in (-1, 1):
            dd = T[:3, :3] @ np.array([sx * hw, 0.0, 1.0]) * 2.0
            ax.plot([c[0], c[0] + dd[0]], [c[1], c[1] + dd[1]], "-", color="tab:blue", lw=1)
        ax.plot(c[0], c[1], "o", color="tab:blue", ms=4)
        ax.set_aspect("equal")
        ax.set_title(f"{ref.extra.get('room_type', '')}, floor z {ref.floor_z:.2f}", fontsize=8)
        ax.tick_params(labelsize=6)
        for k in range(nv):
            a = row[3 + k]
            p = cdir / "furniture" / "views" / f"{k:02d}_rgb.png"
            if p.exists():
                a.imshow(read_rgb(p))
                a.set_title(f"view {k}", fontsize=8)
        for a in list(row[:2]) + list(row[3:]):
            a.axis("off")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
