"""Random host-law inputs shared by the law tests: snapshots, controller states and commands from near trim to far
beyond the throws (``k`` spans five decades), as the host passes them (plain floats)."""

from __future__ import annotations

import math

import numpy as np


def host_inputs(law, n: int, seed: int, direct_layout: bool = False):
    """Yield ``(snapshot, state, gamma_cmd_rad, psi_cmd_rad)`` for ``law`` (its ``initial_state()`` perturbed).

    ``direct_layout``: the direct law's state order, whose psi reference sits near the measured track and whose
    throttle integrator and airspeed filter span the throttle stops and the speed protection's band."""
    rng = np.random.default_rng(seed)
    x0 = law.initial_state()
    for _ in range(n):
        k = 10.0 ** rng.uniform(-5.0, 0.0)
        s = (k * rng.normal(0.0, 0.5), k * rng.normal(0.0, 0.3), k * rng.normal(0.0, 0.1), k * rng.normal(0.0, 0.1),
             0.05 + k * rng.normal(0.0, 0.05), k * rng.normal(0.0, 0.1), k * rng.normal(0.0, 0.02),
             k * rng.normal(0.0, 0.05), k * rng.normal(0.0, 0.1), rng.uniform(-7.0, 7.0),
             400.0 + rng.normal(0.0, 20.0), 10000.0)
        x = tuple(v + k * rng.normal(0.0, 0.05) for v in x0)
        if direct_layout:
            x = x[:4] + (s[9] + k * rng.normal(0.0, 0.05),) + x[5:9] + (rng.uniform(-0.2, 1.3),
                                                                         400.0 + rng.normal(0.0, 20.0)) + x[11:]
        gc, pc = k * rng.normal(0.0, 0.1), s[9] + k * rng.normal(0.0, 0.1) + 2.0 * math.pi * rng.integers(-1, 2)
        yield tuple(map(float, s)), tuple(map(float, x)), float(gc), float(pc)
