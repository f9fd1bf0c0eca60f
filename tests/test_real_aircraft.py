"""The 5-DOF real aircraft (Eqs. A1-A3), its reduction to the ideal aircraft (A6, A7), the rudder laws (A4 and
beta-hold) and the open-loop Fig. 2 behaviour the paper describes."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.laws.paper import rudder
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import STATE_NAMES, DragModel, RealAircraft
from autopilot.paper_study import StudyConfig, run_figure

F16 = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"

# A made-up set with every unsteady term of A1 nonzero, so each implicit term is exercised.
FULL = Derivatives(Z_alpha=1.2, Z_de=0.08, M_q=1.1, M_alpha=2.0, M_de=-15.0, Y_beta=0.35, Y_p=0.01, Y_r=-0.02,
                   Y_dr=0.03, L_beta=-3.0, L_p=-3.2, L_r=0.6, L_da=19.0, L_dr=6.0, N_beta=10.0, N_p=-0.1,
                   N_r=-0.5, N_da=1.6, N_dr=-3.1, alpha0_rad=0.02, V0_fps=770.0, M_alphadot=0.3, Y_betadot=0.05,
                   L_betadot=0.2, L_rdot=0.04, N_betadot=0.1, N_pdot=0.03)
X = (0.02, 0.03, 0.15, -0.04, 0.07, 0.6, 0.05, -0.3)
U = (0.01, -0.02, 0.015)


@pytest.fixture(scope="module")
def f16() -> Derivatives:
    return Derivatives.load(F16)


def test_a1_implicit_equations_hold_exactly():
    """Each of A1a-A1e, A2 and A3 with the derivatives on both sides, to 1e-12."""
    d, air = FULL, RealAircraft(FULL)
    beta, alpha, p, q, r, phi, _g, _s = X
    de, da, dr = U
    bd, ad, pd, qd, rd, phid, gd, sd = air.derivatives(X, U)
    gV = d.g_over_V
    assert bd == pytest.approx(-r + d.alpha0_rad * p + gV * math.sin(phi) + d.Y_dr * dr - d.Y_betadot * bd
                               - d.Y_p * p - d.Y_r * r - d.Y_beta * beta, abs=1e-12)
    assert ad == pytest.approx(q - d.Z_alpha * alpha - gV * (1 - math.cos(phi)) + d.Z_de * de, abs=1e-12)
    assert pd == pytest.approx(d.L_p * p + d.L_r * r + d.L_da * da + d.L_betadot * bd + d.L_beta * beta
                               + d.L_rdot * rd + d.L_dr * dr, abs=1e-12)
    assert qd == pytest.approx(-d.M_q * q - d.M_alpha * alpha - d.M_alphadot * ad + d.M_de * de, abs=1e-12)
    assert rd == pytest.approx(d.N_r * r + d.N_p * p + d.N_beta * beta + d.N_betadot * bd + d.N_pdot * pd
                               + d.N_dr * dr + d.N_da * da, abs=1e-12)
    q_w, r_w = q - ad, r - d.alpha0_rad * p + bd
    assert phid == p
    assert gd == pytest.approx(q_w * math.cos(phi) - r_w * math.sin(phi), abs=1e-15)
    assert sd == pytest.approx(q_w * math.sin(phi) + r_w * math.cos(phi), abs=1e-15)
    assert air.q_w(X, de) == pytest.approx(q_w, abs=1e-15)


def test_trim_is_an_equilibrium(f16):
    air = RealAircraft(f16)
    assert max(abs(v) for v in air.derivatives(air.trim_state(), (0.0, 0.0, 0.0))) == 0.0
    assert air.state_names == STATE_NAMES


def test_ideal_roll_equation_a6_on_the_zero_sideslip_manifold():
    """On beta = 0 with A5 (r - alpha0 p = (g/V0) sin(phi)) and the beta-hold rudder, A1a gives beta_dot = 0 and
    A1c gives exactly A6: p_dot = Lbar_p p + Lbar_phi sin(phi) + Lbar_da da (N_pdot = 0, as A6 assumes)."""
    d = dataclasses.replace(FULL, N_pdot=0.0)
    c = d.ideal(rudder="A4")
    air = RealAircraft(d)
    coeffs = rudder.RudderCoefficients.from_derivatives(d)
    for p, phi, da in [(0.15, 0.6, -0.02), (-0.4, -1.0, 0.05), (0.0, 0.3, 0.0)]:
        r = d.alpha0_rad * p + d.g_over_V * math.sin(phi)
        x = (0.0, 0.01, p, 0.02, r, phi, 0.0, 0.0)
        dr_hold = rudder.rudder_beta_hold(coeffs, 5.0, 0.0, p, r, phi)
        assert dr_hold == pytest.approx(rudder.rudder_a4(coeffs, 0.0, p, r), abs=1e-15)  # extra term vanishes
        bd, pd, _rd = air.lateral_rates(x, (0.0, da, dr_hold))
        assert bd == pytest.approx(0.0, abs=1e-15)
        assert pd == pytest.approx(c.Lbar_p * p + c.Lbar_phi * math.sin(phi) + c.Lbar_da * da, abs=1e-12)


def test_ideal_pitch_equation_a7():
    """With alpha eliminated through q_w = q - alpha_dot (A1b, A3a), A1d is Eq. 16 row 2 with the A7 constants
    (M_alphadot = 0, the folded form, where A7 is exact)."""
    d = dataclasses.replace(FULL, M_alphadot=0.0)
    c, air = d.ideal(rudder="A4"), RealAircraft(d)
    for x, de in [(X, 0.01), ((0.0, -0.05, 0.0, 0.1, 0.0, -0.8, 0.0, 0.0), -0.03)]:
        q_w = air.q_w(x, de)
        qd = air.derivatives(x, (de, 0.0, 0.0))[3]
        assert qd == pytest.approx(c.Mbar_q * x[3] + c.Mbar_qw * q_w + c.Mbar_phi * (math.cos(x[5]) - 1)
                                   + c.Mbar_de * de, abs=1e-12)


def test_beta_hold_rudder_gives_beta_dot_minus_k_beta():
    """Eq. 14 on y = beta: with the rudder law on the *same* derivatives, A1a reads beta_dot = -k_beta beta."""
    d, air = FULL, RealAircraft(FULL)
    coeffs = rudder.RudderCoefficients.from_derivatives(d)
    beta, _a, p, _q, r, phi = X[:6]
    dr = rudder.rudder_beta_hold(coeffs, 4.0, beta, p, r, phi)
    assert air.lateral_rates(X, (0.0, 0.0, dr))[0] == pytest.approx(-4.0 * beta, abs=1e-12)
    # and A4 cancels every side force of A1a: beta_dot = -r + alpha0 p + (g/V0) sin(phi) over (1 + Y_betadot)
    dr4 = rudder.rudder_a4(coeffs, beta, p, r)
    expect = (-r + d.alpha0_rad * p + d.g_over_V * math.sin(phi)) / (1 + d.Y_betadot)
    assert air.lateral_rates(X, (0.0, 0.0, dr4))[0] == pytest.approx(expect, abs=1e-12)


def test_a4_destroys_weathercock_stiffness_on_the_f16(f16):
    """ERRATA A4: on the f16 set, A4 leaves N_beta + N_dr Y_beta / Y_dr < 0 and a real root near +5.8 1/s."""
    assert f16.N_beta > 0
    assert rudder.effective_weathercock_a4(f16) == pytest.approx(-30.47, abs=0.05)
    A, B = RealAircraft(f16).linearization()
    K = np.zeros((3, 8))
    K[2, 0], K[2, 2], K[2, 4] = f16.Y_beta / f16.Y_dr, f16.Y_p / f16.Y_dr, f16.Y_r / f16.Y_dr
    lam = np.linalg.eigvals(A + B @ K)
    assert float(np.max(lam.real)) == pytest.approx(5.83, abs=0.05)
    # the beta-hold rudder leaves every lateral root stable (gain on beta, p, r, phi from its linear form)
    c = rudder.RudderCoefficients.from_derivatives(f16)
    for j in (0, 2, 4, 5):
        e = np.zeros(4)
        e[[0, 2, 4, 5].index(j)] = 1e-6
        K[2, j] = rudder.rudder_beta_hold(c, 5.0, e[0], e[1], e[2], e[3]) / 1e-6
    assert float(np.max(np.linalg.eigvals(A + B @ K).real)) < 1e-9


def test_rudder_laws_reject_zero_side_force_derivative(f16):
    with pytest.raises(UserInputError, match="Y_dr"):
        rudder.RudderCoefficients.from_derivatives(dataclasses.replace(f16, Y_dr=0.0))


def test_drag_equation_varies_airspeed(f16):
    air = RealAircraft(f16, DragModel())
    x = air.trim_state()
    assert air.state_names[-1] == "vt_fps" and x[-1] == f16.V0_fps
    climbing = x[:6] + (0.1, 0.0, f16.V0_fps)
    assert air.derivatives(climbing, (0, 0, 0))[-1] == pytest.approx(-f16.g_ftps2 * math.sin(0.1), rel=1e-12)


def test_fig2_open_loop_behaviour_from_the_log(f16):
    """Fig. 2 as the paper describes it: after the aileron pulse a steady bank, alpha drops, gamma and psi both
    change, and the Dutch roll in beta and r is underdamped."""
    run = run_figure(f16, StudyConfig(figure="2"))
    log, s = run.log, run.summary
    assert s["completed"]
    t = log.time_s.to_numpy()
    phi = np.degrees(log.phi_rad.to_numpy())
    late = (t > 10) & (t < 20)
    assert 15.0 < abs(phi[late]).min() and np.ptp(phi[late]) < 0.1 * abs(phi[late]).mean()  # steady bank
    assert np.degrees(log.alpha_rad.iloc[-1]) < -0.3                                         # alpha drops
    assert abs(s["final_gamma_deg"]) > 5.0 and abs(s["final_psi_deg"]) > 5.0                 # both paths change
    # Dutch roll: r oscillates after the pulse, each sign change of (r - its 1-s moving mean) counted
    sel = (t > 2.0) & (t < 8.0)
    r = log.r_rad_s.to_numpy()[sel]
    k = int(round(1.0 / (t[1] - t[0])))
    resid = r - np.convolve(r, np.ones(k) / k, mode="same")
    crossings = int(np.sum(np.diff(np.sign(resid[k:-k])) != 0))
    assert crossings >= 4
    assert 0.05 < s["dutch_roll_damping"] < 0.3
    assert s["dutch_roll_rad_s"][1] == pytest.approx(3.46, abs=0.1)
    assert s["max_abs_beta_deg"] > 0.2
