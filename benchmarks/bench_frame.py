"""Where a frame of the flight loop goes: CPU us per frame per component, against a bare ``fdm.run()``, same process.

For each aircraft (trimmed at its reference condition, the law ``autopilot fly`` picks) the loop is rebuilt piece by
piece, each stage adding one component to the one before, ``--steps`` frames per stage, stages interleaved
``--repeats`` times (minimum kept, so that a loaded machine biases every stage alike):

=========  ===================================================================================================
stage      adds
=========  ===================================================================================================
bare       ``fdm.run()`` alone
frame-io   the frame stepper both hosts use (:func:`autopilot.host.frame.frame_stepper`) around a law that
           returns its trim outputs without computing: the snapshot's 12 property reads (the ground track
           unwrapped), the surface and throttle writes, the Euler step, the calls
law-py     ``law.step`` evaluated (the generated fused step, Python) instead
law-c      the same step compiled to C (:mod:`autopilot.theory.compiled`) instead
frame-c    the C step in the C frame (:mod:`autopilot.host.cframe`): frame I/O + law (component: against bare)
fly-1Hz..  :func:`autopilot.host.flight.fly` itself with ``[output] log_rate_hz = 1`` (adds the loss-of-control
           monitor, the stop checks, the command lists, multi-engine throttles; a log row once a second); C step
fly-py     :func:`autopilot.host.flight.fly` logging every frame, in-memory log (adds the log rows); Python step
           (``AUTOPILOT_COMPILED=0``)
fly-c      the same with the C step (the default)
=========  ===================================================================================================

The difference between consecutive stages is that component's cost per frame (law-c and fly-c: against frame-io
and fly-1Hz). The stages fly the same closed loop (a level flight at the trim), so the FDM does the same work in
each. Ratios printed: the loop (frame I/O + law + ``fdm.run()``: the law stage over bare; issue 11's target
<= 1.5) and ``fly`` over bare, each with the Python and the C step. Also printed: ``cProfile`` of one ``fly``
(``--profile``).

    python benchmarks/bench_frame.py [--aircraft f16 c172p 737] [--steps 6000] [--repeats 5] [--profile]
                                     [--schedule]

``--schedule``: each aircraft flies the altitude-scheduled direct law (``DirectHostConfig(schedule=...)``) on
derivatives identified at its reference altitude and 2500 / 5000 ft above it at the reference KCAS (the 737's gain
scheduling; its per-step interpolation is part of the law stages).
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import math
import os
import time

from autopilot.host import cframe, flight, law_backend, wiring
from autopilot.host.frame import SIGNAL_PATHS, SNAPSHOT_SIGNALS, frame_stepper, unwrap_start
from autopilot.host.jsbsim_adapter import FDM
from autopilot.host.variants import load_config
from autopilot.theory import compiled
from autopilot.scenarios.flight_file import parse_flight

AXES = ("elevator", "aileron", "rudder")
STAGES = ("bare", "frame-io", "law-py", "law-c", "frame-c", "fly-1Hz-log", "fly-py", "fly-c")
_PREV = {"frame-io": "bare", "law-py": "frame-io", "law-c": "frame-io", "frame-c": "bare", "fly-1Hz-log": "frame-c",
         "fly-py": "fly-1Hz-log", "fly-c": "fly-1Hz-log"}


def _stage(host, stage: str, steps: int) -> float:
    """CPU s per frame of ``steps`` frames of the loop cut at ``stage`` (GC off, as in the loop)."""
    fdm, law = host.fdm, host.law
    run = fdm.raw.run
    if stage.startswith("fly"):
        old = os.environ.get(law_backend.ENV)
        os.environ[law_backend.ENV] = "0" if stage == "fly-py" else "1"
        try:
            res = flight.fly(host)
        finally:
            if old is None:
                os.environ.pop(law_backend.ENV)
            else:
                os.environ[law_backend.ENV] = old
        if res.summary["law_backend"] != ("python" if stage == "fly-py" else "c"):
            raise SystemExit(f"{stage}: flew {res.summary['law_backend']} ({res.summary.get('law_backend_note')})")
        return res.summary["cpu_us_per_step"] * 1e-6
    x = tuple(law.initial_state())
    g0, p0 = host.plan.gamma_deg * math.pi / 180, host.plan.heading_deg * math.pi / 180
    step = law.step
    if stage in ("law-c", "frame-c"):
        step, _ = compiled.compiled_step(law.step, (len(SNAPSHOT_SIGNALS), len(x), None, None))
    if stage == "frame-io":  # the law's outputs at the trim, every frame, without evaluating it
        const = step(tuple(fdm.get(SIGNAL_PATHS[n]) for n in SNAPSHOT_SIGNALS), x, g0, p0)
        step = lambda s, x, g, p: const  # noqa: E731
    surf = fdm.config.surfaces
    advance = None
    if stage != "bare":
        psi_raw = fdm.get(SIGNAL_PATHS["psi_rad"])
        make = cframe.frame_stepper_c if stage == "frame-c" else frame_stepper
        advance, *_ = make(
            [fdm.node(SIGNAL_PATHS[n]).get_double_value for n in SNAPSHOT_SIGNALS], step,
            [fdm.node(surf[a].command).set_double_value for a in AXES],
            [fdm.node(p).set_double_value for p in fdm.throttle_paths], [1.0 / host.surface_gains[a] for a in AXES],
            n_states=len(x), dt_s=fdm.dt_s, psi_rad=unwrap_start(p0, psi_raw), psi_raw_prev_rad=psi_raw)
    gc.disable()
    t0 = time.process_time()
    if advance is None:
        for _ in range(steps):
            run()
    else:
        for _ in range(steps):
            _snap, _out, x, _ce, _ca, _cr = advance(x, g0, p0)
            run()
    cpu = time.process_time() - t0
    gc.enable()
    return cpu / steps


def reference_plan(aircraft: str, steps: int, dt: float = 1.0 / 120.0):
    """A level flight of ``steps`` frames at ``aircraft``'s reference condition (also ``bench_log.py``'s)."""
    ref = load_config(aircraft).reference
    return parse_flight({"aircraft": aircraft, "duration_s": steps * dt, "dt_s": dt,
                         "initial": {"altitude_ft": ref["altitude_ft"], "speed_kcas": ref["speed_kcas"]}},
                        name=f"bench-{aircraft}")


def schedule_config(aircraft: str, plan):
    """The direct law scheduled on derivatives identified at the plan's altitude, +2500 and +5000 ft (its KCAS)."""
    from autopilot.identification.identify import identify
    from autopilot.laws.direct.six_dof import DirectHostConfig

    pts = tuple((h, identify(aircraft, h, plan.speed_kcas).derivatives)
                for h in (plan.altitude_ft, plan.altitude_ft + 2500.0, plan.altitude_ft + 5000.0))
    return DirectHostConfig(schedule=pts)


def measure(aircraft: str, steps: int, repeats: int, profile: bool = False, schedule: bool = False) -> dict[str, float]:
    dt = 1.0 / 120.0
    plan = reference_plan(aircraft, steps, dt)
    fdm = FDM(aircraft, dt_s=dt)
    plan_1hz = dataclasses.replace(plan, log_rate_hz=1.0)
    kw = {"inner_loop": "direct", "direct_config": schedule_config(aircraft, plan)} if schedule else {}
    best = {s: math.inf for s in STAGES}
    for _ in range(repeats):
        for s in STAGES:
            # trimmed again: every stage starts from the same state
            host = wiring.prepare(plan_1hz if s == "fly-1Hz-log" else plan, fdm=fdm, **kw)
            best[s] = min(best[s], _stage(host, s, steps))
    if profile:
        import cProfile
        import pstats

        host = wiring.prepare(plan, fdm=fdm, **kw)
        prof = cProfile.Profile()
        prof.runcall(flight.fly, host)
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--aircraft", nargs="+", default=["f16", "c172p", "737"])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--profile", action="store_true", help="also print cProfile of one fly() per aircraft")
    ap.add_argument("--schedule", action="store_true", help="fly the altitude-scheduled direct law (see above)")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} {os.getloadavg()[1]:.1f} {os.getloadavg()[2]:.1f}; "
          f"CPU us per frame at 120 Hz, min of {args.repeats}; component = stage minus the stage before")
    print(f"{'aircraft':9s} {'bare':>6s} " + " ".join(f"{s[:7]:>7s}" for s in STAGES[1:])
          + "   loop py / c / c-frame   fly py / c (x bare)")
    for a in args.aircraft:
        b = measure(a, args.steps, args.repeats, args.profile, args.schedule)
        comp = [1e6 * (b[s] - b[_PREV[s]]) for s in STAGES[1:]]
        print(f"{a:9s} {1e6 * b['bare']:6.2f} " + " ".join(f"{c:+7.2f}" for c in comp)
              + f"   {b['law-py'] / b['bare']:5.2f} {b['law-c'] / b['bare']:5.2f} {b['frame-c'] / b['bare']:5.2f}"
              + f"   {b['fly-py'] / b['bare']:5.2f} {b['fly-c'] / b['bare']:5.2f}", flush=True)


if __name__ == "__main__":
    main()
