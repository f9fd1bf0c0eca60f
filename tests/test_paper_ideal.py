"""On the ideal aircraft (Eqs. 16-17) the two-loop law makes gamma and psi obey Eq. 31 exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.laws.autopilot import AutopilotConfig, PaperAutopilot
from autopilot.models.derivatives import Derivatives
from autopilot.paper_study import finish
from autopilot.scenarios.paper_profiles import figure_profile, zero_g_pushover
from autopilot.simulation import IdealPlant, simulate

F16 = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"
CFG = AutopilotConfig(q_feedback=False, rudder="none")


@pytest.fixture(scope="module")
def runs():
    d = Derivatives.load(F16)
    c = d.ideal(rudder="A4")
    ap = PaperAutopilot(d, CFG)
    out = {}
    for fig in ("3a", "3b", "3c"):
        res = simulate(IdealPlant(c), ap, figure_profile(fig, c.g_over_V))
        assert res.completed, res.stop_reason
        out[fig] = finish(res, CFG)[0]
    return out


@pytest.mark.parametrize("fig", ["3a", "3b", "3c"])
def test_closed_loop_equals_eq31(runs, fig):
    """gamma and psi equal the Eq. 31 linear responses to their own commands to 1e-6 rad (measured: ~5e-11)."""
    log = runs[fig]
    worst = {ch: float(np.max(np.abs(log[f"{ch}_rad"] - log[f"{ch}_ref_rad"]))) for ch in ("gamma", "psi")}
    assert max(worst.values()) < 1e-6, worst
    assert np.max(np.abs(log.psi_ref_rad if fig != "3b" else log.gamma_ref_rad)) > 0.08  # something was commanded


def test_cross_responses_vanish(runs):
    """A horizontal command leaves gamma at 0 and a vertical one leaves psi at 0, to 1e-8 rad, even at 40 deg bank."""
    assert np.degrees(np.max(np.abs(runs["3a"].phi_rad))) > 38.0
    assert np.max(np.abs(runs["3a"].gamma_rad)) < 1e-8
    assert np.max(np.abs(runs["3b"].psi_rad)) < 1e-8


def test_zero_g_pushover_on_the_ideal_model():
    """Without the guard a push-over at 1.5 g/V0 rad/s reaches |D| = 0 and the run stops (the law would divide by
    zero) keeping its log; with the guard the flight completes with n >= 0.25 g/V0 and the limit logged."""
    d = Derivatives.load(F16)
    c = d.ideal(rudder="A4")
    prof = zero_g_pushover(c.g_over_V)
    bare = simulate(IdealPlant(c), PaperAutopilot(d, AutopilotConfig(q_feedback=False, rudder="none", guard=None)),
                    prof)
    assert not bare.completed and "zero-g singularity" in bare.stop_reason
    assert 2.0 < bare.log.time_s.iloc[-1] < 4.0 and bare.log.n_rad_s.iloc[-1] < 0.1 * c.g_over_V
    guarded = simulate(IdealPlant(c), PaperAutopilot(d, CFG), prof)
    assert guarded.completed
    assert guarded.log.n_rad_s.min() >= 0.249 * c.g_over_V
    assert guarded.log.guard_active.sum() > 100
    lim = guarded.log[guarded.log.guard_active.astype(bool)]
    assert (lim.w3_rad_s3 > lim.w3_unlimited_rad_s3).all()  # the guard raised w3 against the push-over


def test_ideal_plant_refuses_nothing_silently():
    with pytest.raises(UserInputError, match="open loop"):
        d = Derivatives.load(F16)
        c = d.ideal(rudder="A4")
        simulate(IdealPlant(c), PaperAutopilot(d, CFG), figure_profile("2", c.g_over_V, -3.0, 19.0))
