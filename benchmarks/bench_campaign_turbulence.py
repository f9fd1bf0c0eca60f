"""Turbulent campaign throughput (issue 12): 60-s flights in moderate turbulence, 1 and 2 local workers, Dask.

Targets: 1000 turbulent 60-s flights in <= 2 min on 2 cores; 2 local workers >= 1.8x one worker; a Dask
LocalCluster (2 workers) within 15 % of the local backend. The campaign is ``--flights`` flights of the c172p and
f16 turn90 files stretched to 60 s, moderate turbulence from the host's seeded Dryden gusts (no twins), 10 %
derivative errors, sensor noise and delay, wind, each backend from a fresh run folder (the wall time includes
starting the workers and loading their FDMs). Also printed: bare JSBSim (``fdm.run()`` only) for the same number of
frames in this process, so the figures can be read against the machine's load. Run:
``nice -n 10 .venv/bin/python benchmarks/bench_campaign_turbulence.py [--flights 40] [--no-dask] [--cpu N]``
(``--cpu N``: only the CPU time per flight in one process and the idle-machine estimate from it).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import tomli_w

from autopilot.campaign.runner import run_campaign
from autopilot.campaign.spec import load_campaign

ROOT = Path(__file__).resolve().parents[1]


def bare_jsbsim_s(frames: int) -> float:
    """Wall time of ``frames`` bare ``fdm.run()`` calls on the trimmed c172p (the machine's yardstick)."""
    from autopilot.host.jsbsim_adapter import FDM, quiet_stdout

    with quiet_stdout():
        f = FDM("c172p")
        f.trim(4000, 100, 0, 0)
    run = f.raw.run
    t0 = time.perf_counter()
    for _ in range(frames):
        run()
    return time.perf_counter() - t0


def cpu_per_flight(spec, n: int) -> None:
    """CPU seconds per campaign flight in one process (the worker's own cost, whatever the machine's load): the
    campaign's jobs flown as a worker flies them (:func:`autopilot.campaign.backends._fly_one`), one warm-up flight per aircraft
    (FDM load, imports, compiled-law cache) left out. The idle-machine figure for 1000 flights on 2 cores is
    ``1000 * cpu / 2`` (two workers that share nothing but the machine)."""
    from autopilot.campaign.backends import _fly_one as fly_job  # what a worker runs per flight (GC settled)
    from autopilot.campaign.perturbations import draw

    by_flight: dict[int, list[int]] = {}
    for i in range(spec.n_flights):
        by_flight.setdefault(draw(spec, spec.job(i)[0]).flight_index, []).append(i)
    total_cpu = total_n = 0
    for fi, jobs in sorted(by_flight.items()):
        fly_job(spec, jobs[0])
        t0 = time.process_time()
        rows = [fly_job(spec, j) for j in jobs[1:1 + n]]
        cpu = (time.process_time() - t0) / len(rows)
        total_cpu += cpu * len(rows)
        total_n += len(rows)
        done = sum(r["status"] == "completed" for r in rows)
        print(f"{rows[0].get('aircraft', fi)}: {cpu:.3f} s CPU per 60-s flight ({len(rows)} flights, {done} completed)")
    cpu = total_cpu / total_n
    print(f"mean {cpu:.3f} s CPU per flight; idle 2-core estimate for 1000 flights: {1000 * cpu / 2 / 60:.2f} min "
          f"(target 2 min); load average {os.getloadavg()[0]:.1f}")


def main() -> None:
    from autopilot.scenarios.flight_file import load_flight

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=40, help="flights per backend (half c172p, half f16)")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--cpu", type=int, default=0, metavar="N",
                    help="only the CPU time per flight: N flights of each aircraft in this process (after one warm-up "
                         "flight each), and the idle-machine estimate for 1000 flights on 2 cores")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_turb_"))
    print("run folders:", tmp)
    files = []
    for src in ("runs/compare/c172p_turn90.toml", "runs/turn90.toml"):
        plan = replace(load_flight(ROOT / src), duration_s=60.0)
        p = tmp / Path(src).name
        p.write_text(plan.dumps())
        files.append(str(p))
    spec_path = tmp / "bench.toml"
    spec_path.write_text(tomli_w.dumps({
        "name": "bench_turbulence", "flights": files, "n_per_flight": max(1, args.flights // 2, args.cpu + 1), "seed": 1,
        "perturbations": {"derivative_error": 0.1, "turbulence": "moderate", "turbulence_source": "host",
                          "wind_kt": 10, "sensor_delay_s": 0.01,
                          "sensor_noise": {"angles_deg": 0.05, "rates_deg_s": 0.1, "vt_fps": 0.3, "h_ft": 1.0}}}))
    spec = load_campaign(spec_path)
    frames = spec.n_flights * 7200
    if args.cpu:
        cpu_per_flight(spec, args.cpu)
        return
    bare = bare_jsbsim_s(min(frames, 200_000)) * frames / min(frames, 200_000)
    print(f"{spec.n_flights} turbulent 60-s flights (c172p + f16 turn90), {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f}; bare JSBSim for their {frames} frames in one process: {bare:.1f} s")
    print(f"{'backend':8} {'workers':>7} {'wall_s':>8} {'flights/min':>12} {'speed-up':>9} "
          f"{'1000 flights min':>17} {'wall / bare':>12} {'cpu_s':>7} {'cpu_s/flight':>13}")
    base = None
    rates, cpus = {}, {}
    for backend, workers in [("local", 1), ("local", 2)] + ([] if args.no_dask else [("dask", 2)]):
        t0 = time.perf_counter()
        c0 = _cpu_s()
        res = run_campaign(spec, tmp / f"{backend}{workers}", workers=workers, backend=backend, progress=False)
        wall = time.perf_counter() - t0
        cpu = _cpu_s() - c0
        rate = 60.0 * spec.n_flights / wall
        base = base or rate
        rates[(backend, workers)] = rate
        cpus[(backend, workers)] = cpu
        assert res.report["completed"] == spec.n_flights, res.report
        print(f"{backend:8} {workers:7d} {wall:8.1f} {rate:12.1f} {rate / base:9.2f} {1000 / rate:17.2f} "
              f"{wall * workers / bare:12.2f} {cpu:7.1f} {cpu / spec.n_flights:13.3f}")
    print(f"targets: 1000 flights <= 2 min on 2 workers: {1000 / rates[('local', 2)]:.2f} min; 2 workers / 1: "
          f"{rates[('local', 2)] / rates[('local', 1)]:.2f} (>= 1.8)"
          + ("" if args.no_dask else f"; dask / local: {rates[('dask', 2)] / rates[('local', 2)]:.2f} (>= 0.85)"))
    c2 = cpus[("local", 2)] / spec.n_flights
    print(f"load-free (CPU seconds of this process and its workers): {c2:.3f} s per flight with 2 local workers, "
          f"1000 flights on 2 idle cores {1000 * c2 / 2 / 60:.2f} min"
          + ("" if args.no_dask else f"; local CPU / dask CPU {cpus[('local', 2)] / cpus[('dask', 2)]:.2f}"))


def _cpu_s() -> float:
    """CPU seconds of this process and of its children that have ended (the workers, once joined)."""
    import resource

    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


if __name__ == "__main__":
    main()
