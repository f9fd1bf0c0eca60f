"""Speed of the theory engine (issue 2 targets): one compiled evaluation of the paper's full law and the analysis.

Run: ``.venv/bin/python benchmarks/bench_theory.py``. Prints each figure with its target and the ratio.
Targets: the full law (Eq. 21 inner loop + Eq. 29 outer loop) <= 3 us per evaluation on floats (it runs every
1/120 s beside a JSBSim step of 5-10 us); the symbolic analysis and law derivation of the paper's aircraft < 2 s.
"""

from __future__ import annotations

import time
import timeit

from autopilot.models import ideal_aircraft as ia


def main() -> None:
    t0 = time.perf_counter()
    inner = ia.inner_loop_system().decoupling()
    outer = ia.outer_loop_system(extended=True).decoupling()
    inner_law = inner.control_law()
    outer_law = outer.control_law(poles=[[-1.0, -1.5, -2.0], [-1.0, -1.5, -2.0]])
    t_analysis = time.perf_counter() - t0
    params = dict(Z_alpha=1.15, Z_de=0.06, Mbar_q=-1.3, Mbar_qw=5.0, Mbar_phi=0.1, Mbar_de=-16.5, Lbar_p=-3.3,
                  Lbar_phi=0.02, Lbar_da=-30.0, g_over_V=0.05)
    t0 = time.perf_counter()
    fin = inner_law.bind(params)
    fout = outer_law.bind({"g_over_V": 0.05})
    t_compile = time.perf_counter() - t0
    rin, rout = fin.raw, fout.raw

    def full_law() -> tuple:
        w2, w3 = rout(0.3, 0.01, 0.02, 0.001, 0.01, 0.2, 0.05, 0.4)
        return rin(0.02, 0.03, 0.01, 0.3, 0.01, 0.001, w2)

    n = 200_000
    per_call_us = min(timeit.repeat(full_law, number=n, repeat=5)) / n * 1e6
    print(f"symbolic analysis + laws of the paper's aircraft: {t_analysis:.3f} s (target < 2 s, "
          f"ratio {t_analysis / 2.0:.2f})")
    print(f"compiling both laws (lambdify, cse): {t_compile:.3f} s")
    print(f"one evaluation of the full law (Eq. 29 then Eq. 21): {per_call_us:.2f} us (target <= 3 us, "
          f"ratio {per_call_us / 3.0:.2f})")


if __name__ == "__main__":
    main()
