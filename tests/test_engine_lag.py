"""The margins' engine model where the throttle moves nothing with the engine held at trim
(:func:`autopilot.margins.loop.linearize_plant`): a measured lag carried as a thrust state where the throttle has
authority and the measured thrust acts as a thrust (its regressed effect on the airspeed within
:data:`~autopilot.margins.loop.ENGINE_NEWTON_BAND` of Newton's ``cos(alpha) / m``); the throttle loop open where a
step moves less than :data:`~autopilot.margins.loop.ENGINE_AUTHORITY_FRACTION` of the thrust. The p51d at its cruise
has its manifold pressure at its limit: the former lag model (30 lbf per unit, -1.86 x Newton) made its loop at trim
"grow" at 0.006 1/s, which its flight does not show, and it was the one flying fleet aircraft without margins."""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_engine_lag_is_a_thrust():
    """c172p at 4000 ft / 100 KCAS: the lag's thrust accelerates the aircraft as Newton says, within 15 % (1.07)."""
    from autopilot.host import wiring
    from autopilot.margins.loop import ENGINE_NEWTON_BAND, PLANT_STATES, linearize_plant
    from autopilot.margins.run import condition_plan

    host = wiring.prepare(condition_plan("c172p", 4000.0, 100.0))
    plant = linearize_plant(host)
    assert plant.engine is not None and plant.state_names[-1] == "thrust_lbf"
    newton = plant.A[PLANT_STATES.index("vt_fps"), -1] * host.fdm.get("inertia/mass-slugs") / math.cos(plant.s0[4])
    assert ENGINE_NEWTON_BAND[0] <= newton <= ENGINE_NEWTON_BAND[1]
    assert newton == pytest.approx(1.0, abs=0.15)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_throttle_without_authority_leaves_the_throttle_loop_open():
    """p51d at 5000 ft / 250 KCAS: no thrust state, the throttle column zero, the loop at trim stable, and every
    other loop's margins there (measured: elevator 59.1 deg, all loops 0.101 s)."""
    pytest.importorskip("control")
    from autopilot.margins.run import condition_plan, margins_at

    pt = margins_at(condition_plan("p51d", 5000.0, 250.0))
    plant = pt.loop.plant
    assert plant.engine is not None and plant.engine["throttle_authority"] is False
    assert "thrust_lbf" not in plant.state_names and np.max(np.abs(plant.B[:, 3])) < 1e-9
    for a in ("elevator", "aileron", "rudder"):
        lm = pt.margins.loops[a]
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= 6.0 and lm.phase_margin_deg >= 45.0, (a, lm)
    assert pt.margins.simultaneous.delay_margin_s >= 0.1
