"""Bode and Nichols plots per loop and the margin map over a grid (plotting computes nothing: every curve and
cell comes from :func:`autopilot.margins.run.frequency_data` and :meth:`MarginPoint.row`)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _label(c: dict) -> str:
    return f"{c['aircraft']} {c['altitude_ft']:g} ft {c['speed_kcas']:g} KCAS ({c['law']})"


def plot_bode(curves: list[dict], loop: str, path: str | Path) -> Path:
    """``curves``: per condition ``omega_rad_s``, ``magnitude_db``, ``phase_deg`` and the label fields, plus the
    crossover marks ``gain_crossover_rad_s``."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for c in curves:
        line, = a1.semilogx(c["omega_rad_s"], c["magnitude_db"], lw=1.1, label=_label(c))
        a2.semilogx(c["omega_rad_s"], c["phase_deg"], lw=1.1, color=line.get_color())
        for w in c.get("gain_crossover_rad_s", []):
            a1.axvline(w, color=line.get_color(), ls=":", lw=0.8)
    a1.axhline(0.0, color="k", lw=0.8)
    lo = min(float(np.min(c["phase_deg"])) for c in curves) - 30.0
    hi = max(float(np.max(c["phase_deg"])) for c in curves) + 30.0
    for k in range(-6, 3):
        if lo <= -180.0 + 360.0 * k <= hi:
            a2.axhline(-180.0 + 360.0 * k, color="k", lw=0.6, ls="--")
    a2.set_ylim(lo, hi)
    a1.set_ylabel("|L| [dB]")
    a2.set_ylabel("arg L [deg]")
    a2.set_xlabel("frequency [rad/s]")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=7)
    fig.suptitle(f"Bode: loop broken at the {loop} (others closed)")
    return _save(fig, path)


def plot_nichols(curves: list[dict], loop: str, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 7))
    for c in curves:
        ax.plot(c["phase_deg"], c["magnitude_db"], lw=1.1, label=_label(c))
    lo = min(float(np.min(c["phase_deg"])) for c in curves) - 30.0
    hi = max(float(np.max(c["phase_deg"])) for c in curves) + 30.0
    for k in range(-6, 3):
        if lo <= -180.0 + 360.0 * k <= hi:
            ax.plot(-180.0 + 360.0 * k, 0.0, "r+", ms=12, mew=2)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("arg L [deg]")
    ax.set_ylabel("|L| [dB]")
    ax.set_ylim(-60, 60)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(f"Nichols: loop broken at the {loop} (others closed); + marks the critical points")
    return _save(fig, path)


MAP_FIELDS: tuple[tuple[str, str, float], ...] = (
    ("worst_gm_db", "worst single-loop gain margin [dB]", 6.0),
    ("worst_pm_deg", "worst single-loop phase margin [deg]", 45.0),
    ("delay_margin_s", "delay margin, all loops [s]", 0.1),
    ("disk_gm_db", "disk gain margin, all loops [dB]", 6.0),
)
"""Cells of the margin map: row key, title, requirement (cells below it are hatched)."""


def plot_margin_map(rows: list[dict], failed: list[tuple[float, float, str]], path: str | Path, title: str) -> Path:
    """Heat maps over altitude x speed of :data:`MAP_FIELDS` (points that did not trim left blank)."""
    hs = sorted({r["altitude_ft"] for r in rows} | {f[0] for f in failed})
    vs = sorted({r["speed_kcas"] for r in rows} | {f[1] for f in failed})
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for ax, (key, name, req) in zip(axes.flat, MAP_FIELDS):
        Z = np.full((len(hs), len(vs)), np.nan)
        for r in rows:
            v = r[key]
            Z[hs.index(r["altitude_ft"]), vs.index(r["speed_kcas"])] = v if math.isfinite(v) else np.nan
        im = ax.imshow(Z, origin="lower", aspect="auto", cmap="RdYlGn")
        fig.colorbar(im, ax=ax)
        _annotate_cells(ax, Z, req)
        ax.set_xticks(range(len(vs)), [f"{v:g}" for v in vs])
        ax.set_yticks(range(len(hs)), [f"{h:g}" for h in hs])
        ax.set_xlabel("KCAS")
        ax.set_ylabel("altitude [ft]")
        ax.set_title(f"{name} (hatched < {req:g})", fontsize=9)
    fig.suptitle(title)
    return _save(fig, path)


FLEET_FIELDS: tuple[tuple[str, str, float], ...] = (
    ("gm", "gain margin, min of up and |down| [dB]", 6.0),
    ("pm_deg", "phase margin [deg]", 45.0),
    ("dm_s", "delay margin [s]", 0.1),
)
"""Panels of the fleet map: row-key suffix per loop, title, requirement."""


def plot_fleet_map(rows: list[dict], loops: tuple[str, ...], path: str | Path, title: str) -> Path:
    """Per condition (rows: aircraft, altitude, speed) and loop (columns, plus ``all`` for the simultaneous
    margins: disk gain and phase margins, the common delay margin) the margins of :data:`FLEET_FIELDS`; cells
    below the requirement hatched."""
    labels = [f"{r['aircraft']} {r['altitude_ft']:g}/{r['speed_kcas']:g} ({r['law']})" for r in rows]
    cols = list(loops) + ["all"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 1.2 + 0.55 * len(rows)))
    for ax, (key, name, req) in zip(axes, FLEET_FIELDS):
        Z = np.full((len(rows), len(cols)), np.nan)
        for i, r in enumerate(rows):
            for j, a in enumerate(cols):
                if a == "all":
                    v = {"gm": r["disk_gm_db"], "pm_deg": r["disk_pm_deg"], "dm_s": r["delay_margin_s"]}[key]
                elif key == "gm":
                    v = min(r[f"{a}_gm_db"], -r[f"{a}_gm_low_db"])
                else:
                    v = r[f"{a}_{key}"]
                Z[i, j] = v if math.isfinite(v) else np.nan
        im = ax.imshow(np.minimum(Z, 3 * req), aspect="auto", cmap="RdYlGn", vmin=0, vmax=3 * req)
        fig.colorbar(im, ax=ax)
        _annotate_cells(ax, Z, req)
        ax.set_xticks(range(len(cols)), cols)
        ax.set_yticks(range(len(rows)), labels if ax is axes[0] else [""] * len(rows))
        ax.set_title(f"{name} (hatched < {req:g})", fontsize=9)
    fig.suptitle(title)
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _annotate_cells(ax, Z, req: float) -> None:
    """Each finite cell's value written on the map; below ``req``: bold and hatched."""
    for i in range(Z.shape[0]):
        for j in range(Z.shape[1]):
            z = Z[i, j]
            if np.isfinite(z):
                ax.text(j, i, f"{z:.3g}", ha="center", va="center", fontsize=8,
                        fontweight="bold" if z < req else "normal")
                if z < req:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", lw=0))
