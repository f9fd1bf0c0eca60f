"""Tail-aft aircraft (issue 6) on the 5-DOF real aircraft with each aircraft's identified derivatives: the
zero-dynamics selection, the paper's inner loop diverging where the check says so, and the direct law reaching the
issue's figures (turn90, climb, Fig. 3c) with exact and with +-10 % offset derivatives."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from autopilot.simulation import direct_validation as dv
from autopilot.laws.direct.law import DirectAutopilot
from autopilot.host.selection import UnstableInnerLoopWarning, build_autopilot, select_inner_loop
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import RealAircraft
from autopilot.paper_study import Offsets

ROOT = Path(__file__).resolve().parents[1]
AIRCRAFT = ("c172p", "737", "T38", "f16")


def _derivs(ac: str) -> Derivatives:
    return Derivatives.load(ROOT / "jsbsim_models" / ac / "derivatives.toml")


@pytest.mark.parametrize("ac, rep", [("c172p", "direct"), ("737", "direct"), ("T38", "direct"), ("f16", "paper")])
def test_selection_from_zero_dynamics(ac, rep):
    sel = select_inner_loop(_derivs(ac))
    assert sel.representation == rep
    assert sel.paper_zero_dynamics.verdict == ("unstable" if rep == "direct" else "stable")
    assert "zero-dynamics check of Eq. 21" in sel.report and "(auto)" in sel.report
    assert select_inner_loop(_derivs(ac), "direct").representation == "direct"


def test_paper_inner_loop_on_c172p_warns_and_diverges():
    d = _derivs("c172p")
    with pytest.warns(UnstableInnerLoopWarning, match="zero dynamics at trim are unstable"):
        sel = select_inner_loop(d, "paper")
    assert sel.representation == "paper" and "diverge" in sel.warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        select_inner_loop(_derivs("f16"), "paper")  # stable there: no warning
    # The warning is right: the paper's law on the c172p's own derivatives leaves the 5-DOF aircraft unstable.
    from autopilot.simulation.closed_loop import closed_loop_linearization
    from autopilot.simulation.plants import RealPlant

    from autopilot.laws.paper.two_loop import AutopilotConfig

    # (the paper's q feedback cannot even be designed there: its internal mode has no frequency)
    ap = build_autopilot(d, sel, config=AutopilotConfig(q_feedback=False))
    ev = closed_loop_linearization(RealPlant(RealAircraft(d)), ap)
    from autopilot.laws.direct.law import rhp_zero

    # the closed loop's worst eigenvalue is the zero the inversion cancels (+15.1 1/s)
    assert max(e.real for e in ev) == pytest.approx(rhp_zero(d.ideal()), rel=1e-4)


LIMITS = {"gamma_per_bank": 0.002, "altitude_dev_ft": 3.0, "max_abs_beta_deg": 0.3, "psi_dev_deg_climb": 0.02,
          "superposition_deg": 0.05}


def _fly_all(law, air):
    t90 = dv.run(air, law, "turn90")
    clb = dv.run(air, law, "climb")
    f3c = dv.run(air, law, "3c")
    return t90, clb, f3c


@pytest.mark.parametrize("ac", AIRCRAFT)
def test_direct_law_reaches_issue_figures_on_5dof(ac):
    d = _derivs(ac)
    law = DirectAutopilot(d)
    t90, clb, f3c = _fly_all(law, RealAircraft(d))
    for r in (t90, clb, f3c):
        assert r["completed"], r["stop_reason"]
    msg = f"{ac}: turn90 {t90['gamma_per_bank']:.2e} {t90['altitude_dev_ft']:.3f} ft {t90['max_abs_beta_deg']:.3f} " \
          f"deg; climb psi {clb['psi_dev_deg']:.3g}; 3c {f3c['superposition_dev_deg']}"
    assert t90["max_abs_bank_deg"] == pytest.approx(30.0, abs=1.0), msg
    assert t90["gamma_per_bank"] <= LIMITS["gamma_per_bank"] / 4, msg      # measured 2e-5 .. 4e-4
    assert t90["altitude_dev_ft"] <= LIMITS["altitude_dev_ft"] / 10, msg   # measured 0.004 .. 0.03 ft
    assert t90["max_abs_beta_deg"] <= LIMITS["max_abs_beta_deg"] / 5, msg  # measured 3e-5 .. 0.04 deg
    assert clb["psi_dev_deg"] <= LIMITS["psi_dev_deg_climb"], msg
    assert clb["gamma_dev_deg"] <= 0.05, msg                                # gamma follows its Eq. 31 reference
    assert max(f3c["superposition_dev_deg"].values()) <= LIMITS["superposition_deg"], msg


def test_5dof_scored_like_the_host():
    """The 5-DOF validation measures what the host measures: altitude against metrics.altitude_reference_ft of the
    gamma reference (Fig. 3b on the c172p read 155.9 ft = max|h| against h_ref = 0; now 0.0125 ft), gamma and psi
    against the exact Eq. 31 response of the commands (metrics.reference_response), not the law's Euler states."""
    import numpy as np

    from autopilot import metrics

    d = _derivs("c172p")
    law = DirectAutopilot(d)
    r = dv.run(RealAircraft(d), law, "3b")
    assert r["completed"], r["stop_reason"]
    assert r["altitude_dev_ft"] < 0.1  # measured 0.0125 ft
    log = r["log"]
    kg, kp = law.gains.reference_coefficients
    g_ref = metrics.reference_response(log.time_s, log.gamma_cmd_rad, kg, y0=float(log.gamma_cmd_rad.iloc[0]))
    h_ref = metrics.altitude_reference_ft(log.time_s, g_ref, log.vt_fps, float(log.h_ft.iloc[0]))
    assert np.allclose(log.gamma_ref_rad, g_ref, rtol=0, atol=1e-12)
    assert np.allclose(log.h_ref_ft, h_ref, rtol=0, atol=1e-9)
    assert r["gamma_dev_deg"] == pytest.approx(metrics.max_abs_deg(log.gamma_rad - g_ref))


@pytest.mark.parametrize("ac", ("c172p", "737"))
@pytest.mark.parametrize("sign", ("plus", "minus"))
def test_direct_law_with_ten_percent_offsets(ac, sign):
    """The paper's robustness check (every derivative +-10 %), on the law designed on the nominal set."""
    d = _derivs(ac)
    t90, _clb, f3c = _fly_all(DirectAutopilot(d), RealAircraft(Offsets(0.1, sign).apply(d)))
    assert t90["gamma_per_bank"] <= LIMITS["gamma_per_bank"]
    assert t90["altitude_dev_ft"] <= LIMITS["altitude_dev_ft"]
    assert t90["max_abs_beta_deg"] <= LIMITS["max_abs_beta_deg"]
    assert max(f3c["superposition_dev_deg"].values()) <= LIMITS["superposition_deg"]


def test_speed_protection_bound_moves_to_the_sustainable_gamma():
    import math

    from autopilot.conventions import G_FTPS2, KT_TO_FPS
    from autopilot.laws.common.speed_protection import SpeedProtection

    sp = SpeedProtection()
    vt_ref, gamma = 675.0, math.radians(5.0)
    state = sp.initial_state(vt_ref, gamma)
    # away from the throttle stops: no effect, bounds parked 5 deg beyond gamma
    out, active, _ = sp.limit(gamma, gamma, vt_ref, vt_ref, 0.8, state)
    assert out == gamma and not active
    # full throttle, 5 kt slow and losing 1 ft/s^2: the climb bound heads for the sustainable angle ...
    vt = vt_ref - 5.0 * KT_TO_FPS
    state = (vt + 1.0 * sp.tau_s, state[1], state[2])          # filter state such that vt_dot = -1 ft/s^2
    want = math.asin(math.sin(gamma) + (-1.0 + sp.k_v_1_s * (vt - (vt_ref - 3.0 * KT_TO_FPS))) / G_FTPS2)
    assert math.degrees(want) == pytest.approx(2.01, abs=0.01)
    t, dt, lim = 0.0, 0.05, None
    while t < 30.0:
        lim, active, d = sp.limit(gamma, gamma, vt, vt_ref, 1.0, state)
        state = (state[0], state[1] + dt * d[1], state[2] + dt * d[2])
        assert abs(d[1]) <= math.radians(sp.rate_deg_s) + 1e-12  # ... at no more than 0.5 deg/s
        t += dt
    assert active and lim == pytest.approx(want, abs=1e-4)


def test_speed_protection_bad_setting_names_the_value():
    from autopilot.errors import UserInputError
    from autopilot.laws.common.speed_protection import SpeedProtection

    with pytest.raises(UserInputError, match=r"tau_s = -1\.0: must be > 0"):
        SpeedProtection(tau_s=-1.0)
    with pytest.raises(UserInputError, match=r"margin_kt = -2\.0: must be >= 0"):
        SpeedProtection(margin_kt=-2.0)
