"""Overlay plot of one flight flown by several autopilots (plotting only: every curve is a log column)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from autopilot.conventions import DEG_PER_RAD  # noqa: E402

PANELS: tuple[tuple[str, str, float], ...] = (
    ("h_dev_ft", "altitude - reference [ft]", 1.0),
    ("gamma_rad", "gamma [deg]", DEG_PER_RAD),
    ("psi_rad", "ground track [deg]", DEG_PER_RAD),
    ("phi_rad", "bank [deg]", DEG_PER_RAD),
    ("beta_rad", "sideslip [deg]", DEG_PER_RAD),
    ("vt_fps", "true airspeed [ft/s]", 1.0),
)
"""Log column (``h_dev_ft`` = ``h_ft - h_ref_ft``, added by :func:`autopilot.compare.compare`), axis label,
scale."""


def plot_overlay(logs: dict[str, pd.DataFrame], path: str | Path, title: str) -> Path:
    """Six panels (:data:`PANELS`), one line per autopilot; the psi panel also shows the command."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for ax, (col, label, scale) in zip(axes.flat, PANELS):
        for name, log in logs.items():
            ax.plot(log["time_s"], log[col] * scale, label=name, lw=1.3)
        if col == "psi_rad" and logs:
            first = next(iter(logs.values()))
            ax.plot(first["time_s"], first["psi_cmd_rad"] * scale, "k--", lw=0.9, label="command")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
