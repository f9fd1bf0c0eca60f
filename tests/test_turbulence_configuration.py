"""The turbulence configuration (issue 12's gust rejection within issue 13's margins): an aircraft's
``[autopilot.turbulence]`` keys go on top of its law in campaigns and ``autopilot margins --robust`` and never in
calm air; the f16 flies its configured direct law there, whose turbulence poles keep every loop within the margin
targets where the paper's two loops do not; the c172p's faster gamma error poles lower its gust response on the
moderate campaign's own draws."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.host import aircraft_law

ROOT = Path(__file__).resolve().parents[1]


def test_turbulence_keys_go_on_top_only_in_the_turbulence_configuration():
    """f16 (configured direct law): calm air keeps its [autopilot] poles, the turbulence configuration takes the
    [autopilot.turbulence] ones, a flight file's key still wins; c172p: its gamma_zero_fraction only in turbulence;
    another law asked for gets none of them."""
    calm_choice, calm = aircraft_law.resolve("f16", {})
    turb_choice, turb = aircraft_law.resolve("f16", {}, turbulence=True)
    assert calm_choice == turb_choice == "direct"
    assert "turbulence" not in calm and calm["gamma_error_poles"] != turb["gamma_error_poles"]
    # the turbulence poles: two pairs at 3.5 rad/s, damping 0.7 (jsbsim_models/f16/config.toml)
    for re, im in turb["gamma_error_poles"]:
        assert math.hypot(re, im) == pytest.approx(3.5, abs=1e-3) and -re / math.hypot(re, im) == pytest.approx(0.7,
                                                                                                             abs=1e-3)
    assert {k: v for k, v in turb.items() if k != "gamma_error_poles"} == \
        {k: v for k, v in calm.items() if k != "gamma_error_poles"}
    poles = [[-1.0, 1.0], [-1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
    assert aircraft_law.resolve("f16", {"gamma_error_poles": poles}, turbulence=True)[1]["gamma_error_poles"] == poles
    calm = aircraft_law.resolve("c172p", {})[1]
    assert "gamma_zero_fraction" not in calm
    assert aircraft_law.resolve("c172p", {}, turbulence=True)[1] == {**calm, "gamma_zero_fraction": 0.364}
    assert aircraft_law.resolve("c172p", {}, "paper", turbulence=True)[1] == {"inner_loop": "paper"}


def test_turbulence_keys_of_an_aircraft_without_a_named_law_go_on_the_selection(monkeypatch):
    """An aircraft whose config.toml has ``[autopilot.turbulence]`` alone: its keys go on the law the zero-dynamics
    selection gives (``auto``), only in turbulence."""
    from autopilot.host import jsbsim_adapter

    class _Cfg:
        path = "jsbsim_models/x/config.toml"
        autopilot = {"turbulence": {"gamma_zero_fraction": 0.4}}

    monkeypatch.setattr(jsbsim_adapter, "resolve_config", lambda name: _Cfg)
    assert aircraft_law.resolve("x", {}) == ("auto", {"inner_loop": "auto"})
    assert aircraft_law.resolve("x", {}, turbulence=True) == ("auto", {"inner_loop": "auto",
                                                                        "gamma_zero_fraction": 0.4})
    assert aircraft_law.resolve("x", {}, "paper", turbulence=True) == ("paper", {"inner_loop": "paper"})


def test_turbulence_table_keys_are_validated(monkeypatch):
    """A bad key or an ``inner_loop`` in ``[autopilot.turbulence]`` is a one-line error naming the table."""
    from autopilot.host import jsbsim_adapter

    class _Cfg:
        path = "jsbsim_models/x/config.toml"
        autopilot = {"turbulence": {"inner_loop": "paper"}}

    monkeypatch.setattr(jsbsim_adapter, "resolve_config", lambda name: _Cfg)
    with pytest.raises(UserInputError) as exc:
        aircraft_law.turbulence_table("x")
    assert "[autopilot.turbulence]" in str(exc.value) and "\n" not in str(exc.value)
    _Cfg.autopilot = {"turbulence": {"gamma_zero_fraction": "fast"}}
    with pytest.raises(UserInputError) as exc:
        aircraft_law.turbulence_table("x")
    assert "gamma_zero_fraction" in str(exc.value)


def _loops_meet_targets(m) -> list[str]:
    """Issue 13's targets: every loop >= 6 dB both ways, >= 45 deg, >= 0.1 s; all loops >= 0.1 s."""
    bad = []
    for name, lm in m.as_dict()["loops"].items():
        if not (lm["gain_margin_db"] >= 6.0 and lm["gain_reduction_margin_db"] <= -6.0):
            bad.append(f"{name} gain {lm['gain_margin_db']:.1f}/{lm['gain_reduction_margin_db']:.1f} dB")
        if not lm["phase_margin_deg"] >= 45.0:
            bad.append(f"{name} phase {lm['phase_margin_deg']:.1f} deg")
        if not lm["delay_margin_s"] >= 0.1:
            bad.append(f"{name} delay {lm['delay_margin_s']:.3f} s")
    if not m.as_dict()["simultaneous"]["delay_margin_s"] >= 0.1:
        bad.append(f"all loops delay {m.as_dict()['simultaneous']['delay_margin_s']:.3f} s")
    return bad


@pytest.mark.slow
@pytest.mark.jsbsim
def test_f16_turbulence_configuration_meets_the_margins_the_paper_law_and_the_calm_poles_miss(monkeypatch):
    """The f16 at 10000 ft / 400 KCAS in its turbulence configuration (``autopilot margins --robust``, the law
    campaigns fly): its direct law with the turbulence poles meets every target (measured: elevator 52.2 deg at
    8.2 rad/s, 0.112 s). The same robust base with the calm poles keeps the elevator at 41.5 deg, the paper's two
    loops at a delay margin of 0.038 s: the reasons for the turbulence poles and for the law choice."""
    from autopilot.margins import run as mrun

    plan = mrun.condition_plan("f16")
    pt = mrun.margins_at(plan, robust=True)
    assert pt.law == "direct"
    assert _loops_meet_targets(pt.margins) == []
    paper = mrun.margins_at(plan, "paper", robust=True)
    assert paper.margins.as_dict()["simultaneous"]["delay_margin_s"] < 0.06
    monkeypatch.setattr(aircraft_law, "turbulence_table", lambda aircraft: {})
    calm_poles = mrun.margins_at(plan, robust=True).margins.as_dict()["loops"]["elevator"]
    assert calm_poles["phase_margin_deg"] < 45.0, calm_poles


@pytest.mark.slow
@pytest.mark.jsbsim
def test_c172p_turbulence_poles_lower_the_gust_response_on_the_same_draws(monkeypatch):
    """The c172p's straight twins of moderate draws 0 and 1 (``turbulence_moderate_100.toml``: body-axis gusts,
    10 % derivative errors, wind, noise, delay), flown with and without its ``[autopilot.turbulence]`` gamma error
    poles (0.364 z: 5.5 rad/s instead of 5.0): the rms gamma deviation after the first 5 s falls on each draw, by
    more than 5 % on average (measured 0.324 -> 0.291 and 0.343 -> 0.303 deg: 10-12 %), both flights completed,
    and the campaign records the direct law."""
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw
    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(ROOT / "runs" / "campaigns" / "turbulence_moderate_100.toml")
    with_table = aircraft_law.turbulence_table
    ratios = []
    for i in (0, 1):
        rms = []
        for table in (lambda aircraft: {}, with_table):
            monkeypatch.setattr(aircraft_law, "turbulence_table", table)
            d = draw(spec, i)
            plan = F.twin_plan(F.plan_for(spec, d))
            assert plan.aircraft == "c172p"
            res, host = F.fly_draw(spec, d, plan, "decoupling")
            assert res.completed, res.stop_reason
            assert F.law_kind(host.law, "?") == "direct"
            log = res.log
            g = np.degrees(log.gamma_dev_rad.to_numpy()[log.time_s.to_numpy() > 5.0])
            rms.append(float(np.sqrt(np.mean(g ** 2))))
        assert rms[1] < rms[0], (i, rms)
        ratios.append(rms[1] / rms[0])
    assert np.mean(ratios) < 0.95, ratios


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_discovered_aircrafts_turbulence_law_keeps_its_margin_shaped_poles():
    """The t6texan2 (no project configuration) in its turbulence configuration, as the campaigns fly it: the robust
    keys go on top of the law shape its identification-time rule chose by the margins, so the all-loop delay
    margin stays >= 0.1 s (measured 0.121 s; the robust keys on the configured aircraft's defaults instead, as
    before: 0.057 s, the elevator crossing over at 16 rad/s), and every loop >= 6 dB / 45 deg."""
    pytest.importorskip("control")
    from autopilot.margins import run as mrun

    plan = mrun.condition_plan("t6texan2", 5000.0, 180.0)
    pt = mrun.margins_at(plan, robust=True)
    assert pt.margins.simultaneous.delay_margin_s >= 0.1, pt.margins.simultaneous
    for name, lm in pt.margins.loops.items():
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= 6.0 and lm.phase_margin_deg >= 45.0, (name, lm)
