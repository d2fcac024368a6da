"""Benchmark curves as PNG, one line per method (like the paper's figures).

From the records of ``gopi_geo.bench.compare.run_methods`` (each with a ``measured`` dict or None for a
failed case, which counts as a failure at every threshold):
- collision success vs tau_col (m), frustum success vs tau_frus, translation success vs threshold (m):
  the share of cases whose measured value is <= the threshold;
- yaw-error percentiles (deg), plain and symmetry-aware.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

CURVES = {  # key in measured -> (x label, thresholds, file stem)
    "col_p95": ("wall penetration threshold τ_col (m)", np.linspace(0.0, 0.20, 81), "collision_vs_threshold"),
    "frus_r": ("frustum overflow threshold τ_frus", np.linspace(0.0, 0.5, 101), "frustum_vs_threshold"),
    "trans_err": ("translation threshold (m)", np.linspace(0.0, 1.5, 151), "translation_vs_threshold"),
}


def _values(records, method, key):
    return np.array([np.inf if r.get("measured") is None else float(r["measured"][key])
                     for r in records if r["method"] == method])


def success_curve(values: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Percent of ``values`` (N,) that are <= each threshold (T,) -> (T,)."""
    v = np.asarray(values, float)
    if len(v) == 0:
        return np.full(len(thresholds), np.nan)
    return 100.0 * (v[None, :] <= np.asarray(thresholds)[:, None]).mean(1)


def _methods(records):
    return list(dict.fromkeys(r["method"] for r in records))


def plot_all(records: list[dict], out, dpi: int = 70) -> list[Path]:
    """Write the four single plots and a 2x2 overview (``curves.png``) into ``out``; return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    methods = _methods(records)
    paths = []
    fig_all, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    panels = list(CURVES.items()) + [("yaw", None)]
    for ax_all, (key, spec) in zip(axes.ravel(), panels):
        fig, ax = plt.subplots(figsize=(5, 3.75))
        for a in (ax, ax_all):
            if key == "yaw":
                q = np.linspace(0, 100, 101)
                for i, m in enumerate(methods):
                    for k, ls in (("yaw_err_deg", "-"), ("yaw_err_sym_deg", "--")):
                        v = _values(records, m, k)
                        y = np.percentile(np.where(np.isfinite(v), v, 180.0), q) if len(v) else q * np.nan
                        a.plot(q, y, ls, color=f"C{i}", label=f"{m}{' (symmetry-aware)' if ls == '--' else ''}")
                a.set_xlabel("percentile of cases")
                a.set_ylabel("yaw error (deg)")
                a.set_ylim(0, 180)
                a.set_title("yaw-error percentiles (failures = 180°)")
            else:
                label, th, _ = spec
                for i, m in enumerate(methods):
                    a.plot(th, success_curve(_values(records, m, key), th), color=f"C{i}", label=m)
                a.set_xlabel(label)
                a.set_ylabel("success (%)")
                a.set_ylim(0, 101)
                a.set_title(label.split(" threshold")[0] + " success vs threshold")
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        fig.tight_layout()
        p = out / f"{'yaw_percentiles' if key == 'yaw' else spec[2]}.png"
        fig.savefig(p, dpi=dpi)
        plt.close(fig)
        paths.append(p)
    fig_all.tight_layout()
    p = out / "curves.png"
    fig_all.savefig(p, dpi=dpi)
    plt.close(fig_all)
    return paths + [p]
