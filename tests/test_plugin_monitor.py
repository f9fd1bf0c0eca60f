"""The plugin's loss-of-control stops (fly's :class:`autopilot.host.monitor.LossOfControlMonitor` in its live-reference
mode): the live mode's checks on synthetic frames (fast), then the plugin on a user's c172p: a failed actuator and a
track command the aircraft cannot follow disengage with the monitor's reason (status -2), a normal step flight
completes and is held, an engagement in a steep turn does not trip the bank checks."""

from __future__ import annotations

import math

import pytest

from autopilot.host.monitor import LossOfControlMonitor
from autopilot.laws.interface import SurfaceLimits

DT = 1.0 / 120.0
LIMITS = (SurfaceLimits(-0.4, 0.4), SurfaceLimits(-0.3, 0.3), SurfaceLimits(-0.5, 0.5))
OUT = (0.0, 0.0, 0.0, 0.5)
VT = 170.0


class _Law:
    output_names = ()
    state_names = ("gamma_ref_rad", "psi_ref_rad", "psi_ref_rate_rad_s")


def _snap(phi=0.0, gamma=0.0, psi=0.0):
    return (phi, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, gamma, psi, VT, 4000.0)


def _first_stop(m, frames):
    for k, (snap, state) in enumerate(frames):
        r = m.check(k, snap, OUT, state)
        if r is not None:
            return k * DT, r
    return None


def test_live_track_reference_lost_after_5_s_off_by_more_than_10_deg():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    # the law's reference moves on (a 3 deg/s ramp from 1 s); the aircraft's track stays put
    frames = [(_snap(), (0.0, max(0.0, (k * DT - 1.0)) * math.radians(3.0), math.radians(3.0) * (k * DT > 1.0)))
              for k in range(int(20 / DT))]
    t, reason = _first_stop(m, frames)
    assert reason.startswith("lost track command: track")
    assert "left of its reference" in reason
    # 10 deg off at 1 + 10/3 s, then PSI_PERSIST_S = 5 s (checks at 10 Hz)
    assert t == pytest.approx(1.0 + 10.0 / 3.0 + 5.0, abs=0.15)
    # the same aircraft following the reference within 10 deg: no stop
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    assert _first_stop(m, [(_snap(psi=s[1] - math.radians(9.0) * (k > 120)), s)
                           for k, (_, s) in enumerate(frames)]) is None


def test_live_gamma_reference_lost_is_fly_s_criterion():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    frames = [(_snap(gamma=math.radians(-3.5)), (0.0, 0.0, 0.0)) for _ in range(int(5 / DT))]
    t, reason = _first_stop(m, [(_snap(), (0.0, 0.0, 0.0))] + frames)
    assert reason.startswith("lost gamma command: gamma 3.5 deg below its reference (> 3 deg) for 3.0 s")


def test_live_bank_needed_is_the_reference_s_turn_rate_so_far():
    """A turn in progress at engagement (the law's psi reference already turning at the bank's rate): a 50-deg
    bank is what the commands need, not a bank beyond them nor an upset; the same bank with the reference not
    turning is one."""
    rate = 32.174 * math.tan(math.radians(50.0)) / VT
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, rate))
    assert math.degrees(m.phi_need_rad) == pytest.approx(50.0, abs=1e-9)
    assert math.degrees(m.phi_upset_rad) == pytest.approx(80.0)
    frames = [(_snap(phi=math.radians(52.0), psi=k * DT * rate), (0.0, k * DT * rate, rate)) for k in range(1200)]
    assert _first_stop(m, frames) is None
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    t, reason = _first_stop(m, [(_snap(phi=math.radians(52.0)), (0.0, 0.0, 0.0))] * 1200)
    assert reason.startswith("bank beyond command: |bank| 52 deg > 15 deg") and t == pytest.approx(1.9, abs=0.11)
    # the need is a running maximum: after the turn, the turn's bank is still within the need
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    frames = [(_snap(phi=math.radians(30.0)), (0.0, 0.0, rate if k < 240 else 0.0)) for k in range(1200)]
    assert _first_stop(m, frames) is None


def test_continue_from_carries_the_persistence_over_a_rebuild():
    m = LossOfControlMonitor.live(_Law(), LIMITS, DT, VT, state0=(0.0, 0.0, 0.0))
    frames = [(_snap(gamma=math.radians(-4.0)), (0.0, 0.0, 0.0))] * int(2.0 / DT)
    assert _first_stop(m, [(_snap(), (0.0, 0.0, 0.0))] + frames) is None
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
    # measured 2026-12-15: gamma 0.009 deg, track 0.014 deg off the law's references, bank 16 deg
    assert s["completed"] and s["held"], s["engagements"][0]["held_reason"]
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
