"""``autopilot margins``: stability margins of the closed loop at every actuator, at trim, over a grid and the fleet.

Examples::

    autopilot margins --aircraft f16                                  # the reference condition
    autopilot margins --aircraft 737 --altitude-ft 20000 --speed-kcas 300 --verify
    autopilot margins --aircraft c172p --grid 5                      # 5 x 5 about the reference condition
    autopilot margins --aircraft T38 --altitude-ft 5000:25000:5000 --speed-kcas 250,300,350
    autopilot margins --aircraft f16,c172p,737,T38                    # the fleet at its reference conditions
    autopilot margins runs/turn90.toml                                # a flight file's aircraft, trim and law
    autopilot margins --fleet [--aircraft c172r,A320]                 # fleet aircraft at their cruise conditions
    autopilot margins --aircraft T38 --grid 5 --derive-schedule psi:aileron,all   # the direct law's bandwidth schedule

The law is the one ``autopilot fly`` flies there (the aircraft's configured law, else the zero-dynamics selection;
``--inner-loop`` overrides; ``--robust``: the turbulence configurations, on the law campaigns fly: the aircraft's configured law). For
each condition: the loop broken at elevator, aileron, rudder and throttle with the others closed (gain margins
up and down in dB, phase margin, crossovers, delay margin) and all loops at once (disk margin, the delay margin
with the same delay in every loop); see :mod:`autopilot.margins`. Writes ``margins.json`` (``points``: each
condition; ``loops``/``simultaneous``: the smallest over all of them), ``grid.csv``, Bode and Nichols plots per
loop (``bode_<loop>.png``, ``nichols_<loop>.png``, every condition of an aircraft in one plot) and, over a grid,
``margin_map_<aircraft>.png``; over several aircraft ``margin_map_fleet.png``. ``--verify`` flies each aircraft's first condition with a pure delay of 0.7 and
1.5 x the delay margin and each surface's gain at 0.7 and 1.3 x its gain margins (dB), and reports whether each
flight held or departed as predicted (exit code 1 if one disagrees). Exit code 2 on bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from autopilot.cli import out_folder
from autopilot.errors import UserInputError

FLEET: tuple[str, ...] = ("f16", "c172p", "737", "T38")
"""The configured aircraft (``--aircraft fleet``)."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("margins", help="stability margins at every actuator at trim (python-control)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flight", nargs="?", type=Path, help="flight file (TOML): its aircraft, trim and [autopilot]")
    p.add_argument("--aircraft", help="aircraft, a comma list, or 'fleet' (f16,c172p,737,T38)")
    p.add_argument("--fleet", action="store_true",
                   help="the fleet of `autopilot fleet` (every powered fixed-wing aircraft of the installed jsbsim "
                        "package, or those of --aircraft) at each one's cruise condition; aircraft that do not trim "
                        "or whose loop is unstable at trim are listed as skipped")
    p.add_argument("--altitude-ft", help="altitude(s), ft: 10000 | 5000,15000 | 5000:25000:10000 "
                                         "(default: the aircraft's reference)")
    p.add_argument("--speed-kcas", help="calibrated airspeed(s), kt: 400 | 240,300 | 240:360:60")
    p.add_argument("--grid", help="N or NxM: N altitudes from 0.5 to 1.5 x the reference altitude and M speeds "
                                  "from 0.8 to 1.2 x the reference speed")
    p.add_argument("--inner-loop", choices=("auto", "paper", "direct"), default=None,
                   help="which law (default: the flight file's, else the selection autopilot fly makes)")
    p.add_argument("--robust", action="store_true",
                   help="the laws' robust configurations (what campaigns in turbulence fly) instead of the default")
    p.add_argument("--verify", action="store_true", help="fly the delay and gain checks (first condition per aircraft)")
    p.add_argument("--derive-schedule", action="append", metavar="CHANNEL:LOOPS", default=None,
                   help="derive the direct law's bandwidth schedule over the grid (repeatable, in the order derived; "
                        "e.g. psi:aileron,rudder,all; channels gamma, psi, rudder, autothrottle; loops elevator, "
                        "aileron, rudder, throttle, all) and print its [autopilot.pole_schedule] table")
    p.add_argument("--out", type=out_folder, default=None,
                   help="output folder (default runs/out/margins-<name>-<time>/)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    return p


def _grid(text: str) -> tuple[int, int]:
    try:
        parts = [int(x) for x in text.lower().split("x")]
    except ValueError:
        parts = []
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or not all(1 <= n <= 20 for n in parts):
        raise UserInputError(f"--grid {text!r}: allowed N or NxM with 1 <= N, M <= 20")
    return parts[0], parts[1]


def _conditions(args, aircraft: str) -> tuple[list[float], list[float]]:
    from autopilot.cli.identify import parse_values
    from autopilot.host.jsbsim_adapter import resolve_config

    ref = resolve_config(aircraft).reference
    if args.grid:
        if args.altitude_ft or args.speed_kcas:
            raise UserInputError("give either --grid or --altitude-ft/--speed-kcas, not both")
        if "altitude_ft" not in ref or "speed_kcas" not in ref:
            raise UserInputError(f"aircraft {aircraft!r} has no reference condition for --grid; give "
                                 "--altitude-ft and --speed-kcas lists")
        na, nv = _grid(args.grid)
        h0, v0 = ref["altitude_ft"], ref["speed_kcas"]
        hs = [round(h0 * f, -2) for f in _span(0.5, 1.5, na)]
        vs = [round(v0 * f, 0) for f in _span(0.8, 1.2, nv)]
        return hs, vs
    hs = parse_values(args.altitude_ft, "--altitude-ft") if args.altitude_ft else [ref.get("altitude_ft")]
    vs = parse_values(args.speed_kcas, "--speed-kcas") if args.speed_kcas else [ref.get("speed_kcas")]
    if hs[0] is None or vs[0] is None:
        raise UserInputError(f"aircraft {aircraft!r} has no reference condition: give --altitude-ft and --speed-kcas")
    for h in hs:
        if not -1000.0 <= h <= 100000.0:
            raise UserInputError(f"--altitude-ft {h:g} outside [-1000, 100000] ft")
    for v in vs:
        if not 1.0 <= v <= 2000.0:
            raise UserInputError(f"--speed-kcas {v:g} outside [1, 2000] kt")
    return hs, vs


def _span(lo: float, hi: float, n: int) -> list[float]:
    return [1.0] if n == 1 else [lo + (hi - lo) * k / (n - 1) for k in range(n)]


def _fmt(v: float, spec: str) -> str:
    width = int(spec.split(".")[0]) if spec[0].isdigit() else 0
    return f"{v:{spec}}" if math.isfinite(v) else ("inf" if v > 0 else "-inf").rjust(width)


def _print_point(pt) -> None:
    print(f"{pt.aircraft} at {pt.altitude_ft:g} ft, {pt.speed_kcas:g} KCAS, law: {pt.law}"
          f"{' (robust configuration)' if pt.extra.get('robust') else ''} "
          f"({pt.elapsed_s:.2f} s)")
    print(f"  {'loop':9s} {'GM up dB':>9s} {'GM down dB':>10s} {'PM deg':>7s} {'w_c rad/s':>9s} {'DM s':>7s}")
    for a, lm in pt.margins.loops.items():
        wc = lm.gain_crossover_rad_s[0] if lm.gain_crossover_rad_s else math.nan
        print(f"  {a:9s} {_fmt(lm.gain_margin_db, '9.2f')} {_fmt(lm.gain_reduction_margin_db, '10.2f')} "
              f"{_fmt(lm.phase_margin_deg, '7.1f')} {_fmt(wc, '9.3g')} {_fmt(lm.delay_margin_s, '7.3f')}")
    s = pt.margins.simultaneous
    print(f"  all loops: disk GM {s.disk_gain_margin_db:.2f} dB, disk PM {s.disk_phase_margin_deg:.1f} deg "
          f"(at {s.disk_frequency_rad_s:.3g} rad/s), delay margin {s.delay_margin_s:.3f} s "
          f"({s.delay_margin_frames} frames, at {s.delay_crossover_rad_s:.3g} rad/s)")
    for line in pt.shortfalls():
        print(f"  below requirement: {line}")


def _derive_schedule(args: argparse.Namespace) -> int:
    """``--derive-schedule``: :func:`autopilot.margins.schedule.derive` over the aircraft's conditions."""
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.margins import schedule

    if args.flight is not None or args.fleet or not args.aircraft or "," in args.aircraft \
            or args.aircraft.strip() == "fleet":
        raise UserInputError("--derive-schedule takes one --aircraft NAME (with --grid or --altitude-ft/--speed-kcas)")
    ignored = [flag for flag, on in (("--robust", args.robust), ("--verify", args.verify), ("--out", args.out),
                                     ("--inner-loop", args.inner_loop), ("--no-plots", args.no_plots)) if on]
    if ignored:
        # the derivation prints the schedule of the calm-air configured law and writes nothing
        raise UserInputError(f"--derive-schedule does not take {', '.join(ignored)}; allowed with it: --aircraft, "
                             "--grid or --altitude-ft/--speed-kcas (it prints the [autopilot.pole_schedule] table of "
                             "the calm-air direct law and writes no files)")
    aircraft = args.aircraft.strip()
    resolve_config(aircraft)
    assignments = dict(schedule.parse_assignment(c) for c in args.derive_schedule)
    hs, vs = _conditions(args, aircraft)
    d = schedule.derive(aircraft, hs, vs, assignments, progress=lambda s: print(s, file=sys.stderr, flush=True))
    print("\n".join(schedule.report(d)))
    return 0


def run(args: argparse.Namespace) -> int:
    from autopilot.margins import analysis

    analysis._control()  # python-control missing: the one-line error before anything loads
    if args.flight is not None and args.aircraft:
        raise UserInputError("give either a flight file or --aircraft, not both")
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.margins import run as mrun
    from autopilot.output import logs

    if args.derive_schedule:
        return _derive_schedule(args)
    plans: list[tuple[str, list]] = []
    failed: list[tuple[str, float, float, str]] = []
    if args.flight is not None:
        from autopilot.scenarios.flight_file import load_flight

        plan = load_flight(args.flight)
        resolve_config(plan.aircraft)
        plans.append((plan.aircraft, [plan]))
        name = plan.name
    elif args.fleet:
        from autopilot.campaign.fleet import _cruise, catalog

        if args.grid or args.altitude_ft or args.speed_kcas:
            raise UserInputError("--fleet flies each aircraft at its own cruise condition: no --grid, "
                                 "--altitude-ft or --speed-kcas")
        fleet = catalog().fleet_aircraft()
        names = [a.strip() for a in args.aircraft.split(",") if a.strip()] if args.aircraft else list(fleet)
        if not names:
            raise UserInputError(f"--aircraft {args.aircraft!r} names no aircraft; allowed: a,b,... (fleet names), "
                                 "or no --aircraft for the whole fleet")
        for a in names:
            if a not in fleet:
                raise UserInputError(f"aircraft {a!r} is not in the fleet ({len(fleet)} powered fixed-wing "
                                     "aircraft; autopilot margins --fleet without --aircraft takes them all)")
        for a in names:
            try:
                h, v = _cruise(a)
            except UserInputError as exc:  # TrimError included: no cruise condition found
                failed.append((a, math.nan, math.nan, str(exc)))
                print(f"autopilot margins: skipped {a}: {exc}", file=sys.stderr)
                continue
            plans.append((a, [mrun.condition_plan(a, h, v)]))
        name = "fleet" if not args.aircraft else "fleet-" + "-".join(names[:4])
    elif args.aircraft:
        names = list(FLEET) if args.aircraft.strip() == "fleet" else [a.strip() for a in args.aircraft.split(",")
                                                                      if a.strip()]
        if not names:
            raise UserInputError(f"--aircraft {args.aircraft!r} names no aircraft")
        for a in names:
            resolve_config(a)  # unknown aircraft: one-line error with close names
        for a in names:
            hs, vs = _conditions(args, a)
            plans.append((a, [mrun.condition_plan(a, h, v) for h in hs for v in vs]))
        name = "-".join(names) if len(names) <= 4 else f"{len(names)}-aircraft"
    else:
        raise UserInputError("a flight file or --aircraft NAME is required")
    from autopilot.host.output import default_out_dir

    out_path = args.out or default_out_dir(f"margins-{name}")
    from autopilot.host.jsbsim_adapter import FDM

    points, checks, disagree = [], {}, 0
    for aircraft, ps in plans:
        try:
            fdm = FDM(aircraft, dt_s=ps[0].dt_s)
        except UserInputError as exc:
            if not args.fleet:
                raise
            failed.append((aircraft, ps[0].altitude_ft, ps[0].speed_kcas, str(exc)))
            print(f"autopilot margins: skipped {aircraft}: {exc}", file=sys.stderr)
            continue
        first = None
        for plan in ps:
            try:
                pt = mrun.margins_at(plan, args.inner_loop, fdm=fdm, robust=args.robust)
            except UserInputError as exc:
                if len(ps) == 1 and not args.fleet:
                    raise
                failed.append((aircraft, plan.altitude_ft, plan.speed_kcas, str(exc)))
                print(f"autopilot margins: skipped {aircraft} {plan.altitude_ft:g} ft {plan.speed_kcas:g} KCAS: "
                      f"{exc}", file=sys.stderr)
                continue
            pt.extra.pop("fdm", None)
            points.append(pt)
            _print_point(pt)
            if first is None:
                first = (plan, pt)
        if args.verify and first is not None:
            from autopilot.margins.verify import checks as fly_checks

            plan, pt = first
            cs = fly_checks(plan, pt.loop, pt.margins, inner_loop=args.inner_loop, fdm=fdm, robust=args.robust)
            checks[f"{aircraft} {plan.altitude_ft:g} ft {plan.speed_kcas:g} KCAS"] = [c.as_dict() for c in cs]
            print(f"  flight checks ({aircraft}):")
            for c in cs:
                what = (f"delay {c.value:.4f} s ({c.relative_to_margin:.2f} x DM)" if c.kind == "delay" else
                        f"{c.actuator} gain x{c.value:.3g} ({c.relative_to_margin:.2f} x GM dB)")
                disagree += not c.agrees
                print(f"    {what:42s} predicted {'holds' if c.predicted_holds else 'departs':7s} flown "
                      f"{'holds' if c.flown_holds else 'departs':7s} {'agree' if c.agrees else 'DISAGREE'}"
                      f"  ({c.stop_reason})")
    if not points:
        raise UserInputError(f"no condition could be analysed; first: {failed[0][3]}")
    data = {"generated_by": "autopilot margins " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["margins"] else "",
            **mrun.worst_over(points), "points": [p.as_dict() for p in points],
            "failed": [{"aircraft": a, "altitude_ft": h, "speed_kcas": v, "reason": r} for a, h, v, r in failed],
            "requirements": mrun.REQUIREMENTS}
    if checks:
        data["flight_checks"] = checks
    out = logs.make_run_dir(out_path)  # only once there is something to write
    logs.write_json(data, out, "margins.json")
    rows = [p.row() for p in points]
    import pandas as pd

    pd.DataFrame(rows).to_csv(out / "grid.csv", index=False)
    if not args.no_plots:
        from autopilot.margins import plots

        for aircraft, _ in plans:
            mine = [p for p in points if p.aircraft == aircraft]
            if not mine:
                continue
            suffix = f"_{aircraft}" if len(plans) > 1 else ""
            for a in mrun.ACTUATORS:
                curves = []
                for p in mine:
                    fd = mrun.frequency_data(p)[a]
                    curves.append({**fd, "aircraft": p.aircraft, "altitude_ft": p.altitude_ft,
                                   "speed_kcas": p.speed_kcas, "law": p.law,
                                   "gain_crossover_rad_s": p.margins.loops[a].gain_crossover_rad_s})
                plots.plot_bode(curves, a, out / f"bode_{a}{suffix}.png")
                plots.plot_nichols(curves, a, out / f"nichols_{a}{suffix}.png")
            if len(mine) > 1:
                plots.plot_margin_map([p.row() for p in mine],
                                      [(h, v, r) for ac, h, v, r in failed if ac == aircraft],
                                      out / f"margin_map_{aircraft}.png", f"{aircraft}: margins over the grid")
        if len(plans) > 1:
            plots.plot_fleet_map(rows, mrun.ACTUATORS, out / "margin_map_fleet.png",
                                 "margins over the fleet (all: disk gain / phase margin, common delay margin)")
    print(f"{'run folder':22s} {out}")
    return 1 if disagree else 0
