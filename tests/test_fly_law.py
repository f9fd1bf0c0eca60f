"""The host law (autopilot.laws.paper.six_dof) as a pure function: Eq. 21/29/A4 reproduced with the extensions
off, trim folding (zero transient), anti-windup, autothrottle."""

from __future__ import annotations

from dataclasses import replace

import math

import hand_forms
import numpy as np
import pytest

from autopilot.laws.paper import outer_loop, rudder
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains
from autopilot.laws.interface import SNAPSHOT_NAMES, SurfaceLimits, TrimCommands
from autopilot.laws.paper.six_dof import OUTPUT_NAMES, STATE_NAMES, HostAutopilot, HostConfig
from autopilot.laws.paper.inner_loop import QFeedback
from autopilot.paper_study import DEFAULT_DERIVATIVES
from autopilot.models.derivatives import Derivatives

D = Derivatives.load(DEFAULT_DERIVATIVES)
TRIM = TrimCommands(elevator_rad=-0.0186, aileron_rad=0.001, rudder_rad=-0.002, throttle_norm=0.31,
                    vt_fps=D.V0_fps, gamma_rad=0.0, psi_rad=0.3, alpha_rad=D.alpha0_rad)
LIMITS = (SurfaceLimits(-0.436, 0.436, 1.45), SurfaceLimits(-0.375, 0.375, 1.25), SurfaceLimits(-0.524, 0.524, 1.31))
PAPER = HostConfig(integral=False, rates="model", inner_tracking_1_s=0.0, alpha_dot="measured", rudder="A4",
                   limits=False, autothrottle=False, guard=None)


def trim_snapshot(law):
    t = law.trim
    return (0.0, 0.0, 0.0, 0.0, t.alpha_rad, 0.0, 0.0, 0.0, t.gamma_rad, t.psi_rad, t.vt_fps, 10000.0)


def test_names_and_lengths():
    law = HostAutopilot(D, TRIM, LIMITS)
    out, xd = law.step(trim_snapshot(law), law.initial_state(), 0.0, TRIM.psi_rad)
    assert len(out) == len(OUTPUT_NAMES) and len(xd) == len(STATE_NAMES) == len(law.initial_state())
    assert len(SNAPSHOT_NAMES) == 12 and OUTPUT_NAMES[:4] == ("elevator_cmd_rad", "aileron_cmd_rad",
                                                             "rudder_cmd_rad", "throttle_cmd_norm")


@pytest.mark.parametrize("cfg", [HostConfig(), PAPER], ids=["host", "paper"])
def test_starts_in_trim(cfg):
    """Trim folded into the state: at the trim snapshot the law returns the trim commands and no state motion."""
    law = HostAutopilot(D, TRIM, LIMITS, cfg)
    out, xd = law.step(trim_snapshot(law), law.initial_state(), TRIM.gamma_rad, TRIM.psi_rad)
    assert out[0] == pytest.approx(TRIM.elevator_rad, abs=1e-15)
    assert out[1] == pytest.approx(TRIM.aileron_rad, abs=1e-15)
    assert out[2] == pytest.approx(TRIM.rudder_rad, abs=1e-15)
    assert out[3] == pytest.approx(TRIM.throttle_norm, abs=1e-15)
    assert max(abs(v) for v in xd) < 1e-12


def test_paper_form_equals_eq21_eq29_a4():
    """With every extension off the host law is Eq. 29 (teammate's hand form), Eq. 21 and A4, to rounding."""
    # the track fade off: random states reach below 0.6 g, where it blends w2 on purpose (tests/test_law_sources.py)
    law = HostAutopilot(D, TRIM, LIMITS, replace(PAPER, track_fade=None))
    c = D.ideal(rudder="A4")
    gains = outer_loop.OuterGains.from_poles(PAPER.gamma_poles, PAPER.psi_poles)
    kq = QFeedback.for_damping(c, 0.7).k_q_s
    rc = rudder.RudderCoefficients.from_derivatives(D)
    rng = np.random.default_rng(1)
    for _ in range(200):
        phi, p, q, r = rng.uniform(-0.8, 0.8), rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(-.1, .1)
        alpha, ad, beta, bd = 0.01 + rng.uniform(-.02, .02), rng.uniform(-.05, .05), rng.uniform(-.01, .01), 0.0
        gamma, psi = rng.uniform(-0.1, 0.1), TRIM.psi_rad + rng.uniform(-0.3, 0.3)
        x = list(law.initial_state())
        x[0] = -0.02 + rng.uniform(-0.01, 0.01)
        x[1] = w1 = rng.uniform(-0.05, 0.05)
        x[4:7] = rng.uniform(-0.1, 0.1, 3)          # any reference state: the error form cancels it exactly
        x[7:10] = [TRIM.psi_rad + rng.uniform(-0.1, 0.1), rng.uniform(-.05, .05), rng.uniform(-.05, .05)]
        gc, pc = rng.uniform(-0.1, 0.1), TRIM.psi_rad + rng.uniform(-0.3, 0.3)
        out, xd = law.step((phi, p, q, r, alpha, ad, beta, bd, gamma, psi, D.V0_fps, 1e4), tuple(x), gc, pc)
        q_w = q - ad
        w2, w3 = hand_forms.eq29(c.g_over_V, gains, (phi, p, q_w, w1, gamma, psi), (gc, pc))
        de_dot, da = hand_forms.eq21(c, (q_w, q, p, phi, x[0]), (w1, w2))
        assert out[5] == pytest.approx(w2, rel=1e-9, abs=1e-12)
        assert out[6] == pytest.approx(w3, rel=1e-9, abs=1e-12)
        assert xd[0] == pytest.approx(de_dot, rel=1e-9, abs=1e-12)
        assert out[1] == pytest.approx(da + TRIM.aileron_rad, rel=1e-9, abs=1e-12)
        assert out[0] == pytest.approx(x[0] + kq * q, rel=1e-12)
        assert out[2] == pytest.approx(rudder.rudder_a4(rc, beta, p, r) + TRIM.rudder_rad, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("x0, w1, side", [(0.5, -1.0, +1), (-0.5, 1.0, -1)], ids=["upper", "lower"])
def test_elevator_anti_windup_and_rate_limit(x0, w1, side):
    """At a throw the elevator integrator may not run further out. The state is chosen so that the unclamped
    de_dot (limits off) points beyond the throw (+7.0 rad/s at the upper, -7.7 at the lower): the clamp must stop it.
    (The earlier state had de_dot = -1.45 on either side of the command, so the clamp was never exercised.)"""
    x = list(HostAutopilot(D, TRIM, LIMITS, HostConfig(autothrottle=False)).initial_state())
    x[0] = x0                                            # integrator beyond the +-0.436 throw
    x[STATE_NAMES.index("w1_rad_s2")] = w1               # w1 asks for more elevator on that side
    s = trim_snapshot(HostAutopilot(D, TRIM, LIMITS, HostConfig(autothrottle=False)))
    free = HostAutopilot(D, TRIM, LIMITS, HostConfig(autothrottle=False, limits=False))
    _, xd_free = free.step(s, tuple(x), 0.0, TRIM.psi_rad)
    assert side * xd_free[0] > 1.45                      # unclamped: outward, beyond the rate limit too
    law = HostAutopilot(D, TRIM, LIMITS, HostConfig(autothrottle=False))
    out, xd = law.step(s, tuple(x), 0.0, TRIM.psi_rad)
    assert out[0] == pytest.approx(side * 0.436) and out[-1] is True
    assert side * xd[0] <= 0.0                           # anti-windup: no outward motion at the throw
    assert xd[STATE_NAMES.index("gamma_dev_int_rad_s")] == 0.0 and xd[STATE_NAMES.index("w1_rad_s2")] == 0.0
    # inward it is rate-limited: w1 the other way asks for an inward rate beyond 1.45 rad/s
    x[STATE_NAMES.index("w1_rad_s2")] = -w1
    _, xd_free = free.step(s, tuple(x), 0.0, TRIM.psi_rad)
    _, xd = law.step(s, tuple(x), 0.0, TRIM.psi_rad)
    assert -side * xd_free[0] > 1.45
    assert xd[0] == pytest.approx(-side * 1.45)


def test_autothrottle_pi_and_clip():
    at = Autothrottle(AutothrottleGains(0.02, 0.004), 800.0)
    u, d = at.step(790.0, 0.5)
    assert u == pytest.approx(0.7) and d == pytest.approx(0.04)
    u, d = at.step(700.0, 0.95)                          # clipped at 1: the integrator stops
    assert u == 1.0 and d == 0.0


def test_psi_error_wrapped():
    """A command of psi + 2 pi is the same ground track: the law does not turn a full circle."""
    law = HostAutopilot(D, TRIM, LIMITS, PAPER)
    s = trim_snapshot(law)
    a, _ = law.step(s, law.initial_state(), 0.0, TRIM.psi_rad + 0.1)
    b, _ = law.step(s, law.initial_state(), 0.0, TRIM.psi_rad + 0.1 + 2 * math.pi)
    assert a[5] == pytest.approx(b[5], rel=1e-9)
