"""Turbulence, wind, sensor noise: the robust configurations and the campaign harness, on JSBSim.

What is pinned (each figure measured on the full 200-flight campaigns, see the README's campaign section):

* a reused FDM does not carry the last flight's gust into the next one (JSBSim's Dryden filters keep their state);
* the steady wind is there *in trim* (JSBSim's run_ic zeroes a wind set before the trim);
* the robust laws keep a transient near zero g survivable (|det D| floor, the sign kept) and stay pure;
* small campaigns (6 flights per aircraft) of the shipped campaign files: moderate turbulence completes with the
  gamma deviation of a straight flight in the same air (the turn adds no coupling), and the calm file (noise,
  10 ms delay, wind <= 10 kt) meets gamma_per_bank <= 0.005 on every flight.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.campaign import flights as F
from autopilot.campaign.perturbations import draw
from autopilot.campaign.spec import load_campaign
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.models.derivatives import Derivatives

ROOT = Path(__file__).resolve().parents[1]
TURB = ROOT / "runs" / "campaigns" / "robust_turn90.toml"
CALM = ROOT / "runs" / "campaigns" / "robust_turn90_calm.toml"
C172P, F16 = tuple(range(0, 6)), tuple(range(100, 106))   # flight indices of each aircraft (100 per flight file)


# ------------------------------------------------------------------------------------------------ pure parts
def _f16_law(cfg: HostConfig) -> HostAutopilot:
    d = Derivatives.load(ROOT / "jsbsim_models" / "f16" / "derivatives.toml")
    lim = (SurfaceLimits(-0.436, 0.436, 1.45), SurfaceLimits(-0.375, 0.375, 1.25), SurfaceLimits(-0.524, 0.524, 1.3))
    return HostAutopilot(d, TrimCommands(elevator_rad=-0.02, throttle_norm=0.3, vt_fps=d.V0_fps,
                                         alpha_rad=d.alpha0_rad), lim, cfg)


def test_det_d_floor_keeps_the_inversion_finite_and_the_sign():
    """At n = +-0.01 g/V0 the law with det_floor_g = 0.2 inverts |n| = 0.2 g/V0 with the sign of n: its w2 is the
    unfloored law's scaled by 0.01 / 0.2 (same sign), and the host still sees the measured n."""
    for sign in (1.0, -1.0):
        w2s = {}
        for floor in (0.0, 0.2):
            # the track fade off: this is the inversion's floor alone (the fade: tests/test_law_sources.py)
            law = _f16_law(HostConfig(alpha_dot="measured", det_floor_g=floor, track_fade=None))
            gv = law.nominal.g_over_V
            phi, q = 0.3, 0.01
            n = sign * 0.01 * gv
            alpha_dot = q - (n - gv * math.cos(phi))  # q_w = q - alpha_dot
            s = (phi, 0.02, q, 0.0, law.trim.alpha_rad, alpha_dot, 0.0, 0.0, 0.0, 0.0, law.trim.vt_fps, 1e4)
            x = list(law.initial_state())
            x[law.state_names.index("w1_rad_s2")] = 0.01
            out, xd = law.step(s, tuple(x), 0.0, 0.0)
            assert out[law.output_names.index("n_rad_s")] == pytest.approx(n, rel=1e-9)
            assert all(math.isfinite(v) for v in out) and all(math.isfinite(v) for v in xd)
            w2s[floor] = out[law.output_names.index("w2_rad_s2")]
        assert w2s[0.2] == pytest.approx(w2s[0.0] * 0.01 / 0.2, rel=1e-9)
        assert abs(w2s[0.0]) > 1.0  # without the floor the inversion is 20 times larger


def test_direct_law_det_floor_reports_measured_n():
    d = Derivatives.load(ROOT / "jsbsim_models" / "c172p" / "derivatives.toml")
    lim = (SurfaceLimits(-0.49, 0.40), SurfaceLimits(-0.35, 0.26), SurfaceLimits(-0.28, 0.28))
    t = TrimCommands(elevator_rad=0.07, throttle_norm=0.6, vt_fps=d.V0_fps, alpha_rad=d.alpha0_rad)
    law = HostDirectAutopilot(d, t, lim, DirectHostConfig.robust())
    gv = law.law.gV
    x = list(law.initial_state())
    # measured alpha_dot with the robust blend: q_w = Z_alpha (alpha - alpha_t) + ... ; put n at +0.02 g/V0
    phi = 0.0
    alpha = t.alpha_rad + (0.02 * gv - gv) / law.law.constants.Z_alpha
    s = (phi, 0.0, 0.0, 0.0, alpha, 0.0, 0.0, 0.0, 0.0, 0.0, t.vt_fps, 4000.0)
    x[-1] = alpha  # filter settled: no correction term
    out, xd = law.step(s, tuple(x), 0.0, 0.0)
    assert out[law.output_names.index("n_rad_s")] == pytest.approx(0.02 * gv, rel=1e-6)
    assert all(math.isfinite(v) for v in out[:4])
    out2, xd2 = law.step(s, tuple(x), 0.0, 0.0)
    assert out2 == out and xd2 == xd  # pure
    # the floor acts (review finding: this test passed with det_floor_g = 0): the same law without it inverts
    # the small n and commands different surfaces
    import dataclasses
    bare = HostDirectAutopilot(d, t, lim, dataclasses.replace(DirectHostConfig.robust(), det_floor_g=0.0))
    out0, _ = bare.step(s, tuple(x), 0.0, 0.0)
    assert out0[law.output_names.index("n_rad_s")] == pytest.approx(0.02 * gv, rel=1e-6)
    assert max(abs(a - b) for a, b in zip(out0[:3], out[:3])) > 1e-6


# ------------------------------------------------------------------------------------------------ harness
def test_reused_fdm_does_not_carry_the_gust_into_the_next_flight():
    """Flight 2 of the turbulence campaign gives the same result flown first or after another turbulent flight
    (before the reset, 170 of 200 flights stopped within 0.1 s on the carried gust step)."""
    spec = load_campaign(TURB)
    F._FDMS.pop("c172p", None)
    first = F.fly_job(spec, 2)
    F.fly_job(spec, 3)
    again = F.fly_job(spec, 2)
    assert first["status"] == again["status"] == "completed"
    # within 1 % (measured 7e-4 relative: a fresh FDM and a reset one are not bit-identical); the carried gust
    # changed it by a factor (or stopped the flight at t = 0.025 s)
    assert again["gamma_per_bank"] == pytest.approx(first["gamma_per_bank"], rel=0.01)
    assert again["altitude_dev_ft"] == pytest.approx(first["altitude_dev_ft"], rel=0.01)


def test_wind_is_in_trim():
    """After _into_wind the aircraft flies on in trim in the moving air: airspeed, alpha and pitch rate steady over
    2 s, the atmosphere's wind the drawn one, the ground track drifted by the crosswind."""
    spec = load_campaign(CALM)
    d = draw(spec, 17)  # c172p, 9.4 kt from 138 deg
    assert d.wind_speed_kt > 9.0
    plan = F.offset_initial_condition(F.plan_for(spec, d), d)
    fdm = F._fdm(plan.aircraft, plan.dt_s)
    F._set_atmosphere(fdm, None, False)
    F._clean_ic(fdm, plan)
    fdm.trim(plan.altitude_ft, plan.speed_kcas, plan.gamma_deg, plan.heading_deg)
    vc0, alpha0 = fdm.get("velocities/vc-kts"), fdm.get("aero/alpha-rad")
    F._into_wind(fdm, d)
    w = d.wind_speed_kt * 1.6878098571
    a = math.radians(d.wind_from_deg)
    assert fdm.get("atmosphere/wind-north-fps") == pytest.approx(-w * math.cos(a), abs=1e-6)
    assert fdm.get("atmosphere/wind-east-fps") == pytest.approx(-w * math.sin(a), abs=1e-6)
    for _ in range(240):
        fdm.raw.run()
    assert abs(fdm.get("velocities/vc-kts") - vc0) < 0.01
    assert abs(fdm.get("aero/alpha-rad") - alpha0) < 1e-4
    assert abs(fdm.get("velocities/q-rad_sec")) < 1e-4
    track = fdm.get("flight-path/psi-gt-rad")
    heading = fdm.get("attitude/psi-rad")
    cross = -(-w * math.sin(a)) * math.cos(heading) + (-w * math.cos(a)) * math.sin(heading)  # wind from the right +
    drift = (track - heading + math.pi) % (2 * math.pi) - math.pi
    assert drift == pytest.approx(-math.atan2(cross, fdm.get("velocities/vt-fps")), abs=0.005)
    F._set_atmosphere(fdm, None, False)
    F._clean_ic(fdm, plan)


# ------------------------------------------------------------------------------------------------ campaigns
def _rows(path: Path, indices) -> list[dict]:
    spec = load_campaign(path)
    return [F.fly_job(spec, i) for i in indices]


@pytest.fixture(scope="module")
def turbulent_rows():
    return _rows(TURB, C172P + F16)


def test_moderate_turbulence_campaign_completes(turbulent_rows):
    """12 flights of robust_turn90.toml (10 % derivative errors, moderate turbulence, noise, 10 ms, wind): all
    complete (before: 20 of 200 in the full campaign). Measured on these 12: c172p gamma_per_bank 0.022-0.037,
    f16 0.005-0.006; the full campaign's p99 is 0.057 / 0.0088."""
    bad = [(r["index"], r["reason"]) for r in turbulent_rows if r["status"] != "completed"]
    assert not bad
    g = {ac: np.array([r["gamma_per_bank"] for r in turbulent_rows if r["aircraft"] == ac]) for ac in ("c172p", "f16")}
    assert np.max(g["c172p"]) < 0.06 and np.median(g["c172p"]) < 0.04
    assert np.max(g["f16"]) < 0.009 and np.median(g["f16"]) < 0.0075
    alt = np.array([r["altitude_dev_ft"] for r in turbulent_rows])
    assert np.max(alt) < 25.0


def test_turbulence_deviation_is_the_gust_response_not_coupling(turbulent_rows):
    """The same flights without the turn (same turbulence seed, same draw): gamma deviates as much or more, so the
    turn adds no measurable coupling; gamma_per_bank <= 0.005 would need a gust rejection the elevator does
    not have (c172p: a straight flight in this air alone gives about 1 deg of gamma, 0.025 of a 40-deg bank)."""
    from dataclasses import replace

    spec = load_campaign(TURB)
    ratios = []
    orig = F.plan_for
    try:
        F.plan_for = lambda s, d: replace(orig(s, d), commands=())
        for r in turbulent_rows[:3] + turbulent_rows[6:9]:
            s = F.fly_job(spec, r["index"])
            assert s["status"] == "completed"
            ratios.append(r["gamma_dev_deg"] / s["gamma_dev_deg"])
    finally:
        F.plan_for = orig
    assert max(ratios) < 1.2, ratios  # measured 0.56-1.01: the turn never deviates more than the straight flight


def test_calm_campaign_with_noise_delay_and_wind_meets_the_target():
    """12 flights of robust_turn90_calm.toml (noise, 10 ms delay, wind <= 10 kt, 10 % derivatives): every one
    completes with gamma_per_bank <= 0.005 (before: 139 of 200 completed, 45.5 % met it). Measured here: c172p
    0.0012-0.0017, f16 0.0004-0.0007."""
    rows = _rows(CALM, C172P + F16)
    assert all(r["status"] == "completed" for r in rows), [r["reason"] for r in rows]
    g = np.array([r["gamma_per_bank"] for r in rows])
    assert np.max(g) <= 0.0025, g
