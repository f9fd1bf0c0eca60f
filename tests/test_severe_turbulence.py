"""Severe turbulence (issue 12): the turbulence configurations' speed protection, the gamma check against the
protection's limited command, the zero-g stop only where the law inverts D; and, flown on JSBSim in the severe
campaign's own draws, that a straight flight through a near-zero-g gust completes and that a c172p left without its
speed protection in a long downdraft still stalls and stops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.conventions import G_FTPS2
from autopilot.host.monitor import LossOfControlMonitor, zero_g_stop_band
from autopilot.laws.common.speed_protection import SpeedProtection
from autopilot.laws.common.track_fade import TrackFade
from autopilot.laws.interface import SurfaceLimits

DT = 1.0 / 120.0
LIMITS = (SurfaceLimits(-0.4, 0.4), SurfaceLimits(-0.3, 0.3), SurfaceLimits(-0.5, 0.5))
I_REF = 4  # where the fake law's gamma_law_ref_rad output sits


class _ProtectedLaw:
    """A law whose outputs carry its own reference of the (speed-protection limited) gamma command."""

    output_names = ("elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm",
                    "gamma_law_ref_rad", "gust_north_fps", "gust_east_fps", "gust_down_fps")


def _snap(gamma):
    return (0.0, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, gamma, 0.0, 180.0, 4000.0)


def _first_stop(m, gammas, law_refs, gust_down_fps=40.0):
    for k, (g, lr) in enumerate(zip(gammas, law_refs)):
        r = m.check(k, _snap(g), (0.0, 0.0, 0.0, 1.0, lr, 0.0, 0.0, gust_down_fps))
        if r is not None:
            return k, r
    return None, None


def test_gamma_check_accepts_the_limited_command_and_stops_a_flight_off_both_references():
    """The file's command is level flight. Holding the speed protection's limited command 10 deg below it in a
    40-ft/s downdraft at 180 ft/s (12.7 deg of air-mass descent, beyond the climb performance) is not a loss of
    control; the same in still air (the protection limits for want of thrust) is, and so is 5 deg off both
    references for 3 s, after the check's 3-s persistence; a law without that output keeps the old check."""
    n = 1200
    m = LossOfControlMonitor(_ProtectedLaw(), LIMITS, DT, [0.0] * n, [0.0] * n, 180.0)
    dive = [-math.radians(10.0) * min(1.0, k / 240.0) for k in range(n)]  # the limited reference, reached in 2 s
    k, r = _first_stop(m, dive, dive)
    assert r is None
    m = LossOfControlMonitor(_ProtectedLaw(), LIMITS, DT, [0.0] * n, [0.0] * n, 180.0)
    k, r = _first_stop(m, dive, dive, gust_down_fps=0.0)
    assert r is not None and r.startswith("lost gamma command"), r
    m = LossOfControlMonitor(_ProtectedLaw(), LIMITS, DT, [0.0] * n, [0.0] * n, 180.0)
    # 5 deg below both from t = 1 s (deviations are taken about their value at t = 0)
    k, r = _first_stop(m, [d - (math.radians(5.0) if i >= 120 else 0.0) for i, d in enumerate(dive)], dive)
    assert r is not None and r.startswith("lost gamma command") and "below" in r, r
    assert 1.0 + 3.0 - 0.1 <= k * DT <= 1.0 + 3.0 + 0.15, (k * DT, r)

    class _Plain:
        output_names = ()

    m = LossOfControlMonitor(_Plain(), LIMITS, DT, [0.0] * n, [0.0] * n, 180.0)
    for k in range(n):
        r = m.check(k, _snap(-math.radians(4.0) if k >= 120 else 0.0), (0.0, 0.0, 0.0, 1.0))
        if r is not None:
            break
    assert r is not None and r.startswith("lost gamma command")


def test_turbulence_speed_protection_moves_at_its_load_factor_rate_and_never_steps():
    """rate_g: the bound tightens at rate_g g / V (0.3 g: 3.1 deg/s at 180 ft/s, 0.82 deg/s at 675 ft/s); the
    margin is margin_fraction of the reference airspeed; with smooth_release the limited command is continuous
    when the limit condition ends (the throttle leaves its stop) and relaxes at the same rate."""
    for vt_ref in (180.0, 675.0):
        sp = SpeedProtection(rate_g=0.3, smooth_release=True, margin_fraction=0.1)
        rate = 0.3 * G_FTPS2 / vt_ref
        state = sp.initial_state(vt_ref, 0.0)
        vt = 0.85 * vt_ref  # 15 % slow at full throttle: the climb bound tightens
        out_prev, dt, steps = 0.0, 0.01, 1500
        outs = []
        for i in range(steps):
            thr = 1.0 if i < 1000 else 0.9  # the throttle leaves its stop after 10 s
            out, active, xd = sp.limit(0.0, 0.0, vt, vt_ref, thr, state)
            assert -rate - 1e-12 <= xd[1] <= rate + 1e-12
            assert abs(out - out_prev) <= rate * dt + 1e-9  # never a step, either way
            out_prev = out
            outs.append(out)
            state = (state[0] + dt * xd[0], state[1] + dt * xd[1], state[2] + dt * xd[2])
        assert min(outs) < -math.radians(2.0)  # it did limit
        assert outs[-1] > outs[999]  # and relaxes once the condition has ended
        # the margin (without smooth release the bound applies only while its condition holds): 6 % slow at
        # full throttle is beyond half the 10 % margin and limits, 4 % slow does not
        hard = SpeedProtection(rate_g=0.3, margin_fraction=0.1)
        parked_low = (vt_ref, -0.05, -0.2)
        assert hard.limit(0.0, 0.0, 0.94 * vt_ref, vt_ref, 1.0, parked_low)[1]
        assert not hard.limit(0.0, 0.0, 0.96 * vt_ref, vt_ref, 1.0, parked_low)[1]
    # the default (calm-air) protection is unchanged: 0.5 deg/s, 3 kt, no smooth release
    d = SpeedProtection()
    assert (d.rate_g, d.margin_fraction, d.smooth_release, d.rate_deg_s, d.margin_kt) == (0.0, 0.0, False, 0.5, 3.0)


def test_zero_g_stop_only_where_the_law_inverts_d():
    """With a track fade (authority 0 below lo_g = 0.3 g) the zero-g stop's band (|n| below singular_tol_g) is
    empty; without the fade it is 0 .. singular_tol_g g/V0; a tolerance above lo_g keeps lo_g .. tol."""
    class _Nom:
        g_over_V = 0.18

    class _Law:
        def __init__(self, fade, tol):
            self.nominal = _Nom()
            self.config = type("C", (), {"singular_tol_g": tol, "track_fade": fade})()

    lo, hi = zero_g_stop_band(_Law(TrackFade(), 0.1))
    assert not any(lo < n < hi for n in np.linspace(0.0, 0.5 * 0.18, 200))
    lo, hi = zero_g_stop_band(_Law(None, 0.1))
    assert lo < 0.0 and hi == pytest.approx(0.018)
    lo, hi = zero_g_stop_band(_Law(TrackFade(lo_g=0.3, hi_g=0.6), 0.4))
    assert (lo, hi) == (pytest.approx(0.3 * 0.18), pytest.approx(0.4 * 0.18))


# ------------------------------------------------------------------ JSBSim, the severe campaign's own draws
def _severe():
    from pathlib import Path

    from autopilot.campaign.spec import load_campaign

    return load_campaign(Path(__file__).resolve().parents[1] / "runs" / "campaigns" / "turbulence_severe.toml")


def _fly(spec, draw_index, twin, autopilot="decoupling", table=None):
    from autopilot.campaign.flights import fly_one_draw

    return fly_one_draw(spec, draw_index, twin=twin, autopilot=autopilot, autopilot_table=table)


@pytest.mark.slow
@pytest.mark.jsbsim
def test_straight_737_twin_flies_through_a_near_zero_g_gust():
    """737 straight twin of severe draw 25: an updraft takes the load factor below 0.1 g (the law's singular
    tolerance) for about the 0.5 s that stopped the flight as a zero-g singularity before; the track fade has
    the track's authority at 0 there (|n| < 0.3 g), and the flight completes with gamma within 3 deg of its
    reference (measured 0.8 deg) and the bank within 10 deg of level."""
    res, host = _fly(_severe(), 25, twin=True)
    log = res.log
    gV = host.law.nominal.g_over_V
    n_g = np.abs(log.n_rad_s.to_numpy()) / gV
    dt = float(log.time_s.iloc[1] - log.time_s.iloc[0])
    low = n_g < host.law.config.singular_tol_g
    run = best = 0
    for v in low:
        run = run + 1 if v else 0
        best = max(best, run)
    # the near-zero-g gust is there: about 0.5 s below 0.1 g (the zero-g stop's 0.5 s; measured 0.49-0.51 s), and
    # the track without authority (below 0.3 g) the whole time
    assert best * dt > 0.4 and n_g.min() < 0.05, (best * dt, n_g.min())
    assert res.completed, res.stop_reason
    assert res.summary["gamma_dev_deg"] < 3.0 and res.summary["max_abs_bank_deg"] < 10.0, res.summary


@pytest.mark.slow
@pytest.mark.jsbsim
def test_c172p_downdraft_stall_stops_without_the_speed_protection_and_not_with_it():
    """c172p straight twin of severe draw 6: a downdraft of 40-60 ft/s for about 10 s. Without the speed
    protection the law holds altitude by trading airspeed (181 -> 70 ft/s) until a stall (alpha past 25 deg):
    that flight still stops, as a stall. With the turbulence configuration's protection it descends with the air
    (the gamma check follows the limited command) and keeps its airspeed above 1.1 times its measured 1-g stall
    speed (the stall-based protection lets it decay towards 1.3 V_s; measured 91.9 ft/s, 1.11 V_s = 82.8 ft/s x
    1.11, where the 20 %-of-reference protection held 0.60 of trim) and alpha below the c172p's CLmax alpha (16 deg)."""
    spec = _severe()
    bare, _ = _fly(spec, 6, twin=True, table={"speed_protection": False})
    assert not bare.completed and "stall" in bare.stop_reason, bare.stop_reason
    res, host = _fly(spec, 6, twin=True)
    assert res.completed, res.stop_reason
    vs = getattr(host.law, "inner", host.law)._speed_protection.stall_speed_fps  # noqa: SLF001 - what flew
    assert res.log.vt_fps.min() > 1.1 * vs, (res.log.vt_fps.min(), vs)
    assert math.degrees(res.log.alpha_rad.max()) < 16.0
    assert res.log.speed_limit_active.astype(bool).any()
