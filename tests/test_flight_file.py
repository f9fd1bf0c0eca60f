"""Flight-file schema (autopilot.scenarios.flight_file) and the `autopilot fly` input errors (exit code 2)."""

from __future__ import annotations

import math

import pytest

from autopilot.cli import main
from autopilot.errors import UserInputError
from autopilot.scenarios.flight_file import load_flight, load_scenario, parse_flight, scenario_names

BASE = {"aircraft": "f16", "duration_s": 60, "initial": {"altitude_ft": 10000, "speed_kcas": 400}}


def plan(**changes):
    d = {**BASE, **changes}
    return parse_flight(d, name="t")


def test_issue_example_parses_and_ramps():
    p = plan(initial={"altitude_ft": 10000, "speed_kcas": 400, "heading_deg": 0, "gamma_deg": 0},
             command=[{"t_s": 5, "psi_deg": 90, "rate_deg_s": 3}, {"t_s": 30, "gamma_deg": 3, "rate_deg_s": 0.5}])
    psi, gam = p.psi_profile_rad(), p.gamma_profile_rad()
    assert psi(5.0) == 0.0 and psi(35.0) == pytest.approx(math.radians(90), abs=1e-12)
    assert psi(20.0) == pytest.approx(math.radians(45), abs=1e-12)
    assert gam(30.0) == 0.0 and gam(36.0) == pytest.approx(math.radians(3), abs=1e-12)


def test_overlapping_commands_chain_from_the_current_value():
    p = plan(command=[{"t_s": 0, "psi_deg": 90, "rate_deg_s": 3}, {"t_s": 10, "psi_deg": 0, "rate_deg_s": 3}])
    psi = p.psi_profile_rad()
    assert psi(10.0) == pytest.approx(math.radians(30))          # the first ramp was at 30 deg
    assert psi(20.0) == pytest.approx(0.0, abs=1e-12)            # 30 deg back at 3 deg/s


def test_shipped_scenarios_validate():
    names = scenario_names()
    for required in ("turn90", "climb", "fig3a", "fig3b", "fig3c"):
        assert required in names
    for n in names:
        assert load_scenario(n).duration_s > 0


def test_the_papers_figure_files_fly_the_papers_law_on_the_f16_only():
    """runs/fig3a-c.toml reproduce the paper's Fig. 3 with the paper's two loops (the f16's configured law is the
    direct law); flown by another aircraft (``--aircraft A320 --scenario fig3c``) the pin goes and that aircraft's
    own choice flies (the paper's inner loop diverges on a tail-aft aircraft)."""
    from autopilot.host import aircraft_law

    for name in ("fig3a", "fig3b", "fig3c"):
        p = load_scenario(name)
        assert p.aircraft == "f16" and dict(p.autopilot) == {"inner_loop": "paper"}
        assert aircraft_law.resolve(p.aircraft, p.autopilot)[0] == "paper"
        other = load_scenario(name, "c172p")
        assert "inner_loop" not in dict(other.autopilot)
        # the c172p's own choice (its config.toml's [autopilot] table: the direct law with its schedule), not the pin
        assert aircraft_law.resolve(other.aircraft, other.autopilot)[0] == aircraft_law.resolve("c172p", {})[0]
        assert aircraft_law.resolve(other.aircraft, other.autopilot)[0] != "paper"
    for name in ("turn90", "climb"):  # the f16's configured law (jsbsim_models/f16/config.toml [autopilot])
        p = load_scenario(name)
        assert "inner_loop" not in dict(p.autopilot)
        assert aircraft_law.resolve(p.aircraft, p.autopilot)[0] == "direct"


def test_resolved_file_round_trips(tmp_path):
    p = load_scenario("fig3c")
    f = tmp_path / "x.toml"
    f.write_text(p.dumps())
    q = load_flight(f)
    assert q.commands == p.commands and q.altitude_ft == p.altitude_ft and q.name == p.name


@pytest.mark.parametrize("changes, words", [
    ({"duraton_s": 5}, ("duraton_s", "allowed", "duration_s")),
    ({"duration_s": -5}, ("duration_s", "-5")),
    ({"duration_s": "60"}, ("duration_s", "str")),
    ({"initial": {"altitude_ft": 10000, "speed_kcas": 400, "spd": 1}}, ("spd", "allowed")),
    ({"initial": {"altitude_ft": 10000}}, ("speed_kcas",)),
    ({"command": [{"t_s": 1, "gamma_deg": 45, "rate_deg_s": 1}]}, ("gamma_deg", "45")),
    ({"command": [{"t_s": 1, "psi_deg": 90, "rate_deg_s": 20}]}, ("rate_deg_s", "bank")),
    ({"command": [{"t_s": 1, "gamma_deg": 3, "rate_deg_s": 9}]}, ("rate_deg_s", "envelope")),
    ({"command": [{"t_s": 1, "psi_deg": 90}]}, ("rate_deg_s",)),
    ({"command": [{"t_s": 99, "psi_deg": 90, "rate_deg_s": 1}]}, ("t_s", "99")),
    ({"autopilot": {"rudder": "magic"}}, ("rudder", "magic", "allowed")),
    ({"autopilot": {"integral": 1}}, ("integral", "bool")),
])
def test_bad_flight_files_name_the_key(changes, words):
    with pytest.raises(UserInputError) as exc:
        plan(**changes)
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def _write(tmp_path, text):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    return f


GOOD = 'aircraft = "{a}"\nduration_s = {d}\n[initial]\naltitude_ft = 10000\nspeed_kcas = {v}\n'


@pytest.mark.parametrize("text, words", [
    (GOOD.format(a="f16", d=5, v=400) + "colour = 1\n", ("colour",)),
    (GOOD.format(a="f16", d=-1, v=400), ("duration_s",)),
    (GOOD.format(a="f61", d=5, v=400), ("f61", "f16")),
    (GOOD.format(a="f16", d=5, v=400) + "[[command]]\nt_s = 1\ngamma_deg = 40\nrate_deg_s = 1\n", ("gamma_deg",)),
])
def test_cli_exit_code_2_one_line(tmp_path, capsys, text, words):
    rc = main(["fly", str(_write(tmp_path, text)), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err


@pytest.mark.jsbsim
def test_cli_untrimmable_speed_exit_2(tmp_path, capsys):
    rc = main(["fly", str(_write(tmp_path, GOOD.format(a="c172p", d=5, v=300))), "--out", str(tmp_path / "o"),
               "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "trim" in err and len(err.splitlines()) == 1, err


def test_cli_unknown_scenario(capsys):
    rc = main(["fly", "--scenario", "turn91"])
    err = capsys.readouterr().err
    assert rc == 2 and "turn90" in err


def test_controller_every_validated():
    assert plan(controller_every=2, dt_s=1.0 / 240.0).controller_every == 2
    with pytest.raises(UserInputError, match="controller_every"):
        plan(controller_every=0)
    with pytest.raises(UserInputError, match="controller_every"):
        plan(controller_every=4, dt_s=0.01)


@pytest.mark.parametrize("key, value", [("rudder", "yaw-moment-pd"), ("rudder", "beta-hold"), ("rudder", "A4"),
                                        ("rates", "kinematic"), ("rates", "kinematic-blend"), ("rates", "model"),
                                        ("alpha_dot", "blend"), ("alpha_dot", "measured")])
def test_autopilot_table_accepts_every_law_choice(key, value):
    """The [autopilot] table accepts every choice HostConfig accepts (its own defaults yaw-moment-pd / kinematic were
    rejected, and alpha_dot was not in the schema), validated against the law's constants, and the value reaches
    the law's config."""
    from autopilot.host.wiring import host_config

    p = plan(autopilot={key: value})
    assert getattr(host_config(p), key) == value


@pytest.mark.parametrize("key", ["rudder", "rates", "alpha_dot"])
def test_autopilot_table_names_the_law_choices(key):
    from autopilot.laws.paper import six_dof as ha

    allowed = {"rudder": ha.RUDDER_FORMS, "rates": ha.RATE_SOURCES, "alpha_dot": ha.ALPHA_DOT_SOURCES}[key]
    with pytest.raises(UserInputError) as exc:
        plan(autopilot={key: "magic"})
    msg = str(exc.value)
    assert "\n" not in msg and key in msg and "magic" in msg
    assert all(a in msg for a in allowed), msg


def test_autopilot_table_applies_over_a_base_configuration():
    """Regression (review finding): in a turbulence campaign any [autopilot] key used to drop the whole robust
    configuration; the table's keys now go on top of the base and the rest of the base is kept."""
    from autopilot.host.wiring import host_config
    from autopilot.laws.paper.six_dof import HostConfig

    robust = HostConfig.robust()
    p = plan(autopilot={"integral": False})
    cfg = host_config(p, base=robust)
    assert cfg.integral is False
    assert (cfg.det_floor_g, cfg.zero_g_persist_s, cfg.rates) == (robust.det_floor_g, robust.zero_g_persist_s,
                                                                  robust.rates)
    assert host_config(p) == HostConfig(integral=False)
