"""Run folder of a JSBSim flight: ``log.csv``, ``summary.json``, ``flight.toml`` (the resolved flight file), plots.

Plotting computes nothing: :func:`write_flight` adds the two display columns (``vt_kt``, ``abs_det_d_rad_s``)
before handing the log to :mod:`autopilot.output.plots`.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from autopilot.conventions import KT_TO_FPS
from autopilot.files import safe_path_name
from autopilot.host.flight import FlightResult
from autopilot.output import logs
from autopilot.scenarios.flight_file import RUNS_DIR

FLIGHT_FILE = "flight.toml"
PLOT_FILES: tuple[str, ...] = ("fig3-layout.png", "deviation.png", "flight.png")
"""The plots :func:`write_flight` draws; removed before a run is written into a folder that holds an earlier one."""


def default_out_dir(name: str) -> Path:
    """``runs/out/<flight>-<UTC timestamp>/`` (git-ignored); the flight's name is made one safe path component
    (``name = "../../x"`` or ``"/etc/x"`` in a flight file stays under ``runs/out/``)."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return RUNS_DIR / "out" / f"{safe_path_name(name)}-{stamp}"


def clear_plots(out_dir: str | Path) -> None:
    """Remove this module's own plots (:data:`PLOT_FILES`) from ``out_dir``: a rerun into the same folder (with
    ``--no-plots``, or one that stops before a plot can be drawn) must not leave the earlier run's plots beside the
    new log. Nothing else in the folder is touched; log, summary and flight file are always rewritten."""
    for name in PLOT_FILES:
        (Path(out_dir) / name).unlink(missing_ok=True)


def write_flight(result: FlightResult, out_dir: str | Path, plots_on: bool = True) -> Path:
    """Write the run folder of ``result`` and return its path."""
    out = logs.make_run_dir(out_dir)
    clear_plots(out)
    logs.write_log(result.log, out)
    logs.write_json(result.summary, out, logs.SUMMARY_FILE)
    (out / FLIGHT_FILE).write_text(result.plan.dumps())
    if plots_on and len(result.log) > 1:
        from autopilot.output import plots  # matplotlib (~0.5 s) only when a plot is drawn

        deg = logs.with_degrees(result.log)
        deg["vt_kt"] = deg["vt_fps"] / KT_TO_FPS
        if "det_d_rad_s" in deg.columns:
            deg["abs_det_d_rad_s"] = deg["det_d_rad_s"].abs()
        s = result.summary
        tag = (f"{result.plan.aircraft} ({s.get('variant', '')}), {result.plan.altitude_ft:g} ft, "
               f"{result.plan.speed_kcas:g} KCAS - {s.get('stop_reason', '')}")
        plots.plot_figure(deg, out / "fig3-layout.png", f"{result.plan.name}: {result.plan.description}\n{tag}")
        plots.plot_deviation(deg, out / "deviation.png", f"{result.plan.name}: deviation from the Eq. 31 responses")
        plots.plot_flight_extras(deg, out / "flight.png", f"{result.plan.name}: altitude, airspeed, beta, surfaces")
    return out
