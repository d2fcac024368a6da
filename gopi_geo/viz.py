"""Pictures of cases and placements (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .config import CheckConfig

# the furniture points drawn are z-buffered as the frustum check does
VISIBILITY_EPS = CheckConfig().zbuffer_eps


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, dpi: int) -> Path:
    """Lay out, write and close a figure; returns the path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def draw_mask_rect(ax, scene, color="yellow") -> None:
    """Outline the bounding rectangle of the scene's mask M on an image axis."""
    from matplotlib.patches import Rectangle

    u0, v0, u1, v1 = scene.mask_rect
    ax.add_patch(Rectangle((u0 - 0.5, v0 - 0.5), u1 - u0 + 1, v1 - v0 + 1, fill=False, ec=color, lw=1.5))


def plot_case(case, path, dpi: int = 100) -> Path:
    """Write a PNG of a case: RGB with M outlined, depth (metres), the mask, and the fused furniture
    points seen from the front and from above. Returns the path."""
    plt = _plt()
    s, f = case.scene, case.furniture
    fig, axs = plt.subplots(1, 5, figsize=(20, 3.6))
    axs[0].imshow(s.rgb)
    draw_mask_rect(axs[0], s)
    axs[0].set_title(f"RGB + mask M ({case.name or s.name})")
    d = np.where(s.depth > 0, s.depth, np.nan)
    im = axs[1].imshow(d, cmap="viridis")
    fig.colorbar(im, ax=axs[1], fraction=0.046, label="depth (m)")
    axs[1].set_title("depth (invalid: white)")
    axs[2].imshow(s.mask, cmap="gray")
    axs[2].set_title(f"mask M ({'open' if s.open_mask else 'closed'})")
    c = f.colors / 255.0
    axs[3].scatter(f.points[:, 1], f.points[:, 2], c=c, s=1)
    axs[3].set_title(f"{f.category} ({f.support}): front view (y, z)")
    axs[3].set_xlabel("y (m)")
    axs[3].set_ylabel("z (m)")
    axs[4].scatter(f.points[:, 0], f.points[:, 1], c=c, s=1)
    axs[4].annotate("", xy=(f.size[0] * 0.8, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "red"})
    axs[4].set_title(f"top view (x, y), front = +x; {len(f.points)} fused points")
    axs[4].set_xlabel("x (m)")
    for ax in axs[3:]:
        ax.set_aspect("equal")
    for ax in axs[:3]:
        ax.axis("off")
    return save_figure(fig, path, dpi)


def _footprint(pose, bounds) -> np.ndarray:
    """(5, 2) closed outline of the posed furniture's bounding-box footprint in world xy."""
    (x0, y0), (x1, y1) = bounds[0, :2], bounds[1, :2]
    c = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0], [x0, y0, 0]])
    return pose.transform(c)[:, :2]


def plot_placement(scene, furniture, placement, path, dpi: int = 100) -> Path:
    """Write a PNG of a placement: left, the RGB with M outlined and the posed furniture's visible
    points overlaid; right, a top-down plan with the observed points, the alternatives and the chosen
    pose, plus, when the placement carries its ``trace`` (the geometry-first methods do), the
    detected walls, the frustum's footprint and the checked candidates coloured by ranking score.
    """
    plt = _plt()
    from .geometry.projection import zbuffer_visibility as zvis

    pose = placement.pose
    cam = scene.camera
    fig, axs = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1.25, 1]})
    ax = axs[0]
    ax.imshow(scene.rgb)
    W = pose.transform(furniture.points[:: max(1, len(furniture.points) // 6000)])
    vis, pix, ok, _ = zvis(cam, W[None], scene.depth, scene.mask, VISIBILITY_EPS)
    vis, pix = vis[0], pix[0]
    cols = furniture.colors[:: max(1, len(furniture.points) // 6000)]
    ax.scatter(pix[vis] % cam.width, pix[vis] // cam.width, c=cols[vis] / 255.0, s=2, alpha=0.8)
    draw_mask_rect(ax, scene)
    ax.set_xlim(-0.5, cam.width - 0.5)
    ax.set_ylim(cam.height - 0.5, -0.5)
    feas = "feasible" if placement.feasible else "NOT feasible"
    ax.set_title(f"{furniture.category} by {placement.method}: {feas}, score {placement.score:.2f}")
    ax.axis("off")

    ax = axs[1]
    P, _, _ = cam.backproject_depth(scene.depth, scene.valid)
    P = P[:: max(1, len(P) // 20000)]
    z = P[:, 2]
    ax.scatter(P[:, 0], P[:, 1], c=z, cmap="Greys", vmin=z.min() - 0.5 * np.ptp(z), vmax=z.max(), s=0.3, alpha=0.5)
    trace = placement.trace
    if trace is not None and trace.geometry is not None:
        g = trace.geometry

        def back(P):  # the analysis' levelled world -> the caller's, where the scene points are drawn
            P = np.atleast_2d(P)
            return (P - g.camera.center) @ g.level + g.camera.center

        for w in g.walls:
            seg = back(np.c_[w.segment_xy(), np.full(2, g.camera.center[2])])
            ax.plot(seg[:, 0], seg[:, 1], color="tab:red", lw=2.5)
        fr = g.frustum
        for z in (fr.z_near, fr.z_far):
            c4 = back(fr.corners(z))
            ax.plot(*np.vstack([c4, c4[:1]])[:, :2].T, color="tab:orange", lw=0.8, ls="--")
        for r in fr.rays:
            seg = back(np.stack([fr.center + fr.z_near * r, fr.center + fr.z_far * r]))
            ax.plot(seg[:, 0], seg[:, 1], color="tab:orange", lw=0.8, ls="--")
    if trace is not None:
        sc = ax.scatter(trace.t[:, 0], trace.t[:, 1], c=trace.score, cmap="viridis", s=10, zorder=3)
        fig.colorbar(sc, ax=ax, fraction=0.046, label="candidate score")
    for alt in placement.alternatives:
        ax.plot(*_footprint(alt.pose, furniture.bounds).T, color="tab:blue", lw=0.8, alpha=0.7)
    ax.plot(*_footprint(pose, furniture.bounds).T, color="tab:green", lw=2.2, zorder=4, label="chosen pose")
    f = pose.front * 0.6 * max(furniture.size[0], 0.3)
    ax.annotate("", xy=(pose.t[0] + f[0], pose.t[1] + f[1]), xytext=(pose.t[0], pose.t[1]),
                arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 2}, zorder=5)
    ax.plot(*cam.center[:2], marker="^", color="k", ms=8, label="camera")
    ax.set_aspect("equal")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_title("top view: observed points (darker = higher), walls (red), frustum (orange),\nalternatives (blue)",
                 fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path, dpi)
