"""``autopilot identify``: stability derivatives of a JSBSim aircraft at one trim point or over a grid.

Examples::

    autopilot identify --aircraft f16 --altitude-ft 10000 --speed-kcas 400 --out f16.toml
    autopilot identify --aircraft 737 --altitude-ft 5000,15000,25000 --speed-kcas 240:360:60 --out 737.json
"""

from __future__ import annotations

import argparse
import math
import sys

from autopilot.errors import TrimError, UserInputError
from autopilot.files import check_output_file


def parse_values(text: str, flag: str) -> list[float]:
    """``"5000"``, ``"5000,15000"`` or ``"240:360:60"`` (start:stop:step, stop included) -> floats.

    Raises
    ------
    UserInputError
        Not a number/list/range, or a range that is empty, has step <= 0, or more than 1000 values (each its own
        message: the specific one is not replaced by the generic one).
    """
    generic = f"{flag} {text!r} is not a number, a list a,b,c or a range start:stop:step"
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise UserInputError(generic)
        try:
            start, stop, step = (float(x) for x in parts)
        except ValueError:
            raise UserInputError(generic) from None
        if not all(math.isfinite(v) for v in (start, stop, step)):
            raise UserInputError(f"{flag} {text!r}: a range needs finite start, stop and step")
        if step <= 0 or stop < start:
            raise UserInputError(f"{flag} {text!r}: a range start:stop:step needs step > 0 and stop >= start")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > 1000:
            raise UserInputError(f"{flag} {text!r}: {n} values; at most 1000 allowed")
        return [start + k * step for k in range(n)]
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserInputError(generic) from None
    if not values or not all(math.isfinite(v) for v in values):
        raise UserInputError(generic)
    return values


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "identify", help="identify the paper's stability derivatives from JSBSim trim linearizations",
        description="Trim (JSBSim full trim), linearize and map A, B to the paper's derivatives (Eqs. A1, A6, A7) "
                    "for the bare airframe (FCS feedback removed). Grid: comma lists or start:stop:step ranges.")
    p.add_argument("--aircraft", required=True, help="project aircraft (jsbsim_models/<name>) or JSBSim name")
    p.add_argument("--altitude-ft", required=True, help="altitude(s), ft: 10000 | 5000,15000 | 5000:25000:10000")
    p.add_argument("--speed-kcas", required=True, help="calibrated airspeed(s), kt: 400 | 240,300 | 240:360:60")
    p.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle, deg (default 0)")
    p.add_argument("--out", help="output file; .toml or .json picks the format")
    p.add_argument("--method", choices=("fglinearization", "central"), default="fglinearization",
                   help="JSBSim's FGLinearization (default) or the fast central differences (~5 ms/point)")
    p.add_argument("--alphadot", choices=("separated", "folded"), default="separated",
                   help="M_alphadot taken out of M_q, M_alpha, M_de from the model's Cm_alphadot term (default) "
                        "or left folded in them (JSBSim's rows as they come)")
    p.add_argument("--variant", choices=("bare", "original"), default=None,
                   help="aircraft variant (default: the project configuration's, bare for the jets)")
    return p


def run(args: argparse.Namespace) -> int:
    from autopilot.identification.identify import format_table, identify_grid, stderr_progress  # noqa: PLC0415
    from autopilot.identification.io import SUFFIXES, write_points  # noqa: PLC0415

    altitudes = parse_values(args.altitude_ft, "--altitude-ft")
    speeds = parse_values(args.speed_kcas, "--speed-kcas")
    if not math.isfinite(args.gamma_deg):
        raise UserInputError(f"--gamma-deg {args.gamma_deg!r} is not finite")
    if args.out is not None and not args.out.lower().endswith(SUFFIXES):
        raise UserInputError(f"--out {args.out!r}: extension must be one of {', '.join(SUFFIXES)}")
    if args.out is not None:
        check_output_file(args.out)  # a folder named x.toml, /proc/x, a path under a file: before any trim
    n = len(altitudes) * len(speeds)
    progress = stderr_progress if n > 1 and sys.stderr.isatty() else None
    result = identify_grid(args.aircraft, altitudes, speeds, args.gamma_deg, method=args.method,
                           variant=args.variant, progress=progress, alphadot=args.alphadot)
    if n == 1 and result.failed:
        raise TrimError(result.failed[0][2])
    if not result.points:  # one error line, not a skip line per point before it
        raise TrimError(f"no grid point trimmed ({len(result.failed)} tried); first: {result.failed[0][2]}")
    for h, v, msg in result.failed:
        print(f"autopilot identify: skipped {h:g} ft {v:g} KCAS: {msg}", file=sys.stderr)
    p0 = result.points[0]
    print(f"{p0.aircraft} ({p0.variant}, jsbsim {p0.jsbsim_version}, {p0.method}, M_alphadot {args.alphadot}); derivatives in the paper's signs "
          f"(Eqs. A1), control per {'rad' if p0.control_unit == 'rad' else 'unit of normalized position'}; "
          f"ideal constants: {p0.ideal.rudder_form if p0.ideal else 'undefined'} rudder form")
    print(format_table(result.points))
    for p in result.points:
        for w in p.warnings:
            print(f"warning {p.trim.altitude_ft:g} ft {p.trim.speed_kcas:.0f} KCAS: {w}")
    if args.out is not None:
        cmd = (f"autopilot identify --aircraft {args.aircraft} --altitude-ft {args.altitude_ft} "
               f"--speed-kcas {args.speed_kcas} --gamma-deg {args.gamma_deg:g} --method {args.method} "
               f"--alphadot {args.alphadot}"
               + (f" --variant {args.variant}" if args.variant else "") + f" --out {args.out}")
        path = write_points(args.out, result.points, result.failed, header={"generated_by": cmd})
        print(f"wrote {len(result.points)} point(s) to {path}" +
              (f" ({len(result.failed)} skipped)" if result.failed else ""))
    return 0
