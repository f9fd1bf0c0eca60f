"""``autopilot fly``: fly a scripted flight (TOML flight file) on JSBSim with the decoupling autopilot.

``autopilot fly FLIGHT.toml [--out DIR]`` or ``autopilot fly --aircraft NAME --scenario NAME [--out DIR]``.
Writes ``log.parquet`` (``--log-format csv``: ``log.csv``; read it with ``pd.read_parquet(DIR / "log.parquet")``),
``summary.json``, ``flight.toml`` (the resolved flight) and PNG plots to DIR (default
``runs/out/<flight>-<timestamp>/``) and prints the headline figures. The log streams to DIR during the flight.
Exit code 0 when the flight completed, 1 when it stopped early (the reason is printed; the log up to that moment is
written); a completed flight kept control by the loss-of-control monitor's limits, and the printed ``held`` says
whether it also held its commands within the held tolerances (``held_reason`` says which figure did not: "completed,
not held" is exit 0 with ``held False``; a flight file and a JSBSim script alike), 2 for bad input, 130 on Ctrl-C and 143 on SIGTERM (the flight stops, its log and summary are written;
a second interrupt while they are written is held until they are on disk, then the plots are skipped).
``--realtime [--rate-factor X]`` paces the flight to the wall clock (to watch it with ``--flightgear``) and reports
missed frames (:mod:`autopilot.host.pacing`). ``--out`` is checked before anything flies; a rerun into the same
folder removes that folder's earlier plots.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from dataclasses import replace
from pathlib import Path

from autopilot.cli import out_folder
from autopilot.errors import UserInputError
from autopilot.files import check_output_dir
from autopilot.scenarios.flight_file import load_flight, load_scenario, scenario_names

HEADLINE = ("max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "psi_lag_s", "gamma_per_bank", "max_abs_beta_deg",
            "altitude_dev_ft", "airspeed_dev_kt", "completed", "stop_reason", "held", "held_reason", "steps", "wall_s")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("fly", help="fly a scripted flight on JSBSim with the decoupling autopilot",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flight", nargs="?", type=Path,
                   help="flight file (TOML), e.g. runs/turn90.toml, or a JSBSim script (XML) that engages the "
                        "autopilot through its ap/decoupling/ properties, e.g. runs/c172p-reset01-leveloff-turn.xml")
    p.add_argument("--aircraft", help="aircraft (with --scenario: fly a shipped scenario with this aircraft)")
    p.add_argument("--scenario", help=f"shipped scenario name ({', '.join(scenario_names())})")
    p.add_argument("--out", type=out_folder, default=None, help="output folder (default runs/out/<flight>-<timestamp>/)")
    p.add_argument("--duration", type=float, default=None, help="override duration_s of the flight")
    p.add_argument("--flightgear", action="store_true",
                   help="stream to FlightGear (UDP, JSBSim's FLIGHTGEAR output directive; port from the file)")
    p.add_argument("--realtime", action="store_true",
                   help="pace the flight to the wall clock (to watch it in FlightGear); missed frames are reported")
    p.add_argument("--rate-factor", type=float, default=None, metavar="X",
                   help="with --realtime: simulated seconds per wall second (default 1; 0.5 = slow motion)")
    p.add_argument("--no-plots", action="store_true",
                   help="skip the PNG plots (plots of an earlier run in the same folder are removed)")
    p.add_argument("--log-format", choices=("parquet", "csv"), default=None,
                   help="run-folder log format (default: the flight file's [output] log_format, parquet)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--inner-loop", choices=("auto", "paper", "direct"), default=None,
                   help="inner-loop representation: auto (zero-dynamics check of Eq. 21 at trim: the paper's loops "
                        "where stable, else the direct law), paper (Eq. 21 + Eq. 29, warns where unstable), direct "
                        "(Z_de out of the inversion, autopilot.laws.direct.law); default: the flight file's "
                        "inner_loop, else the aircraft's configured law (jsbsim_models/<aircraft>/config.toml "
                        "[autopilot]; the f16's: the direct law), else auto")
    return p


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _shown(summary: dict, key: str) -> bool:
    """Headline keys printed: ``held_reason`` only when the flight was not held (the verdict's why)."""
    return key != "held_reason" or not summary.get("held", False)


def _at_cruise(plan):
    """A shipped scenario flown by another aircraft: from that aircraft's own cruise condition, with the turn rate
    of about 30 deg of bank (:func:`autopilot.host.fleet_catalog.cruise_condition`; printed on stderr)."""
    from autopilot.host import fleet_catalog
    from autopilot.host.jsbsim_adapter import quiet_stdout, resolve_config
    from autopilot.scenarios.flight_file import at_condition

    resolve_config(plan.aircraft)  # a refusal (glider, ...) or an unknown name: one line, exit 2
    with quiet_stdout():
        alt, kcas = fleet_catalog.cruise_condition(plan.aircraft)
    rate = fleet_catalog.bank_turn_rate_deg_s(kcas, alt, 30.0)
    print(f"cruise condition of {plan.aircraft}: {alt:g} ft, {kcas:g} KCAS; ground-track rate {rate:.2f} deg/s "
          f"(about 30 deg of bank){fleet_catalog.margin_note(plan.aircraft)}", file=sys.stderr)
    return at_condition(plan, alt, kcas, rate)


def run(args: argparse.Namespace) -> int:
    if args.flight is not None and (args.scenario or args.aircraft):
        raise UserInputError("give either a flight file or --aircraft/--scenario, not both")
    if args.flight is not None and args.flight.suffix.lower() == ".xml":
        return run_script(args)
    if args.flight is not None:
        plan = load_flight(args.flight)
    elif args.scenario:
        plan = load_scenario(args.scenario, args.aircraft)
        if args.aircraft is not None and args.aircraft != load_scenario(args.scenario).aircraft:
            plan = _at_cruise(plan)
    else:
        raise UserInputError("a flight file or --scenario NAME is required; scenarios: "
                             + ", ".join(scenario_names()))
    if args.duration is not None:
        plan = plan.override_duration(args.duration)  # the file's checks: range, commands within the flight
    if args.flightgear:
        plan = replace(plan, flightgear=True)
    if args.log_format is not None:
        plan = replace(plan, log_format=args.log_format)
    if args.rate_factor is not None and not args.realtime:
        raise UserInputError(f"--rate-factor {args.rate_factor:g} needs --realtime")
    from autopilot.host import flight, interrupts, output
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.output import logs

    pacer = None
    if args.realtime:
        from autopilot.host.pacing import Pacer

        pacer = Pacer(plan.dt_s, 1.0 if args.rate_factor is None else args.rate_factor)  # checks the factor
    out_dir = check_output_dir(args.out or output.default_out_dir(plan.name))  # before anything flies
    from autopilot.host.law_backend import enabled

    enabled()  # a bad $AUTOPILOT_COMPILED: one line, before anything flies
    resolve_config(plan.aircraft)  # unknown aircraft: one-line error with close names, before anything loads
    created = not out_dir.exists()
    out_dir = logs.make_run_dir(out_dir)  # a bad --out: found before flying
    progress = None if args.quiet or plan.duration_s < 20.0 else flight.stderr_progress
    from autopilot.host import wiring

    with interrupts.handling():
        try:
            host = wiring.prepare(plan, inner_loop=args.inner_loop,
                                  report=lambda text: print(text, file=sys.stderr))
            if plan.flightgear:
                host.fdm.stream_flightgear(plan.flightgear_port, plan.flightgear_rate_hz)
        except BaseException:  # nothing flown (bad input, untrimmable, Ctrl-C): leave no empty folder behind
            if created:
                with contextlib.suppress(OSError):
                    out_dir.rmdir()
            raise
        result = flight.fly(host, progress=progress, spill=out_dir / output.STREAM_FILE, hold_after=True,
                            pacer=pacer)
        if progress is not None:
            print(file=sys.stderr)
        if result.interrupted:  # (further interrupts are held until the log and summary are written)
            print(f"autopilot fly: {result.stop_reason}; writing the log and summary", file=sys.stderr, flush=True)
        if pacer is not None:
            result.summary.update(pacer.report())
            print(pacer.describe(), file=sys.stderr)
        try:
            out = output.write_flight(result, out_dir, not args.no_plots)
        except interrupts.Interrupted as exc:  # held during the write: log, summary and flight file are written
            print(f"autopilot fly: interrupted ({exc.label}); plots skipped", file=sys.stderr)
            result.interrupted, out = True, out_dir
            result.signal_name = result.signal_name or exc.label
            result.extra["signum"] = exc.signum
    for key in HEADLINE:
        if key in result.summary and _shown(result.summary, key):
            print(f"{key:22s} {_fmt(result.summary[key])}")
    print(f"{'run folder':22s} {out}")
    if result.interrupted:
        return 143 if "SIGTERM" in (result.signal_name or "") else 130
    return 0 if result.completed else 1


SCRIPT_HEADLINE = ("max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg",
                   "altitude_dev_ft", "engage_gamma_dev_deg", "engage_bank_dev_deg", "completed", "stop_reason",
                   "held", "held_reason", "sim_time_s")


def run_script(args: argparse.Namespace) -> int:
    """``autopilot fly SCRIPT.xml``: the JSBSim script with the plugin attached (:mod:`autopilot.host.script`)."""
    if args.scenario or args.aircraft or args.duration is not None or args.flightgear:
        raise UserInputError("a JSBSim script sets its own aircraft and end time; --aircraft, --scenario, "
                             "--duration and --flightgear apply to flight files only")
    from autopilot.host import script
    from autopilot.host.output import default_out_dir

    result = script.fly_script(args.flight, inner_loop=args.inner_loop or "auto")
    out = script.write_script_run(result, args.out or default_out_dir(result.script.stem), not args.no_plots)
    for eng in result.summary["engagements"]:
        if eng.get("selection"):
            print(eng["selection"], file=sys.stderr)
            break
    for key in SCRIPT_HEADLINE:
        if key in result.summary and _shown(result.summary, key):
            print(f"{key:22s} {_fmt(result.summary[key])}")
    print(f"{'engagements':22s} {len(result.summary['engagements'])}")
    print(f"{'run folder':22s} {out}")
    if result.interrupted:
        return 130
    return 0 if result.completed else 1
