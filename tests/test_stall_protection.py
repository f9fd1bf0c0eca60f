"""The turbulence configurations' speed protection on the stall margin (issue 12): the stall measured on the model's
own lift curve, the stall-based climb bound of :class:`SpeedProtection`, and, flown on JSBSim in the campaigns' own
draws, a c172x that holds its altitude in a moderate downdraft within its excess thrust (as the classical baseline
does) and descends with the air in a severe one beyond it, keeping alpha below its stall alpha."""

from __future__ import annotations

import math

import pytest

from autopilot.conventions import G_FTPS2, KT_TO_FPS
from autopilot.laws.common.speed_protection import TURBULENCE_STALL_FACTOR, SpeedProtection


def _fly_state(sp, vt, vt_dot, thr=1.0, phi=0.0, gamma=0.0, gamma_cmd=0.0, vt_ref=180.0, seconds=3.0, dt=0.01,
               load_g=1.0):
    """The limited command after ``seconds`` at airspeed ``vt`` decaying at ``vt_dot`` (the filter's state set to
    give that rate), gamma held."""
    state = sp.initial_state(vt_ref, gamma)
    out = gamma_cmd
    for _ in range(int(seconds / dt)):
        s = (vt - vt_dot * sp.tau_s, state[1], state[2])  # the filter's vt_dot = (vt - vt_filt) / tau
        out, active, xd = sp.limit(gamma_cmd, gamma, vt, vt_ref, thr, s, phi, load_g)
        state = (s[0], state[1] + dt * xd[1], state[2] + dt * xd[2])
    return out, active


def test_stall_based_bound_allows_a_slow_decay_far_from_the_floor_and_limits_a_fast_one():
    """V_s = 71 ft/s (the c172x at 4000 ft), floor 1.3 V_s = 92 ft/s, k_v = 0.2 1/s, reference 180 ft/s: at full
    throttle, once 20 % below the reference (144 ft/s), the speed may decay at most at k_v (V - floor). At 120 ft/s
    a decay of 3.7 ft/s^2 (the moderate downdraft of draw 123, allowance 5.6) is not limited; 15 ft/s^2 at 140 ft/s
    (allowance 9.6) is, by (vt_dot + allowance) / g once the bound has caught up; above the trigger (165 ft/s) and
    below the throttle stop nothing is limited; the floor grows with sqrt(n) at the level turn's load factor (60 deg
    of bank: 1.41 x)."""
    sp = SpeedProtection(rate_g=0.3, smooth_release=True, margin_fraction=0.2, trigger_fraction=1.0,
                         stall_factor=1.3, stall_speed_fps=71.0, stall_rate_g=0.5)
    assert not _fly_state(sp, 120.0, -3.7)[1]
    assert not _fly_state(sp, 165.0, -15.0)[1]
    out, active = _fly_state(sp, 140.0, -15.0, seconds=12.0)
    allowance = 0.2 * (140.0 - 1.3 * 71.0)
    assert active and out == pytest.approx(math.asin((-15.0 + allowance) / G_FTPS2), abs=2e-3)
    assert not _fly_state(sp, 140.0, -15.0, thr=0.95)[1]
    # load factor: at 60 deg of bank the floor is 92 sqrt(2) = 130.5 ft/s, so 120 ft/s is below it
    out, active = _fly_state(sp, 120.0, 0.0, phi=math.radians(60.0))
    assert active and out < 0.0
    assert not _fly_state(sp, 135.0, 0.0, phi=math.radians(60.0))[1]
    # the gusts' load: with stall_gust_factor 1 the floor is at least the stall speed at the measured load factor
    # (2.5 g: 112 ft/s, above the 92 of 1.3 V_s at 1 g)
    gust = SpeedProtection(rate_g=0.3, smooth_release=True, margin_fraction=0.2, trigger_fraction=1.0,
                           stall_factor=1.3, stall_speed_fps=71.0, stall_rate_g=0.5, stall_gust_factor=1.0)
    assert not _fly_state(gust, 105.0, 0.0, load_g=1.0)[1]
    out, active = _fly_state(gust, 105.0, 0.0, load_g=2.5, seconds=12.0)
    assert active and out == pytest.approx(math.asin(0.2 * (105.0 - 71.0 * math.sqrt(2.5)) / G_FTPS2), abs=2e-3)
    # without a measured stall speed it is the reference-margin form (20 % below the reference)
    ref = SpeedProtection(rate_g=0.3, smooth_release=True, margin_fraction=0.2, trigger_fraction=1.0,
                          stall_factor=1.3)
    assert not _fly_state(ref, 165.0, -15.0)[1]
    assert _fly_state(ref, 140.0, 0.0)[1] and not _fly_state(sp, 140.0, 0.0)[1]


def test_stall_based_bound_moves_at_its_load_factor_rate_at_the_current_airspeed():
    """While it limits, the climb bound tightens at stall_rate_g g / V with V the current airspeed (below the
    reference): 0.5 g at 100 ft/s is 9.2 deg/s, where 0.3 g at the reference airspeed's 180 ft/s gives 3.1."""
    sp = SpeedProtection(rate_g=0.3, smooth_release=True, margin_fraction=0.2, trigger_fraction=1.0,
                         stall_factor=1.3, stall_speed_fps=71.0, stall_rate_g=0.5)
    state = sp.initial_state(180.0, 0.0)
    s = (100.0 + 20.0, state[1], state[2])  # 20 ft/s^2 of decay at 100 ft/s: far beyond the allowance
    _out, _active, xd = sp.limit(0.0, 0.0, 100.0, 180.0, 1.0, s, 0.0)
    assert xd[1] == pytest.approx(-0.5 * G_FTPS2 / 100.0)
    with pytest.raises(Exception):
        SpeedProtection(stall_factor=0.9)


def _fly_series(sp, vt_series, dt=0.01, vt_ref=180.0, gamma=0.0, gamma_cmd=0.0):
    """The limited commands along an airspeed history (full throttle, gamma held), the filter integrated."""
    state = sp.initial_state(vt_series[0], gamma)
    state = (vt_series[0], state[1], state[2])
    outs = []
    for vt in vt_series:
        out, _active, xd = sp.limit(gamma_cmd, gamma, vt, vt_ref, 1.0, state, 0.0, 1.0)
        state = (state[0] + dt * xd[0], state[1] + dt * xd[1], state[2] + dt * xd[2])
        outs.append(out)
    return outs


def test_turbulence_allowance_eases_a_horizontal_gusts_limit_and_keeps_a_severe_deficits():
    """c172x, V_s 71 ft/s, floor 92 ft/s, full throttle at 118 ft/s (1.6 V_s, the 20 % trigger long passed), the
    energy deficit of a moderate downdraft (-2 ft/s^2) plus a u gust taking 11 ft/s off in 1.2 s and giving it back
    (moderate draw 123 at 31 s): with the calm allowance (k_v 0.2) the bound limits the command by 3.4 deg (flown:
    3.45); with the turbulence configuration's k_v = 0.25 (an allowance 1.15 ft/s^2 larger, 2 deg of gamma) by at
    least 0.5 deg less (2.6 deg; flown, this halves the flight's altitude deviation, 8.2 -> 4.0 ft, the law's
    reference following a shallower, shorter dip). A severe deficit (12 ft/s^2 from 140 ft/s) is limited by both,
    the turbulence one at most 0.3 s later and, 4 s in, within 1.5 deg."""
    from autopilot.laws.common.speed_protection import TURBULENCE_STALL_K_V_1_S

    kw = dict(rate_g=0.3, smooth_release=True, margin_fraction=0.2, trigger_fraction=1.0, stall_factor=1.3,
              stall_speed_fps=71.0, stall_rate_g=0.5)
    calm = SpeedProtection(**kw)
    turb = SpeedProtection(k_v_1_s=TURBULENCE_STALL_K_V_1_S, **kw)
    dt = 0.01
    t = [k * dt for k in range(int(8.0 / dt))]
    # 3 s of the deficit alone (the filter settled), then the gust's dip: a raised cosine of 11 ft/s over 2.4 s
    gust = [(-5.5 * (1.0 - math.cos(2.0 * math.pi * (x - 3.0) / 2.4)) if 3.0 <= x <= 5.4 else 0.0) for x in t]
    vt = [118.0 - 2.0 * (x - 3.0) + g for x, g in zip(t, gust)]
    lim_calm = math.degrees(min(_fly_series(calm, vt, dt)))
    lim_turb = math.degrees(min(_fly_series(turb, vt, dt)))
    assert lim_calm < -2.5, lim_calm
    assert lim_calm + 0.5 < lim_turb <= 0.0, (lim_calm, lim_turb)  # -2.6: the bound moves for a shorter time
    severe = [140.0 - 12.0 * max(0.0, x - 1.0) for x in t[:int(5.0 / dt)]]
    oc, ot = _fly_series(calm, severe, dt), _fly_series(turb, severe, dt)
    first = [next(i for i, o in enumerate(out) if o < -math.radians(1.0)) * dt for out in (oc, ot)]
    assert 0.0 <= first[1] - first[0] <= 0.3, first  # 0.26 s: the larger allowance is crossed later
    assert abs(math.degrees(ot[-1] - oc[-1])) < 1.5, (math.degrees(ot[-1]), math.degrees(oc[-1]))


# ------------------------------------------------------------------ JSBSim
@pytest.mark.jsbsim
def test_stall_point_from_the_lift_curve():
    """c172p at 4000 ft / 100 KCAS: the lift curve's maximum is the model's stall onset (<alphalimits> 0.28 rad =
    16.0 deg, where its CLwbh table peaks), C_Lmax 1.49 (table 1.47 plus the elevator's share), and the 1-g stall
    speed about the POH's 48 KCAS (measured 49.1 KTAS, about 46 KCAS; within 10 %). The 737 has no <alphalimits>: its
    first lift maximum (13.1 deg, C_L 1.19). The measurement leaves the trim as it was (gust 0, integration on,
    the state bit-identical on the 737)."""
    from autopilot.host.jsbsim_adapter import FDM

    f = FDM("c172p")
    tr = f.trim(4000.0, 100.0)
    sp = f.stall_point()
    assert math.degrees(sp.alpha_rad) == pytest.approx(16.0, abs=0.3)
    assert sp.cl_max == pytest.approx(1.49, abs=0.03)
    sigma = f.get("atmosphere/rho-slugs_ft3") / 0.0023769
    vs_kcas = sp.stall_speed_fps * math.sqrt(sigma) / KT_TO_FPS
    assert vs_kcas == pytest.approx(48.0, rel=0.10), vs_kcas
    assert sp.stall_speed_fps == pytest.approx(tr.vt_fps * math.sqrt(sp.cl_trim / sp.cl_max))
    assert f.get("atmosphere/gust-down-fps") == 0.0 and not f.raw.integration_suspended()
    g = FDM("737")
    g.trim(20000.0, 300.0)
    before = g.state_array()
    s7 = g.stall_point()
    assert (g.state_array() == before).all()
    assert math.degrees(s7.alpha_rad) == pytest.approx(13.1, abs=0.5) and s7.cl_max == pytest.approx(1.19, abs=0.05)


def _fly(campaign, draw_index, twin, autopilot="decoupling", table=None):
    from pathlib import Path

    from autopilot.campaign.flights import fly_one_draw
    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(Path(__file__).resolve().parents[1] / "runs" / "campaigns" / f"{campaign}.toml")
    return fly_one_draw(spec, draw_index, twin=twin, autopilot=autopilot, autopilot_table=table)


@pytest.mark.slow
@pytest.mark.jsbsim
def test_c172x_holds_altitude_in_a_moderate_downdraft_within_its_stall_margin():
    """Moderate draw 123 (the c172x turn90): a downdraft of 20-32 ft/s for about 15 s at 100 KCAS, full throttle.
    The airspeed decays to about 110 ft/s (1.55 V_s; the classical baseline's 105) and the stall-based protection
    lets it (its floor is 1.3 V_s = 92 ft/s once the turn is done): altitude held within 5 ft (measured 4.0 ft; with
    the calm allowance k_v 0.2, 8.2 ft: a u gust at 31 s read as a decay beyond the allowance; with the
    20 %-of-reference protection 147 ft; the classical baseline 9.9 ft; the protection off 1.95 ft)."""
    res, host = _fly("turbulence_moderate", 123, twin=False)
    law = getattr(host.law, "inner", host.law)
    vs = law._speed_protection.stall_speed_fps  # noqa: SLF001 - the stall speed that flew
    assert 65.0 < vs < 77.0, vs  # the c172x's measured 1-g stall speed at 4000 ft (71 ft/s)
    assert res.completed, res.stop_reason
    assert res.summary["altitude_dev_ft"] < 5.0, res.summary["altitude_dev_ft"]
    assert res.log.vt_fps.min() > TURBULENCE_STALL_FACTOR * vs


@pytest.mark.slow
@pytest.mark.jsbsim
def test_c172x_descends_with_a_severe_downdraft_and_keeps_its_stall_margin():
    """Severe draw 45, straight twin: a downdraft building to 60-77 ft/s within 3 s and held for 10 s, far
    beyond the c172x's excess thrust. The protection gives up altitude (more than 100 ft; measured 340 ft) and
    keeps alpha below the stall alpha of the lift curve (16 deg; measured 11.7) and the airspeed above 1.1 V_s
    (measured 86 ft/s, 1.2 V_s); without the protection the same flight stalls and stops."""
    res, host = _fly("turbulence_severe", 45, twin=True)
    law = getattr(host.law, "inner", host.law)
    vs = law._speed_protection.stall_speed_fps  # noqa: SLF001
    assert res.completed, res.stop_reason
    assert res.log.gust_down_fps.max() > 60.0
    assert res.summary["altitude_dev_ft"] > 100.0
    assert math.degrees(res.log.alpha_rad.max()) < 16.0
    assert res.log.vt_fps.min() > 1.1 * vs
    bare, _ = _fly("turbulence_severe", 45, twin=True, table={"speed_protection": False})
    assert not bare.completed and "stall" in bare.stop_reason, bare.stop_reason
