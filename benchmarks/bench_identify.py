"""Seconds per grid point of ``identify`` (trim + linearization + mapping), per aircraft and method.

Target (issue 3): <= 50 ms per point. Prints the mean over a small grid and the ratio to the target
(< 1 meets it). Run: ``.venv/bin/python benchmarks/bench_identify.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import time

from autopilot.host.jsbsim_adapter import FDM
from autopilot.identification import identify

TARGET_S = 0.050
GRIDS = {
    "f16": ([5000.0, 15000.0], [300.0, 400.0, 500.0]),
    "c172p": ([2000.0, 4000.0], [80.0, 100.0]),
    "737": ([10000.0, 20000.0], [260.0, 300.0]),
    "T38": ([5000.0, 15000.0], [300.0, 350.0]),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--methods", default="central,fglinearization")
    args = ap.parse_args()
    print(f"{'aircraft':8} {'method':16} {'points':>6} {'s/point':>9} {'ratio to 50 ms':>15}")
    for name, (alts, speeds) in GRIDS.items():
        fdm = FDM(name)
        for method in args.methods.split(","):
            n = 0
            t0 = time.perf_counter()
            for _ in range(args.repeat):
                for h in alts:
                    for v in speeds:
                        identify(fdm, h, v, method=method)
                        n += 1
            per = (time.perf_counter() - t0) / n
            print(f"{name:8} {method:16} {n:6d} {per:9.4f} {per / TARGET_S:15.2f}")


if __name__ == "__main__":
    main()
