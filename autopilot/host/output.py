"""Run folder of a JSBSim flight: ``log.csv``, ``summary.json``, ``flight.toml`` (the resolved flight file), plots.

Plotting computes nothing: :func:`write_flight` adds the two display columns (``vt_kt``, ``abs_det_d_rad_s``)
before handing the log to :mod:`autopilot.output.plots`.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from autopilot.conventions import KT_TO_FPS
from autopilot.host.flight import FlightResult
from autopilot.output import logs, plots
from autopilot.scenarios.flight_file import RUNS_DIR

FLIGHT_FILE = "flight.toml"


def default_out_dir(name: str) -> Path:
    """``runs/out/<flight>-<UTC timestamp>/`` (git-ignored)."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return RUNS_DIR / "out" / f"{name}-{stamp}"


def write_flight(result: FlightResult, out_dir: str | Path, plots_on: bool = True) -> Path:
    """Write the run folder of ``result`` and return its path."""
    out = logs.make_run_dir(out_dir)
    logs.write_log(result.log, out)
    logs.write_json(result.summary, out, logs.SUMMARY_FILE)
    (out / FLIGHT_FILE).write_text(result.plan.dumps())
    if plots_on and len(result.log) > 1:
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
