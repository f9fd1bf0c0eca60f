"""``autopilot campaign``: N perturbed flights of one or more flight files (robustness as a distribution).

Examples::

    autopilot campaign runs/campaigns/robust_turn90.toml --out runs/out/robust --workers 2
    autopilot campaign runs/campaigns/robust_turn90.toml --out runs/out/robust --resume
    autopilot campaign runs/campaigns/robust_turn90.toml --out runs/out/robust --backend dask --scheduler tcp://h:8786

The campaign file format is in :mod:`autopilot.campaign.spec`; the run folder in :mod:`autopilot.campaign.runner`.
Exit code 0 when every flight has a result, 1 when some are missing or lost (run again with --resume), 2 on bad
input.
"""

from __future__ import annotations

import argparse
import sys

from autopilot.cli import out_folder
from autopilot.errors import UserInputError
from autopilot.files import check_output_dir


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "campaign", help="fly a campaign of seeded, perturbed flights in parallel; table, percentiles, histograms",
        description="N flights per flight file with seeded random perturbations (derivative errors, JSBSim "
                    "turbulence, steady wind, sensor noise and delay, initial-condition spread). Results are "
                    "written as they arrive; --resume flies only the missing ones.")
    p.add_argument("campaign", help="campaign file (TOML), e.g. runs/campaigns/robust_turn90.toml")
    p.add_argument("--out", type=out_folder, required=True, help="run folder (results.jsonl, flights.csv, campaign.json, plots)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes, or LocalCluster workers (2)")
    p.add_argument("--backend", choices=("local", "dask"), default="local",
                   help="local processes (default) or Dask distributed")
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786); implies --backend dask; "
                                       "without it --backend dask starts a LocalCluster")
    p.add_argument("--resume", action="store_true", help="keep the results in --out and fly only the missing")
    p.add_argument("--limit", type=int, help="fly at most this many flights now (the rest stay missing)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--gust-axes", metavar="AXES",
                   help="override the file's [perturbations] gust_axes: ned | path | body (host gusts only)")
    return p


SCHEDULER_SCHEMES: tuple[str, ...] = ("tcp", "tls", "ws", "wss", "ucx", "inproc")
"""Address schemes of dask.distributed's comm backends (``tcp`` when an address has none)."""


def check_scheduler_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address (``[scheme://]host:port``, ``inproc://...``), else a one-line
    :class:`UserInputError` (dask itself answers a bad address with a long traceback, after the campaign started)."""
    import re

    allowed = f"allowed: tcp://host:port (schemes {', '.join(SCHEDULER_SCHEMES)}; tcp when omitted)"
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in SCHEDULER_SCHEMES:
        raise UserInputError(f"--scheduler {address!r}: unknown scheme {scheme!r}; {allowed}")
    if scheme == "inproc":
        if not rest:
            raise UserInputError(f"--scheduler {address!r}: no address; {allowed}")
        return address
    m = re.fullmatch(r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})", rest)
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise UserInputError(f"--scheduler {address!r} is not host:port with a port in 1..65535; {allowed}")
    return address


def with_gust_axes(spec, axes: str):
    """``spec`` with its host gusts in ``axes`` (``--gust-axes``; checked as the file's key is)."""
    from dataclasses import replace

    from autopilot.campaign.spec import GUST_AXES

    if axes not in GUST_AXES:
        raise UserInputError(f"--gust-axes {axes!r}; allowed: {', '.join(GUST_AXES)}")
    p = spec.perturbations
    if axes != "ned" and (p.turbulence_source != "host" or p.turbulence == "none"):
        raise UserInputError(f"--gust-axes {axes}: the campaign flies no host gusts (turbulence = "
                             f"{p.turbulence!r}, turbulence_source = {p.turbulence_source!r}); allowed: ned")
    return replace(spec, perturbations=replace(p, gust_axes=axes))


def format_report(report: dict) -> str:
    aps = ", ".join(report.get("autopilots") or [report["autopilot"]])
    lines = [f"campaign {report['campaign']} ({aps}): {report['flights']} flights, "
             f"{report['completed']} completed, {report['failed']} failed, {report['lost']} lost, "
             f"{report['missing']} missing" + (f", {report['skipped']} skipped" if report.get("skipped") else "")
             + f"; {report.get('held', 0)} held their commands"
             + (f"; gusts in {report['gust_axes']} axes" if report.get("gust_axes", "ned") != "ned" else "")]
    for reason, n in report.get("failure_reasons", {}).items():
        lines.append(f"  {n:4d} x {reason}")
    if report.get("twins"):
        return "\n".join(lines + [_twin_table(report)])
    t = report["gamma_per_bank_target"]
    lines.append(f"{'group':8s} {'flights':>7s} {'done':>5s} {'gpb<=' + format(t, 'g'):>10s} {'gpb p50':>9s} "
                 f"{'gpb p99':>9s} {'alt p50 ft':>10s} {'alt p99 ft':>10s} {'psi p99 deg':>11s}")
    for name, g in report["groups"].items():
        pc = g.get("percentiles", {})

        def q(metric, key):
            v = pc.get(metric, {}).get(key)
            return "-" if v is None else f"{v:.4g}"

        frac = g.get("fraction_gamma_per_bank_ok")
        lines.append(f"{name:8s} {g['flights']:7d} {g['completed']:5d} "
                     f"{'-' if frac is None else format(100 * frac, '.1f') + ' %':>10s} "
                     f"{q('gamma_per_bank', 'p50'):>9s} {q('gamma_per_bank', 'p99'):>9s} "
                     f"{q('altitude_dev_ft', 'p50'):>10s} {q('altitude_dev_ft', 'p99'):>10s} "
                     f"{q('psi_dev_deg', 'p99'):>11s}")
    return "\n".join(lines)


def _twin_table(report: dict) -> str:
    """Per group: the coupling against the straight twin and the deviations (p50 / p99)."""
    cols = (("coupling_gamma_per_bank", "cpl g/bank"), ("coupling_altitude_ft", "cpl alt ft"),
            ("altitude_dev_ft", "alt dev ft"), ("gamma_dev_deg", "gamma dev"), ("max_abs_beta_deg", "beta deg"))
    w = max(8, max(len(n) for n in report["groups"]))
    head = f"{'group':{w}s} {'flights':>7s} {'done':>5s} " + " ".join(f"{lab + ' p50/p99':>21s}" for _, lab in cols)
    lines = [head]
    for name, g in report["groups"].items():
        pc = g.get("percentiles", {})
        cells = []
        for k, _ in cols:
            a, b = pc.get(k, {}).get("p50"), pc.get(k, {}).get("p99")
            cells.append(f"{'-' if a is None else format(a, '.3g')} / {'-' if b is None else format(b, '.3g')}"
                         .rjust(21))
        lines.append(f"{name:{w}s} {g['flights']:7d} {g['completed']:5d} " + " ".join(cells))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from autopilot.campaign.runner import run_campaign
    from autopilot.campaign.spec import load_campaign

    if args.workers < 1:
        raise UserInputError(f"--workers {args.workers}; allowed: an integer >= 1")
    if args.limit is not None and args.limit < 1:
        raise UserInputError(f"--limit {args.limit}; allowed: an integer >= 1 (omit it to fly every flight)")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    from autopilot.host.law_backend import enabled

    enabled()  # a bad $AUTOPILOT_COMPILED: one line, not a campaign of failed flights
    spec = load_campaign(args.campaign)
    if getattr(args, "gust_axes", None) is not None:
        spec = with_gust_axes(spec, args.gust_axes)
    check_output_dir(args.out)  # before the first flight (a campaign's results are written as they arrive)
    backend = "dask" if args.scheduler else args.backend
    res = run_campaign(spec, args.out, workers=args.workers, backend=backend, scheduler=args.scheduler,
                       resume=args.resume, progress=not args.no_progress, limit=args.limit)
    print(format_report(res.report))
    print(f"wrote {res.out_dir}/campaign.json, {res.report.get('table', 'flights.csv')} "
          f"({res.flown_now} flown now)")
    sys.stdout.flush()
    return 0 if res.report["missing"] == 0 and res.report["lost"] == 0 else 1
