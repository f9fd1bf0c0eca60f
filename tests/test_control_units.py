"""One unit for the control derivatives and the host's command conversion (``autopilot.conventions``): the law's
model of a surface must be what JSBSim does with the law's output after the host converts it to ``fcs/*-cmd-norm``.

The T38's aerodynamics reads normalized positions only and its aileron moves 0.862 normalized position per unit
command at 10000 ft / 350 KCAS (0.739 up, 0.986 down). Derivatives per *command* (the surface gains taken as 1,
``control_unit = "cmd-norm"``, before the fix) with the host dividing the law's output by the measured 0.862
made the aileron act 1.16 times what the law believed (L_da 7.12 against 8.25 1/s^2 per law unit, the margins
engineer's 16 %): these tests measure that ratio on JSBSim and fail beyond 1 %."""

from __future__ import annotations

import pytest

from autopilot.errors import UserInputError
from autopilot.host import flight, wiring
from autopilot.scenarios.flight_file import parse_flight

T38 = {"aircraft": "T38", "duration_s": 4.0, "initial": {"altitude_ft": 10000.0, "speed_kcas": 350.0}}
RATIO_TOL = 0.01  # the law's control derivative against JSBSim's response, relative (the fix gives 1.0000)


def _measured_per_law_unit(host, axis: str, path: str, du: float = 0.01) -> float:
    """JSBSim's body-axis angular acceleration per unit of the law's ``axis`` output, through the host's conversion
    (command = output / surface gain), central difference at trim with integration suspended and the trim flag set
    (the FCS passes the command through, no state moves)."""
    fdm = host.fdm
    raw = fdm.raw
    s = fdm.config.surfaces[axis]
    c0 = fdm.get(s.command)
    out = []
    raw.set_trim_status(True)
    raw.suspend_integration()
    try:
        for d in (du, -du):
            fdm.set(s.command, c0 + d / host.surface_gains[axis])
            raw.run()
            out.append(fdm.get(path))
    finally:
        fdm.set(s.command, c0)
        raw.run()
        raw.set_trim_status(False)
        fdm.set_dt(fdm.dt_s)
    return (out[0] - out[1]) / (2 * du)


@pytest.mark.jsbsim
@pytest.mark.parametrize("derivatives", ["auto", "identify"])  # the stored jsbsim_models/T38 file; identify() now
def test_t38_law_model_of_the_surfaces_matches_jsbsim(derivatives):
    host = wiring.prepare(parse_flight({**T38, "derivatives": derivatives}, name="t38-units"), inner_loop="auto")
    d = host.derivatives
    assert d.meta["control_unit"] == "norm-position"
    assert host.surface_gains["aileron"] == pytest.approx(0.862, abs=0.01)  # the gain that hid the mismatch
    for axis, path, k in (("aileron", "accelerations/pdot-rad_sec2", "L_da"),
                          ("rudder", "accelerations/rdot-rad_sec2", "N_dr"),
                          ("aileron", "accelerations/rdot-rad_sec2", "N_da")):
        meas = _measured_per_law_unit(host, axis, path)
        assert meas / getattr(d, k) == pytest.approx(1.0, abs=RATIO_TOL), (k, meas, getattr(d, k))


@pytest.mark.jsbsim
def test_derivatives_per_command_are_refused(tmp_path):
    """An identification made before the rule (per command, gains 1) names the unit and asks to re-identify."""
    from autopilot.host.variants import MODELS_DIR

    text = (MODELS_DIR / "T38" / "derivatives.toml").read_text()
    old = tmp_path / "t38-cmd-norm.toml"
    old.write_text(text.replace('control_unit = "norm-position"', 'control_unit = "cmd-norm"'))
    with pytest.raises(UserInputError, match="control_unit 'cmd-norm'.*re-identify"):
        flight.prepare(parse_flight({**T38, "derivatives": str(old)}, name="t38-old"),
                       law_factory=lambda *a: None, control_units=("rad", "norm-position"))
