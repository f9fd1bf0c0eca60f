"""The classical baseline (bank-to-heading, gamma PI with roll-to-pitch compensation, yaw damper): pure-law
figures and a c172x 90-deg turn on JSBSim."""

from __future__ import annotations

import math

import pytest

from autopilot.conventions import G_FTPS2, RAD_PER_DEG
from autopilot.errors import UserInputError
from autopilot.laws.baseline import classical
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.models.derivatives import Derivatives
from autopilot.host.variants import MODELS_DIR

D = Derivatives.load(MODELS_DIR / "c172x" / "derivatives.toml")
TRIM = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.003, throttle_norm=0.6, vt_fps=179.0,
                    gamma_rad=0.0, psi_rad=0.0, alpha_rad=0.014)
LIMITS = (SurfaceLimits(-0.34, 0.34), SurfaceLimits(-0.305, 0.305), SurfaceLimits(-0.279, 0.279))


def _snap(phi=0.0, p=0.0, q=0.0, r=0.0, gamma=0.0, psi=0.0, vt=179.0):
    return (phi, p, q, r, 0.014, 0.0, 0.0, 0.0, gamma, psi, vt, 4000.0)


def test_trim_in_trim_out():
    law = classical.ClassicalAutopilot(D, TRIM, LIMITS)
    out, xd = law.step(_snap(), law.initial_state(), 0.0, 0.0)
    assert out[:4] == pytest.approx((TRIM.elevator_rad, TRIM.aileron_rad, TRIM.rudder_rad, TRIM.throttle_norm),
                                    abs=1e-15)
    assert xd == pytest.approx((0.0,) * 6, abs=1e-15)


def test_roll_to_pitch_term_is_level_turn_pitch_rate():
    law = classical.ClassicalAutopilot(D, TRIM, LIMITS)
    phi = 30.0 * RAD_PER_DEG
    out, _ = law.step(_snap(phi=phi), law.initial_state(), 0.0, 0.0)
    rtp = out[classical.OUTPUT_NAMES.index("roll_to_pitch_rad_s")]
    assert rtp == pytest.approx(G_FTPS2 / 179.0 * math.tan(phi) * math.sin(phi), rel=1e-12)  # 0.0519 rad/s
    assert out[classical.OUTPUT_NAMES.index("q_cmd_rad_s")] == pytest.approx(rtp, rel=1e-12)


def test_heading_error_banks_toward_it_within_limit():
    law = classical.ClassicalAutopilot(D, TRIM, LIMITS)
    x = law.initial_state()
    # 10 deg heading error right, command at rest: phi_c = atan(V (err / tau) / g)
    out, _ = law.step(_snap(), x[:3] + (10 * RAD_PER_DEG,) + x[4:], 0.0, 10 * RAD_PER_DEG)
    phi_c = out[classical.OUTPUT_NAMES.index("phi_cmd_rad")]
    assert phi_c == pytest.approx(math.atan(179.0 * (10 * RAD_PER_DEG / 2.0) / G_FTPS2), rel=1e-12)
    assert out[1] > TRIM.aileron_rad  # L_da > 0: positive aileron rolls right
    out, _ = law.step(_snap(), x[:3] + (math.pi,) + x[4:], 0.0, math.pi * 0.99)
    assert out[classical.OUTPUT_NAMES.index("phi_cmd_rad")] == pytest.approx(45 * RAD_PER_DEG)


def test_saturation_freezes_integrators():
    law = classical.ClassicalAutopilot(D, TRIM, LIMITS)
    out, xd = law.step(_snap(q=-3.0), law.initial_state(), 0.0, 0.0)
    assert out[-1] is True and out[0] == LIMITS[0].min_rad
    assert xd[0] == 0.0 and xd[1] == 0.0 and xd[2] == 0.0


def test_bad_gain_named():
    with pytest.raises(UserInputError, match="k_q_1_s = -1"):
        classical.ClassicalGains(k_q_1_s=-1)


@pytest.mark.jsbsim
def test_c172x_turn90_roll_to_pitch_compensation():
    """90-deg turn at 5.9 deg/s (100 KCAS, 4000 ft, c172x bare). Measured: altitude deviation 4.66 ft with the
    compensation (k_roll_to_pitch = 1), 15.8 ft without; bank peak 38.5 deg."""
    from autopilot.host import flight, wiring
    from autopilot.scenarios.flight_file import parse_flight

    plan = parse_flight({"aircraft": "c172x", "duration_s": 40.0,
                         "initial": {"altitude_ft": 4000.0, "speed_kcas": 100.0},
                         "command": [{"t_s": 5.0, "psi_deg": 90.0, "rate_deg_s": 5.9}]}, name="turn90")
    devs = []
    for k in (1.0, 0.0):
        cfg = classical.ClassicalConfig(gains=classical.ClassicalGains(k_roll_to_pitch=k))
        res = flight.fly(flight.prepare(plan, law_factory=wiring.classical_factory(cfg)))
        assert res.completed, res.stop_reason
        devs.append(res.summary["altitude_dev_ft"])
        assert math.degrees(res.log.psi_rad.iloc[-1]) == pytest.approx(90.0, abs=0.5)
    assert devs[0] == pytest.approx(4.66, abs=1.0)
    assert devs[1] == pytest.approx(15.8, abs=2.0)
