"""``autopilot margins``: seconds for one condition and for a 5 x 5 grid, per configured aircraft; and the
fleet's flight checks (prediction against flight; the test suite flies the f16's only).

Targets (issue 13): margins at one condition <= 2 s, a 5 x 5 envelope grid <= 30 s. One condition is what the
CLI does per point with the aircraft loaded: prepare as ``autopilot fly`` (trim, derivatives: stored at the
reference condition, identified by FGLinearization elsewhere, as ``autopilot fly`` does), linearize the loop,
all margins. For scale, the bare JSBSim trim of the same condition is timed in the same run (``trim ratio``).
The grid is ``--grid 5`` of the CLI (0.5-1.5 x the reference altitude, 0.8-1.2 x the reference speed), its law's
derivatives identified by central differences at every point (:func:`autopilot.margins.run.margins_grid`); its CPU
time (this process) is printed beside the wall time, which a shared machine's load inflates.

Run: ``.venv/bin/python benchmarks/bench_margins.py [--aircraft f16,c172p,737,T38] [--no-grid] [--no-checks]``.
"""

from __future__ import annotations

import argparse
import time

TARGET_POINT_S = 2.0
TARGET_GRID_S = 30.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", default="f16,c172p,737,T38")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-grid", action="store_true")
    ap.add_argument("--no-checks", action="store_true")
    args = ap.parse_args()

    from autopilot.cli.margins import _span
    from autopilot.host.jsbsim_adapter import FDM, resolve_config
    from autopilot.margins import analysis
    from autopilot.margins import run as mrun
    from autopilot.margins.verify import checks

    analysis._control()  # the import of python-control (~1 s) is paid once per process, not per condition
    names = args.aircraft.split(",")
    print(f"{'aircraft':8} {'law':6} {'s/condition':>11} {'ratio to 2 s':>12} {'trim s':>7} {'trim ratio':>10} "
          f"{'5x5 grid s':>10} {'ratio to 30 s':>13} {'grid CPU s':>10} {'trimmed':>7}")
    fleet_checks = {}
    for name in names:
        plan = mrun.condition_plan(name)
        fdm = FDM(name, dt_s=plan.dt_s)
        mrun.margins_at(plan, fdm=fdm)  # warm (variant cache, lazy imports)
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            pt = mrun.margins_at(plan, fdm=fdm)
        per = (time.perf_counter() - t0) / args.repeat
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            fdm.trim(plan.altitude_ft, plan.speed_kcas)
        trim = (time.perf_counter() - t0) / args.repeat
        grid_s, grid_cpu_s, trimmed = float("nan"), float("nan"), ""
        if not args.no_grid:
            ref = resolve_config(name).reference
            hs = [round(ref["altitude_ft"] * f, -2) for f in _span(0.5, 1.5, 5)]
            vs = [round(ref["speed_kcas"] * f, 0) for f in _span(0.8, 1.2, 5)]
            t0, c0 = time.perf_counter(), time.process_time()
            pts, failed = mrun.margins_grid(name, hs, vs)
            grid_s, grid_cpu_s = time.perf_counter() - t0, time.process_time() - c0
            trimmed = f"{len(pts)}/25"
        print(f"{name:8} {pt.law:6} {per:11.3f} {per / TARGET_POINT_S:12.2f} {trim:7.3f} {per / trim:10.1f} "
              f"{grid_s:10.2f} {grid_s / TARGET_GRID_S:13.2f} {grid_cpu_s:10.2f} {trimmed:>7}")
        if not args.no_checks:
            fleet_checks[name] = checks(plan, pt.loop, pt.margins, fdm=pt.extra.get("fdm"))
    for name, cs in fleet_checks.items():
        n_ok = sum(c.agrees for c in cs)
        print(f"\nflight checks {name}: {n_ok}/{len(cs)} agree with the prediction")
        for c in cs:
            what = (f"delay {c.value:.4f} s ({c.relative_to_margin:.2f} x DM)" if c.kind == "delay" else
                    f"{c.actuator} gain x{c.value:.3g} ({c.relative_to_margin:.2f} x GM dB)")
            print(f"  {what:40s} predicted {'holds' if c.predicted_holds else 'departs':7s} "
                  f"(growth {c.predicted_growth_1_s:+.3f} 1/s) flown {'holds' if c.flown_holds else 'departs':7s} "
                  f"late/nominal rates {c.late_peak_rad_s:.2g} rad/s  {c.stop_reason}")


if __name__ == "__main__":
    main()
