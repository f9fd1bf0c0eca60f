"""Command profiles of the paper's figures (Fig. 2 pulse, Fig. 3a/3b/3c ramps) and the zero-g push-over.

The paper prints no time scales; these are the choices (all breakpoints on whole seconds, so a fixed-step
integrator lands on every corner):

* **Fig. 3a** (horizontal): psi_c ramps up (right turn) 2-12 s, down (left turn) 12-22 s, up (right turn) 22-32 s,
  then holds to 40 s. The ramp rate is the steady turn rate at ``bank_deg`` (40 deg), ``(g/V0) tan(bank)``, so the
  bank reaches about 40 deg.
* **Fig. 3b** (vertical): gamma_c ramps at ``climb_rate_deg_s`` (1 deg/s): pull-up 2-7 s to +5 deg, hold, push-over
  12-22 s to -5 deg, hold, pull-up 27-32 s back to 0, hold to 40 s.
* **Fig. 3c**: both at once.
* **Fig. 2**: open loop, a rectangular aileron pulse at wings level (1-2 s) sized for about ``bank_deg`` = 20 deg of
  bank with roll damping alone, ``da = bank (-L_p) / (L_da T)``.
* **zero-g**: a push-over at wings level steeper than g/V0 (gamma_c falling at 1.5 g/V0 rad/s from 2 s to 12 s).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.conventions import RAD_PER_DEG
from autopilot.errors import UserInputError

FIGURES: tuple[str, ...] = ("2", "3a", "3b", "3c")


@dataclass(frozen=True)
class Ramp:
    """Piecewise-linear signal through ``(time_s, value)`` breakpoints, held constant outside them."""

    times_s: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        if len(self.times_s) != len(self.values) or not self.times_s:
            raise UserInputError("a ramp needs as many values as breakpoint times (at least one)")
        if any(b <= a for a, b in zip(self.times_s, self.times_s[1:])):
            raise UserInputError(f"ramp breakpoint times {self.times_s} must increase")

    @classmethod
    def zero(cls) -> Ramp:
        return cls((0.0,), (0.0,))

    def __call__(self, t: float) -> float:
        ts, vs = self.times_s, self.values
        if t <= ts[0]:
            return vs[0]
        if t >= ts[-1]:
            return vs[-1]
        i = bisect.bisect_right(ts, t) - 1
        return vs[i] + (vs[i + 1] - vs[i]) * (t - ts[i]) / (ts[i + 1] - ts[i])

    def __add__(self, other: Ramp) -> Ramp:
        ts = tuple(sorted(set(self.times_s) | set(other.times_s)))
        return Ramp(ts, tuple(self(t) + other(t) for t in ts))


@dataclass(frozen=True)
class Pulse:
    """Rectangular pulse of ``amplitude`` between ``start_s`` and ``end_s`` (else 0)."""

    start_s: float
    end_s: float
    amplitude: float

    def __call__(self, t: float) -> float:
        return self.amplitude if self.start_s <= t < self.end_s else 0.0


@dataclass(frozen=True)
class Profile:
    """What a figure commands: ``gamma_cmd_rad(t)``, ``psi_cmd_rad(t)``, or an open-loop aileron ``pulse``."""

    name: str
    duration_s: float
    gamma_cmd_rad: Ramp
    psi_cmd_rad: Ramp
    aileron_pulse: Pulse | None = None

    @property
    def closed_loop(self) -> bool:
        return self.aileron_pulse is None


def _scaled(times: Sequence[float], shape: Sequence[float], scale: float) -> Ramp:
    return Ramp(tuple(float(t) for t in times), tuple(scale * s for s in shape))


def horizontal(g_over_V: float, bank_deg: float = 40.0) -> Ramp:
    """Fig. 3a psi_c: right, left, right turn ramps at the steady turn rate of ``bank_deg``."""
    rate = g_over_V * math.tan(bank_deg * RAD_PER_DEG)
    return _scaled((0, 2, 12, 22, 32), (0, 0, 10, 0, 10), rate)


def vertical(climb_rate_deg_s: float = 1.0) -> Ramp:
    """Fig. 3b gamma_c: pull-up, push-over, pull-up ramps (+-5 deg)."""
    return _scaled((0, 2, 7, 12, 22, 27, 32), (0, 0, 5, 5, -5, -5, 0), climb_rate_deg_s * RAD_PER_DEG)


def figure_profile(figure: str, g_over_V: float, L_p: float = -1.0, L_da: float = 1.0,
                   bank_deg: float | None = None, duration_s: float = 40.0) -> Profile:
    """The command profile of ``figure`` (one of :data:`FIGURES`)."""
    if figure not in FIGURES:
        raise UserInputError(f"figure {figure!r} unknown; allowed: {', '.join(FIGURES)}")
    if figure == "2":
        bank = (20.0 if bank_deg is None else bank_deg) * RAD_PER_DEG
        if L_da == 0.0 or L_p >= 0.0:
            raise UserInputError("Fig. 2 pulse sizing needs L_da != 0 and L_p < 0")
        amp = bank * (-L_p) / (L_da * 1.0)
        return Profile("2", duration_s, Ramp.zero(), Ramp.zero(), Pulse(1.0, 2.0, amp))
    bank_deg = 40.0 if bank_deg is None else bank_deg
    gam = vertical() if figure in ("3b", "3c") else Ramp.zero()
    psi = horizontal(g_over_V, bank_deg) if figure in ("3a", "3c") else Ramp.zero()
    return Profile(figure, duration_s, gam, psi)


def zero_g_pushover(g_over_V: float, rate_factor: float = 1.5, duration_s: float = 15.0) -> Profile:
    """Push-over at wings level with gamma_c falling at ``rate_factor * g/V0`` rad/s from 2 s to 12 s."""
    if rate_factor <= 0:
        raise UserInputError(f"push-over rate factor {rate_factor!r} must be > 0")
    gam = Ramp((0.0, 2.0, 12.0), (0.0, 0.0, -10.0 * rate_factor * g_over_V))
    return Profile("zero-g", duration_s, gam, Ramp.zero())
