"""Histogram plot of a campaign's per-flight metrics (plotting only: every value is a column of the table)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

PANELS: tuple[tuple[str, str], ...] = (
    ("gamma_per_bank", "gamma deviation / bank [deg/deg]"),
    ("altitude_dev_ft", "altitude deviation [ft]"),
    ("psi_dev_deg", "ground-track deviation [deg]"),
    ("max_abs_beta_deg", "max |sideslip| [deg]"),
)


def plot_histograms(table: pd.DataFrame, path: str | Path, title: str, gamma_per_bank_target: float) -> Path:
    """Four histograms (:data:`PANELS`), one colour per aircraft; the gamma/bank target as a vertical line."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    groups = list(table.groupby("aircraft")) if "aircraft" in table.columns else [("all", table)]
    for ax, (col, label) in zip(axes.flat, PANELS):
        if col not in table.columns:
            ax.set_visible(False)
            continue
        vals = table[col].to_numpy(dtype=float)
        vals = vals[np.isfinite(vals)]
        bins = np.linspace(0.0, float(vals.max()) * 1.02 if vals.size and vals.max() > 0 else 1.0, 31)
        for name, g in groups:
            ax.hist(g[col].dropna(), bins=bins, alpha=0.6, label=f"{name} ({len(g)})")
        if col == "gamma_per_bank":
            ax.axvline(gamma_per_bank_target, color="k", ls="--", lw=1.0, label=f"target {gamma_per_bank_target:g}")
        ax.set_xlabel(label)
        ax.set_ylabel("flights")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
