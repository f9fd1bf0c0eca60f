"""``autopilot analyze``: the decoupling analysis of the paper's aircraft (Theorem 1, relative degrees, zero dynamics).

Prints, for the inner loop (Eq. 18), the first outer-loop representation (Eq. 23) and its dynamic extension
(Eq. 24): relative degrees, D(x), f*(x), det D and where it vanishes. With ``--derivatives FILE`` (or
``--aircraft NAME`` for the committed file under ``jsbsim_models/``) it also evaluates the zero dynamics of the inner
loop at trim and says whether the paper's elevator -> q_w inversion is internally stable for that aircraft.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from autopilot.errors import NotDecouplableError, UserInputError
from autopilot.models import ideal_aircraft as ia
from autopilot.models.derivatives import Derivatives

MODELS_DIR = Path(__file__).resolve().parents[2] / "jsbsim_models"


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("analyze", help="decoupling analysis of the paper's ideal aircraft (Theorem 1, zero dynamics)",
                       description=__doc__.split("\n\n")[1])
    src = p.add_mutually_exclusive_group()
    src.add_argument("--derivatives", metavar="FILE", help="derivative file (TOML/JSON) for the zero-dynamics check")
    src.add_argument("--aircraft", metavar="NAME",
                     help="use jsbsim_models/NAME/derivatives.toml for the zero-dynamics check")
    p.add_argument("--rudder", choices=("auto", "A4", "yaw-moment"), default="auto",
                   help="sideslip-nulling rudder the ideal model assumes (default: auto)")
    return p


def _derivatives(args: argparse.Namespace) -> Derivatives | None:
    if args.derivatives:
        return Derivatives.load(args.derivatives)
    if args.aircraft:
        path = MODELS_DIR / args.aircraft / "derivatives.toml"
        if not path.is_file():
            known = sorted(d.name for d in MODELS_DIR.iterdir() if (d / "derivatives.toml").is_file())
            raise UserInputError(f"no derivatives for aircraft {args.aircraft!r}; committed: {', '.join(known)}")
        return Derivatives.load(path)
    return None


def run(args: argparse.Namespace) -> int:
    der = _derivatives(args)
    inner = ia.inner_loop_system().decoupling()
    print(inner.summary())
    print()
    try:
        ia.outer_loop_system(extended=False).decoupling()
    except NotDecouplableError as exc:
        print(f"outer loop (Eq. 23): not decouplable (Theorem 1): {exc}")
    print()
    outer = ia.outer_loop_system(extended=True).decoupling()
    print(outer.summary())
    print("  physical meaning: det D is minus the normal load factor times g/V0; it vanishes at zero g")
    if der is None:
        print("\n(give --aircraft NAME or --derivatives FILE to evaluate the inner loop's zero dynamics at trim)")
        return 0
    const = der.ideal(rudder=args.rudder)
    params = ia.param_values(const)
    zd = inner.zero_dynamics({s.name: 0.0 for s in inner.system.states}, u0=[0.0, 0.0], params=params)
    label = der.meta.get("aircraft", args.aircraft or args.derivatives)
    print(f"\ninner loop (Eq. 21) at trim for {label}: {zd.describe()}")
    print(f"  (roots of s^2 - Mbar_q s - Mbar_de Z_alpha / Z_de with Mbar_q = {const.Mbar_q:.4g}, "
          f"Mbar_de = {const.Mbar_de:.4g}, Z_alpha = {const.Z_alpha:.4g}, Z_de = {const.Z_de:.4g})")
    if zd.verdict == "unstable":
        print("  WARNING: the paper's exact elevator -> q_w inversion is internally unstable on this aircraft")
    return 0
