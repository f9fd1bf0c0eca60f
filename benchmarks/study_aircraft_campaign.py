"""One aircraft's jobs of a campaign, flown as the campaign flies them, with a per-draw table (a study).

The campaign's draws are a function of ``(seed, draw index)`` over the whole file, so a study file holding one
flight would fly other draws; this script flies exactly the jobs of the named aircraft in the campaign file (the
same ``fly_job`` as ``autopilot campaign``), or with ``--seed`` the same file with another seed (an independent
check that a change is not fitted to the shipped draws). Printed: per draw, each autopilot's altitude_dev_ft (and
the decoupling law's coupling_gamma_per_bank and its twin's altitude_dev_ft, and any stop's reason), then the p50 /
p99 over completed flights as ``campaign.json`` computes them (``numpy.percentile``), and ours / each baseline's p99.

Run: ``nice -n 10 .venv/bin/python benchmarks/study_aircraft_campaign.py runs/campaigns/turbulence_moderate.toml
--aircraft c172x [--seed 4242] [--autopilots decoupling,classical] [--workers 2] [--json out.json]``.
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

_SPEC = None


def _init(path: str, seed: int | None) -> None:
    global _SPEC
    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(path)
    _SPEC = replace(spec, seed=seed) if seed is not None else spec


def _fly(index: int) -> dict:
    from autopilot.campaign.flights import fly_job

    return fly_job(_SPEC, index)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign")
    ap.add_argument("--aircraft", required=True, help="the flight file's aircraft (e.g. c172x)")
    ap.add_argument("--seed", type=int, default=None, help="fly the file with this seed instead of its own")
    ap.add_argument("--autopilots", default=None, help="comma-separated subset of the file's autopilots")
    ap.add_argument("--draws", default=None, help="comma-separated draw numbers within the aircraft (0-based)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write the rows here")
    args = ap.parse_args()

    from autopilot.campaign.spec import load_campaign
    from autopilot.scenarios.flight_file import load_flight

    spec = load_campaign(args.campaign)
    fi = [i for i, f in enumerate(spec.flights) if load_flight(f).aircraft == args.aircraft]
    if not fi:
        raise SystemExit(f"--aircraft {args.aircraft!r}: no flight file of {args.campaign} flies it")
    aps = spec.flown_autopilots if args.autopilots is None else tuple(args.autopilots.split(","))
    k = len(spec.flown_autopilots)
    sub = range(spec.n_per_flight) if args.draws is None else [int(x) for x in args.draws.split(",")]
    jobs = [(f * spec.n_per_flight + j) * k + spec.flown_autopilots.index(a)
            for f in fi for j in sub for a in aps]
    with ProcessPoolExecutor(args.workers, initializer=_init, initargs=(args.campaign, args.seed)) as ex:
        rows = list(ex.map(_fly, jobs))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1, default=float)

    by = {(r["draw"], r["autopilot"]): r for r in rows}
    draws = sorted({r["draw"] for r in rows})
    head = "draw  " + "  ".join(f"{a[:10]:>10}" for a in aps) + "   coupling  twin_alt  (decoupling)  status"
    print(head)
    for d in draws:
        cells = []
        for a in aps:
            r = by.get((d, a), {})
            v = r.get("altitude_dev_ft", math.nan) if r.get("status") == "completed" else math.nan
            cells.append(f"{v:10.2f}" if math.isfinite(v) else f"{r.get('status', '-')[:10]:>10}")
        r = by.get((d, "decoupling"), {})
        bad = [f"{a}: {by[(d, a)]['reason']}" for a in aps
               if (d, a) in by and by[(d, a)]["status"] not in ("completed", "skipped")]
        print(f"{d:4d}  " + "  ".join(cells) + f"   {r.get('coupling_gamma_per_bank', math.nan):8.4f}"
              f"  {r.get('twin_altitude_dev_ft', math.nan):8.2f}  " + "; ".join(bad))
    p99 = {}
    for a in aps:
        done = [r for r in rows if r["autopilot"] == a and r["status"] == "completed"]
        n = len([r for r in rows if r["autopilot"] == a and r["status"] != "skipped"])
        alt = np.array([r["altitude_dev_ft"] for r in done], dtype=float)
        cp = np.array([r.get("coupling_gamma_per_bank", math.nan) for r in done], dtype=float)
        cp = cp[np.isfinite(cp)]
        if not alt.size:
            print(f"{a}: {len(done)}/{n} completed")
            continue
        p99[a] = float(np.percentile(alt, 99))
        cps = f"; coupling p50 / p99 {np.percentile(cp, 50):.4f} / {np.percentile(cp, 99):.4f}" if cp.size else ""
        print(f"{a}: {len(done)}/{n} completed; altitude_dev_ft p50 / p99 {np.percentile(alt, 50):.2f} / "
              f"{p99[a]:.2f} (max {alt.max():.2f}){cps}")
    if "decoupling" in p99:
        for a, v in p99.items():
            if a != "decoupling" and v > 0:
                print(f"ours / {a}: {p99['decoupling'] / v:.3f}")


if __name__ == "__main__":
    main()
