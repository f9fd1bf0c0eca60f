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

import numpy as np
import pandas as pd

from autopilot.conventions import KT_TO_FPS
from autopilot.files import safe_path_name
from autopilot.host import interrupts
from autopilot.host.flight import FlightResult
from autopilot.output import logs
from autopilot.scenarios.flight_file import RUNS_DIR

FLIGHT_FILE = "flight.toml"
STREAM_FILE = ".log.stream"
"""The log streamed during the flight (raw float64 rows), removed once the log file is written."""
WRITE_ROWS = 8192
"""Rows per block (and Parquet row group) when writing the log: a one-hour flight is written ~7 MB at a time."""
PLOT_MAX_ROWS = 20_000
"""Longer logs (a 600-s flight at 120 Hz has 72,001 rows, a one-hour one 432,001) are plotted as their envelope:
the minimum and maximum of each column over :data:`PLOT_BINS` bins of consecutive rows (:func:`envelope`; a panel
is ~450 pixels wide). Measured: matplotlib holds ~60 MB more for 20,000 points a line than for 100."""
PLOT_BINS = 4000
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


def _plot_columns() -> list[str]:
    """The log columns (radian names) the plots draw from."""
    from autopilot.output import plots

    cols = {"time_s", "vt_fps", "det_d_rad_s"}
    for _, names, _ in plots.PANELS + plots.FLIGHT_PANELS:
        for c in names:
            cols.add(c[:-4] + "_rad" if c.endswith("_deg") else c[:-6] + "_rad_s" if c.endswith("_deg_s") else c)
    cols.update(("gamma_dev_rad", "psi_dev_rad"))
    return sorted(cols)


def envelope(block, k: int) -> dict[str, np.ndarray]:
    """Per bin of ``k`` consecutive rows of ``block`` (``{column: array}`` with ``time_s``; the last bin may be
    shorter), two rows: the minimum of every column at the bin's first time, the maximum at its last time. Drawn
    as a line, that is what drawing every row shows at a figure's resolution (every peak kept; plain decimation
    would alias an oscillation faster than the kept rate). ``k = 1``: the block itself."""
    cols = {c: np.asarray(block[c]) for c in block}
    if k <= 1:
        return cols
    t = cols.pop("time_s")
    n = len(t)
    if n == 0:
        return {"time_s": t, **cols}
    edges = np.arange(0, n, k)
    last = np.minimum(edges + k, n) - 1
    out = {"time_s": np.column_stack([t[edges], t[last]]).ravel()}
    for c, v in cols.items():
        v = v.astype(float, copy=False)
        out[c] = np.column_stack([np.minimum.reduceat(v, edges), np.maximum.reduceat(v, edges)]).ravel()
    return out


def _tee(chunks, see):
    for block in chunks:
        see(block)
        yield block


def write_flight(result: FlightResult, out_dir: str | Path, plots_on: bool = True, fmt: str | None = None) -> Path:
    """Write the run folder of ``result`` and return its path (``fmt``: the log format, default the flight
    file's ``[output] log_format``)."""
    fmt = fmt or result.plan.log_format
    rec = result.recorded
    written = False
    try:
        out = logs.make_run_dir(out_dir)
        clear_plots(out)
        for other, name in logs.LOG_FILES.items():  # an earlier run's log in the other format would be read first
            if other != fmt:
                with contextlib.suppress(FileNotFoundError):
                    (out / name).unlink()
        chunks = rec.column_chunks(WRITE_ROWS)
        plot_parts: list[dict] = []
        if plots_on and rec.rows > 1 and not (rec.complete and rec.rows <= PLOT_MAX_ROWS):
            # the plotted columns (their envelope past PLOT_MAX_ROWS) taken from the blocks on their way to the file
            k = 1 if rec.rows <= PLOT_MAX_ROWS else math.ceil(rec.rows / PLOT_BINS)
            cols = [c for c in _plot_columns() if c in set(rec.column_order())]
            chunks = _tee(chunks, lambda block: plot_parts.append(envelope({c: block[c] for c in cols}, k)))
        path = logs.write_log_chunks(chunks, out, fmt)
        rec.file, rec.reader = path, logs.read_log
        logs.write_json(result.summary, out, logs.SUMMARY_FILE)
        logs.write_text(out / FLIGHT_FILE, result.plan.dumps())
        rec.discard_spill()
        written = True
    finally:
        interrupts.release(raise_held=written)  # a held Ctrl-C/SIGTERM: raised here, the plots are skipped
    if plots_on and rec.rows > 1:
        from autopilot.output import plots  # matplotlib: only when plotting

        if plot_parts:
            frame = pd.DataFrame({c: np.concatenate([p[c] for p in plot_parts]) for c in plot_parts[0]})
        else:
            frame = rec.dataframe()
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
