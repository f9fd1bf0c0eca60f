"""Start-up time of the CLI, end to end in fresh processes: ``autopilot --help`` and a 1-s flight.

Each command runs ``--repeats`` times as a new ``python -m autopilot ...`` process (wall time from spawn to exit,
the minimum is reported: the least disturbed run on a shared machine; also the child's CPU time, user + system,
which a loaded machine disturbs less). In the same run, and interleaved with them,
the baseline is a bare JSBSim process doing the same flight's FDM work: ``import jsbsim``, load the f16, set the
initial condition and run 120 steps (1 s at 120 Hz), no autopilot. Printed: seconds and the ratio to that baseline.

Targets (issue 14): ``autopilot --help`` fast (it imports no command), and the 1-s flight <= 0.8 s end to end.
The flight is a level 1-s f16 flight at 10000 ft, 400 KCAS (a flight file written to a temporary folder, no
commands: ``--duration 1`` on a file whose commands start later is refused), ``--no-plots --quiet``.

    python benchmarks/bench_startup.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import resource
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_FLY_S = 0.8

FLIGHT = """name = "startup-1s"
aircraft = "f16"
duration_s = 1
[initial]
altitude_ft = 10000
speed_kcas = 400
"""

BARE = """
import jsbsim
fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir(), None)
fdm.set_debug_level(0)
fdm.load_model("f16")
fdm["ic/h-sl-ft"] = 10000
fdm["ic/vc-kts"] = 400
fdm.run_ic()
for _ in range(120):
    fdm.run()
"""


def _wall(argv: list[str]) -> tuple[float, float]:
    """Wall time and CPU time (user + system of the child) of one run."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr.strip()[-400:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        flight = Path(tmp) / "startup-1s.toml"
        flight.write_text(FLIGHT)
        cases = {
            "bare JSBSim, 120 steps": [py, "-c", BARE],
            "python -c pass": [py, "-c", "pass"],
            "autopilot --help": [py, "-m", "autopilot", "--help"],
            "autopilot fly --help": [py, "-m", "autopilot", "fly", "--help"],
            "autopilot fly (1 s)": [py, "-m", "autopilot", "fly", str(flight), "--no-plots", "--quiet",
                                    "--out", str(Path(tmp) / "out")],
        }
        times: dict[str, list[tuple[float, float]]] = {k: [] for k in cases}
        _wall(cases["autopilot fly (1 s)"])  # warm the variant cache and the bytecode
        for _ in range(args.repeats):  # interleaved: a loaded machine slows every case alike
            for name, argv in cases.items():
                times[name].append(_wall(argv))
    base = min(w for w, _ in times["bare JSBSim, 120 steps"])
    base_cpu = min(c for _, c in times["bare JSBSim, 120 steps"])
    print("load average after the runs: " + " ".join(f"{v:.1f}" for v in os.getloadavg()))
    print(f"{'case':26s} {'min s':>7s} {'median s':>9s} {'x bare':>7s} {'min CPU s':>10s} {'x bare':>7s}")
    for name, ts in times.items():
        walls = sorted(w for w, _ in ts)
        cpu = min(c for _, c in ts)
        print(f"{name:26s} {walls[0]:7.3f} {walls[len(walls) // 2]:9.3f} {walls[0] / base:7.2f} {cpu:10.3f} "
              f"{cpu / base_cpu:7.2f}")
    fly = min(w for w, _ in times["autopilot fly (1 s)"])
    print(f"1-s flight end to end: {fly:.3f} s (target <= {TARGET_FLY_S} s): "
          f"{'met' if fly <= TARGET_FLY_S else 'NOT met'}")


if __name__ == "__main__":
    main()
