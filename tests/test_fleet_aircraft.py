"""The fleet (issue 10 items 1-5): classification from each aircraft's own XML, refusals, external properties,
the automatic bare airframe, our own trim where JSBSim's fails, and the cruise condition.

Measured on jsbsim 1.3.3 (41 powered fixed-wing aircraft of 61 folders); the tests pin facts of the models, not
numbers of one run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.errors import UserInputError

KINDS = {
    "c172r": "piston-single", "J3Cub": "piston-single", "c310": "piston-twin", "B17": "piston-multi",
    "pc7": "turboprop", "C130": "turboprop", "fokker50": "turboprop", "A320": "jet-transport",
    "787-8": "jet-transport", "fokker100": "jet-transport", "A4": "fighter", "f15": "fighter", "f104": "fighter",
    "Concorde": "elevon-delta", "XB-70": "elevon-delta", "T37": "jet-light", "t6texan2": "jet-light",
}
REFUSED = {
    "SGS": ("glider", "no <engine>"), "sgs233": ("glider", "no <engine>"), "ah1s": ("rotorcraft", "rotor"),
    "F450": ("rotorcraft", "multirotor"), "ZLT-NT": ("airship", "buoyant"), "Submarine_Scout": ("airship", "buoyant"),
    "weather-balloon": ("balloon", "buoyant"), "J246": ("launch-vehicle", "rocket"), "X15": ("launch-vehicle", "rocket"),
    "mk82": ("store", "wing area"), "paraglider": ("paraglider", "Paraglider"),
}


@pytest.mark.jsbsim
@pytest.mark.parametrize("name, kind", sorted(KINDS.items()))
def test_classification_of_fixed_wing_kinds(name, kind):
    from autopilot.host.fleet_catalog import classify

    got, reason = classify(name)
    assert got == kind, reason
    assert reason and "\n" not in reason


@pytest.mark.jsbsim
@pytest.mark.parametrize("name, expect", sorted(REFUSED.items()))
def test_refusals_name_why(name, expect):
    from autopilot.host.fleet_catalog import classify, fleet_aircraft

    kind, reason = classify(name)
    assert kind == expect[0] and expect[1] in reason
    assert name not in fleet_aircraft()


@pytest.mark.jsbsim
def test_fleet_is_every_powered_fixed_wing_aircraft():
    from autopilot.host.fleet_catalog import fleet_aircraft

    fleet = fleet_aircraft()
    assert set(KINDS) <= set(fleet) and not set(REFUSED) & set(fleet)
    assert {"c172p", "f16", "737", "T38", "c172x"} <= set(fleet)  # the configured ones are fleet aircraft too
    assert len(fleet) >= 35  # "about 40" at jsbsim 1.3.3 (41 measured)


@pytest.mark.jsbsim
@pytest.mark.parametrize("name, word", [("SGS", "glider"), ("ah1s", "rotorcraft"), ("weather-balloon", "balloon")])
def test_cli_refuses_a_non_airplane_in_one_line(name, word, capsys):
    from autopilot.cli import main

    assert main(["fly", "--aircraft", name, "--scenario", "turn90", "--no-plots", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and word in err and name in err


@pytest.mark.jsbsim
@pytest.mark.parametrize("name, prop", [("fokker100", "/sim/model/pushback/position-norm"),
                                        ("f104", "systems/radar/range"),
                                        ("fokker50", "/controls/engines/engine[1]/throttle")])
def test_missing_external_properties_are_created_neutral(name, prop):
    """These models read FlightGear-side properties nothing defines (run_ic raised on them before): each is
    created with 0 before the first step, listed, and the aircraft initializes and steps."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM(name)
    assert prop in fdm.created_properties
    assert fdm.discovery_summary()["created_properties"] == list(fdm.created_properties)
    fdm._set_ic(10000.0, 250.0, 0.0, 0.0, 0.0)
    fdm.step(12)
    assert math.isfinite(fdm.get("position/h-sl-ft"))


@pytest.mark.jsbsim
def test_fokker50_throttle_is_the_eec_input():
    """The fokker50's EEC writes fcs/throttle-cmd-norm[i] from FlightGear's throttle: that input is discovered."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM("fokker50")
    assert fdm.throttle_paths == ("/controls/engines/engine/throttle", "/controls/engines/engine[1]/throttle")


@pytest.mark.jsbsim
def test_bare_variant_bypasses_the_yaw_damper_of_any_aircraft():
    """A4 (no project configuration): its yaw damper feeds yaw rate to the rudder. In the derived bare variant a
    yaw rate at the initial condition leaves the rudder where the pilot command puts it; in the stock FCS it
    does not. What was bypassed is recorded."""
    from autopilot.host.jsbsim_adapter import FDM

    rudder = {}
    for variant in ("original", "bare"):
        fdm = FDM("A4", variant=variant)
        fdm._set_ic(10000.0, 300.0, 0.0, 0.0, 0.0)
        raw = fdm.raw
        raw["ic/r-rad_sec"] = 0.2
        raw.set_trim_status(True)
        fdm._run_ic()
        raw.set_trim_status(False)
        rudder[variant] = fdm.get("fcs/rudder-pos-rad")
        if variant == "bare":
            assert any("yaw-damper-rate" in c for c in fdm.discovery_summary()["bypassed_feedback"])
    assert abs(rudder["original"]) > 1e-3
    assert abs(rudder["bare"]) < 1e-9


@pytest.mark.jsbsim
def test_fly_by_wire_law_replaced_by_the_pilot_command():
    """f22: its roll law (an fcs_function of the roll-rate integrator, v and p, clipped to +-5) is replaced in the
    bare variant by the aileron command scaled onto +-5. A roll rate at the initial condition moves the stock
    aileron and not the bare one; a command moves the bare aileron to the same throw the law's full output gives."""
    from autopilot.host.jsbsim_adapter import FDM

    pos = {}
    for variant in ("original", "bare"):
        fdm = FDM("f22", variant=variant)
        fdm._set_ic(20000.0, 350.0, 0.0, 0.0, 0.0)
        raw = fdm.raw
        raw["ic/p-rad_sec"] = 0.3
        raw.set_trim_status(True)
        fdm._run_ic()
        pos[variant] = fdm.get("fcs/left-aileron-pos-rad")
        if variant == "bare":
            fdm.command(aileron_norm=1.0)
            raw.run()
            assert fdm.get("fcs/left-aileron-pos-rad") == pytest.approx(0.436, abs=1e-3)  # its throw
        raw.set_trim_status(False)
    assert abs(pos["original"]) > 1e-3
    assert abs(pos["bare"]) < 1e-9
    s = FDM("f22").discovery_summary()
    assert not s["fbw_kept"] and any("fcs/roll-cmd" in d and "fcs/aileron-cmd-norm" in d for d in s["fbw_direct"])


def test_best_power_mixture_is_the_piston_models_own():
    from autopilot.host.jsbsim_adapter import BEST_POWER_FUEL_AIR, PISTON_MIXTURE_EFFICIENCY

    # indicated power ~ fuel flow x efficiency ~ (fuel/air) x efficiency: the largest product of the table
    products = [far * me for far, me in PISTON_MIXTURE_EFFICIENCY]
    assert BEST_POWER_FUEL_AIR == PISTON_MIXTURE_EFFICIENCY[int(np.argmax(products))][0] == 0.1012
    # full rich (1.3 mixture p_SL / (14.7 p)) is beyond the table's end (0.125) at 10000 ft (p/p_SL = 0.688)
    assert 1.3 / (14.7 * 0.688) > PISTON_MIXTURE_EFFICIENCY[-1][0]


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", ["B17", "p51d"])
def test_piston_mixture_leaned_and_engines_run_at_altitude(name):
    """B17 at 10000 ft: started full rich its engines stopped (fuel/air 0.128, no power). Leaned at every
    condition they run; the p51d's automatic mixture control (lever between 0.1 and 0.9: normal run) gets the
    lever position whose mixture is nearest best power."""
    from autopilot.host.jsbsim_adapter import BEST_POWER_FUEL_AIR, FDM

    fdm = FDM(name)
    fdm._set_ic(10000.0, 200.0, 0.0, 0.0, 0.0)
    raw = fdm.raw
    ratio = raw["atmosphere/P-psf"] / raw["atmosphere/P-sl-psf"]
    for i in range(fdm.n_engines):
        far = 1.3 * raw[f"fcs/mixture-pos-norm[{i}]"] / (14.7 * ratio)
        # B17: the best-power mixture itself; p51d: its normal-run position holds fuel/air 0.088 at any altitude
        # (full rich there: 0.128, beyond the efficiency table), inside the table's full-efficiency band
        assert 0.0778 <= far <= BEST_POWER_FUEL_AIR + 1e-6
        assert raw[f"propulsion/engine[{i}]/set-running"] == 1.0
        assert raw[f"propulsion/engine[{i}]/power-hp"] > 100.0


@pytest.mark.jsbsim
def test_p51d_throttle_is_the_manifold_pressure_governor_input():
    """p51d: a MAP governor (autothrottle PID) writes the butterfly fcs/throttle-pos-norm toward a target pressure
    scheduled on FlightGear's /controls/engines/engine/throttle and reads FlightGear's /engines/engine/mp-inhg.
    The throttle input is traced to the first; the second is read as JSBSim's propulsion/engine/map-inhg."""
    from autopilot.host import aircraft_xml as AX
    from autopilot.host import variants as V
    from autopilot.host.jsbsim_adapter import jsbsim_root_dir

    root = jsbsim_root_dir()
    assert AX.throttle_inputs(AX.read("p51d", root), 1) == ["/controls/engines/engine/throttle"]
    assert AX.throttle_inputs(AX.read("c172r", root), 1) == ["fcs/throttle-cmd-norm[0]"]
    info = V.auto_bare(V.fleet_config("p51d", "piston-single"), root)
    assert "/engines/engine/mp-inhg -> propulsion/engine/map-inhg" in info.meta["flightgear_mirrors"]
    text = (info.aircraft_dir / "p51d" / "Systems" / "autothrottle.xml").read_text()
    assert "/engines/engine/mp-inhg" not in text and "propulsion/engine/map-inhg" in text


def test_flightgear_mirror_needs_an_engine_that_defines_it():
    from autopilot.host.aircraft_xml import EngineInfo, mirror_target

    piston = (EngineInfo("e", "piston", "propeller"),)
    jet = (EngineInfo("e", "turbine", "direct"),)
    assert mirror_target("/engines/engine/mp-inhg", piston) == "propulsion/engine/map-inhg"
    assert mirror_target("/engines/engine[0]/thruster/rpm", piston) == "propulsion/engine/propeller-rpm"
    assert mirror_target("/engines/engine/mp-inhg", jet) is None  # a jet has no manifold pressure
    assert mirror_target("/engines/engine[1]/n1", jet) is None  # no second engine
    assert mirror_target("/controls/engines/engine/throttle", piston) is None  # an input, not a mirror


@pytest.mark.jsbsim
def test_effectors_discovered_from_the_catalog():
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM("c310")
    s = fdm.config.surfaces
    assert (s["elevator"].position_rad, s["aileron"].position_rad, s["rudder"].position_rad) == (
        "fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/rudder-pos-rad")
    # both ailerons move with the roll command, in opposite directions; the throws come from the model
    g = fdm.effectors["aileron"]
    assert g["fcs/left-aileron-pos-rad"] == pytest.approx(-g["fcs/right-aileron-pos-rad"], rel=1e-6)
    lo, hi = fdm.config.channels["Roll"]["range_rad"]
    assert lo < 0.0 < hi


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("speed_kcas", [80.0, 150.0])
def test_own_trim_where_jsbsim_trim_fails_c310(speed_kcas):
    """c310 at 6000 ft (issue 10: JSBSim's trim fails at every speed the host tried, 150 KCAS among them; at
    80 KCAS it fails in milliseconds, at 150 KCAS it takes up to 40 s to fail, so that attempt is not repeated
    here): ours (least squares, engines marched in real time) leaves every body acceleration below TRIM_TOL
    (5e-4 g, 5e-4 rad/s^2), and the aircraft then holds the condition with its commands frozen for 3 s."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM("c310")
    if speed_kcas == 80.0:
        fdm._set_ic(6000.0, speed_kcas, 0.0, 0.0, 0.0)
        assert not fdm._try_trim(1)
    tp = fdm.trim(6000.0, speed_kcas)
    assert tp.method == "least-squares" and tp.residual < fdm.TRIM_TOL == 5e-4
    assert tp.speed_kcas == pytest.approx(speed_kcas, abs=0.1) and 0.0 < tp.throttle_norm < 1.0
    s0 = fdm.state()
    fdm.step(int(round(3.0 / fdm.dt_s)))
    s1 = fdm.state()
    # a 5e-4 g residual left on u dot or w dot moves the speed by 0.03 kt and gamma by about 0.003 deg in 3 s
    assert abs(s1.h_ft - s0.h_ft) < 1.0
    assert abs(s1.vc_kts - s0.vc_kts) < 0.3
    assert abs(math.degrees(s1.gamma_rad - s0.gamma_rad)) < 0.05
    # the least-squares trim is at zero sideslip with the bank free (0.054 deg here): the bank is held, not zero
    assert abs(math.degrees(s0.beta_rad)) < 1e-4
    assert abs(math.degrees(s1.phi_rad - s0.phi_rad)) < 0.05 and abs(math.degrees(s1.beta_rad)) < 0.2


@pytest.mark.jsbsim
def test_untrimmable_fleet_condition_names_the_band():
    from autopilot.errors import TrimError
    from autopilot.host.jsbsim_adapter import FDM

    with pytest.raises(TrimError, match=r"trimmable band at 6000 ft: \d+-\d+ KCAS") as exc:
        FDM("c310").trim(6000.0, 40.0)
    assert "\n" not in str(exc.value)


def test_turn_rate_for_30_deg_of_bank():
    from autopilot.host.fleet_catalog import bank_turn_rate_deg_s

    # psi_dot = g tan(phi) / V: 100 KCAS at sea level, 30 deg of bank -> 3.15 deg/s (a standard-rate turn is 3)
    assert bank_turn_rate_deg_s(100.0, 0.0, 30.0) == pytest.approx(
        math.degrees(32.174 * math.tan(math.radians(30.0)) / (100.0 * 1.6878098571011957)), rel=1e-9)
    assert bank_turn_rate_deg_s(300.0, 30000.0) < bank_turn_rate_deg_s(300.0, 0.0)


def test_scenario_at_another_condition_keeps_gamma_and_retimes_psi():
    from autopilot.scenarios.flight_file import at_condition, load_scenario

    plan = load_scenario("turn90")
    new = at_condition(plan, 5000.0, 100.0, 1.5)
    assert (new.altitude_ft, new.speed_kcas) == (5000.0, 100.0)
    assert [c.rate_deg_s for c in new.commands if c.psi_deg is not None] == [1.5]
    # the 90 deg ramp from t = 5 s takes 60 s at 1.5 deg/s instead of 30 s: the flight is 30 s longer
    assert new.duration_s == pytest.approx(plan.duration_s + 30.0)
    fig = load_scenario("fig3c")
    new = at_condition(fig, 5000.0, 100.0, 1.5)
    assert [c.rate_deg_s for c in new.commands if c.gamma_deg is not None] == \
        [c.rate_deg_s for c in fig.commands if c.gamma_deg is not None]


def test_zero_actuator_lag_is_dropped():
    """FGActuator (jsbsim 1.3) applies a given lag always: a lag of 0 holds the output for ever outside trim."""
    import xml.etree.ElementTree as ET

    from autopilot.host.variants import _drop_zero_lags

    root = ET.fromstring("<flight_control><channel><actuator name='a'><input>x</input><lag> 0.0 </lag>"
                         "<rate_limit>2</rate_limit></actuator><actuator name='b'><input>y</input><lag>12</lag>"
                         "</actuator></channel></flight_control>")
    assert [a.get("name") for a in _drop_zero_lags(root)] == ["a"]
    a, b = root.iter("actuator")
    assert a.find("lag") is None and a.find("rate_limit") is not None and b.findtext("lag") == "12"


@pytest.mark.jsbsim
def test_f22_surfaces_follow_the_command_in_flight():
    """f22: its elevator, aileron and rudder actuators carry <lag> 0.0 </lag>; in the derived variant they follow
    the command outside trim mode (stock: frozen at their first position)."""
    from autopilot.host.jsbsim_adapter import FDM

    for variant, moves in (("original", False), ("bare", True)):
        fdm = FDM("f22", variant=variant)
        fdm._ic_raw(20000.0, 400.0, 0.0, 0.0, 0.0)
        before = fdm.get("fcs/rudder-pos-norm")
        fdm.command(rudder_norm=0.3)
        fdm.step(40)  # 1/3 s: the rudder's rate limit allows far more than 0.3
        moved = abs(fdm.get("fcs/rudder-pos-norm") - before) > 0.1
        assert moved == moves, variant
        if variant == "bare":
            assert fdm.get("fcs/rudder-pos-norm") == pytest.approx(0.3, abs=1e-6)
            assert any("fcs/rudder-act" in a for a in fdm.discovery_summary()["zero_lag_actuators"])


@pytest.mark.jsbsim
def test_turboprop_limiter_and_propeller_unit_rules_pick_only_inconsistent_files():
    """fokker50's IELU (640 ft*lb at 1296 rpm = 158 hp of its 2500 hp) is bypassed; the pc7's, DHC6's and L410's
    limits match their ratings (546, 727, 693 hp of 550, 680, 700) and stay. Only the L410's propeller gives its
    diameter without a unit (99: read in feet by JSBSim)."""
    from autopilot.host import aircraft_xml as AX
    from autopilot.host.jsbsim_adapter import jsbsim_root_dir

    root = jsbsim_root_dir()
    lim = {n: AX.inconsistent_torque_limiters(AX.read(n, root), root) for n in ("fokker50", "pc7", "DHC6", "L410")}
    assert [d["file"] for d in lim["fokker50"]] == ["PW125BX"]
    assert lim["fokker50"][0]["allowed_hp"] == pytest.approx(640.0 * 2 * math.pi * 1296 / 60 / 550, rel=1e-9)
    assert not lim["pc7"] and not lim["DHC6"] and not lim["L410"]
    assert [d["file"] for d in AX.unitless_propeller_diameters(AX.read("L410", root), root)] == ["vrtule2"]
    assert not AX.unitless_propeller_diameters(AX.read("fokker50", root), root)


@pytest.mark.jsbsim
def test_turboprop_keeps_its_spool_through_run_ic():
    """FGTurboProp drops N1 to idle at the first step after run_ic (its trim phase at dt = 0): the adapter's
    run_ic for trims keeps the N1 the engine had (pc7, full throttle), and the engines are not restarted once
    running (a restart's engine steady state winds the IELU's throttle memory down)."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM("pc7")
    fdm._ic_raw(12000.0, 150.0, 0.0, 0.0, 0.0)
    fdm.command(throttle_norm=1.0)
    fdm.step(int(6.0 / fdm.dt_s))
    n1 = fdm.get("propulsion/engine/n1")
    assert n1 > 95.0  # idle is 60
    assert fdm._turboprops_running()
    fdm._run_ic_keeping_engines()
    fdm.step(1)
    assert fdm.get("propulsion/engine/n1") == pytest.approx(n1, abs=0.5)
    fdm._ic_raw(12000.0, 150.0, 0.0, 0.0, 0.0)  # a new condition: no restart, the limiter not engaged
    assert fdm.get("propulsion/engine/set-running") == 1.0
    assert fdm.get("propulsion/engine/ielu_intervent") == 0.0


@pytest.mark.jsbsim
def test_jet_engine_driving_a_propeller_is_named():
    """C130: its t56 is a turbine_engine (FGTurbine) with a propeller: JSBSim feeds the propeller 10080 lbf of
    thrust as 10080 ft*lbf/s of power (18 hp; measured: 26 lbf of thrust per engine at full throttle). Only the
    C130 of the package is built so; the no-cruise message names it."""
    from autopilot.host import aircraft_xml as AX
    from autopilot.host.jsbsim_adapter import jsbsim_root_dir, package_aircraft_names

    root = jsbsim_root_dir()
    found = {}
    for n in package_aircraft_names():
        try:
            notes = AX.turbine_propeller_mismatch(AX.read(n, root), root)
        except Exception:  # noqa: BLE001 - an XML the package ships broken
            continue
        if notes:
            found[n] = notes
    assert list(found) == ["C130"] and "18 hp" in found["C130"][0]


@pytest.mark.jsbsim
@pytest.mark.slow
def test_fokker50_turns_within_the_targets(tmp_path):
    """fokker50, the turboprop whose engines made no power before (IELU limiter wound below zero and bypassed as
    inconsistent, N1 kept through the dt = 0 runs): a 90-deg turn at about 30 deg of bank at 12000 ft / 145 KCAS
    meets the issue's turn90 targets (gamma/bank <= 0.002, altitude within 3 ft, |beta| <= 0.5 deg)."""
    import json

    from autopilot.cli import main
    from autopilot.host.fleet_catalog import bank_turn_rate_deg_s

    rate = bank_turn_rate_deg_s(145.0, 12000.0)
    flight = tmp_path / "fk.toml"
    flight.write_text(f'name = "fk"\naircraft = "fokker50"\nduration_s = {5 + 90 / rate + 15:.1f}\n'
                      '[initial]\naltitude_ft = 12000\nspeed_kcas = 145\nheading_deg = 30\ngamma_deg = 0\n'
                      f'[[command]]\nt_s = 5\npsi_deg = 120\nrate_deg_s = {rate:.4f}\n')
    assert main(["fly", str(flight), "--out", str(tmp_path / "out"), "--no-plots", "--quiet"]) == 0
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert 25.0 < s["max_abs_bank_deg"] < 35.0
    assert s["gamma_per_bank"] <= 0.002 and s["altitude_dev_ft"] <= 3.0 and s["max_abs_beta_deg"] <= 0.5


@pytest.mark.jsbsim
def test_unboosted_piston_rated_above_ambient_is_named():
    """B17: its R-1820-97 is rated at 48 inHg with no supercharger in the model; FGPiston caps the manifold pressure
    at ambient (measured: 470 hp of 1200 per engine at 2000-5000 ft, 2200 lbf of thrust where level flight at
    130 KCAS needs about 3700). Only the B17 of the fleet is built so."""
    from autopilot.host import aircraft_xml as AX
    from autopilot.host.fleet_catalog import fleet_aircraft
    from autopilot.host.jsbsim_adapter import jsbsim_root_dir

    root = jsbsim_root_dir()
    found = [n for n in fleet_aircraft() if AX.unboosted_piston_notes(AX.read(n, root), root)]
    assert found == ["B17"]
