"""``autopilot fleet``: turn90 and climb on every powered fixed-wing JSBSim aircraft at its own cruise, in parallel.

Examples::

    autopilot fleet --workers 2 --out runs/out/fleet
    autopilot fleet --aircraft c172r,A320,f16 --out runs/out/fleet3
    autopilot fleet --conditions varied --out runs/out/fleet-varied      # + left turn, other altitude and speed
    autopilot fleet --cruise-rule                                        # how each aircraft's cruise is found

Flies on the campaign machinery (worker processes, ``results.jsonl`` as flights finish, ``--resume``); writes
``fleet.csv`` (one row per flight), ``fleet.json`` (per aircraft: flies or the reasons it does not) and
``fleet.png`` (coupling per aircraft), and prints the table. The flights, targets and verdicts are in
:mod:`autopilot.campaign.fleet`. Exit code 0 when every flight has a result (whatever the verdicts), 1 when some
are missing, 2 on bad input (an aircraft outside the fleet is named with the reason).
"""

from __future__ import annotations

import argparse
import sys
from autopilot.cli import out_folder
from autopilot.errors import UserInputError


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "fleet", help="turn90 and climb on every fixed-wing JSBSim aircraft at its cruise; table, verdicts, plot",
        description="Flies turn90 (30 deg of bank) and climb (gamma 0 -> 3 deg) on each powered fixed-wing aircraft "
                    "of the installed jsbsim package at its own cruise condition, in parallel, and reports which "
                    "hold the decoupling targets and why the others do not.")
    p.add_argument("--aircraft", help="comma-separated aircraft (default: the whole fleet)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    p.add_argument("--out", type=out_folder, default=None, help="run folder (default runs/out/fleet-<timestamp>/)")
    p.add_argument("--conditions", default="cruise",
                   help="cruise (turn90 and climb at cruise, default) or varied (also a left turn, 60 %% of the "
                        "cruise altitude, 85 %% of the cruise KCAS)")
    p.add_argument("--resume", action="store_true", help="keep the results in --out and fly only the missing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--cruise-rule", action="store_true",
                   help="print the rule that finds each aircraft's cruise condition and exit")
    return p


def run(args: argparse.Namespace) -> int:
    from autopilot.campaign import fleet

    if getattr(args, "cruise_rule", False):
        from autopilot.host.fleet_catalog import CRUISE_RULE

        print(CRUISE_RULE, end="")
        return 0
    if args.workers < 1:
        raise UserInputError(f"--workers {args.workers}; allowed: an integer >= 1")
    if args.conditions not in fleet.CONDITION_SETS:
        raise UserInputError(f"--conditions {args.conditions!r}; allowed: {', '.join(fleet.CONDITION_SETS)}")
    from autopilot.host.law_backend import enabled

    enabled()  # a bad $AUTOPILOT_COMPILED: one line, not a fleet of failed flights
    names = None
    if args.aircraft is not None:
        names = [n.strip() for n in args.aircraft.split(",") if n.strip()]
        if not names:
            raise UserInputError(f"--aircraft {args.aircraft!r}: no aircraft named; allowed: a,b,... (fleet names)")
    spec = fleet.make_spec(names, args.conditions)
    if args.out is None:
        from autopilot.host.output import default_out_dir

        out = default_out_dir("fleet")
    else:
        out = args.out
    if out.exists() and not out.is_dir():
        raise UserInputError(f"--out {str(out)!r} is a file; allowed: a folder (new or holding a fleet run)")
    print(f"fleet: {len(spec.aircraft)} aircraft, {spec.n_flights} flights ({args.conditions}) on "
          f"{args.workers} worker(s) -> {out}", file=sys.stderr)
    report, out_dir = fleet.run_fleet(spec, out, workers=args.workers, resume=args.resume,
                                      progress=not args.no_progress)
    print(fleet.format_table(report))
    print(f"wrote {out_dir}/fleet.csv, fleet.json, fleet.png")
    sys.stdout.flush()
    return 0 if report["flights"] == spec.n_flights else 1
