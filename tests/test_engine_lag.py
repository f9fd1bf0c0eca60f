"""The margins' throttle input is the one the host writes (``FDM.throttle_paths``), and the engine lag it measures
where the throttle moves nothing with the engine held at trim is a thrust.

The p51d's throttle is its manifold-pressure governor's input (``/controls/engines/engine/throttle``); the margins
perturbed ``fcs/throttle-cmd-norm[0]``, which that governor overwrites: a 0.02 step moved 0.6 lbf of its 996, the
lag fitted to it (30 lbf per unit, its lag at the fit's 20-s end) slowed the aircraft (-1.86 x Newton's
cos(alpha)/m), and its loop at trim "grew" at 0.006 1/s, which its flight does not show: it was the one flying
fleet aircraft without margins."""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_engine_lag_is_a_thrust():
    """c172p at 4000 ft / 100 KCAS: the lag's thrust accelerates the aircraft as Newton says, within 15 % (measured
    1.07; c172r 1.04, c182 1.05, pa28 1.06, J3Cub 1.08, dr1 1.05, Camel 0.98, Boeing314 1.01, Short_S23 1.22, c310
    1.07, L17 1.04, c172x 1.03)."""
    from autopilot.host import wiring
    from autopilot.margins.loop import PLANT_STATES, linearize_plant
    from autopilot.margins.run import condition_plan

    host = wiring.prepare(condition_plan("c172p", 4000.0, 100.0))
    plant = linearize_plant(host)
    assert plant.engine is not None and plant.state_names[-1] == "thrust_lbf"
    newton = plant.A[PLANT_STATES.index("vt_fps"), -1] * host.fdm.get("inertia/mass-slugs") / math.cos(plant.s0[4])
    assert newton == pytest.approx(1.0, abs=0.15)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_p51d_throttle_loop_is_its_governor_input():
    """p51d at 5000 ft / 250 KCAS: its throttle input is not ``fcs/throttle-cmd-norm[0]``; through it the measured
    lag is a thrust (6098 lbf per unit, tau 0.21 s), the closed loop at trim is stable, and every loop meets 6 dB
    both ways and 45 deg, all loops 0.1 s (measured: throttle 79.8 deg at 0.85 rad/s, elevator 59.2 deg, all loops
    0.101 s)."""
    pytest.importorskip("control")
    from autopilot.margins.loop import PLANT_STATES
    from autopilot.margins.run import REQUIREMENTS, condition_plan, margins_at

    pt = margins_at(condition_plan("p51d", 5000.0, 250.0))
    assert pt.extra["fdm"].throttle_paths[0] != "fcs/throttle-cmd-norm[0]"
    plant = pt.loop.plant
    assert plant.engine is not None and plant.engine["thrust_lbf_per_norm"] > 1000.0  # was 30 (measured 6098)
    newton = plant.A[PLANT_STATES.index("vt_fps"), -1] * pt.extra["fdm"].get("inertia/mass-slugs") / math.cos(
        plant.s0[4])
    assert newton == pytest.approx(1.0, abs=0.25)  # measured 1.18 (Short_S23 1.22); was -1.86
    for a, lm in pt.margins.loops.items():
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= REQUIREMENTS["gain_margin_db"], (a, lm)
        assert lm.phase_margin_deg >= REQUIREMENTS["phase_margin_deg"], (a, lm)
    assert np.isfinite(pt.margins.loops["throttle"].phase_margin_deg)
    assert pt.margins.simultaneous.delay_margin_s >= REQUIREMENTS["delay_margin_s"]
