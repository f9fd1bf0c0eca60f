"""PNG plots laid out like the paper's Figs. 2 and 3 (gamma, psi, phi, alpha, beta, q, r, controls).

Plotting computes nothing: every curve is a column of the log (degree columns from
:func:`autopilot.output.logs.with_degrees`; reference responses as ``gamma_ref_deg``/``psi_ref_deg`` if present).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from autopilot.output.logs import atomic_path  # noqa: E402

PANELS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("gamma", ("gamma_deg", "gamma_cmd_deg", "gamma_ref_deg"), "deg"),
    ("psi", ("psi_deg", "psi_cmd_deg", "psi_ref_deg"), "deg"),
    ("phi", ("phi_deg",), "deg"),
    ("alpha", ("alpha_deg",), "deg"),
    ("beta", ("beta_deg",), "deg"),
    ("q", ("q_deg_s",), "deg/s"),
    ("r", ("r_deg_s",), "deg/s"),
    ("controls", ("elevator_deg", "aileron_deg", "rudder_deg"), "deg"),
)
"""Panel title, columns drawn (those present), unit."""

STYLES = {"_cmd_deg": dict(ls="--", lw=1.0), "_ref_deg": dict(ls=":", lw=1.2)}


def _panel_grid(log: pd.DataFrame, path: str | Path, title: str, panels, shape: tuple[int, int],
                figsize: tuple[float, float], style) -> Path:
    """Draw ``panels`` (title, columns drawn where present, unit) column-major on a grid and save a PNG."""
    fig, axes = plt.subplots(*shape, figsize=figsize, sharex=True)
    for ax, (name, cols, unit) in zip(axes.T.flat, panels):
        for col in cols:
            if col in log.columns:
                ax.plot(log["time_s"], log[col], label=col, **style(col))
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
        if len(cols) > 1:
            ax.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return _save(fig, path, title)


def _save(fig, path: str | Path, title: str) -> Path:
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    try:
        with atomic_path(path) as tmp:  # an interrupted save leaves no truncated PNG
            fig.savefig(tmp, dpi=90, format="png")
    finally:
        plt.close(fig)
    return path


def plot_figure(log: pd.DataFrame, path: str | Path, title: str) -> Path:
    """Draw the eight panels of :data:`PANELS` from ``log`` (with degree columns) into ``path`` (PNG)."""
    return _panel_grid(log, path, title, PANELS, (4, 2), (11, 11),
                       lambda col: next((v for k, v in STYLES.items() if col.endswith(k)), dict(lw=1.4)))


def plot_deviation(log: pd.DataFrame, path: str | Path, title: str) -> Path:
    """gamma - gamma_ref and psi - psi_ref (columns ``gamma_dev_deg``, ``psi_dev_deg``): the decoupling error."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for a, col in zip(ax, ("gamma_dev_deg", "psi_dev_deg")):
        if col in log.columns:
            a.plot(log["time_s"], log[col])
        a.set_ylabel(f"{col} [deg]")
        a.grid(True, alpha=0.3)
    ax[-1].set_xlabel("time [s]")
    return _save(fig, path, title)


FLIGHT_PANELS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("altitude", ("h_ft", "h_ref_ft"), "ft"),
    ("airspeed", ("vt_kt",), "kt"),
    ("beta", ("beta_deg",), "deg"),
    ("surfaces", ("elevator_deg", "aileron_deg", "rudder_deg"), "deg"),
    ("throttle", ("throttle_cmd_norm", "throttle_pos_norm"), "-"),
    ("|det D|", ("abs_det_d_rad_s",), "rad/s"),
)
"""Panels of :func:`plot_flight_extras` (JSBSim flights): title, columns drawn (those present), unit."""


def plot_flight_extras(log: pd.DataFrame, path: str | Path, title: str) -> Path:
    """Altitude (with its reference), airspeed, beta, surfaces, throttle and |det D| of a JSBSim flight (columns of
    the log with degree columns added; ``vt_kt`` and ``abs_det_d_rad_s`` are columns the caller provides)."""
    return _panel_grid(log, path, title, FLIGHT_PANELS, (3, 2), (11, 9),
                       lambda col: dict(ls=":", lw=1.2) if col.endswith("_ref_ft") else dict(lw=1.3))
