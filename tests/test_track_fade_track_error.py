"""The track fade's roll hold holds the bank the track error asks for (issue 12, severe c172p draw 4): pure
function tests of :class:`autopilot.laws.common.track_fade.TrackFade`, no JSBSim."""

from __future__ import annotations

import math

import pytest

from autopilot.errors import UserInputError
from autopilot.laws.common.track_fade import TURBULENCE_BANK_MARGIN_DEG, TrackFade

DEG = math.pi / 180.0
G_OVER_V = 32.174 / 172.0  # c172p at the stop's 172 ft/s


def _fly_hold(fade, psi_err0_rad, load_g, t_end_s, dt_s=0.005, turn=True):
    """The roll hold on a rigid roll axis (phi'' = p_dot) with the track turning as the level turn at the current
    bank, psi_err' = (g/V) tan(phi) (reference rate 0), the track channel's own command 0: returns the histories of
    bank and track error."""
    phi = p = 0.0
    e = psi_err0_rad
    phis, errs = [], []
    for _ in range(int(t_end_s / dt_s)):
        p_dot, s = fade.roll_command(0.0, load_g * G_OVER_V, G_OVER_V, p, phi, 0.0, 0.0, 0.0, e)
        p += p_dot * dt_s
        phi += p * dt_s
        if turn:
            e += G_OVER_V * math.tan(phi) * dt_s
        phis.append(phi)
        errs.append(e)
    return phis, errs, s


def test_faded_roll_hold_banks_toward_the_track_within_the_margin_and_closes_the_error():
    """With the track channel faded out (0.1 g: s = 0) and the track 15 deg left of its reference (the stop's), the
    hold banks right, never beyond 0.8 of the 10-deg margin (+0.05 deg for the critically damped approach), and the
    error closes: under 2 deg after 30 s (a pure first-order lag at 0.5 rad/s, saturated at 8 deg of bank first:
    g tan(8 deg)/V = 1.5 deg/s closes 15 deg in ~10 s, the linear tail then 0.5 rad/s). Without the correction
    (track_omega 0, the hold about the reference bank as before) the wings stay level and the error does not close
    at all, to 1e-9."""
    fade = TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG)
    phis, errs, s = _fly_hold(fade, -15.0 * DEG, 0.1, 30.0)
    assert s == 0.0
    assert max(phis) > 7.5 * DEG  # it banks toward the track (right), to the track bank
    assert max(phis) <= 0.8 * TURBULENCE_BANK_MARGIN_DEG * DEG + 0.05 * DEG
    assert min(phis) >= -1.0 * DEG  # the roll-out past level: the 2 rad/s hold lags the 0.5 rad/s track loop
    assert abs(errs[-1]) < 2.0 * DEG
    assert max(errs) < 0.5 * DEG  # the error overshoots zero by less than 0.5 deg

    old = TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG, track_omega_rad_s=0.0)
    phis0, errs0, _ = _fly_hold(old, -15.0 * DEG, 0.1, 30.0)
    assert max(abs(x) for x in phis0) < 1e-9 and errs0[-1] == pytest.approx(-15.0 * DEG, abs=1e-9)


def test_track_bank_is_the_level_turn_bank_for_the_closing_rate_in_the_linear_range():
    """A small error (1 deg, inside the clip) held with no turning: the bank settles at atan(-k e / (g/V)) (the
    level-turn bank for psi_dot = -k e), to 0.5 %; sign mirrored for the mirrored error."""
    fade = TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG)
    for e in (1.0 * DEG, -1.0 * DEG):
        phis, _errs, _ = _fly_hold(fade, e, 0.0, 12.0, turn=False)
        want = math.atan(-fade.track_omega_rad_s * e / G_OVER_V)
        assert abs(want) < 0.8 * TURBULENCE_BANK_MARGIN_DEG * DEG
        assert phis[-1] == pytest.approx(want, rel=5e-3)


def test_track_error_changes_nothing_at_full_authority():
    """Above hi_g (s = 1) the track error is not used: without the bank protection the track channel's command
    comes back unchanged, with it the same command as with no track error (calm-air floats bit-identical)."""
    for fade in (TrackFade(), TrackFade(bank_margin_deg=10.0)):
        for load in (0.6, 1.0, 2.5, -1.0):
            a = fade.roll_command(0.3, load * G_OVER_V, G_OVER_V, 0.05, 0.1, 0.02, 0.0, 0.0, 0.2)
            b = fade.roll_command(0.3, load * G_OVER_V, G_OVER_V, 0.05, 0.1, 0.02, 0.0, 0.0, 0.0)
            assert a == b and a[1] == 1.0
    assert TrackFade().roll_command(0.3, G_OVER_V, G_OVER_V, 0.05, 0.1, 0.02, 0.0, 0.0, 0.2) == (0.3, 1.0)


def test_track_correction_parameters_are_checked():
    with pytest.raises(UserInputError, match="track_omega_rad_s"):
        TrackFade(track_omega_rad_s=-0.1)
    with pytest.raises(UserInputError, match="track_bank_deg"):
        TrackFade(track_bank_deg=50.0)
