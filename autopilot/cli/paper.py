"""``autopilot paper``: the paper's own study on its 5-DOF real aircraft (Figs. 2, 3a, 3b, 3c).

Writes a run folder: ``log.parquet`` (units in column names; ``pd.read_parquet``), ``summary.json``, ``config.json`` and PNG plots laid out
like the paper's figures. Prints the summary's headline figures.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from autopilot.cli import out_folder
from autopilot.errors import UserInputError
from autopilot.files import check_output_dir
from autopilot.laws.paper.two_loop import OUTER_LOOPS, AutopilotConfig
from autopilot.laws.paper.rudder import RUDDER_LAWS
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import DragModel
from autopilot.paper_study import (DEFAULT_DERIVATIVES, OFFSET_SIGNS, Offsets, StudyConfig, design_figures,
                                   run_figure, write_run)
from autopilot.scenarios.paper_profiles import FIGURES

HEADLINE = ("max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg",
            "superposition_dev_deg", "dutch_roll_damping", "completed", "stop_reason")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("paper", help="reproduce the paper's Fig. 2-3 study on its 5-DOF real aircraft",
                              description=__doc__)
    p.add_argument("--figure", required=True, choices=FIGURES, help="2 (open loop), 3a, 3b or 3c")
    p.add_argument("--offset", type=float, default=0.10,
                   help="fractional offset of every real-aircraft derivative against the law's (default 0.10)")
    p.add_argument("--offset-sign", choices=OFFSET_SIGNS, default="plus",
                   help="plus/minus: all derivatives up/down; random: a seeded random sign per derivative")
    p.add_argument("--seed", type=int, default=0, help="seed of --offset-sign random (default 0)")
    p.add_argument("--no-q-feedback", action="store_true", help="fly without the q feedback to the elevator")
    p.add_argument("--rudder", choices=RUDDER_LAWS, default="beta-hold",
                   help="rudder law: beta-hold (Eq. 14 on beta, default), A4 (as printed; diverges on the f16), none")
    p.add_argument("--outer", choices=OUTER_LOOPS, default="eq29",
                   help="outer loop: eq29 (default) or alternative (phi_dot = w4, approximate differentiator)")
    p.add_argument("--no-guard", action="store_true", help="disable the zero-g guard")
    p.add_argument("--drag", action="store_true", help="add the drag equation (airspeed varies)")
    p.add_argument("--derivatives", type=Path, default=None,
                   help=f"derivative file (TOML/JSON); default {DEFAULT_DERIVATIVES}")
    p.add_argument("--duration", type=float, default=40.0, help="run length, s (default 40)")
    p.add_argument("--out", type=out_folder, default=None, help="output folder (default ./paper-fig<FIGURE>)")
    return p


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return str(v)


def run(args: argparse.Namespace) -> int:
    path = args.derivatives or DEFAULT_DERIVATIVES
    if not 0.0 < args.duration <= 600.0:
        raise UserInputError(f"--duration {args.duration!r} out of range; allowed: 0 < duration <= 600 s")
    if args.seed < 0:
        raise UserInputError(f"--seed {args.seed}; allowed: an integer >= 0")
    out_dir = check_output_dir(args.out or Path(f"paper-fig{args.figure}"))
    nominal = Derivatives.load(path)  # a missing file, a folder, not UTF-8, bad values: one line each
    ap = AutopilotConfig(q_feedback=not args.no_q_feedback, rudder=args.rudder, outer=args.outer,
                         **({"guard": None} if args.no_guard else {}))
    cfg = StudyConfig(figure=args.figure, offsets=Offsets(args.offset, args.offset_sign, args.seed), autopilot=ap,
                      drag=DragModel() if args.drag else None, duration_s=args.duration)
    result = run_figure(nominal, cfg)
    design = design_figures(nominal, ap, cfg.offsets.apply(nominal)) if args.rudder != "none" else None
    out = write_run(result, out_dir, str(path), design)
    for key in HEADLINE:
        if key in result.summary:
            print(f"{key:24s} {_fmt(result.summary[key])}")
    print(f"{'run folder':24s} {out}")
    return 0 if result.summary["completed"] else 1
