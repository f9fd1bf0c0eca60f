"""autopilot.host.pacing: `fly --realtime [--rate-factor X]` paces the FDM steps to the wall clock and counts the
frames that ran more than one frame late (on a fake clock, so the test is exact and takes no wall time)."""

from __future__ import annotations

import pytest

from autopilot.errors import UserInputError
from autopilot.host.pacing import Pacer


class FakeClock:
    def __init__(self):
        self.t = 100.0
        self.slept = 0.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        assert s > 0
        self.t += s
        self.slept += s


@pytest.mark.parametrize("rate", [1.0, 4.0, 0.5])
def test_idle_loop_runs_at_the_rate_factor_and_misses_nothing(rate):
    clk = FakeClock()
    dt = 1.0 / 120.0
    p = Pacer(dt, rate, clock=clk, sleep=clk.sleep)
    step = p.wrap(lambda: None)
    work_s = 0.1 * dt / rate  # each step costs 10 % of its wall budget
    for _ in range(1201):
        step()
        clk.t += work_s
    # step k starts at wall0 + k dt / rate: 1200 steps after the first = 10 s simulated
    assert clk.t - 100.0 == pytest.approx(1200 * dt / rate + work_s, rel=1e-9)
    assert p.missed_frames == 0 and p.worst_lag_s == 0.0
    assert p.report()["realtime_steps"] == 1201


def test_a_stall_counts_missed_frames_and_the_worst_lag_then_catches_up():
    clk = FakeClock()
    dt = 0.01
    p = Pacer(dt, 1.0, clock=clk, sleep=clk.sleep)
    step = p.wrap(lambda: None)
    for k in range(100):
        step()
        if k == 10:
            clk.t += 0.055  # one step takes 5.5 frames: steps 11..15 start late by 4.5, 3.5, ..., 0.5 frames
    assert p.worst_lag_s == pytest.approx(0.045, abs=1e-12)
    assert p.missed_frames == 4  # lags 4.5, 3.5, 2.5, 1.5 frames (> 1 frame); 0.5 frame is not a miss
    # back on schedule afterwards: step 99 starts at wall0 + 0.99 s
    assert clk.t == pytest.approx(100.0 + 0.99, abs=1e-9)


@pytest.mark.parametrize("rate", [0.0, -1.0, float("nan"), float("inf"), 1000.0])
def test_rate_factor_range(rate):
    with pytest.raises(UserInputError, match="--rate-factor"):
        Pacer(0.01, rate)
