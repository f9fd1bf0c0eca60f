"""Per-frame cost of the plugin's hook (``ap.run()`` on a user's FGFDMExec) against the flight-file loop
(:func:`autopilot.host.flight.fly`) flying the same law, and bare ``fdm.run()``, in the same process.

The flight: c172p at 4000 ft / 100 KCAS, 5 s straight then a 90-deg right turn at 5.945 deg/s, 40 s (the
flight file ``runs/c172p-turn90.toml``); the plugin flies it on an FGFDMExec the script loads and trims by hand,
commanded through ``ap.command`` at the same moment. Target (issue 15): plugin within 10 % of the flight-file loop.
CPU time (``time.process_time``) over the flown frames, best of ``--repeat`` interleaved runs.

    python benchmarks/bench_plugin.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import gc
import time

import autopilot
from autopilot.host import flight, wiring
from autopilot.host.jsbsim_adapter import FDM
from autopilot.scenarios.flight_file import RUNS_DIR, load_flight

HZ = 120


def user_fdm():
    fdm = FDM("c172p").raw  # the plain FGFDMExec, as a user would have it
    fdm["ic/h-sl-ft"] = 4000.0
    fdm["ic/vc-kts"] = 100.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    return fdm


def bare_us(n: int = 4800) -> float:
    fdm = user_fdm()
    run = fdm.run
    c0 = time.process_time()
    for _ in range(n):
        run()
    return 1e6 * (time.process_time() - c0) / n


def standby_us(n: int = 4800) -> float:
    """``ap.run()`` attached but not engaged (the property poll only)."""
    fdm = user_fdm()
    ap = autopilot.attach(fdm)
    run = ap.run
    c0 = time.process_time()
    for _ in range(n):
        run()
    return 1e6 * (time.process_time() - c0) / n


def flight_file_us(plan) -> tuple[float, dict]:
    host = wiring.prepare(plan)
    result = flight.fly(host)
    return result.summary["cpu_us_per_step"], result.summary


def plugin_us(plan) -> tuple[float, dict]:
    fdm = user_fdm()
    ap = autopilot.attach(fdm)
    w0, c0 = time.perf_counter(), time.process_time()
    assert ap.engage(), ap.status_reason
    engage_s = (time.perf_counter() - w0, time.process_time() - c0)
    run = ap.run
    n_straight = int(round(5.0 * HZ))
    n_turn = int(round((plan.duration_s - 5.0) * HZ))
    gc_on = gc.isenabled()
    gc.disable()  # as flight.fly does for its loop
    c0 = time.process_time()
    for _ in range(n_straight):
        run()
    ap.command(psi_deg=90.0, rate_deg_s=5.945)
    for _ in range(n_turn):
        run()
    cpu = time.process_time() - c0
    if gc_on:
        gc.enable()
    return 1e6 * cpu / (n_straight + n_turn), dict(ap.summary(), engage_s=engage_s)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    plan = load_flight(RUNS_DIR / "c172p-turn90.toml")
    bare = min(bare_us() for _ in range(a.repeat))
    standby = min(standby_us() for _ in range(a.repeat))
    ff, pl = [], []
    for _ in range(a.repeat):  # interleaved, so a busy machine's load falls on both alike
        ff.append(flight_file_us(plan))
        pl.append(plugin_us(plan))
    ff_us, ff_s = min(ff, key=lambda r: r[0])
    pl_us, pl_s = min(pl, key=lambda r: r[0])
    print("load average after the runs: " + " ".join(f"{v:.1f}" for v in os.getloadavg()))
    print(f"c172p turn90, {plan.duration_s:g} s at {HZ} Hz, best of {a.repeat} (CPU us per frame)")
    print(f"  bare fdm.run()           {bare:7.2f} us")
    print(f"  ap.run() not engaged     {standby:7.2f} us  ({standby / bare:.2f}x bare)")
    print(f"  flight-file loop         {ff_us:7.2f} us  ({ff_us / bare:.2f}x bare)  gamma/bank "
          f"{ff_s['gamma_per_bank']:.2e}")
    print(f"  plugin hook ap.run()     {pl_us:7.2f} us  ({pl_us / bare:.2f}x bare)  gamma/bank "
          f"{pl_s['gamma_per_bank']:.2e}")
    ratio = pl_us / ff_us
    eng = sorted(r[1]["engage_s"] for r in pl)
    print(f"  engagement ap.engage()   wall {eng[0][0]:.3f}-{eng[-1][0]:.3f} s, CPU {eng[0][1]:.3f}-{eng[-1][1]:.3f} s "
          f"(the first: loading the copy too)")
    print(f"  plugin / flight-file     {ratio:7.3f}   (target <= 1.10: {'met' if ratio <= 1.10 else 'NOT met'})")


if __name__ == "__main__":
    main()
