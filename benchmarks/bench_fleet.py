"""Wall time of ``autopilot fleet`` over the whole fleet (turn90 and climb per aircraft, identification included).

Target (issue 10): the whole fleet, 2 flights each, <= 5 min on 2 cores. The wall time is printed, and so is the
workers' CPU time over the number of workers (what the wall time would be on idle cores: on a shared machine the
wall time measures the others' load too). A first run also finds every aircraft's cruise condition (cached in
``jsbsim_models/.cache/`` afterwards); run it twice to see both. Also printed, measured in the same run:
the bare JSBSim cost of the same number of FDM steps (``fdm.run()`` alone on the c172r, one core), so the ratio
says how much of the time is the autopilot, identification, trim and loading rather than JSBSim's own stepping.

    nice -n 10 python benchmarks/bench_fleet.py [--workers 2] [--aircraft a,b,...] [--conditions cruise|varied]
"""

from __future__ import annotations

import argparse
import tempfile
import time

TARGET_S = 300.0


def bare_us_per_step(aircraft: str = "c172r", steps: int = 20000) -> float:
    from autopilot.host.jsbsim_adapter import FDM, quiet_stdout

    with quiet_stdout():
        fdm = FDM(aircraft)
        fdm.trim(4000.0, 100.0)
    run = fdm.raw.run
    t0 = time.process_time()
    for _ in range(steps):
        run()
    return 1e6 * (time.process_time() - t0) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--aircraft", default=None, help="comma-separated subset (default: the whole fleet)")
    ap.add_argument("--conditions", default="cruise")
    args = ap.parse_args()
    from autopilot.campaign import fleet

    names = args.aircraft.split(",") if args.aircraft else None
    spec = fleet.make_spec(names, args.conditions)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        report, _ = fleet.run_fleet(spec, out, workers=args.workers, progress=False)
        wall = time.perf_counter() - t0
    steps = sum(int(r.get("steps") or 0) for e in report["aircraft"].values() for r in e["flights"])
    cpu = sum(float(r.get("cpu_s") or 0.0) for e in report["aircraft"].values() for r in e["flights"])
    bare = bare_us_per_step()
    bare_s = steps * bare * 1e-6
    print(f"fleet: {len(spec.aircraft)} aircraft, {spec.n_flights} flights ({args.conditions}), "
          f"{args.workers} workers")
    print(f"wall {wall:.1f} s (target <= {TARGET_S:g} s: {'met' if wall <= TARGET_S else 'NOT met'}), "
          f"{60.0 * spec.n_flights / wall:.1f} flights/min")
    print(f"worker CPU {cpu:.1f} s in all: {cpu / args.workers:.1f} s of wall on {args.workers} idle cores "
          f"(target <= {TARGET_S:g} s: {'met' if cpu / args.workers <= TARGET_S else 'NOT met'}; the wall above "
          "includes other work on a shared machine)")
    print(f"FDM steps flown {steps}; bare JSBSim for them {bare_s:.1f} s on one core ({bare:.2f} us/step, c172r); "
          f"fleet CPU-equivalent / bare = {wall * args.workers / bare_s:.1f}x" if bare_s > 0 else "no steps flown")
    print(f"{report['aircraft_flying']}/{report['aircraft_count']} aircraft within the targets; "
          f"tracebacks {report['tracebacks']}")


if __name__ == "__main__":
    main()
