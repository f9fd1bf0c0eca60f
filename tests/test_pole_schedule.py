"""The direct law's bandwidth schedule over the envelope (issue 13: margins of the configured aircraft over their grids).

* the schedule itself: piecewise-linear in qbar, clamped, one-line errors; the law it builds has the poles scaled
  (pattern kept) and the autothrottle's PI scaled, and nothing changes without a dynamic pressure at trim;
* on JSBSim: at two grid points that missed without it (c172p 4000 ft / 120 KCAS: all-loop delay margin 0.081 s,
  rudder 42.3 deg, throttle 44.6 deg; T38 10000 ft / 420 KCAS: aileron delay margin 0.090 s) the configured
  (scheduled) law meets 6 dB / 45 deg / 0.1 s in every loop and all loops at once, while the same law unscheduled
  misses there; at the T38's reference condition the schedule leaves the margins exactly as they were;
* a run folder's recorded table flies the same law again (the scheduled poles recorded, not scaled twice).
"""

from __future__ import annotations

import cmath
from dataclasses import replace
from pathlib import Path

import pytest

from autopilot.errors import UserInputError
from autopilot.laws.direct.pole_schedule import PoleSchedule
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.models.derivatives import Derivatives

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
LIMITS = (SurfaceLimits(-0.3, 0.2), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))


def test_schedule_interpolates_in_qbar_and_clamps():
    s = PoleSchedule.from_table({"qbar_psf": [30, 50], "psi": [1.0, 0.8], "autothrottle": [0.9, 0.9]})
    assert s.scales_at(40.0) == pytest.approx({"gamma": 1.0, "psi": 0.9, "rudder": 1.0, "autothrottle": 0.9})
    assert s.scales_at(10.0)["psi"] == 1.0 and s.scales_at(90.0)["psi"] == 0.8
    assert PoleSchedule.from_table({}) is None  # what a run folder's flight.toml records: the poles that flew


@pytest.mark.parametrize("table, text", [
    ({"qbar_psf": [50, 30], "psi": [1, 1]}, "increasing"),
    ({"qbar_psf": [30, 50], "psi": [1]}, "1 scales for 2"),
    ({"qbar_psf": [30], "psi": [0.1]}, "allowed: 0.25 to 2"),
    ({"qbar_psf": [30], "yaw": [1]}, "unknown key 'yaw'"),
    ({"psi": [1]}, "qbar_psf"),
    ({"qbar_psf": [30]}, "no channel"),
    ({"qbar_psf": [30], "psi": ["x"]}, "list of numbers"),
])
def test_bad_schedule_is_a_one_line_error(table, text):
    with pytest.raises(UserInputError, match=text) as exc:
        PoleSchedule.from_table(table)
    assert "\n" not in str(exc.value)


def test_scheduled_law_scales_its_poles_and_autothrottle_at_the_trim_qbar():
    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    trim = TrimCommands(elevator_rad=-0.02, throttle_norm=0.6, vt_fps=170.0, altitude_ft=4000.0, qbar_psf=45.0)
    sched = PoleSchedule.from_table({"qbar_psf": [40.0, 50.0], "gamma": [1.0, 0.8], "psi": [0.9, 0.7],
                                     "rudder": [1.0, 0.9], "autothrottle": [0.95, 0.85]})
    base = HostDirectAutopilot(d, trim, LIMITS)
    law = HostDirectAutopilot(d, trim, LIMITS, DirectHostConfig(pole_schedule=sched))
    for name, k in (("gamma_error_poles", 0.9), ("psi_error_poles", 0.8)):
        got, ref = getattr(law.law.gains, name), getattr(base.law.gains, name)
        assert got == pytest.approx([k * z for z in ref], rel=1e-12)
        # the pattern (damping) is kept: the same angles
        assert [cmath.phase(z) for z in got] == pytest.approx([cmath.phase(z) for z in ref], abs=1e-12)
    from autopilot.laws.direct.sideslip_rudder import DEFAULT_POLES

    assert law.config.rudder_poles == pytest.approx([0.95 * complex(z) for z in DEFAULT_POLES])
    assert law.config.autothrottle_gains.k_p_per_fps == pytest.approx(0.9 * base.config.autothrottle_gains.k_p_per_fps)
    assert law.config.autothrottle_gains.k_i_per_ft == pytest.approx(0.9 * base.config.autothrottle_gains.k_i_per_ft)
    # no dynamic pressure at trim (a caller that does not know it): the law flies unscheduled
    plain = HostDirectAutopilot(d, replace(trim, qbar_psf=None), LIMITS, DirectHostConfig(pole_schedule=sched))
    assert plain.law.gains == base.law.gains and plain.pole_scales is None


# ------------------------------------------------------------------------------------------------ on JSBSim
def _margins(aircraft, h, v, table=None):
    from autopilot.margins.run import condition_plan, margins_at

    plan = replace(condition_plan(aircraft, h, v), derivatives="central")
    if table is not None:
        plan = replace(plan, autopilot=table)
    return margins_at(plan)


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.parametrize("aircraft, h, v, missed", [
    ("c172p", 4000.0, 120.0, ("all loops: delay margin", "rudder: phase margin", "throttle: phase margin")),
    ("T38", 10000.0, 420.0, ("aileron: delay margin",)),
])
def test_the_scheduled_law_meets_the_margins_where_the_unscheduled_one_missed(aircraft, h, v, missed):
    pytest.importorskip("control")
    # measured with the schedule: c172p all loops 0.104 s, rudder 54.6 deg, throttle 45.1 deg, aileron 52.9 deg;
    # T38 aileron 0.104 s (63.0 deg at 10.5 rad/s), all loops 0.105 s
    pt = _margins(aircraft, h, v)
    assert pt.shortfalls() == [], pt.shortfalls()
    assert pt.margins.simultaneous.delay_margin_s >= 0.1
    for lm in pt.margins.loops.values():
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= 6.0 and lm.phase_margin_deg >= 45.0
        assert lm.delay_margin_s >= 0.1
    # the same law without the schedule (an empty table: no scaling) misses there, each shortfall as diagnosed
    off = _margins(aircraft, h, v, {"inner_loop": "direct", "pole_schedule": {}})
    text = "; ".join(off.shortfalls())
    for m in missed:
        assert m in text, text


@pytest.mark.slow
@pytest.mark.jsbsim
def test_the_schedule_leaves_the_reference_condition_as_it_was():
    """T38 at 10000 ft / 350 KCAS: the reference condition sits at the 350-KCAS knot (402.8 psf, the column's mean
    qbar; scale 1), so its psi scale is 1 within 1e-3 (measured 0.9999: the trim's qbar is 0.3 psf above the knot)
    and its margins are the unscheduled law's within 0.01 deg and 0.1 ms (measured: aileron 63.114 against 63.113
    deg)."""
    pytest.importorskip("control")
    from autopilot.host import wiring
    from autopilot.margins.run import condition_plan

    assert wiring.prepare(condition_plan("T38")).law.pole_scales["psi"] == pytest.approx(1.0, abs=1e-3)
    on = _margins("T38", 10000.0, 350.0)
    off = _margins("T38", 10000.0, 350.0, {"inner_loop": "direct", "pole_schedule": {}})
    for a, lm in on.margins.loops.items():
        assert lm.phase_margin_deg == pytest.approx(off.margins.loops[a].phase_margin_deg, abs=0.01)
        assert lm.delay_margin_s == pytest.approx(off.margins.loops[a].delay_margin_s, abs=1e-4)
    assert on.margins.simultaneous.delay_margin_s == pytest.approx(off.margins.simultaneous.delay_margin_s, abs=1e-4)


@pytest.mark.slow
@pytest.mark.jsbsim
def test_recorded_table_flies_the_scheduled_law_again():
    """c172p at 4000 ft / 120 KCAS (psi scale 0.85, autothrottle 0.975): the run folder's table (the poles that
    flew, the autothrottle's scale as a constant schedule) builds the same law, not one scaled twice."""
    from autopilot.host import wiring
    from autopilot.margins.run import condition_plan

    plan = condition_plan("c172p", 4000.0, 120.0)
    first = wiring.prepare(plan)
    sc = first.law.pole_scales  # the 120-KCAS knot is the column's mean qbar: 4000 ft is within 0.1 psf of it
    assert sc["psi"] == pytest.approx(0.85, abs=1e-3) and sc["autothrottle"] == pytest.approx(0.975, abs=1e-3)
    again = wiring.prepare(replace(plan, autopilot=first.plan.autopilot))
    assert again.law.law.gains.psi_error_poles == pytest.approx(first.law.law.gains.psi_error_poles, rel=1e-12)
    assert again.law.law.gains.gamma_error_poles == pytest.approx(first.law.law.gains.gamma_error_poles, rel=1e-12)
    assert again.law.config.rudder_poles == pytest.approx(first.law.config.rudder_poles, rel=1e-12)
    assert again.law.config.autothrottle_gains == first.law.config.autothrottle_gains


@pytest.mark.parametrize("argv, text", [
    (["--derive-schedule", "yaw:aileron"], "channel 'yaw' unknown"),
    (["--derive-schedule", "psi:wing"], "loops ['wing']"),
    (["--derive-schedule", "psi"], "CHANNEL:LOOP"),
    (["--derive-schedule", "psi:aileron", "--robust"], "does not take --robust"),
    (["--derive-schedule", "psi:aileron", "--out", "x", "--verify"], "does not take --verify, --out"),
])
def test_derivation_bad_input_is_one_line_exit_2(argv, text, capsys):
    pytest.importorskip("control")
    from autopilot.cli import main

    rc = main(["margins", "--aircraft", "c172p", "--altitude-ft", "4000", "--speed-kcas", "100"] + argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and text in err, err


@pytest.mark.slow
@pytest.mark.jsbsim
def test_the_rule_takes_the_largest_scale_that_meets_the_margins():
    """The derivation on the T38 at 10000 ft, 350 and 420 KCAS (psi for the aileron and all loops): scale 1 where
    the margins are met (350 KCAS), below 1 where they are not (420 KCAS: measured 0.925), every point meeting with
    the derived schedule, and one ladder step more (the next larger scale) missing again: the rule takes no more
    bandwidth out than the margins ask for."""
    pytest.importorskip("control")
    from autopilot.margins.schedule import derive, misses

    d = derive("T38", [10000.0], [350.0, 420.0], {"psi": ("aileron", "all")})
    psi = d.schedule.psi
    assert psi[0] == 1.0 and 0.6 <= psi[1] < 1.0, psi
    assert all(not misses(p, ("aileron", "all")) for p in d.points)
    q = d.qbar_psf[(10000.0, 420.0)]
    up = _margins("T38", 10000.0, 420.0, {"inner_loop": "direct",
                                          "pole_schedule": {"qbar_psf": [q], "psi": [psi[1] + 0.025]}})
    assert misses(up, ("aileron", "all")), up.shortfalls()
