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
    """Four histograms (:data:`PANELS`), one colour per aircraft; the gamma/bank target as a vertical line (a
    twin campaign shows the coupling against the twin instead of gamma/bank)."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    groups = list(table.groupby("aircraft")) if "aircraft" in table.columns else [("all", table)]
    panels = PANELS
    if "coupling_gamma_per_bank" in table.columns:
        panels = (("coupling_gamma_per_bank", "max|gamma - gamma_twin| / max|bank| [rad/rad]"),) + PANELS[1:]
    for ax, (col, label) in zip(axes.flat, panels):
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


COMPARISON_PANELS: tuple[tuple[str, str], ...] = (
    ("altitude_dev_ft", "altitude deviation [ft]"),
    ("gamma_dev_deg", "gamma deviation [deg]"),
    ("psi_dev_deg", "ground-track deviation [deg]"),
    ("max_abs_beta_deg", "max |sideslip| [deg]"),
)


def plot_comparison(table: pd.DataFrame, path: str | Path, title: str) -> Path:
    """The fair fight: per metric (:data:`COMPARISON_PANELS`), one box per aircraft and autopilot over the same
    draws (box: quartiles, whiskers: 1st and 99th percentiles); log scale where the spread needs it."""
    fig, axes = plt.subplots(2, 2, figsize=(13, 8))
    keys = sorted({(str(a), str(p)) for a, p in zip(table["aircraft"], table["autopilot"])})
    aps = sorted({p for _, p in keys})
    colours = {p: f"C{i}" for i, p in enumerate(aps)}
    for ax, (col, label) in zip(axes.flat, COMPARISON_PANELS):
        data, labels, cols = [], [], []
        for ac, ap in keys:
            v = table.loc[(table["aircraft"] == ac) & (table["autopilot"] == ap), col].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                data.append(v)
                labels.append(f"{ac}\n{ap}")
                cols.append(colours[ap])
        if not data:
            ax.set_visible(False)
            continue
        bp = ax.boxplot(data, whis=(1, 99), showfliers=False, patch_artist=True)
        for patch, c in zip(bp["boxes"], cols):
            patch.set_facecolor(c)
            patch.set_alpha(0.6)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=6, rotation=90)
        lo = min(float(np.min(d)) for d in data)
        hi = max(float(np.max(d)) for d in data)
        if lo > 0 and hi / lo > 50:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[p], alpha=0.6) for p in aps]
    axes[0, 0].legend(handles, aps, fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_fleet(table: pd.DataFrame, path: str | Path, title: str, targets: dict) -> Path:
    """Coupling per aircraft: turn90 gamma/bank and altitude deviation, climb psi deviation (log scales), one
    marker per flight (filled: completed and held; x: stopped or not held, drawn at the axis floor), the targets
    as dashed lines."""
    aircraft = list(dict.fromkeys(table["aircraft"]))
    y = {a: i for i, a in enumerate(aircraft)}
    panels = (("turn90", "gamma_per_bank", "turn90: gamma deviation / bank [deg/deg]"),
              ("turn90", "altitude_dev_ft", "turn90: altitude deviation [ft]"),
              ("climb", "psi_dev_deg", "climb: ground-track deviation [deg]"))
    fig, axes = plt.subplots(1, 3, figsize=(15, 0.28 * len(aircraft) + 2.0), sharey=True)
    for ax, (scenario, col, label) in zip(axes, panels):
        g = table[table["flight"] == scenario]
        vals = pd.to_numeric(g[col], errors="coerce").to_numpy(dtype=float)
        ok = (g["status"] == "completed").to_numpy() & g["held"].astype(bool).to_numpy() & np.isfinite(vals)
        pos = vals[ok & (vals > 0)]
        floor = float(pos.min()) / 3.0 if pos.size else 1e-6
        yy = np.array([y[a] for a in g["aircraft"]], dtype=float)
        ax.scatter(np.maximum(vals[ok], floor), yy[ok], s=18, label="completed, held")
        ax.scatter(np.full(int((~ok).sum()), floor), yy[~ok], marker="x", color="r", s=30,
                   label="stopped / not held")
        if col in targets.get(scenario, {}):
            ax.axvline(targets[scenario][col], color="k", ls="--", lw=1.0, label=f"target {targets[scenario][col]:g}")
        ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_yticks(range(len(aircraft)))
    axes[0].set_yticklabels(aircraft, fontsize=8)
    axes[0].invert_yaxis()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
