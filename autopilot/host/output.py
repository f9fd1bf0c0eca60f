"""Run folder of a JSBSim flight: the log (``log.parquet``, or ``log.csv`` with ``[output] log_format = "csv"``),
``summary.json``, ``flight.toml`` (the resolved flight file), plots.

Plotting computes nothing: :func:`write_flight` adds the two display columns (``vt_kt``, ``abs_det_d_rad_s``)
before handing the log to :mod:`autopilot.output.plots`. The log, the summary and the flight file are each written
under a temporary name and renamed when complete, while interrupts are held
(:func:`autopilot.host.interrupts.hold`); a held interrupt is raised once they are on disk, before the plots.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
from pathlib import Path

from autopilot.conventions import KT_TO_FPS
from autopilot.host import interrupts
from autopilot.host.flight import FlightResult
from autopilot.output import logs
from autopilot.scenarios.flight_file import RUNS_DIR

FLIGHT_FILE = "flight.toml"
STREAM_FILE = ".log.stream"
"""The log streamed during the flight (raw float64 rows), removed once the log file is written."""
WRITE_ROWS = 8192
"""Rows per block (and Parquet row group) when writing the log: a one-hour flight is written ~7 MB at a time."""
PLOT_MAX_ROWS = 100_000
"""Longer logs are plotted every k-th row (a one-hour flight at 120 Hz has 432,001 rows)."""


def default_out_dir(name: str) -> Path:
    """``runs/out/<flight>-<UTC timestamp>/`` (git-ignored)."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return RUNS_DIR / "out" / f"{name}-{stamp}"


def _plot_columns() -> list[str]:
    """The log columns (radian names) the plots draw from."""
    from autopilot.output import plots

    cols = {"time_s", "vt_fps", "det_d_rad_s"}
    for _, names, _ in plots.PANELS + plots.FLIGHT_PANELS:
        for c in names:
            cols.add(c[:-4] + "_rad" if c.endswith("_deg") else c[:-6] + "_rad_s" if c.endswith("_deg_s") else c)
    cols.update(("gamma_dev_rad", "psi_dev_rad"))
    return sorted(cols)


def write_flight(result: FlightResult, out_dir: str | Path, plots_on: bool = True, fmt: str | None = None) -> Path:
    """Write the run folder of ``result`` and return its path (``fmt``: the log format, default the flight
    file's ``[output] log_format``)."""
    fmt = fmt or result.plan.log_format
    rec = result.recorded
    written = False
    try:
        out = logs.make_run_dir(out_dir)
        for other, name in logs.LOG_FILES.items():  # an earlier run's log in the other format would be read first
            if other != fmt:
                with contextlib.suppress(FileNotFoundError):
                    (out / name).unlink()
        path = logs.write_log_chunks(rec.column_chunks(WRITE_ROWS), out, fmt)
        rec.file, rec.reader = path, logs.read_log
        logs.write_json(result.summary, out, logs.SUMMARY_FILE)
        logs.write_text(out / FLIGHT_FILE, result.plan.dumps())
        rec.discard_spill()
        written = True
    finally:
        interrupts.release(raise_held=written)  # a held Ctrl-C/SIGTERM: raised here, the plots are skipped
    if plots_on and rec.rows > 1:
        from autopilot.output import plots  # matplotlib: only when plotting

        every = math.ceil(rec.rows / PLOT_MAX_ROWS)
        if rec.complete:
            frame = rec.dataframe().iloc[::every]
        else:  # read back only what is drawn, every k-th row, a row group at a time
            frame = logs.read_log(path, [c for c in _plot_columns() if c in set(rec.column_order())], every=every)
        deg = logs.with_degrees(frame)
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
