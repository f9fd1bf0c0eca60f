"""The bank protection's barrier against a rolling moment its model misses (issue 12, the c172p's lost-track stop
in severe turbulence, severe draw 4): the roll-disturbance observer lets the barrier hold the bank at its margin.

The barrier (:class:`autopilot.laws.common.track_fade.TrackFade`, ``bank_margin_deg``) asks the model's roll row for
a roll acceleration; the aircraft gets that plus what the model misses (dihedral in gust sideslip, ``L_r r``, gust
rolling moments: measured -0.75 rad/s^2 on average over the c172p's stop window). Here the plant is the model plus a
disturbance ``d`` (``phi'' = p_dot_cmd + d``), the track channel asks for far more roll than the margin allows
(a large track error), and the claims are the barrier's own closed loop: without the observer the bank settles at
``m + d / om^2`` (short of the margin by ``|d| / om^2``: 4.8 deg for -0.75 rad/s^2 at om = 3 rad/s), with it at the
margin, within what a first-order estimate at L = 9 rad/s leaves of a moving disturbance."""

from __future__ import annotations

import math

import numpy as np

import pytest

from autopilot.laws.common.track_fade import TURBULENCE_ROLL_OBSERVER_RAD_S, TrackFade

DT = 1.0 / 120.0
G_OVER_V = 32.174 / 176.7  # the c172p's trim, 1/s


def _fly(fade: TrackFade, d_of_t, t_end_s: float = 8.0, p_dot_track: float = 50.0):
    """Bank (rad) at every frame of the barrier's loop on ``phi'' = p_dot_cmd + d(t)`` (1 g, level reference)."""
    phi = p = w = 0.0
    out = []
    n = G_OVER_V  # 1 g: full authority (no fade)
    for k in range(int(round(t_end_s / DT))):
        t = k * DT
        d_hat = fade.roll_disturbance(w, p)
        cmd, s = fade.roll_command(p_dot_track, n, G_OVER_V, p, phi, 0.0, 0.0, 0.0, d_hat)
        assert s == 1.0
        w_dot = fade.roll_observer_rate(w, p, cmd)  # the model's roll acceleration of what flies: cmd
        p_dot = cmd + d_of_t(t)
        p += p_dot * DT
        phi += p * DT
        w += w_dot * DT
        out.append((t, phi, d_hat))
    return out


def test_barrier_without_observer_settles_short_of_its_margin_by_the_unmodelled_roll():
    """The physics of the stop: a PD barrier on a model without the disturbance holds ``m + d / om^2``."""
    fade = TrackFade(bank_margin_deg=10.0)
    d = -0.75
    end = _fly(fade, lambda t: d)[-1]
    expected = math.radians(10.0) + d / fade.bank_omega_rad_s ** 2
    assert math.degrees(end[1]) == pytest.approx(math.degrees(expected), abs=0.1)
    assert math.degrees(math.radians(10.0) - end[1]) > 4.5  # 4.8 deg short
    assert fade.roll_disturbance(1.0, 0.3) == 0.0 and fade.roll_observer_rate(1.0, 0.3, 2.0) == 0.0  # off


def test_barrier_with_observer_holds_the_margin_against_a_constant_and_a_moving_rolling_moment():
    """With the observer (L = 9 rad/s): within 0.3 deg of the 10-deg margin 2 s after the roll-in starts and
    after, against -0.75 rad/s^2 constant (measured 0.21 deg); against -0.75 + 0.75 sin(1 rad/s t) (a gust's rolling
    moment at 1 rad/s, the same size) within 0.6 deg (theory: the first-order estimate misses |0.75 j / (j + 9)| =
    0.083 rad/s^2, through the barrier's 1 / (s^2 + 6 s + 9) at 1 rad/s 0.48 deg; measured 0.48); never beyond the
    margin by more than that; the estimate within 2 % of a constant disturbance."""
    fade = TrackFade(bank_margin_deg=10.0, roll_observer_rad_s=TURBULENCE_ROLL_OBSERVER_RAD_S)
    m_deg = 10.0
    for d_of_t, tol in ((lambda t: -0.75, 0.3), (lambda t: -0.75 + 0.75 * math.sin(t), 0.6)):
        run = _fly(fade, d_of_t)
        late = [math.degrees(phi) for t, phi, _ in run if t >= 2.0]
        assert max(abs(b - m_deg) for b in late) < tol, (min(late), max(late))
        assert max(math.degrees(phi) for _, phi, _ in run) < m_deg + tol
    run = _fly(fade, lambda t: -0.75)
    assert run[-1][2] == pytest.approx(-0.75, rel=0.02)


def test_observer_does_not_move_the_bank_inside_the_margin():
    """Where the track channel asks for less than the margin, the barrier does not act: the command is the track
    channel's whatever the estimate (the observer only shifts the barrier's bounds)."""
    fade = TrackFade(bank_margin_deg=10.0, roll_observer_rad_s=TURBULENCE_ROLL_OBSERVER_RAD_S)
    for d_hat in (-1.0, 0.0, 1.0):
        cmd, _ = fade.roll_command(0.2, G_OVER_V, G_OVER_V, 0.0, math.radians(2.0), 0.0, 0.0, 0.0, d_hat)
        assert cmd == 0.2


# ------------------------------------------------------------------ JSBSim: the c172p in the severe campaign's gusts
def _displaced_track_flight(monkeypatch, draw_index: int, offset_deg: float):
    """The c172p's straight twin of severe draw ``draw_index`` with the law's psi command and reference displaced by
    ``offset_deg`` at engagement (the aircraft ``offset_deg`` left of where its track channel wants it, as a gust
    leaves it); the monitor's tracking stops are off for it (its reference is the file's command, not the
    displaced one); its attitude and bank stops stay."""
    from pathlib import Path

    from autopilot.campaign import flights
    from autopilot.campaign.flights import fly_one_draw
    from autopilot.campaign.spec import load_campaign

    class Displaced(flights.BankGuard):
        follows_reference = False

        def initial_state(self):
            x = list(self.inner.initial_state())
            x[4] += math.radians(offset_deg)  # psi_ref_rad of the direct law's state
            return tuple(x)

        def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):  # the command displaced with it
            return super().step(s, x, gamma_cmd_rad, psi_cmd_rad + math.radians(offset_deg))

    monkeypatch.setattr(flights, "BankGuard", Displaced)
    spec = load_campaign(Path(__file__).resolve().parents[1] / "runs" / "campaigns" / "turbulence_severe.toml")
    return fly_one_draw(spec, draw_index, twin=True)


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.parametrize("draw_index", [0, 1, 2, 4])
def test_c172p_closes_a_15_deg_track_error_at_the_bank_protections_margin_in_severe_gusts(monkeypatch, draw_index):
    """c172p, turbulence configuration, straight in the gusts of severe draws 0-2 and 4 (4: the draw whose turn
    stopped as lost track, 12.8 deg for 5 s, before the observer), the track 15 deg left of the law's command and
    reference at t = 0: the track channel asks for far more roll than the bank protection's 10-deg margin allows,
    and the barrier flies. Claims (each flight): until the error first closes to 2 deg, while it is above 5 deg, the
    bank is on average within 2.5 deg of the margin about the reference's level bank (measured on draws 0-5:
    8.6-9.0 deg; before the observer and the hold 8.3-9.1: in these straight flights the gusts' rolling moment
    averages out, the one-sided moment of the stop is the pure tests' case above); the error is below 10 deg within
    5 s (the monitor's persistence; measured 3.4-4.0 s) and below 2 deg within 10 s (6.8-8.5 s; at the margin's turn
    rate g tan(10 deg) / V = 1.9 deg/s 13 deg take 6.8 s); the track integrator, held while the barrier flies,
    leaves at most 5 deg of overshoot (measured 1.2-3.2 deg; before, winding up while the barrier flew, 14-17 deg:
    a second lost-track error the other way)."""
    res, host = _displaced_track_flight(monkeypatch, draw_index, 15.0)
    log = res.log
    assert res.completed, res.stop_reason
    t = log.time_s.to_numpy()
    e = np.degrees(np.angle(np.exp(1j * (log.psi_rad.to_numpy() - log.ctl_psi_ref_rad.to_numpy()))))
    bank = np.degrees(log.phi_rad.to_numpy())
    g_over_v = 32.174 / log.vt_fps.to_numpy()
    bank_ref = np.degrees(np.arctan(log.ctl_psi_ref_rate_rad_s.to_numpy() / g_over_v))
    t10 = float(t[np.argmax(e > -10.0)])
    t2 = float(t[np.argmax(e > -2.0)])
    rel = float((bank - bank_ref)[(e < -5.0) & (t < t2)].mean())
    overshoot = float(e[t > t2].max())
    assert abs(rel - 10.0) < 2.5, rel
    assert t10 <= 5.0 and t2 <= 10.0, (t10, t2)
    assert overshoot < 5.0, overshoot
