"""Campaign throughput: flights per minute with 1 and 2 local worker processes and through a Dask LocalCluster.

Target (issue 7): 2 workers close to 2x the flights per minute of 1. The campaign is N flights of
``runs/compare/c172p_turn90.toml`` and ``runs/turn90.toml`` (f16) with 10 % derivative errors (so every flight
builds its law from perturbed derivatives), each backend from a fresh run folder; the wall time includes starting
the workers and their FDMs. Run: ``.venv/bin/python benchmarks/bench_campaign.py [--flights 24] [--no-dask]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import tomli_w

from autopilot.campaign.runner import run_campaign
from autopilot.campaign.spec import load_campaign

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=24, help="flights per backend (half c172p, half f16)")
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    spec_path = tmp / "bench.toml"
    spec_path.write_text(tomli_w.dumps({
        "name": "bench", "flights": [str(ROOT / "runs" / "compare" / "c172p_turn90.toml"),
                                     str(ROOT / "runs" / "turn90.toml")],
        "n_per_flight": max(1, args.flights // 2), "seed": 1, "perturbations": {"derivative_error": 0.1}}))
    spec = load_campaign(spec_path)
    runs = [("local", 1), ("local", 2)] + ([] if args.no_dask else [("dask", 2)])
    print(f"{spec.n_flights} flights (c172p turn90 40 s + f16 turn90 50 s), {os.cpu_count()} CPUs")
    print(f"{'backend':8} {'workers':>7} {'wall_s':>8} {'flights/min':>12} {'speed-up':>9} {'mean s/flight':>14}")
    base = None
    for backend, workers in runs:
        t0 = time.perf_counter()
        res = run_campaign(spec, tmp / f"{backend}{workers}", workers=workers, backend=backend, progress=False)
        wall = time.perf_counter() - t0
        rate = 60.0 * spec.n_flights / wall
        base = base or rate
        assert res.report["completed"] == spec.n_flights, res.report
        print(f"{backend:8} {workers:7d} {wall:8.1f} {rate:12.1f} {rate / base:9.2f} "
              f"{res.report['flight_wall_s_mean']:14.2f}")


if __name__ == "__main__":
    main()
