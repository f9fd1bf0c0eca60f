"""The plugin's loss-of-control stops (fly's :class:`autopilot.host.monitor.LossOfControlMonitor` in its live-reference
mode): the live mode's checks on synthetic frames (fast), then the plugin on a user's c172p: a failed actuator and a
track command the aircraft cannot follow disengage with the monitor's reason (status -2), a normal step flight
completes and is held, an engagement in a steep turn does not trip the bank checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot import metrics
from autopilot.host.monitor import CommandReference, LossOfControlMonitor, reference_coefficients
from autopilot.laws.interface import SurfaceLimits

DT = 1.0 / 120.0
LIMITS = (SurfaceLimits(-0.4, 0.4), SurfaceLimits(-0.3, 0.3), SurfaceLimits(-0.5, 0.5))
OUT = (0.0, 0.0, 0.0, 0.5)
VT = 170.0


class _Law:
    output_names = ()
    state_names = ("gamma_ref_rad", "psi_ref_rad", "psi_ref_rate_rad_s")


class _ProtectedLaw(_Law):
    """A law with a speed protection (its own limited reference an output) flown in host gusts (``gust_down_fps``)."""
    output_names = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle_norm", "gamma_law_ref_rad", "gust_down_fps")


def _snap(phi=0.0, gamma=0.0, psi=0.0):
    return (phi, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, gamma, psi, VT, 4000.0)


def _first_stop(m, frames, out=OUT):
    """``frames``: (snapshot, (gamma_cmd, psi_cmd)) per frame, the commands as given."""
    for k, (snap, cmd) in enumerate(frames):
        r = m.check(k, snap, out, None, *cmd)
        if r is not None:
            return k * DT, r
    return None


def test_live_reference_is_fly_s_eq31_response_of_the_commands_as_given():
    """The monitor's live reference (:class:`CommandReference`, Euler at the frame as the laws integrate theirs)
    against fly's profile reference (:func:`autopilot.metrics.reference_response`, exact for ramps) of the same
    commands: a gamma ramp 0 -> 10 deg at 1 deg/s and a track ramp 0 -> 90 deg at 3 deg/s, from rest."""
    n = int(60 / DT)
    t = np.arange(n) * DT
    g_cmd = np.radians(np.clip(t - 2.0, 0.0, 10.0))
    p_cmd = np.radians(np.clip(3.0 * (t - 1.0), 0.0, 90.0))
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    for k in range(n):
        m.check(k, _snap(), OUT, None, g_cmd[k], p_cmd[k])
    ref = np.array(m.reference_rows)
    kg, kp = reference_coefficients(_Law())
    # first-order Euler at 120 Hz: a lag of about dt/2 on the reference's rate (1 and 3 deg/s): 0.004 / 0.013 deg;
    # 0.01 / 0.03 deg allows twice that
    assert np.max(np.abs(ref[:, 0] - metrics.reference_response(t, g_cmd, kg))) < math.radians(0.01)
    assert np.max(np.abs(ref[:, 3] - metrics.reference_response(t, p_cmd, kp))) < math.radians(0.03)


def test_live_track_reference_lost_after_5_s_off_by_more_than_10_deg():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    # the track command ramps at 3 deg/s from 1 s; the aircraft's track stays put
    n = int(20 / DT)
    t = np.arange(n) * DT
    p_cmd = np.radians(3.0) * np.maximum(0.0, t - 1.0)
    frames = [(_snap(), (0.0, p_cmd[k])) for k in range(n)]
    t_stop, reason = _first_stop(m, frames)
    assert reason.startswith("lost track command: track")
    assert "left of its reference" in reason
    # 10 deg off where the Eq. 31 response of the ramp (fly's) is 10 deg, then PSI_PERSIST_S = 5 s (10 Hz checks)
    p_ref = metrics.reference_response(t, p_cmd, reference_coefficients(_Law())[1])
    t10 = t[np.argmax(p_ref > math.radians(10.0))]
    assert t_stop == pytest.approx(t10 + 5.0, abs=0.15)
    # the same aircraft following the reference within 9 deg: no stop
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    assert _first_stop(m, [(_snap(psi=p_ref[k] - math.radians(9.0) * (k > 120)), c)
                           for k, (_, c) in enumerate(frames)]) is None


def test_live_gamma_reference_lost_is_fly_s_criterion():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    frames = [(_snap(gamma=math.radians(-3.5)), (0.0, 0.0)) for _ in range(int(5 / DT))]
    t, reason = _first_stop(m, [(_snap(), (0.0, 0.0))] + frames)
    assert reason.startswith("lost gamma command: gamma 3.5 deg below its reference (> 3 deg) for 3.0 s")


def test_live_gamma_is_scored_against_the_command_not_the_law_s_limited_reference():
    """The review's finding: a climb command beyond the thrust, the law's (speed-protection limited) reference
    following the aircraft at 6.5 deg while 10 deg is commanded. Scored against the law's own reference it never
    stopped; against the commands' it stops 3 s after gamma is 3 deg below. Flown in host gusts, the limited
    reference is fly's alternative only within what the air explains: a 5 ft/s downdraft (1.7 deg at 170 ft/s,
    so 3 + 1.7 deg allowed) explains 3.5 deg (no stop), still air does not."""
    g = math.radians(6.5)
    frames = [(_snap(gamma=g), (math.radians(10.0), 0.0)) for _ in range(int(20 / DT))]
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(g, 0.0, 0.0))
    t, reason = _first_stop(m, frames, out=(0.0, 0.0, 0.0, 1.0))
    assert reason.startswith("lost gamma command: gamma 3.5 deg below its reference (> 3 deg) for 3.0 s"), reason
    # the reference passes 9.5 deg (3 deg above 6.5) within about 1.3 s of the 3.5-deg step (poles 3, 3 +- 3j)
    assert 3.0 < t < 3.0 + 1.5
    m = LossOfControlMonitor.live(_ProtectedLaw(), LIMITS, DT, VT, state0=(g, 0.0, 0.0))
    assert _first_stop(m, frames, out=(0.0, 0.0, 0.0, 1.0, g, 5.0)) is None
    m = LossOfControlMonitor.live(_ProtectedLaw(), LIMITS, DT, VT, state0=(g, 0.0, 0.0))
    t, reason = _first_stop(m, frames, out=(0.0, 0.0, 0.0, 1.0, g, 0.0))
    assert reason.startswith("lost gamma command: gamma 3.5 deg below"), reason


def test_live_bank_needed_is_the_reference_s_turn_rate_so_far():
    """A turn in progress at engagement (the law's psi reference already turning at the bank's rate, the track
    command leading it by the ramp lag (b/a) rate as the plugin sets it): a 50-deg bank is what the commands need,
    not a bank beyond them nor an upset; the same bank with the reference not turning is one."""
    rate = 32.174 * math.tan(math.radians(50.0)) / VT
    _c, b, a = reference_coefficients(_Law())[1]
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, rate))
    assert math.degrees(m.phi_need_rad) == pytest.approx(50.0, abs=1e-9)
    assert math.degrees(m.phi_upset_rad) == pytest.approx(80.0)
    frames = [(_snap(phi=math.radians(52.0), psi=k * DT * rate), (0.0, (k * DT + b / a) * rate))
              for k in range(1200)]
    assert _first_stop(m, frames) is None
    assert m.reference_rows[-1][3] == pytest.approx(1199 * DT * rate, abs=1e-9)  # the ramp kept exactly
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    t, reason = _first_stop(m, [(_snap(phi=math.radians(52.0)), (0.0, 0.0))] * 1200)
    assert reason.startswith("bank beyond command: |bank| 52 deg > 15 deg") and t == pytest.approx(1.9, abs=0.11)
    # the need is a running maximum: after the turn (the command stops at 2 s), its bank is still within the need
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, rate))
    p_cmd = [(min(k, 240) * DT + b / a) * rate for k in range(1200)]
    follow = CommandReference.from_state(_Law(), DT, (0.0, 0.0, rate))
    frames = [(_snap(phi=math.radians(30.0), psi=follow.step(0.0, p_cmd[k])[3]), (0.0, p_cmd[k]))
              for k in range(1200)]
    assert _first_stop(m, frames) is None


def test_continue_from_carries_the_persistence_over_a_rebuild():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    frames = [(_snap(gamma=math.radians(-4.0)), (0.0, 0.0))] * int(2.0 / DT)
    assert _first_stop(m, [(_snap(), (0.0, 0.0))] + frames) is None
    m2 = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    m2.continue_from(m)  # a re-identification after 2 s of the 3 s
    t, reason = _first_stop(m2, frames)
    assert reason.startswith("lost gamma command") and t == pytest.approx(1.0, abs=0.11)


# ---------------------------------------------------------------------------------------------- JSBSim flights
HZ = 120


def _user_c172p(phi_deg=0.0):
    jsbsim = pytest.importorskip("jsbsim")
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.load_model("c172p")
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"], fdm["ic/psi-true-deg"] = 4000.0, 100.0, 0.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    return fdm


def _fly(ap, seconds, at=None):
    for k in range(int(round(seconds * HZ))):
        if at is not None and k in at:
            at[k]()
        ap.run()
        if not ap.active:
            break


@pytest.mark.jsbsim
@pytest.mark.slow
def test_failed_aileron_in_a_turn_stops_with_the_roll_channel_saturated():
    """A roll-trim runaway (fcs/roll-trim-cmd-norm to +1: the aileron summer's other input hard over, the law's
    aileron command alone cannot roll left any more) 2 s after engagement, in a commanded left turn."""
    import autopilot

    fdm = _user_c172p()
    ap = autopilot.attach(fdm)
    assert ap.engage(), ap.status_reason

    def fail():
        fdm["fcs/roll-trim-cmd-norm"] = 1.0
        ap.command(psi_deg=270.0, rate_deg_s=5.0)

    _fly(ap, 30, at={2 * HZ: fail})
    # measured 2026-12-15: aileron command at its lower limit from t = 2.1 s, stop at 7.1 s
    assert ap.status == -2 and fdm["ap/decoupling/status"] == -2 and fdm["ap/decoupling/active"] == 0
    assert "roll channel saturated: aileron command at its lower limit" in ap.status_reason
    s = ap.summary()
    assert not s["completed"] and not s["held"]
    assert s["engagements"][0]["stop_reason"].startswith("roll channel saturated")
    assert s["engagements"][0]["held_reason"].startswith("not completed (roll channel saturated")
    t_stop = ap.log().time_s.iloc[-1]
    assert 2.0 + 5.0 <= t_stop <= 2.0 + 5.0 + 0.5  # saturated at once, SATURATION_PERSIST_S later
    assert fdm["fcs/aileron-cmd-norm"] == pytest.approx(float(ap.log().aileron_cmd_norm.iloc[-1]))  # left as it was


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_track_command_the_aircraft_cannot_follow_stops_with_a_departure():
    """A 180-deg track change ramped at 60 deg/s (the bank it needs: 79 deg at 100 KCAS) departs; before the
    monitor the plugin flew on ('completed')."""
    import autopilot

    fdm = _user_c172p()
    ap = autopilot.attach(fdm)
    assert ap.engage(), ap.status_reason
    _fly(ap, 30, at={2 * HZ: lambda: ap.command(psi_deg=180.0, rate_deg_s=60.0)})
    # measured 2026-12-15: sideslip departure at 12.3 s (|beta| 14.8 deg, bank 74 deg)
    assert ap.status == -2
    reason = ap.status_reason.split(": ", 1)[1]
    assert reason.startswith(("sideslip departure", "attitude upset", "bank beyond command", "lost track command",
                              "roll channel saturated", "yaw channel saturated")), reason
    assert not ap.summary()["completed"]


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_normal_step_flight_completes_and_is_held():
    import autopilot

    fdm = _user_c172p()
    ap = autopilot.attach(fdm)
    assert ap.engage(), ap.status_reason
    _fly(ap, 30, at={2 * HZ: lambda: ap.command(gamma_deg=2.0, psi_deg=30.0)})
    s = ap.summary()
    assert ap.status == 1 and ap.active, ap.status_reason
    # measured 2026-12-15: gamma 0.009 deg, track 0.014 deg off the commands' references, bank 16 deg
    assert s["completed"] and s["held"], s["engagements"][0]["held_reason"]
    # no speed-protection limit: the commands' reference is the law's own to rounding (the same Euler steps)
    log = ap.log()
    assert not log.speed_limit_active.any()
    assert float(np.max(np.abs(log.gamma_ref_rad - log.ctl_gamma_ref_rad))) < 1e-9
    assert float(np.max(np.abs(log.psi_ref_rad - log.ctl_psi_ref_rad))) < 1e-9
    assert s["max_abs_bank_deg"] > 10.0


@pytest.mark.jsbsim
@pytest.mark.slow
def test_engagement_in_a_45_deg_bank_turn_does_not_trip():
    """A 45-deg bank (the user's own aileron loop) at engagement: a turn in progress at the bank's coordinated rate;
    45 deg is beyond 15 deg + 0 and within 15 deg of the 60-deg upset limit of a straight flight, so the checks need
    the bank of the live reference's turn rate from the first frame."""
    import autopilot

    fdm = _user_c172p()
    ap = autopilot.attach(fdm)
    a0 = fdm["fcs/aileron-cmd-norm"]
    for _ in range(int(15 * HZ)):
        e = 50.0 - fdm["attitude/phi-deg"]
        fdm["fcs/aileron-cmd-norm"] = max(-1.0, min(1.0, a0 + 0.02 * e - 0.01 * fdm["velocities/p-rad_sec"] * 57.3))
        fdm["fcs/elevator-cmd-norm"] = -0.25  # enough pull to keep the nose from dropping far
        ap.run()
    phi0 = fdm["attitude/phi-deg"]
    assert 40.0 < phi0 < 55.0  # measured 45.8 deg (a P loop's steady error)
    assert ap.engage(), ap.status_reason
    assert math.degrees(ap._monitor.phi_need_rad) == pytest.approx(abs(phi0), abs=0.5)
    _fly(ap, 10)
    assert ap.status == 1 and ap.active, ap.status_reason
    assert fdm["attitude/phi-deg"] == pytest.approx(phi0, abs=5.0)  # still turning
    assert ap.summary()["completed"]


@pytest.mark.jsbsim
@pytest.mark.slow
def test_cli_verdict_is_the_same_for_a_flight_file_and_a_script(tmp_path, capsys):
    """``autopilot fly``: exit 0 for a completed flight (no loss-of-control stop), and a printed ``held`` verdict with
    its reason when not held: a flight file and a JSBSim script alike. The c172x take-off script completes with a
    2.04-deg sideslip (measured 2026-12-15), over the held tolerance of 2 deg: "completed, not held"."""
    from autopilot.cli import main
    from autopilot.scenarios.flight_file import RUNS_DIR

    assert main(["fly", str(RUNS_DIR / "c172p-turn90.toml"), "--out", str(tmp_path / "a"), "--no-plots",
                 "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.split() == ["held", "True"] for line in lines), lines
    assert not any(line.startswith("held_reason") for line in lines)
    assert main(["fly", str(RUNS_DIR / "c172x-takeoff-engage.xml"), "--out", str(tmp_path / "b"), "--no-plots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.split() == ["completed", "True"] for line in lines), lines
    assert any(line.split() == ["held", "False"] for line in lines), lines
    reason = next(line for line in lines if line.startswith("held_reason"))
    assert "max_abs_beta_deg" in reason and "> 2" in reason


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_climb_beyond_the_thrust_stops_as_fly_stops_it():
    """The review's reproducer: c172p at 4000 ft / 100 KCAS, gamma commanded to 10 deg at 1 deg/s from t = 2 s
    (beyond its thrust: the speed protection limits the law's command to 6.4-6.7 deg). Scored against the law's
    limited reference the plugin read "completed, held"; against the commands' reference it stops with fly's
    reason. Measured 2026-12-15: fly 27.90 s, plugin 27.94 s (both "gamma 4.5 deg below its reference (> 3 deg) for
    3.0 s; throttle at its upper stop"). Allowed: 0.5 s (fly checks at 10 Hz from t = 0, the plugin from its
    engagement frame; the plugin's law is identified at the measured state, fly's at the trim)."""
    import autopilot
    from autopilot.host import flight, wiring
    from autopilot.scenarios.flight_file import parse_flight

    plan = parse_flight({"aircraft": "c172p", "duration_s": 60,
                         "initial": {"altitude_ft": 4000, "speed_kcas": 100, "heading_deg": 0, "gamma_deg": 0},
                         "command": [{"t_s": 2, "gamma_deg": 10, "rate_deg_s": 1.0}]}, name="climb10")
    res = flight.fly(wiring.prepare(plan))
    assert not res.completed and res.stop_reason.startswith("lost gamma command: gamma"), res.stop_reason
    t_fly = float(res.log.time_s.iloc[-1])

    fdm = _user_c172p()
    ap = autopilot.attach(fdm)
    assert ap.engage(), ap.status_reason
    _fly(ap, 60, at={2 * HZ: lambda: ap.command(gamma_deg=10.0, rate_deg_s=1.0)})
    assert ap.status == -2, ap.status_reason
    reason = ap.status_reason.split(": ", 1)[1]
    assert reason.startswith("lost gamma command: gamma") and "below its reference (> 3 deg) for 3.0 s" in reason
    assert "throttle at its upper stop" in reason and "throttle at its upper stop" in res.stop_reason
    log = ap.log()
    assert float(log.time_s.iloc[-1]) == pytest.approx(t_fly, abs=0.5)
    s = ap.summary()
    assert not s["completed"] and not s["held"]
    assert s["gamma_dev_deg"] > 3.0  # scored against the commands' reference, not the law's limited one
    assert float(np.max(np.abs(log.gamma_ref_rad - log.ctl_gamma_ref_rad))) > math.radians(3.0)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_engagement_while_rolling_starts_the_roll_observer_at_a_zero_estimate():
    """Review finding 4: the turbulence configuration's roll-disturbance observer (``d_hat = L p - w``) started at
    ``w = 0``, so an engagement while rolling began with ``d_hat = L p`` (here 9 x 0.30 rad/s = 2.7 rad/s^2, a
    bank-barrier shift of 17 deg at omega = 3 rad/s) whatever the air did; the plugin now sets ``w = L p``
    (:meth:`TrackFade.roll_observer_state`): the estimate starts at zero, as fly's does from its trim."""
    import autopilot

    fdm = _user_c172p()
    ap = autopilot.attach(fdm, turbulence=True)
    a0 = fdm["fcs/aileron-cmd-norm"]
    for _ in range(int(20 * HZ)):  # the user's own roll-in, engaged at 15 deg of bank (measured p 17 deg/s)
        fdm["fcs/aileron-cmd-norm"] = a0 + 0.3
        ap.run()
        if fdm["attitude/phi-deg"] > 15.0:
            break
    p0 = fdm["velocities/p-rad_sec"]
    assert math.degrees(p0) > 10.0
    assert ap.engage(), ap.status_reason
    fade = ap.law.config.track_fade
    assert fade.roll_observer_rad_s > 0.0
    _fly(ap, 2)
    assert ap.status == 1 and ap.active, ap.status_reason
    log = ap.log()
    d0 = fade.roll_disturbance(float(log.ctl_roll_observer_rad_s2.iloc[0]), float(log.p_rad_s.iloc[0]))
    assert abs(d0) < 1e-9 < fade.roll_observer_rad_s * abs(p0) - 1.5  # not L p (> 1.5 rad/s^2)
