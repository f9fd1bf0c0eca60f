"""Aircraft whose derivatives are per unit of normalized surface position (T38, ``control_unit = "norm-position"``) go
through the one :func:`autopilot.host.flight.prepare` (wiring.prepare asks for it with ``control_units``): the
``[guidance]`` table, surface limits from the channel (range in normalized units, rate from travel_time_s) and a
single FDM load, like every other aircraft."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from autopilot.errors import UserInputError
from autopilot.host import flight, wiring

T38_BASE = {"aircraft": "T38", "duration_s": 4.0, "initial": {"altitude_ft": 10000.0, "speed_kcas": 350.0}}


def test_limits_in_normalized_units_use_the_channel():
    fdm = SimpleNamespace(config=SimpleNamespace(channels={
        "Pitch": {"range_rad": [-0.4, 0.3], "travel_time_s": 2.0},     # rad range: not a normalized range
        "Roll": {"clip_norm": [-0.5, 1.0]},                            # a negative gain flips the clip
        "Yaw": {"clip_norm": [-0.5, 1.0], "travel_time_s": 4.0}}))
    gains = {"elevator": 0.9, "aileron": -0.8, "rudder": 1.0}
    e, a, r = flight._limits(fdm, gains, "norm-position")
    assert (e.min_rad, e.max_rad, e.rate_rad_s) == (pytest.approx(-0.9), pytest.approx(0.9), pytest.approx(0.45))
    assert (a.min_rad, a.max_rad, a.rate_rad_s) == (pytest.approx(-0.8), pytest.approx(0.4), math.inf)
    assert (r.min_rad, r.max_rad, r.rate_rad_s) == (pytest.approx(-0.5), pytest.approx(1.0), pytest.approx(0.25))
    e, _, _ = flight._limits(fdm, gains)                                # rad: the channel's range_rad
    assert (e.min_rad, e.max_rad) == (pytest.approx(-0.4), pytest.approx(0.3))


@pytest.mark.jsbsim
def test_t38_guidance_and_one_fdm(monkeypatch):
    """A T38 flight keeps its [guidance] table (the normalized-unit copy of prepare dropped it) and loads the FDM
    once (the copy loaded it again after the host refused the units)."""
    from autopilot.host import jsbsim_adapter

    from autopilot.laws.common.guidance import GuidedLaw
    from autopilot.scenarios.flight_file import parse_flight

    loads = []
    real = jsbsim_adapter.FDM

    class Counting(real):
        def __init__(self, *a, **k):
            loads.append(a)
            super().__init__(*a, **k)

    monkeypatch.setattr(flight, "FDM", Counting)
    monkeypatch.setattr(jsbsim_adapter, "FDM", Counting)
    plan = parse_flight({**T38_BASE, "guidance": {"altitude_hold": True}}, name="t38-guided")
    host = wiring.prepare(plan, inner_loop="auto")
    assert len(loads) == 1
    assert isinstance(host.law, GuidedLaw)
    assert "normalized surface units" in host.derivatives_source
    res = flight.fly(host)
    assert res.completed, res.stop_reason
    assert "gamma_guidance_cmd_rad" in res.log.columns
    assert res.summary["altitude_dev_ft"] < 1.0


@pytest.mark.jsbsim
def test_host_law_still_refuses_normalized_units():
    """The paper's two-loop law (rad only) refuses norm-position derivatives, naming the unit."""
    from autopilot.scenarios.flight_file import parse_flight

    with pytest.raises(UserInputError, match="control_unit 'norm-position'"):
        wiring.prepare(parse_flight(T38_BASE, name="t38"), inner_loop="paper")
