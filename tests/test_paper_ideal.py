"""On the ideal aircraft (Eqs. 16-17) the two-loop law makes gamma and psi obey Eq. 31 exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.laws.paper.two_loop import AutopilotConfig, PaperAutopilot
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


def test_ideal_plant_matches_the_symbolic_ideal_aircraft():
    """The float IdealPlant (typed by hand for speed) against Eq. 18 of autopilot.models.ideal_aircraft plus Eq. 17."""
    import sympy

    from autopilot.laws.paper.two_loop import ControlOutput
    from autopilot.models import ideal_aircraft as ia

    d = Derivatives.load(F16)
    c = d.ideal(rudder="A4")
    sys = ia.inner_loop_system()
    vals = ia.param_values(c, tuple(sys.params))
    rhs = (sys.f + sys.B * sympy.Matrix(sys.inputs)).subs(vals)
    rng = np.random.default_rng(2)
    plant = IdealPlant(c)
    for _ in range(5):
        q_w, q, p, phi, de, de_dot, da = rng.uniform(-0.5, 0.5, 7)
        out = ControlOutput(de, da, 0.0, de_dot, 0, 0, 0, 0, False, 0, 0, ())
        got = plant.derivatives((q_w, q, p, phi, 0.0, 0.0), out)
        subs = dict(zip(sys.states, (q_w, q, p, phi, de))) | dict(zip(sys.inputs, (de_dot, da)))
        want = [float(v) for v in rhs.subs(subs)]
        names = [s.name for s in sys.states]
        for name, value in zip(names, want):
            if name in ("q_w", "q", "p", "phi"):
                assert got[("q_w", "q", "p", "phi").index(name)] == pytest.approx(value, abs=1e-12)
        g = {ia.q_w: q_w, ia.phi: phi} | {k: v for k, v in vals.items()}
        assert got[4] == pytest.approx(float(ia.gamma_dot_expr().subs(g)), abs=1e-12)
        assert got[5] == pytest.approx(float(ia.psi_dot_expr().subs(g)), abs=1e-12)


def test_engine_zero_dynamics_of_the_inner_loop_is_the_q_mode():
    """The theory engine's zero dynamics of Eq. 18 at trim: stable, s^2 - Mbar_q s - Mbar_de Z_alpha / Z_de
    (17.87 rad/s, zeta 0.037 on the f16), the mode the q feedback damps."""
    from autopilot.laws.paper.inner_loop import internal_mode_damping, internal_mode_frequency
    from autopilot.models import ideal_aircraft as ia

    c = Derivatives.load(F16).ideal(rudder="A4")
    sys = ia.inner_loop_system()
    zd = sys.decoupling().zero_dynamics({s: 0.0 for s in sys.states}, {u: 0.0 for u in sys.inputs},
                                        ia.param_values(c, tuple(sys.params)))
    assert zd.verdict == "stable"
    z = max(zd.eigenvalues, key=lambda e: complex(e).imag)
    assert abs(z) == pytest.approx(internal_mode_frequency(c), rel=1e-9)
    assert -z.real / abs(z) == pytest.approx(internal_mode_damping(c), rel=1e-9)
