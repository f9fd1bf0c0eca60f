"""``python -m autopilot.cli.schedule``: derive the direct law's bandwidth schedule (:func:`autopilot.margins.schedule.derive`).

    python -m autopilot.cli.schedule --aircraft c172p --channel psi:aileron,rudder,all \
        --altitude-ft 2000:6000:1000 --speed-kcas 80:120:10

prints the ``[autopilot.pole_schedule]`` table for ``jsbsim_models/<aircraft>/config.toml`` and the margins of
every point with it.
"""

from __future__ import annotations

import argparse
import sys

from autopilot.cli.identify import parse_values
from autopilot.errors import UserInputError
from autopilot.margins.schedule import derive


def _assignment(text: str) -> tuple[str, tuple[str, ...]]:
    ch, sep, loops = text.partition(":")
    if not sep:
        raise UserInputError(f"--channel {text!r}: allowed CHANNEL:LOOP[,LOOP...], e.g. psi:aileron,rudder,all")
    return ch.strip(), tuple(x.strip() for x in loops.split(",") if x.strip())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m autopilot.cli.schedule", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--aircraft", required=True)
    p.add_argument("--channel", action="append", required=True, help="CHANNEL:LOOPS, in the order derived")
    p.add_argument("--altitude-ft", required=True)
    p.add_argument("--speed-kcas", required=True)
    p.add_argument("--step", type=float, default=0.025)
    p.add_argument("--floor", type=float, default=0.6)
    args = p.parse_args(argv)
    try:
        assignments = dict(_assignment(c) for c in args.channel)
        d = derive(args.aircraft, parse_values(args.altitude_ft, "--altitude-ft"),
                   parse_values(args.speed_kcas, "--speed-kcas"), assignments, args.step, args.floor,
                   progress=lambda s: print(s, file=sys.stderr, flush=True))
    except UserInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    t = d.schedule.as_table()
    print("[autopilot.pole_schedule]")
    for k, v in t.items():
        print(f"{k} = [{', '.join(f'{x:.4g}' for x in v)}]")
    for pt in d.points:
        sm = pt.margins.simultaneous
        worst = pt.margins.worst()
        print(f"# {pt.altitude_ft:g} ft {pt.speed_kcas:g} KCAS qbar {d.qbar_psf[(pt.altitude_ft, pt.speed_kcas)]:.0f}"
              f" psf: worst GM {worst['gain_margin_db']:.1f} dB, PM {worst['phase_margin_deg']:.1f} deg, all-loop "
              f"delay {sm.delay_margin_s:.3f} s; {'; '.join(pt.shortfalls()) or 'meets'}")
    for h, v, why in d.failed:
        print(f"# {h:g} ft {v:g} KCAS: not analysed ({why})")
    print(f"# {d.evaluations} margin evaluations, {d.elapsed_s:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
