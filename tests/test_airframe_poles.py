"""The airframe gamma error-pole pattern (:func:`autopilot.laws.direct.law.airframe_error_poles`, issue 13): the
airframe's pitch poles kept, the unstable one mirrored, a double real pole for the flight path.

* on the model (no JSBSim): the direct law (Eq. 14) with these poles places exactly them, and its return ratio at the
  elevator input has ``|1 + L| >= 1`` at every frequency (at least 60 deg), on a statically unstable airframe;
* the model's pitch poles are the linearized JSBSim airframe's (XB-70 at its cruise);
* the XB-70 at its cruise (the one fleet aircraft no fixed pattern served: 34.1 deg): every loop >= 6 dB both ways
  and >= 45 deg and all loops >= 0.1 s by ``autopilot margins`` (python-control), and the flight behind 0.7 and
  1.5 x the all-loop delay margin holds and departs as the linear loop predicts.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.laws.direct.law import _compiled, airframe_error_poles, model_pitch_poles
from autopilot.models.derivatives import IdealConstants
from autopilot.theory.numeric import gains_from_poles

# the XB-70's identified pitch constants at 35000 ft / 230 KCAS (statically unstable: Mbar_qw Z_alpha > -Mbar_q
# Z_alpha); the lateral ones only make D invertible
XB70 = IdealConstants(Z_alpha=0.6932, Z_de=0.0, Mbar_q=-7.3202, Mbar_qw=17.2436, Mbar_phi=0.0, Mbar_de=-4.6249,
                      Lbar_p=-1.0, Lbar_phi=0.0, Lbar_da=2.0, g_over_V=0.09, rudder_form="yaw-moment")


def _model_loop(c: IdealConstants, poles):
    """The model's wings-level pitch channel (states q_w, q, gamma and the gamma integrator z) under the direct law
    (Eq. 14 with the error poles ``poles``, linearized by differences about trim): ``(A, B, K)`` with the elevator
    ``de = K x`` and ``x_dot = A x + B de``."""
    k_int, a, b, cc = gains_from_poles(poles).coefficients
    law = _compiled(c, (a, b, cc), (1.0, 3.0, 3.0))

    def de(x):
        q_w, q, gamma, z = x
        return law.raw(q_w, q, 0.0, 0.0, gamma, 0.0, k_int / a * z, 0.0)[0]

    h = 1e-6
    K = np.array([(de(np.eye(4)[j] * h) - de(-np.eye(4)[j] * h)) / (2 * h) for j in range(4)])
    # Eq. 16 without Z_de at wings level (the model the law inverts), gamma_dot = q_w (Eq. 17), z_dot = -gamma
    A = np.array([[-c.Z_alpha, c.Z_alpha, 0.0, 0.0],
                  [c.Mbar_qw, c.Mbar_q, 0.0, 0.0],
                  [1.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, -1.0, 0.0]])
    B = np.array([0.0, c.Mbar_de, 0.0, 0.0])
    return A, B, K


def test_model_pitch_poles_are_the_pitch_rows_eigenvalues():
    """``s^2 + (Z_alpha - Mbar_q) s - Z_alpha (Mbar_q + Mbar_qw) = 0`` (the (q_w, q) rows of Eq. 16): the XB-70's
    +0.78 and -8.80 1/s; a statically stable short period (-2 +- 3j) stays complex."""
    for c in (XB70, IdealConstants(Z_alpha=1.5, Z_de=0.0, Mbar_q=-2.5, Mbar_qw=-7.8, Mbar_phi=0.0, Mbar_de=-10.0,
                                   Lbar_p=-1.0, Lbar_phi=0.0, Lbar_da=2.0, g_over_V=0.1)):
        want = np.roots([1.0, c.Z_alpha - c.Mbar_q, -c.Z_alpha * (c.Mbar_q + c.Mbar_qw)])
        got = np.array(model_pitch_poles(c))
        assert np.allclose(np.sort_complex(got), np.sort_complex(want), atol=1e-9)
    assert sorted(z.real for z in model_pitch_poles(XB70)) == pytest.approx([-8.7955, 0.7821], abs=1e-3)
    poles = airframe_error_poles(XB70, 2.0)
    assert sorted(z.real for z in poles) == pytest.approx([-8.7955, -2.0, -2.0, -0.7821], abs=1e-3)


@pytest.mark.parametrize("omega", [1.0, 2.0, 3.0])
def test_the_law_places_the_airframe_poles_with_an_all_pass_return_difference(omega):
    """On the model the law's closed loop has exactly the airframe poles (the mirrored one included), and the
    return difference at the elevator input is ``(s + |p_u|) / (s - p_u) * (s + omega)^2 / s^2``: ``|1 + L| >= 1``
    at every frequency, so a phase margin of at least 60 deg; a four-fold pole with the same sum (so the same
    pitch-rate gain) has larger flight-path and integral gains."""
    poles = airframe_error_poles(XB70, omega)
    A, B, K = _model_loop(XB70, poles)
    cl = np.linalg.eigvals(A + np.outer(B, K))
    assert np.allclose(np.sort_complex(cl), np.sort_complex(np.array(poles)), atol=1e-5)
    w = np.geomspace(1e-2, 1e3, 4000)
    rd = np.array([1.0 - K @ np.linalg.solve(1j * x * np.eye(4) - A, B) for x in w])  # 1 + L, L = -K (sI - A)^-1 B
    assert np.min(np.abs(rd)) >= 1.0 - 1e-6
    L = rd - 1.0
    i = np.nonzero(np.diff(np.sign(np.abs(L) - 1.0)))[0]
    pm = [180.0 - abs(math.degrees(np.angle(-L[j]))) for j in i]
    assert pm and min(pm) >= 60.0 - 0.5, pm
    # a four-fold pole of the same sum (the same pitch-rate gain, the loop's high-frequency gain) feeds the flight
    # path and its integral back harder: what the elevator's unmodelled direct lift (Z_de, the right-half-plane zero)
    # acts through (XB-70, omega 2: gamma 48.8 against 20.5, integral 41.4 against 8.6 per rad s)
    four = [complex(-sum(-z.real for z in poles) / 4.0)] * 4
    _A4, _B4, K4 = _model_loop(XB70, four)
    assert K4[1] == pytest.approx(K[1], rel=1e-3)
    assert abs(K4[2]) > 1.3 * abs(K[2]) and abs(K4[3]) > 2.0 * abs(K[3])


@pytest.mark.jsbsim
@pytest.mark.slow
def test_xb70_meets_every_margin_and_flies_as_predicted():
    """XB-70 at 35000 ft / 230 KCAS (statically unstable in pitch, the elevator's right-half-plane zero at 7 1/s):
    the rule takes the airframe pattern (every fixed pattern: 34.1 deg at best, 135 candidates), and
    ``autopilot margins`` (python-control) finds every loop >= 6 dB both ways and >= 45 deg and all loops >= 0.1 s
    (measured: elevator 54.3 deg at 5.6 rad/s, +26.9 / -12.3 dB; all loops 0.149 s); the model's pitch poles are the
    linearized airframe's within 1 %; behind 0.7 x the all-loop delay margin the flight holds, behind 1.5 x it departs,
    as predicted."""
    pytest.importorskip("control")
    from autopilot.margins.run import REQUIREMENTS, condition_plan, margins_at
    from autopilot.margins.verify import checks

    plan = condition_plan("XB-70", 35000.0, 230.0)
    pt = margins_at(plan)
    record = pt.extra.get("pole_rule", "")
    assert "pattern airframe" in record and "meets every target" in record, record
    assert not pt.shortfalls(), pt.shortfalls()
    for a, lm in pt.margins.loops.items():
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= REQUIREMENTS["gain_margin_db"], (a, lm)
        assert lm.phase_margin_deg >= REQUIREMENTS["phase_margin_deg"], (a, lm)
    assert pt.margins.simultaneous.delay_margin_s >= REQUIREMENTS["delay_margin_s"]
    # the model's pitch poles against the JSBSim airframe's (alpha, q rows of the linearized plant)
    plant = pt.loop.plant
    ia, iq = plant.state_names.index("alpha_rad"), plant.state_names.index("q_rad_s")
    airframe = np.sort(np.linalg.eigvals(plant.A[np.ix_([ia, iq], [ia, iq])]).real)
    from autopilot.host import wiring

    host = wiring.prepare(plan, fdm=pt.extra["fdm"])
    model = np.sort([z.real for z in model_pitch_poles(host.law.law.constants)])
    assert airframe[1] > 0.5 and model == pytest.approx(airframe, rel=0.01)
    cs = checks(plan, pt.loop, pt.margins, actuators=(), fdm=pt.extra.get("fdm"))
    assert {("delay", True), ("delay", False)} <= {(c.kind, c.predicted_holds) for c in cs}
    bad = [c.as_dict() for c in cs if not c.agrees]
    assert not bad, bad
