"""The margins' engine model (:func:`autopilot.margins.loop.engine_lag`, carried as a plant state where the throttle
moves nothing with the engine held at trim) is used only where the measured thrust acts as a thrust: its regressed
effect on the airspeed within :data:`~autopilot.margins.loop.ENGINE_NEWTON_BAND` of Newton's ``cos(alpha) / m``.
The p51d's was -1.86 x (30 lbf per unit throttle within the step), and its loop at trim "grew" at 0.006 1/s in the
throttle loop's mode, which its flight does not show."""

from __future__ import annotations

import math

import pytest


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("aircraft, altitude_ft, speed_kcas", [("c172p", 4000.0, 100.0), ("p51d", 5000.0, 250.0)])
def test_the_engine_lag_is_a_thrust_or_refused(aircraft, altitude_ft, speed_kcas):
    from autopilot.errors import UserInputError
    from autopilot.host import wiring
    from autopilot.margins.loop import ENGINE_NEWTON_BAND, PLANT_STATES, linearize_plant
    from autopilot.margins.run import condition_plan

    host = wiring.prepare(condition_plan(aircraft, altitude_ft, speed_kcas))
    if aircraft == "p51d":
        with pytest.raises(UserInputError, match="does not act as a thrust on the airspeed"):
            linearize_plant(host)
        return
    plant = linearize_plant(host)
    assert plant.engine is not None and plant.state_names[-1] == "thrust_lbf"
    b_vt = plant.A[PLANT_STATES.index("vt_fps"), -1]
    alpha = plant.s0[4]
    newton = b_vt * host.fdm.get("inertia/mass-slugs") / math.cos(alpha)
    assert ENGINE_NEWTON_BAND[0] <= newton <= ENGINE_NEWTON_BAND[1]
    assert newton == pytest.approx(1.0, abs=0.15)  # measured 1.07: the thrust line's Newton within 15 %
