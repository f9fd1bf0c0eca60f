"""``autopilot fly``: fly a scripted flight (TOML flight file) on JSBSim with the decoupling autopilot.

``autopilot fly FLIGHT.toml [--out DIR]`` or ``autopilot fly --aircraft NAME --scenario NAME [--out DIR]``.
Writes ``log.csv``, ``summary.json``, ``flight.toml`` (the resolved flight) and PNG plots to DIR (default
``runs/out/<flight>-<timestamp>/``) and prints the headline figures. Exit code 0 when the flight completed, 1 when
it stopped early (the reason is printed; the log up to that moment is written), 2 for bad input, 130 on Ctrl-C
(the log is written too).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

from autopilot.errors import UserInputError
from autopilot.scenarios.flight_file import load_flight, load_scenario, scenario_names

HEADLINE = ("max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg",
            "altitude_dev_ft", "airspeed_dev_kt", "completed", "stop_reason", "steps", "wall_s")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("fly", help="fly a scripted flight on JSBSim with the decoupling autopilot",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flight", nargs="?", type=Path, help="flight file (TOML), e.g. runs/turn90.toml")
    p.add_argument("--aircraft", help="aircraft (with --scenario: fly a shipped scenario with this aircraft)")
    p.add_argument("--scenario", help=f"shipped scenario name ({', '.join(scenario_names())})")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/out/<flight>-<timestamp>/)")
    p.add_argument("--duration", type=float, default=None, help="override duration_s of the flight")
    p.add_argument("--flightgear", action="store_true",
                   help="stream to FlightGear (UDP, JSBSim's FLIGHTGEAR output directive; port from the file)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--inner-loop", choices=("auto", "paper", "direct"), default=None,
                   help="inner-loop representation: auto (zero-dynamics check of Eq. 21 at trim: the paper's loops "
                        "where stable, else the direct law), paper (Eq. 21 + Eq. 29, warns where unstable), direct "
                        "(Z_de out of the inversion, autopilot.laws.direct.law)")
    return p


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def run(args: argparse.Namespace) -> int:
    if args.flight is not None and (args.scenario or args.aircraft):
        raise UserInputError("give either a flight file or --aircraft/--scenario, not both")
    if args.flight is not None:
        plan = load_flight(args.flight)
    elif args.scenario:
        plan = load_scenario(args.scenario, args.aircraft)
    else:
        raise UserInputError("a flight file or --scenario NAME is required; scenarios: "
                             + ", ".join(scenario_names()))
    if args.duration is not None:
        if not 0.0 < args.duration <= 3600.0:
            raise UserInputError(f"--duration {args.duration!r} out of range; allowed: (0, 3600] s")
        plan = plan.with_duration(args.duration)
    if args.flightgear:
        plan = replace(plan, flightgear=True)
    from autopilot.host import flight, output
    from autopilot.host.jsbsim_adapter import resolve_config

    resolve_config(plan.aircraft)  # unknown aircraft: one-line error with close names, before anything loads
    progress = None if args.quiet or plan.duration_s < 20.0 else flight.stderr_progress
    from autopilot.host import wiring

    host = wiring.prepare(plan, inner_loop=args.inner_loop, report=lambda text: print(text, file=sys.stderr))
    if plan.flightgear:
        host.fdm.stream_flightgear(plan.flightgear_port, plan.flightgear_rate_hz)
    result = flight.fly(host, progress=progress)
    if progress is not None:
        print(file=sys.stderr)
    out = output.write_flight(result, args.out or output.default_out_dir(plan.name), not args.no_plots)
    for key in HEADLINE:
        if key in result.summary:
            print(f"{key:22s} {_fmt(result.summary[key])}")
    print(f"{'run folder':22s} {out}")
    if result.interrupted:
        return 130
    return 0 if result.completed else 1
