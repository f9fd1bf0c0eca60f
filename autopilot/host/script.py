"""JSBSim XML scripts with the plugin loaded: ``autopilot fly SCRIPT.xml [--out DIR]``.

The script is JSBSim's own (``<runscript>`` with ``<use aircraft=... initialize=...>`` and ``<event>``s): its events
start the engines, trim (``simulation/do_simple_trim``), raise the gear, set gusts, and engage and command the
autopilot through the plugin's properties (:mod:`autopilot.host.plugin`, prefix ``ap/decoupling/``). Those
properties are created on the ``FGFDMExec`` before the script loads (:meth:`FDM.from_script`), so every event and
condition finds them. The loop is ``run_ic()`` then :meth:`Autopilot.run` until the script ends.

A script given by name without a folder that is not a file here is looked up in the package's ``scripts/`` folder,
then in ``runs/``.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autopilot.errors import UserInputError
from autopilot.host.jsbsim_adapter import FDM, jsbsim_root_dir
from autopilot.host.plugin import Autopilot, property_defaults


@dataclass
class ScriptResult:
    """A flown script: the attached autopilot (log, summary), how the script ended, the script's path."""

    script: Path
    autopilot: Autopilot
    summary: dict[str, Any]
    completed: bool
    stop_reason: str
    interrupted: bool = False


def resolve_script(name: str | Path) -> Path:
    """The script file: ``name`` itself, else ``<jsbsim>/scripts/<name>[.xml]``, else ``runs/<name>[.xml]``."""
    p = Path(name)
    if p.is_file():
        return p
    if p.parent == Path("."):
        from autopilot.scenarios.flight_file import RUNS_DIR

        for folder in (jsbsim_root_dir() / "scripts", RUNS_DIR):
            for cand in (folder / p.name, folder / f"{p.name}.xml"):
                if cand.is_file():
                    return cand
    raise UserInputError(f"script {str(name)!r} not found (a file, or a name in the jsbsim package's scripts/ or "
                         "in runs/)")


def fly_script(script: str | Path, progress=None, **config) -> ScriptResult:
    """Run ``script`` to its end with the autopilot attached (``config``: :class:`AttachConfig` fields)."""
    path = resolve_script(script)
    cfg_prefix = config.get("prefix", "ap/decoupling")
    fdm = FDM.from_script(path, property_defaults(cfg_prefix))
    ap = Autopilot(fdm, **config)
    fdm.run_ic()
    interrupted = False
    run = ap.run
    raw = fdm.raw
    try:
        k = 0
        while run():
            k += 1
            if progress is not None and (k & 1023) == 0:
                progress(float(raw.get_sim_time()), float("nan"))
    except KeyboardInterrupt:
        interrupted = True
    s = ap.summary()
    if interrupted:
        reason, completed = f"interrupted (Ctrl-C) at t = {raw.get_sim_time():.3f} s", False
    elif not s["engagements"]:
        reason = (ap.status_reason if ap.status == -1 else
                  "the script never engaged the autopilot (set ap/decoupling/engage = 1)")
        completed = False
    elif ap.status == -2 or not s["completed"]:
        reason, completed = ap.status_reason, False
    else:
        reason, completed = "completed", True
    s.update(script=str(path), completed=completed, stop_reason=reason, sim_time_s=float(raw.get_sim_time()))
    return ScriptResult(path, ap, s, completed, reason, interrupted)


def write_script_run(result: ScriptResult, out_dir: str | Path, plots_on: bool = True) -> Path:
    """Run folder of a script: ``log.parquet`` (engaged frames; the project's log format), ``summary.json``, the script (``script.xml``), plots."""
    from autopilot.conventions import KT_TO_FPS
    from autopilot.output import logs, plots

    out = logs.make_run_dir(out_dir)
    log = result.autopilot.log()
    logs.write_log(log, out)
    logs.write_json(result.summary, out, logs.SUMMARY_FILE)
    shutil.copyfile(result.script, out / "script.xml")
    if plots_on and len(log) > 1:
        deg = logs.with_degrees(log)
        deg["vt_kt"] = deg["vt_fps"] / KT_TO_FPS
        if "det_d_rad_s" in deg.columns:
            deg["abs_det_d_rad_s"] = deg["det_d_rad_s"].abs()
        s = result.summary
        tag = f"{s['aircraft']} ({s['variant']}) - {result.stop_reason}"
        name = result.script.stem
        plots.plot_figure(deg, out / "fig3-layout.png", f"{name} (engaged frames)\n{tag}")
        plots.plot_deviation(deg, out / "deviation.png", f"{name}: deviation from the law's Eq. 31 references")
        plots.plot_flight_extras(deg, out / "flight.png", f"{name}: altitude, airspeed, beta, surfaces")
    return out
