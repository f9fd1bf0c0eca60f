"""Flight in turbulence (issue 12): seeded Dryden gusts, straight twins in the same air, the coupling against the
twin, the fair fight and the measured-acceleration form.

What is pinned:

* the Dryden filters give MIL-F-8785C's intensities (the variance of the exact discretization is sigma^2) and the
  Fig. 7 / low-altitude scales as JSBSim codes them;
* the same seed gives bit-identical gusts; the host's gusts along a turn and along its straight twin are the same
  (0 ft/s apart), while JSBSim's own model with the same seed is not (its filters use the current airspeed and
  altitude: measured 0.2-1.4 ft/s apart over 40 s, benchmarks/study_jsbsim_turbulence.py);
* a small twin campaign: the coupling figures with a stated tolerance;
* the moment residual of the incremental form is zero on the model and the disturbance in surface units off it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from autopilot.campaign.spec import load_campaign
from autopilot.errors import UserInputError
from autopilot.models import turbulence as T

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------------------------ pure parts
def test_dryden_variance_is_the_mil_spec_intensity():
    """Over 400 correlation times the sample rms of u, v, w is sigma within 8 % (statistical error of the
    estimate about 5 %); a filter that lost its sqrt(T) scaling would be off by a factor."""
    V, h = 400.0, 8000.0
    g = T.dryden_gusts(5, 120 * 1800, 1.0 / 120.0, V, h, 4, 30 * 1.6878, 0.0)
    sc = g.scales
    assert sc.L_u_ft == sc.L_w_ft == 1750.0
    assert sc.sigma_w_fps == pytest.approx(np.interp(8000.0, T.POE_ALTITUDES_FT, T.POE_SIGMA_FPS[4]))
    for series, sigma in ((g.u_fps, sc.sigma_u_fps), (g.v_fps, sc.sigma_v_fps), (g.down_fps, sc.sigma_w_fps)):
        assert np.std(series[120 * 60:]) == pytest.approx(sigma, rel=0.08)


def test_low_altitude_scales_follow_mil_f_8785c():
    """Below 1000 ft: L_w = h, L_u = h / (0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20 (Figs. 10-11)."""
    sc = T.scales(500.0, 4, 50.0)
    k = 0.177 + 0.000823 * 500.0
    assert sc.L_w_ft == 500.0 and sc.L_u_ft == pytest.approx(500.0 / k ** 1.2)
    assert sc.sigma_w_fps == pytest.approx(5.0) and sc.sigma_u_fps == pytest.approx(5.0 / k ** 0.4)


def test_same_seed_same_gusts_other_seed_other_gusts():
    a = T.dryden_gusts(11, 2400, 1 / 120, 170.0, 4000.0, 4, 50.0, 0.3)
    b = T.dryden_gusts(11, 2400, 1 / 120, 170.0, 4000.0, 4, 50.0, 0.3)
    c = T.dryden_gusts(12, 2400, 1 / 120, 170.0, 4000.0, 4, 50.0, 0.3)
    assert np.array_equal(a.north_fps, b.north_fps) and np.array_equal(a.down_fps, b.down_fps)
    assert np.max(np.abs(a.down_fps - c.down_fps)) > 1.0
    assert a.north_fps[0] == a.east_fps[0] == a.down_fps[0] == 0.0   # from rest: the trimmed aircraft


def test_moment_residual_is_zero_on_the_model_and_the_disturbance_off_it():
    """On the model's own q_dot, p_dot the residual is 0; with an extra pitching acceleration d it is -d / Mbar_de
    (the surface that cancels it)."""
    from autopilot.laws.common.incremental import MomentResidual
    from autopilot.models.derivatives import Derivatives

    c = Derivatives.load(ROOT / "jsbsim_models" / "c172p" / "derivatives.toml").ideal(rudder="yaw-moment")
    res = MomentResidual(c)
    q_w, q, p, phi, de, da = 0.02, 0.05, -0.1, 0.4, 0.01, -0.02
    q_dot = c.Mbar_q * q + c.Mbar_qw * q_w + c.Mbar_phi * (math.cos(phi) - 1) + c.Mbar_de * de
    p_dot = c.Lbar_p * p + c.Lbar_phi * math.sin(phi) + c.Lbar_da * da
    assert res.residual(q_w, q, p, phi, de, da, q_dot, p_dot) == pytest.approx((0.0, 0.0), abs=1e-12)
    r_e, r_a = res.residual(q_w, q, p, phi, de, da, q_dot + 0.3, p_dot - 0.2)
    assert r_e == pytest.approx(-0.3 / c.Mbar_de) and r_a == pytest.approx(0.2 / c.Lbar_da)


def test_campaign_keys_are_checked(tmp_path):
    base = {"flights": [str(ROOT / "runs" / "turn90.toml")], "n_per_flight": 2}
    for extra, word in (({"twins": "yes"}, "twins"), ({"autopilots": ["decoupling", "autopid"]}, "autopilots"),
                        ({"autopilots": ["classical"], "autopilot": "classical"}, "one of the two"),
                        ({"perturbations": {"turbulence_source": "fgfs"}}, "turbulence_source"),
                        ({"perturbations": {"sensor_noise": {"ang_accel_deg_s2": -1}}}, "ang_accel_deg_s2")):
        p = tmp_path / "c.toml"
        p.write_text(tomli_w.dumps({**base, **extra}))
        with pytest.raises(UserInputError, match=word):
            load_campaign(p)
    p.write_text(tomli_w.dumps({**base, "autopilots": ["decoupling", "classical", "stock"], "twins": True}))
    spec = load_campaign(p)
    assert spec.n_draws == 2 and spec.n_flights == 6
    # every autopilot flies every draw, the autopilots of a draw one after the other
    assert [spec.job(i) for i in range(6)] == [(0, "decoupling"), (0, "classical"), (0, "stock"),
                                               (1, "decoupling"), (1, "classical"), (1, "stock")]


# ------------------------------------------------------------------------------------------------ on JSBSim
def _spec(tmp_path, flight: str, source: str, duration_s: float = 20.0, **pert):
    p = tmp_path / f"twins_{source}.toml"
    p.write_text(tomli_w.dumps({"name": "twins", "flights": [str(ROOT / flight)], "n_per_flight": 1, "seed": 7,
                                "duration_s": duration_s, "twins": True,
                                "perturbations": {"turbulence": "moderate", "turbulence_source": source, **pert}}))
    return load_campaign(p)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_twin_flies_the_same_gusts_along_its_path(tmp_path):
    """f16 turn90 (52 deg of bank) and its straight twin: with the host's gusts the logged gust vectors are
    identical at every frame; JSBSim's own milspec model with the same seed drifts apart as the airspeed does.
    The same flight flown twice gives the same gusts bit for bit (and the same flight to 1e-3 ft)."""
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw
    from autopilot.host.gusts import GUST_OUTPUTS

    spec = _spec(tmp_path, "runs/turn90.toml", "host")
    d = draw(spec, 0)
    plan = F.plan_for(spec, d)
    turn, _ = F.fly_draw(spec, d, plan, "decoupling")
    twin, _ = F.fly_draw(spec, d, F.twin_plan(plan), "decoupling")
    again, _ = F.fly_draw(spec, d, plan, "decoupling")
    cols = list(GUST_OUTPUTS)
    assert turn.completed and twin.completed
    assert np.array_equal(turn.log[cols].to_numpy(), twin.log[cols].to_numpy())
    assert np.array_equal(turn.log[cols].to_numpy(), again.log[cols].to_numpy())
    # a trim on a reused FDM differs from the last one in the 9th digit (the gusts take the trim airspeed to
    # 0.001 ft/s, so they do not): the flights agree to well below a foot
    assert np.max(np.abs(turn.log.h_ft.to_numpy() - again.log.h_ft.to_numpy())) < 1e-3
    assert float(np.sqrt(np.mean(turn.log[cols].to_numpy() ** 2))) > 2.0       # the air is not calm
    assert turn.log.phi_rad.abs().max() > math.radians(45)                    # and the paths differ
    spec_j = _spec(tmp_path, "runs/turn90.toml", "jsbsim")
    dj = draw(spec_j, 0)
    tj, _ = F.fly_draw(spec_j, dj, plan, "decoupling")
    wj, _ = F.fly_draw(spec_j, dj, F.twin_plan(plan), "decoupling")
    F._set_atmosphere(F._FDMS["f16"], None, False)
    mismatch = np.max(np.abs(tj.log[cols].to_numpy() - wj.log[cols].to_numpy()))
    assert 0.01 < mismatch < 2.0, mismatch   # measured 0.05 ft/s over these 20 s (0.23 over 40 s)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_small_twin_campaign_coupling(tmp_path):
    """One draw each of c172p and f16 turn90 (20 s, moderate host gusts, 10 % derivative errors) with twins,
    through the campaign runner: every flight and twin completes, the twins flew the same air (mismatch 0), and
    the coupling against the twin is below the turn's own gamma/bank (the twin explains part of the deviation).
    Tolerances from the measured values (c172p 0.0077, f16 0.0032 here, seeded; README for the campaigns):
    coupling <= 0.012 (c172p) and <= 0.005 (f16); coupling altitude <= 5 ft (measured 0.4, 1.2)."""
    from autopilot.campaign.runner import run_campaign

    p = tmp_path / "c.toml"
    p.write_text(tomli_w.dumps({"name": "small", "flights": [str(ROOT / "runs/compare/c172p_turn90.toml"),
                                                             str(ROOT / "runs/turn90.toml")],
                                "n_per_flight": 1, "seed": 3, "duration_s": 20.0, "twins": True,
                                "perturbations": {"turbulence": "moderate", "turbulence_source": "host",
                                                  "derivative_error": 0.1}}))
    res = run_campaign(load_campaign(p), tmp_path / "out", workers=1, progress=False)
    t = res.table.set_index("aircraft")
    assert (t.status == "completed").all(), t.reason.tolist()
    assert (t.twin_gust_mismatch_fps == 0.0).all()
    assert t.loc["c172p", "coupling_gamma_per_bank"] <= 0.012
    assert t.loc["f16", "coupling_gamma_per_bank"] <= 0.005
    assert (t.coupling_altitude_ft <= 5.0).all()
    assert "coupling_gamma_per_bank" in res.report["groups"]["f16"]["percentiles"]
    assert (tmp_path / "out" / "histograms.png").is_file()


@pytest.mark.jsbsim
@pytest.mark.slow
def test_incremental_form_halves_the_jet_gust_response(tmp_path):
    """f16 straight flight in moderate gusts (20 s, same seed): the measured-acceleration form cuts the altitude
    deviation to at most 0.75 of the decoupling law's (measured 0.49 here; 0.49-0.55 on f16, 737, T38 over 30 s)."""
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw

    spec = _spec(tmp_path, "runs/turn90.toml", "host")
    d = draw(spec, 0)
    plan = F.twin_plan(F.plan_for(spec, d))
    base, _ = F.fly_draw(spec, d, plan, "decoupling")
    inc, host = F.fly_draw(spec, d, plan, "incremental")
    F._set_atmosphere(F._FDMS["f16"], None, False)
    assert base.completed and inc.completed
    assert "indi_de_rad" in host.law.state_names
    assert inc.summary["altitude_dev_ft"] <= 0.75 * base.summary["altitude_dev_ft"], (
        inc.summary["altitude_dev_ft"], base.summary["altitude_dev_ft"])
