"""Control laws: the engine-derived Eq. 21/29 (and the alternative outer loop) against the hand-typed forms, gains
from poles, q feedback damping, the zero-g guard, the autopilot's purity and its input checks."""

from __future__ import annotations

import math
from pathlib import Path

import hand_forms
import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.laws.paper import alternative_outer, inner_loop, outer_loop
from autopilot.laws.paper.two_loop import AutopilotConfig, PaperAutopilot
from autopilot.laws.interface import Snapshot
from autopilot.laws.paper.inner_loop import QFeedback
from autopilot.laws.paper.outer_loop import ChannelGains, OuterGains, ZeroGGuard
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import RealAircraft
from autopilot.simulation import RealPlant
from autopilot.simulation.closed_loop import closed_loop_linearization

F16 = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"
RNG = np.random.default_rng(4)


@pytest.fixture(scope="module")
def f16() -> Derivatives:
    return Derivatives.load(F16)


def _close(a, b, tol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.all(np.abs(a - b) <= tol * (1 + np.abs(b))), (a, b)


def test_engine_inner_law_equals_eq21(f16):
    c = f16.ideal(rudder="A4")
    eng, hand = inner_loop.inner_law(c), lambda x, v: hand_forms.eq21(c, x, v)
    for _ in range(20):
        x = tuple(RNG.uniform(-1, 1, 5))
        v = tuple(RNG.uniform(-1, 1, 2))
        _close(eng(x, v), hand(x, v))


def test_engine_outer_law_equals_eq29(f16):
    c = f16.ideal(rudder="A4")
    g = OuterGains.from_poles()
    eng, hand = outer_loop.outer_law(c, g), lambda x, v: hand_forms.eq29(c.g_over_V, g, x, v)
    for _ in range(20):
        x = (RNG.uniform(-1.2, 1.2), RNG.uniform(-1, 1), RNG.uniform(0.0, 0.3), RNG.uniform(-1, 1),
             RNG.uniform(-0.5, 0.5), RNG.uniform(-3, 3))  # q_w >= 0 keeps |D| away from 0
        v = tuple(RNG.uniform(-1, 1, 2))
        _close(eng(x, v), hand(x, v))


def test_engine_alternative_outer_law_equals_hand_form(f16):
    c = f16.ideal(rudder="A4")
    g = alternative_outer.AltGains.from_poles()
    eng, hand = alternative_outer.alt_law(c, g), lambda x, v: hand_forms.alt_law_hand(c.g_over_V, g, x, v)
    for _ in range(20):
        x = (RNG.uniform(-1.2, 1.2), RNG.uniform(0.0, 0.3), RNG.uniform(-0.5, 0.5), RNG.uniform(-3, 3))
        v = tuple(RNG.uniform(-1, 1, 2))
        _close(eng(x, v), hand(x, v))


def test_alternative_outer_plant_has_the_same_zero_g_surface():
    import sympy

    an = alternative_outer.alternative_outer_system().decoupling()
    assert tuple(an.relative_degrees) == (1, 1)
    phi, q_w = sympy.symbols("phi q_w")
    gV = sympy.Symbol("g_over_V")
    assert sympy.simplify(an.det_D - (q_w + gV * sympy.cos(phi))) == 0


def test_gains_from_poles_and_eq28():
    g = ChannelGains.from_poles((-3.0, complex(-3, 3), complex(-3, -3)))
    assert (g.a, g.b, g.c) == pytest.approx((54.0, 36.0, 9.0), abs=1e-12)
    assert sorted(np.round(g.poles(), 9), key=lambda z: z.imag) == pytest.approx(
        [complex(-3, -3), -3.0, complex(-3, 3)], abs=1e-9)
    with pytest.raises(UserInputError, match="negative real"):
        ChannelGains.from_poles((-1.0, 0.5, -2.0))
    with pytest.raises(UserInputError, match="3 poles"):
        ChannelGains.from_poles((-1.0, -2.0))


def test_q_feedback_gain_sets_internal_mode_damping(f16):
    """Ideal model: no q feedback leaves zeta = 0.037 at 17.9 rad/s (the paper's lightly damped q); the gain of
    QFeedback.for_damping gives 0.7. Closed-loop linearization of the real aircraft at trim agrees within 0.02."""
    c = f16.ideal(rudder="A4")
    assert inner_loop.internal_mode_frequency(c) == pytest.approx(17.87, abs=0.01)
    assert inner_loop.internal_mode_damping(c) == pytest.approx(0.0368, abs=5e-4)
    qfb = QFeedback.for_damping(c, 0.7)
    assert inner_loop.internal_mode_damping(c, qfb) == pytest.approx(0.7, abs=1e-12)
    plant = RealPlant(RealAircraft(f16))
    for on, zeta in ((False, 0.0368), (True, 0.70)):
        ev = closed_loop_linearization(plant, PaperAutopilot(f16, AutopilotConfig(q_feedback=on)))
        z = max(ev, key=lambda e: e.imag)
        assert z.imag == pytest.approx(17.9 if not on else 14.8, abs=0.3)
        assert -z.real / abs(z) == pytest.approx(zeta, abs=0.02)
        assert np.max(ev.real) < -0.5


def test_unstable_internal_dynamics_is_a_user_error(f16):
    import dataclasses

    c = dataclasses.replace(f16.ideal(rudder="A4"), Z_de=-0.06)  # a tail-aft aircraft's sign
    with pytest.raises(UserInputError, match="unstable"):
        inner_loop.internal_mode_frequency(c)


def test_zero_g_guard_enforces_the_barrier():
    gV = 0.0417
    guard = ZeroGGuard()
    # wings level, pushing over hard: only w3 changes, and lands exactly on the barrier
    w2, w3, active = guard.limit(gV, 0.0, 0.0, -0.5 * gV, -0.05, 0.3, -1.0)
    assert active and w2 == 0.3
    n, n_dot = 0.5 * gV, -0.05
    om = guard.omega_rad_s
    assert w3 == pytest.approx(-om ** 2 * (n - guard.n_min_g * gV) - 2 * om * n_dot, abs=1e-15)
    # in a bank w2 is limited too; the result satisfies the constraint with equality
    phi, p = 0.7, 0.2
    w2, w3, active = guard.limit(gV, phi, p, 0.0, -0.05, 0.3, -1.0)
    n = gV * math.cos(phi)
    n_ddot = w3 - gV * (w2 * math.sin(phi) + p * p * math.cos(phi))
    bound = -om ** 2 * (n - guard.n_min_g * gV) - 2 * om * (-0.05 - gV * p * math.sin(phi))
    assert active and w2 != 0.3 and n_ddot == pytest.approx(bound, abs=1e-14)
    # level flight with mild commands: untouched
    assert guard.limit(gV, 0.0, 0.0, 0.0, 0.0, 0.1, 0.01) == (0.1, 0.01, False)
    with pytest.raises(UserInputError, match="n_min_g"):
        ZeroGGuard(n_min_g=1.5)


def test_autopilot_step_is_pure_and_closes_the_loops(f16):
    """Same inputs, same outputs; on the ideal model the law gives q_w_dot = w1 and p_dot = w2 (Eq. 22)."""
    ap = PaperAutopilot(f16, AutopilotConfig(q_feedback=False, rudder="none"))
    c = ap.constants
    s = Snapshot(q_w_rad_s=0.01, q_rad_s=0.02, p_rad_s=0.1, r_rad_s=0.0, phi_rad=0.4, beta_rad=0.0,
                 gamma_rad=0.01, psi_rad=0.05)
    state = (0.001, 0.002)
    a, b = ap.step(s, state, 0.02, 0.1), ap.step(s, state, 0.02, 0.1)
    assert a == b
    q_w_dot = c.Z_alpha * (s.q_rad_s - s.q_w_rad_s) - c.Z_de * a.elevator_rate_rad_s + c.g_over_V * s.p_rad_s * \
        math.sin(s.phi_rad)
    p_dot = c.Lbar_p * s.p_rad_s + c.Lbar_phi * math.sin(s.phi_rad) + c.Lbar_da * a.aileron_rad
    assert q_w_dot == pytest.approx(state[1], abs=1e-14)   # w1 is the controller state
    assert p_dot == pytest.approx(a.w2_rad_s2, abs=1e-12)
    assert a.state_dot == (a.elevator_rate_rad_s, a.w3_rad_s3)


def test_config_rejects_unknown_choices():
    with pytest.raises(UserInputError, match="rudder law 'X'"):
        AutopilotConfig(rudder="X")
    with pytest.raises(UserInputError, match="outer loop"):
        AutopilotConfig(outer="eq30")
