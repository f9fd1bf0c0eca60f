"""Wall-clock pacing of a flight (``autopilot fly --realtime [--rate-factor X]``): host side, not a law.

A flight runs as fast as the CPU allows (about 200x real time for the f16 at 120 Hz), which cannot be watched in
FlightGear. :class:`Pacer` wraps the FDM's step function: before each step it sleeps until the wall clock has
caught up with the simulated time divided by the rate factor, so simulated time ``t`` is reached at wall time
``t / rate_factor`` after the first step.

**Missed frames.** Each FDM step has a wall-clock deadline, ``wall0 + t_k / rate_factor``. When the loop reaches
step ``k`` later than its deadline plus one step period (``dt / rate_factor``), the step is counted as missed: the
simulation fell more than one frame behind the clock (the law, logging, the OS or a slow machine took the time).
The loop does not skip steps to catch up (a skipped step would change the flight); it runs late steps without
sleeping until it is back on schedule. :attr:`Pacer.missed_frames` counts missed steps and
:attr:`Pacer.worst_lag_s` is the largest lateness seen (wall seconds behind the deadline). Sleep granularity of
the OS (~0.1 ms on Linux) is far below the 8.3 ms step, so an idle machine misses none.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from autopilot.errors import UserInputError

RATE_FACTOR_RANGE: tuple[float, float] = (0.01, 100.0)
"""Allowed ``--rate-factor`` (simulated seconds per wall second): slow motion to 100x."""


@dataclass
class Pacer:
    """Sleep so that simulated time advances at ``rate_factor`` times the wall clock (module docstring).

    Parameters
    ----------
    step_s : float
        Simulated time of one call of the wrapped function (the FDM step), s.
    rate_factor : float
        Simulated seconds per wall-clock second (1 = real time).
    clock, sleep : callables
        Wall clock (s) and sleep (s); defaults ``time.perf_counter`` and ``time.sleep`` (replaceable in tests).
    """

    step_s: float
    rate_factor: float = 1.0
    clock: Callable[[], float] = time.perf_counter
    sleep: Callable[[float], None] = time.sleep
    steps: int = 0
    missed_frames: int = 0
    worst_lag_s: float = 0.0
    _wall0: float | None = field(default=None, repr=False)

    def __post_init__(self):
        lo, hi = RATE_FACTOR_RANGE
        if not (math.isfinite(self.rate_factor) and lo <= self.rate_factor <= hi):
            raise UserInputError(f"--rate-factor {self.rate_factor!r}; allowed: [{lo:g}, {hi:g}] "
                                 "(simulated seconds per wall-clock second)")
        if not self.step_s > 0:
            raise UserInputError(f"pacing step {self.step_s!r} s; allowed: > 0")

    @property
    def frame_wall_s(self) -> float:
        """Wall time of one step, s."""
        return self.step_s / self.rate_factor

    def wait(self) -> None:
        """Called before each step: sleep until its deadline, or count it as missed when a frame late."""
        now = self.clock()
        if self._wall0 is None:
            self._wall0 = now
        deadline = self._wall0 + self.steps * self.frame_wall_s
        lag = now - deadline
        if lag < 0.0:
            self.sleep(-lag)
        else:
            if lag > self.worst_lag_s:
                self.worst_lag_s = lag
            if lag > self.frame_wall_s:
                self.missed_frames += 1
        self.steps += 1

    def wrap(self, step: Callable[[], Any]) -> Callable[[], Any]:
        """``step`` paced: each call waits for its deadline first."""
        wait = self.wait

        def paced():
            wait()
            return step()

        return paced

    def report(self) -> dict[str, Any]:
        """Summary entries: ``realtime_rate_factor``, ``realtime_steps``, ``realtime_missed_frames``,
        ``realtime_worst_lag_s``."""
        return {"realtime_rate_factor": self.rate_factor, "realtime_steps": self.steps,
                "realtime_missed_frames": self.missed_frames, "realtime_worst_lag_s": self.worst_lag_s}

    def describe(self) -> str:
        """One line for the user."""
        return (f"real time x{self.rate_factor:g}: {self.missed_frames} of {self.steps} frames missed "
                f"(> {1e3 * self.frame_wall_s:.1f} ms late), worst lag {1e3 * self.worst_lag_s:.1f} ms")
