"""``autopilot compare``: one flight file flown by this autopilot, the classical baseline and (where the aircraft
ships one) JSBSim's own autopilot; one table and one overlay plot.

Example::

    autopilot compare runs/compare/c172x_turn90.toml --out runs/out/compare-c172x

Writes ``compare.json`` (a list of rows, each with ``autopilot`` and the summary metrics), ``compare.csv``,
``compare.png``, one ``log_<autopilot>.parquet`` per row and the resolved ``flight.toml``. Exit 0 when every row
completed its flight, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from autopilot.cli import out_folder
from autopilot.errors import UserInputError
from autopilot.files import check_output_dir


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "compare", help="the same flight with this autopilot, a classical baseline and the stock JSBSim autopilot",
        description="Fly one flight file with (a) the decoupling autopilot, (b) the classical baseline "
                    "(bank-to-heading, gamma PI with roll-to-pitch compensation, yaw damper) and (c) the "
                    "aircraft's own JSBSim autopilot where it ships one (c172x). Prints the table, writes "
                    "compare.json and an overlay plot in --out.")
    p.add_argument("flight", type=Path, help="flight file (TOML), e.g. runs/compare/c172x_turn90.toml")
    p.add_argument("--out", type=out_folder, required=True, help="output folder")
    p.add_argument("--autopilots", default="decoupling,classical,stock",
                   help="comma list of decoupling, classical, stock (default: all three)")
    p.add_argument("--variant", choices=("original", "bare"),
                   help="airframe of every row (default: the aircraft's configured variant; original = the "
                        "stock FCS with its actuator lag, bias and hysteresis)")
    p.add_argument("--duration", type=float, help="override duration_s of the flight")
    p.add_argument("--perturbations", type=Path,
                   help="fly every row in the air of a campaign draw: a campaign file (or any TOML file) whose "
                        "[perturbations] table is used (turbulence, wind, noise, derivative errors); the rows "
                        "then fly identical seeds. 'incremental' may be named in --autopilots")
    p.add_argument("--seed", type=int, help="with --perturbations: the campaign seed (default: the file's)")
    p.add_argument("--draw", type=int, default=None, help="with --perturbations: which draw (default 0)")
    return p


def run(args: argparse.Namespace) -> int:
    from autopilot.compare import AUTOPILOTS, compare, format_table, write
    from autopilot.scenarios.flight_file import load_flight

    kinds = tuple(a.strip() for a in args.autopilots.split(",") if a.strip())
    if not kinds:
        raise UserInputError(f"--autopilots {args.autopilots!r} names no autopilot; allowed: a comma list of "
                             f"{', '.join(AUTOPILOTS)}")
    allowed = AUTOPILOTS + (("incremental",) if args.perturbations else ())
    for a in kinds:
        if a not in allowed:
            raise UserInputError(f"--autopilots: {a!r} unknown; allowed: {', '.join(allowed)}")
    if args.perturbations and args.variant:
        raise UserInputError("--variant and --perturbations: allowed: one of the two (a campaign draw flies the "
                             "aircraft's configured variant)")
    for flag, value in (("--seed", args.seed), ("--draw", args.draw)):
        if value is not None and not args.perturbations:
            raise UserInputError(f"{flag} {value} without --perturbations: it chooses a campaign draw's air; "
                                 f"allowed: {flag} with --perturbations FILE")
    if args.seed is not None and args.seed < 0:
        raise UserInputError(f"--seed {args.seed}; allowed: an integer >= 0")
    if args.draw is not None and args.draw < 0:
        raise UserInputError(f"--draw {args.draw}; allowed: an integer >= 0")
    plan = load_flight(args.flight)
    if args.duration is not None:
        plan = plan.override_duration(args.duration)  # the file's checks: range, commands within the flight
    from autopilot.host.jsbsim_adapter import quiet_stdout, resolve_config

    cfg = resolve_config(plan.aircraft)
    from autopilot.host.stock_autopilot import STOCK_AUTOPILOTS, stock_autopilot_for

    if set(kinds) == {"stock"} and stock_autopilot_for(cfg.base) is None:
        raise UserInputError(f"--autopilots stock: nothing to fly: aircraft {plan.aircraft!r} (JSBSim {cfg.base!r}) "
                             f"has no stock autopilot (stock autopilots: {', '.join(sorted(STOCK_AUTOPILOTS))})")
    check_output_dir(args.out)  # a file, /proc/x, a path under a file: before anything flies
    with quiet_stdout():
        if args.perturbations:
            from autopilot.compare import compare_perturbed

            result = compare_perturbed(plan, args.perturbations, kinds, args.seed, args.draw or 0)
        else:
            result = compare(plan, kinds, args.variant)
    print(format_table(result.rows))
    for kind, why in result.skipped.items():
        print(f"skipped {kind}: {why}")
    paths = write(result, plan, args.out)
    print(f"wrote {paths['json']}, {paths['plot']}")
    return 0 if all(r.get("completed") for r in result.rows) else 1
