"""Issue 6 on JSBSim: c172p (4000 ft, 100 KCAS), 737 (20000 ft, 300 KCAS) and T38 (10000 ft, 350 KCAS) flown by the
direct law through the host (``runs/<aircraft>-*.toml``), against the issue's figures; the paper's inner loop
forced on the c172p warns before the flight and diverges; the selection hands the f16 to the two-loop law."""

from __future__ import annotations

import dataclasses
import math
import warnings

import pytest

from autopilot import metrics
from autopilot.host import flight
from autopilot.host.wiring import prepare, selecting_factory
from autopilot.laws.direct.six_dof import HostDirectAutopilot
from autopilot.host.selection import UnstableInnerLoopWarning
from autopilot.scenarios.flight_file import RUNS_DIR, load_flight

TAIL_AFT = ("c172p", "737", "T38")


def _fly(plan):
    res = flight.fly(prepare(plan))
    assert res.completed, res.stop_reason
    return res


@pytest.mark.parametrize("ac", TAIL_AFT)
def test_turn90(ac):
    res = _fly(load_flight(RUNS_DIR / f"{ac}-turn90.toml"))
    s = res.summary
    msg = f"{ac} turn90: {s}"
    assert s["max_abs_bank_deg"] == pytest.approx(30.0, abs=2.0), msg
    # issue: gamma_per_bank <= 0.002, altitude_dev_ft <= 3, max_abs_beta_deg <= 0.3
    # measured: c172p 1.7e-4 / 0.04 ft / 0.016 deg; 737 4e-5 / 0.09 / 0.008; T38 3e-5 / 0.03 / 0.006
    assert s["gamma_per_bank"] <= 0.002 / 4, msg
    assert s["altitude_dev_ft"] <= 3.0 / 10, msg
    assert s["max_abs_beta_deg"] <= 0.3 / 10, msg
    assert abs(math.degrees(res.log.psi_rad.iloc[-1]) - 90.0) < 0.05, msg
    assert s["saturated_s"] == 0.0
    if ac in ("737", "T38"):  # their stock yaw damper / yaw SAS is out of the loop (project 'bare' variant)
        assert s["variant"] == "bare"


@pytest.mark.parametrize("ac", TAIL_AFT)
def test_climb(ac):
    s = _fly(load_flight(RUNS_DIR / f"{ac}-climb.toml")).summary
    # issue: psi_dev_deg <= 0.02 (measured 0.0012 c172p, 1.2e-4 737, 6e-5 T38); gamma follows its Eq. 31 reference
    assert s["psi_dev_deg"] <= 0.02 / 4, s
    assert s["gamma_dev_deg"] <= 0.05, s


@pytest.mark.parametrize("ac", TAIL_AFT)
def test_fig3c_superposition(ac):
    plan = load_flight(RUNS_DIR / f"{ac}-fig3c.toml")
    part_a = dataclasses.replace(plan, commands=tuple(c for c in plan.commands if c.psi_deg is not None))
    part_b = dataclasses.replace(plan, commands=tuple(c for c in plan.commands if c.gamma_deg is not None))
    logs = [_fly(p).log for p in (plan, part_a, part_b)]
    sup = metrics.superposition_dev_deg(logs[0], logs[1:])
    # issue: within 0.05 deg per channel (measured 0.016/0.038 c172p, 0.033/0.024 737, 0.025/0.036 T38)
    assert max(sup.values()) <= 0.05, sup


def test_paper_inner_loop_on_c172p_warns_before_flight_and_diverges():
    plan = load_flight(RUNS_DIR / "c172p-turn90.toml")
    reports = []
    with pytest.warns(UnstableInnerLoopWarning, match="zero dynamics at trim are unstable"):
        host = flight.prepare(plan, law_factory=selecting_factory("paper", report=reports.append))
    assert "WARNING" in reports[0] and "+15.08" in reports[0]
    res = flight.fly(host)
    assert not res.completed and res.summary["duration_s"] < 3.0, res.stop_reason


def test_auto_selection_reports_and_picks_the_direct_law():
    """(The f16 side, Eq. 21 stable -> the two-loop law, is pinned on its derivatives in tests/test_tailaft.py.)"""
    reports = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableInnerLoopWarning)
        for ac in TAIL_AFT:
            plan = load_flight(RUNS_DIR / f"{ac}-turn90.toml")
            host = prepare(plan.with_duration(1.0), inner_loop="auto", report=reports.append)
            assert host.law.selection.representation == "direct"
            assert isinstance(host.law, HostDirectAutopilot)
    assert all("unstable" in r and "direct law" in r for r in reports)


def _plan(ac, alt, kcas, commands, duration_s, name):
    from autopilot.scenarios.flight_file import parse_flight

    return parse_flight({"aircraft": ac, "duration_s": duration_s,
                         "initial": {"altitude_ft": alt, "speed_kcas": kcas}, "command": commands}, name=name)


def test_speed_protection_737_steep_climb():
    """A 7-deg climb at 20000 ft / 300 KCAS needs more than full throttle: with the protection the command is
    limited (logged) and the true airspeed settles 3 kt low; without it the 737 loses 78 kt in two minutes."""
    from autopilot.conventions import KT_TO_FPS
    from autopilot.laws.direct.six_dof import DirectHostConfig

    plan = _plan("737", 20000, 300, [{"t_s": 5, "gamma_deg": 7, "rate_deg_s": 0.5}], 120, "climb7")
    res = flight.fly(prepare(plan))
    assert res.completed, res.stop_reason
    L = res.log
    vt0 = L.vt_fps.iloc[0]
    active_s = L.speed_limit_active.astype(bool).sum() * (L.time_s.iloc[1] - L.time_s.iloc[0])
    assert active_s > 80.0                                               # measured 97.5 s
    assert (vt0 - L.vt_fps.min()) / KT_TO_FPS < 8.0                       # measured 6.9 kt (transient)
    assert (vt0 - L.vt_fps.iloc[-1]) / KT_TO_FPS == pytest.approx(3.0, abs=0.3)   # settles at the margin
    assert math.degrees(L.gamma_cmd_limited_rad.iloc[-1]) < 5.0          # what the excess thrust allows (4.4 deg)
    off = flight.fly(prepare(plan, direct_config=DirectHostConfig(speed_protection=None)))
    assert (vt0 - off.log.vt_fps.iloc[-1]) / KT_TO_FPS > 50.0             # measured 78 kt


def test_gain_scheduling_737_climb_through_5000_ft_then_turn():
    """3-deg climb from 20000 to 25000 ft (CAS falls from 300 to 277 kt at constant TAS), then a 90-deg turn at
    the top, with derivatives interpolated from three identified points along the path: same figures."""
    import numpy as np

    from autopilot.identification.identify import identify
    from autopilot.laws.direct.six_dof import DirectHostConfig

    grid = ((20000.0, 300.0), (22500.0, 288.3), (25000.0, 277.9))
    pts = tuple((h, identify("737", h, v).derivatives) for h, v in grid)
    t_turn = 168
    cmds = [{"t_s": 5, "gamma_deg": 3, "rate_deg_s": 0.5}, {"t_s": 148, "gamma_deg": 0, "rate_deg_s": 0.5},
            {"t_s": t_turn, "psi_deg": 90, "rate_deg_s": 1.58}]
    res = flight.fly(prepare(_plan("737", 20000, 300, cmds, 250, "climb-turn"), direct_config=DirectHostConfig(schedule=pts)))
    assert res.completed, res.stop_reason
    assert res.summary["law_backend"] == "c", res.summary.get("law_backend_note")  # the scheduled law compiles
    L = res.log
    climb, turn = L[L.time_s < t_turn - 1], L[L.time_s >= t_turn - 1]
    assert turn.h_ft.iloc[0] - L.h_ft.iloc[0] == pytest.approx(5000.0, abs=100.0)
    assert np.degrees(np.max(np.abs(climb.psi_rad - climb.psi_ref_rad))) <= 0.02        # measured 1e-4
    gpb = np.max(np.abs(turn.gamma_rad - turn.gamma_ref_rad)) / np.max(np.abs(turn.phi_rad))
    assert gpb <= 0.002                                                                    # measured 7e-5
    assert np.max(np.abs(turn.h_ft - turn.h_ft.iloc[0])) <= 3.0                            # measured 0.11 ft
    assert np.degrees(np.max(np.abs(turn.beta_rad))) <= 0.3                                # measured 0.010 deg


def test_direct_law_also_flies_the_f16_when_asked():
    """The f16's Eq. 21 is internally stable (auto keeps the paper's loops there), but the direct law needs no such
    luck: asked for explicitly it reaches the same figures (measured 4e-5, 0.02 ft, 0.004 deg at 30 deg of bank)."""
    plan = _plan("f16", 10000, 400, [{"t_s": 5, "psi_deg": 90, "rate_deg_s": 1.36}], 90, "turn90")
    s = _fly(plan).summary
    assert s["gamma_per_bank"] <= 0.002 / 4 and s["altitude_dev_ft"] <= 0.3 and s["max_abs_beta_deg"] <= 0.03, s


def test_aircraft_outside_the_list_identified_at_its_initial_condition_then_flown():
    """c172x at 3000 ft / 90 KCAS: no stored derivatives there, so the host identifies them at the initial condition;
    the selection picks the direct law (Eq. 21 zero +21 1/s); turn90 at 30 deg of bank, no tuning."""
    reports = []
    plan = _plan("c172x", 3000, 90, [{"t_s": 5, "psi_deg": 90, "rate_deg_s": 6.704}], 39, "turn90")
    host = prepare(plan, inner_loop="auto", report=reports.append)
    assert host.derivatives_source.startswith("identified at 3000 ft, 90 KCAS")
    assert host.law.selection.representation == "direct" and "unstable" in reports[0]
    res = flight.fly(host)
    assert res.completed, res.stop_reason
    s = res.summary
    # measured 8e-5, 0.015 ft, 0.013 deg
    assert s["gamma_per_bank"] <= 0.002 / 4 and s["altitude_dev_ft"] <= 0.3 and s["max_abs_beta_deg"] <= 0.03, s
