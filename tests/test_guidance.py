"""Guidance modes: altitude hold/select and heading select (pure), and both in front of the host law on JSBSim."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.conventions import G_FTPS2, RAD_PER_DEG
from autopilot.errors import UserInputError
from autopilot.laws.common import guidance as gd


def test_altitude_command_linear_then_limited():
    # 80 ft low at 180 ft/s with tau 8 s: h_dot_c = 10 ft/s -> gamma_c = asin(10/180)
    g = gd.altitude_gamma_cmd_rad(3920.0, 4000.0, 180.0, 8.0, 5.0 * RAD_PER_DEG)
    assert g == pytest.approx(math.asin(10.0 / 180.0), rel=1e-12)
    # 2000 ft high: limited at -5 deg exactly
    assert gd.altitude_gamma_cmd_rad(6000.0, 4000.0, 180.0, 8.0, 5.0 * RAD_PER_DEG) == pytest.approx(
        -5.0 * RAD_PER_DEG, abs=1e-12)
    assert gd.altitude_gamma_cmd_rad(4000.0, 4000.0, 180.0, 8.0, 0.1) == 0.0


def test_heading_select_rate_is_bank_limited_and_short_way_round():
    v = 179.0
    top = G_FTPS2 * math.tan(30.0 * RAD_PER_DEG) / v
    assert gd.bank_limited_rate_rad_s(v, 30.0 * RAD_PER_DEG) == pytest.approx(top, rel=1e-12)
    assert gd.heading_select_rate_rad_s(0.0, math.pi / 2, v, 30.0 * RAD_PER_DEG, 2.0) == pytest.approx(top)
    # 350 deg from 10 deg: turn left (-20 deg the short way)
    r = gd.heading_select_rate_rad_s(10.0 * RAD_PER_DEG, 350.0 * RAD_PER_DEG, v, 30.0 * RAD_PER_DEG, 2.0)
    assert r == pytest.approx(-top)
    # inside the capture zone: err / capture_s
    r = gd.heading_select_rate_rad_s(0.0, 0.01, v, 30.0 * RAD_PER_DEG, 2.0)
    assert r == pytest.approx(0.005, rel=1e-9)


def test_heading_select_ramp_integrates_to_target_without_overshoot():
    v, dt = 179.0, 0.01
    psi = 0.0
    for _ in range(3000):
        psi += dt * gd.heading_select_rate_rad_s(psi, math.pi / 2, v, 30.0 * RAD_PER_DEG, 2.0)
        assert psi <= math.pi / 2 + 1e-12
    assert psi == pytest.approx(math.pi / 2, abs=1e-3)


def test_from_table_errors_name_key():
    with pytest.raises(UserInputError, match="unknown key 'bank_deg'.*allowed: altitude_hold"):
        gd.from_table({"bank_deg": 30})
    with pytest.raises(UserInputError, match="bank_max_deg = 70"):
        gd.from_table({"heading_select": True, "bank_max_deg": 70})
    with pytest.raises(UserInputError, match="altitude_hold = 'yes'"):
        gd.from_table({"altitude_hold": "yes"})
    alt, hdg = gd.from_table({"altitude_ft": 4200, "heading_select": True, "bank_max_deg": 25})
    assert alt.altitude_ft == 4200.0 and hdg.bank_max_rad == pytest.approx(25 * RAD_PER_DEG)


class _Echo:
    """A stand-in inner law: outputs the commands it receives."""

    state_names = ("a",)
    output_names = ("gamma_c", "psi_c")

    def initial_state(self):
        return (0.0,)

    def step(self, s, x, gc, pc):
        return (gc, pc), (0.0,)


def test_guided_law_replaces_commands():
    law = gd.GuidedLaw(_Echo(), gd.AltitudeHold(4100.0), gd.HeadingSelect(), h0_ft=4000.0, psi0_rad=0.0)
    assert law.state_names == ("a", "psi_select_cmd_rad")
    s = (0.0,) * 10 + (180.0, 4000.0)
    out, xd = law.step(s, law.initial_state(), 0.3, math.pi / 2)
    assert out[0] == pytest.approx(math.asin(100.0 / 8.0 / 180.0))  # gamma from the altitude error, not 0.3
    assert out[1] == 0.0  # ramp starts at psi0
    assert xd[-1] == pytest.approx(gd.bank_limited_rate_rad_s(180.0, 30 * RAD_PER_DEG))


@pytest.mark.jsbsim
def test_guided_flight_c172x_altitude_select_and_heading_select():
    """c172x (bare) with the host's direct law: select 4200 ft and track 90 deg from a step command.

    Measured: altitude 4199.86-4199.93 ft over the last 5 s, bank peak 26.5 deg (the 5 deg/s selected ramp is
    below the 5.9 deg/s bank-limited rate), track 90.000 deg, gamma command at its 5 deg limit in the climb."""
    from autopilot.host import flight
    from autopilot.host import wiring
    from autopilot.scenarios.flight_file import parse_flight

    plan = parse_flight({"aircraft": "c172x", "duration_s": 60.0,
                         "initial": {"altitude_ft": 4000.0, "speed_kcas": 100.0},
                         "command": [{"t_s": 2.0, "psi_deg": 90.0, "rate_deg_s": 5.0}]}, name="guided")
    alt, hdg = gd.AltitudeHold(4200.0), gd.HeadingSelect(30.0 * RAD_PER_DEG)
    base = wiring.factory()

    def factory(d, tc, limits, *rest):
        return gd.GuidedLaw(base(d, tc, limits, *rest), alt, hdg, h0_ft=4000.0, psi0_rad=tc.psi_rad)

    host = flight.prepare(replace(plan, derivatives="auto"), law_factory=factory)
    res = flight.fly(host)
    log = res.log
    assert res.completed, res.stop_reason
    assert log.h_ft.iloc[-1] == pytest.approx(4200.0, abs=3.0)
    assert np.degrees(log.phi_rad.abs().max()) < 31.5
    assert np.degrees(log.psi_rad.iloc[-1]) == pytest.approx(90.0, abs=0.5)
    assert np.degrees(log.gamma_guidance_cmd_rad.max()) <= 5.0 + 1e-9


@pytest.mark.jsbsim
def test_guidance_from_flight_file(tmp_path):
    """``[guidance]`` in a flight file: heading select makes a 90-deg step at 25 deg of bank at most; altitude hold
    keeps 4000 ft. Measured on c172p (direct law): bank peak 25.3 deg, altitude within 0.024 ft, track 90.000 deg."""
    from autopilot.host import flight
    from autopilot.host import wiring
    from autopilot.scenarios.flight_file import load_flight, parse_flight

    p = tmp_path / "g.toml"
    p.write_text('aircraft = "c172p"\nduration_s = 45\n[initial]\naltitude_ft = 4000\nspeed_kcas = 100\n'
                 '[[command]]\nt_s = 2\npsi_deg = 90\nrate_deg_s = 9\n'
                 '[guidance]\naltitude_hold = true\nheading_select = true\nbank_max_deg = 25\n')
    plan = load_flight(p)
    assert dict(plan.guidance) == {"altitude_hold": True, "heading_select": True, "bank_max_deg": 25}
    assert "guidance" in plan.as_dict()
    res = flight.fly(wiring.prepare(plan, inner_loop="auto"))
    assert res.completed, res.stop_reason
    log = res.log
    assert np.degrees(log.phi_rad.abs().max()) == pytest.approx(25.0, abs=1.0)
    assert (log.h_ft - 4000.0).abs().max() < 1.0
    assert np.degrees(log.psi_rad.iloc[-1]) == pytest.approx(90.0, abs=0.5)
    with pytest.raises(UserInputError, match=r"\[guidance\]: unknown key 'bank'"):
        parse_flight({"aircraft": "c172p", "duration_s": 5, "initial": {"altitude_ft": 4000, "speed_kcas": 100},
                      "guidance": {"bank": 3}})


@pytest.mark.jsbsim
def test_guided_flight_scored_against_guidance_commands():
    """A ``[guidance]`` flight is scored against the commands the law flies (``*_guidance_cmd_rad``), not the flight
    file's: heading select on a step to 90 deg at 30 deg of bank (c172p, direct law). Scored against the flight
    file's ramp this flight read psi_dev 11.8 deg (c172p-turn90 with heading select: 20.8); against the guidance
    command it is 0.015 deg (gamma_dev 0.003 deg)."""
    from autopilot.host import wiring
    from autopilot.host import flight
    from autopilot.scenarios.flight_file import parse_flight

    plan = parse_flight({"aircraft": "c172p", "duration_s": 30.0,
                         "initial": {"altitude_ft": 4000.0, "speed_kcas": 100.0},
                         "command": [{"t_s": 2.0, "psi_deg": 90.0, "rate_deg_s": 5.945}],
                         "guidance": {"heading_select": True, "bank_max_deg": 30}}, name="guided-score")
    res = flight.fly(wiring.prepare(plan, inner_loop="auto"))
    assert res.completed, res.stop_reason
    log = res.log
    assert np.allclose(log.psi_ref_rad.iloc[0], log.psi_guidance_cmd_rad.iloc[0])
    assert res.summary["psi_dev_deg"] < 0.1
    assert res.summary["gamma_dev_deg"] < 0.02
