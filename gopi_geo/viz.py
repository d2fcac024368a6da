"""Pictures of cases and placements (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
