"""The direct law's psi-pole limits for aircraft without a configuration (issue 10 at the varied conditions): the roll
rate the rudder can coordinate (fokker50 at 12000 ft / 123 KCAS) and the psi reference's separation from the gamma
error poles (DHC6 at 2600 ft / 106 KCAS). Rule-level: no JSBSim."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from autopilot.errors import UserInputError
from autopilot.laws.direct.law import (COORDINATED_ROLL_ERROR, COORDINATED_ROLL_REFERENCE, PSI_RADIUS_FRACTION,
                                       DirectGains, coordinated_roll_rate)
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.models.derivatives import Derivatives

ROOT = Path(__file__).resolve().parents[1]


def _radius(poles) -> float:
    return max(abs(complex(p)) for p in poles)


def _ref(g: DirectGains) -> float:
    return -complex(g.psi_reference_poles[0]).real


def test_coordinated_roll_rate_is_the_rudder_travel_over_the_adverse_roll_yaw():
    d = Derivatives.load(ROOT / "jsbsim_models" / "c172p" / "derivatives.toml")
    # the fokker50 below its Reynolds-number stall initiator (identified at 12000 ft / 123 KCAS)
    f50 = dataclasses.replace(d, N_p=-2.4098, N_dr=-0.4511, N_da=-0.0328, L_p=-0.7438, L_da=1.0576)
    assert coordinated_roll_rate(f50, 0.3405) == pytest.approx(0.4511 * 0.3405 / 2.4098, rel=1e-12)
    assert 0.06 < coordinated_roll_rate(f50, 0.3405) < 0.07
    assert coordinated_roll_rate(dataclasses.replace(f50, N_p=0.335), 0.1) is None  # proverse (Camel)
    assert coordinated_roll_rate(dataclasses.replace(f50, N_dr=0.0), 0.3) is None
    assert coordinated_roll_rate(f50, 0.0) is None


def test_coordination_limits_the_psi_reference_and_error_poles():
    z = 4.5  # gamma omega at its 1.5 floor (z/3), as on the fokker50
    base = DirectGains.for_aircraft(z, 0.35)
    pc = 0.064
    lim = DirectGains.for_aircraft(z, 0.35, coordinated_roll_rate_rad_s=pc)
    assert _ref(lim) == pytest.approx(min(_ref(base), COORDINATED_ROLL_REFERENCE * pc), rel=1e-12)
    assert _radius(lim.psi_error_poles) == pytest.approx(COORDINATED_ROLL_ERROR * pc, rel=1e-12)
    assert _radius(base.psi_error_poles) == pytest.approx(PSI_RADIUS_FRACTION * 1.5, rel=1e-12)
    assert lim.gamma_error_poles == base.gamma_error_poles
    # an airframe whose rudder coordinates several rad/s (c172r 5.2): nothing changes
    assert DirectGains.for_aircraft(z, 0.35, coordinated_roll_rate_rad_s=5.2) == base
    with pytest.raises(UserInputError, match="coordinated roll rate"):
        DirectGains.for_aircraft(z, 0.35, coordinated_roll_rate_rad_s=0.0)


def test_psi_reference_at_most_a_fraction_of_the_gamma_error_poles():
    z = 5.62  # DHC6 at 2600 ft / 106 KCAS: gamma error poles scaled by 0.4 z = 2.25 rad/s
    base = DirectGains.for_aircraft(z, 2.0, gamma_zero_fraction=0.4)
    assert _ref(base) == pytest.approx(0.6)
    sep = DirectGains.for_aircraft(z, 2.0, gamma_zero_fraction=0.4, psi_reference_gamma_fraction=1.0 / 6.0)
    assert _ref(sep) == pytest.approx(0.4 * z / 6.0, rel=1e-12)  # the gamma pattern's scale omega_g = 0.4 z
    assert (sep.gamma_error_poles, sep.psi_error_poles) == (base.gamma_error_poles, base.psi_error_poles)
    # already separated (c172r: gamma poles 5.65 rad/s, ratio 0.106): unchanged
    assert DirectGains.for_aircraft(14.1, 2.0, gamma_zero_fraction=0.4, psi_reference_gamma_fraction=1.0 / 6.0) \
        == DirectGains.for_aircraft(14.1, 2.0, gamma_zero_fraction=0.4)
    with pytest.raises(UserInputError, match="psi_reference_gamma_fraction"):
        DirectGains.for_aircraft(z, 2.0, psi_reference_gamma_fraction=1.5)


def test_host_applies_the_coordination_limit_only_when_configured_to():
    """The host computes p_c from the rudder's travel left from trim; a configured aircraft (default config) keeps
    its gains."""
    d = Derivatives.load(ROOT / "jsbsim_models" / "c172p" / "derivatives.toml")
    f50 = dataclasses.replace(d, N_p=-2.4098, N_dr=-0.4511)
    tc = TrimCommands(elevator_rad=-0.05, aileron_rad=0.0072, rudder_rad=-0.0005, throttle_norm=0.6, vt_fps=249.2,
                      gamma_rad=0.0, psi_rad=0.5, alpha_rad=0.064, phi_rad=0.0, altitude_ft=12000.0)
    limits = (SurfaceLimits(-0.35, 0.3), SurfaceLimits(-0.35, 0.35), SurfaceLimits(-0.35, 0.35))
    plain = HostDirectAutopilot(f50, tc, limits).law.gains
    lim = HostDirectAutopilot(f50, tc, limits, DirectHostConfig(coordinated_roll=True)).law.gains
    pc = 0.4511 * (0.35 - 0.0005) / 2.4098
    assert _ref(lim) == pytest.approx(min(_ref(plain), COORDINATED_ROLL_REFERENCE * pc), rel=1e-9)
    assert _radius(lim.psi_error_poles) == pytest.approx(min(_radius(plain.psi_error_poles), COORDINATED_ROLL_ERROR * pc), rel=1e-9)
    assert _radius(lim.psi_error_poles) < _radius(plain.psi_error_poles)
    assert not math.isclose(_ref(lim), _ref(plain))


@pytest.mark.jsbsim
@pytest.mark.slow
def test_fokker50_turns_below_its_stall_initiator():
    """fokker50 turn90 at 85 % of its cruise KCAS (12000 ft / 123 KCAS, Re 9.3e6: its model's low-Reynolds lateral
    derivatives): stopped with the aileron at its stop before the coordination limit; now within issue 10's
    targets (measured 6.0e-4, 0.17 ft, beta 0.007 deg)."""
    from autopilot.campaign import fleet

    row = fleet.fly_fleet_flight(fleet.FleetFlight("fokker50", "turn90", speed_factor=0.85), 0)
    assert row["status"] == "completed", row["reason"]
    assert row["meets_targets"], row["target_miss"]
    assert row["max_abs_beta_deg"] < 0.1
