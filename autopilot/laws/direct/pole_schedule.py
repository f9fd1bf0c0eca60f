"""Gain schedule of the direct law's loop bandwidths over the envelope: pole-radius scales as functions of the
dynamic pressure at trim.

The direct law's error poles (:class:`~autopilot.laws.direct.law.DirectGains`: gamma and psi, four each) and its
sideslip rudder's poles (:mod:`autopilot.laws.direct.sideslip_rudder`, three) set each loop's crossover: the loop
broken at the elevator or the aileron is about ``(c s^3 + b s^2 + a s + k) / s^4`` of that channel's error
polynomial, crossing over near ``c``, the sum of the poles, and the delay margin is the phase margin over the
crossover. Multiplying a channel's poles by ``s`` keeps their pattern (damping) and moves that crossover by about
``s``. A :class:`PoleSchedule` gives that factor per channel as a piecewise-linear function of the dynamic pressure
``qbar`` (psf) at the flight's trim, clamped to its end values outside its knots; 1 leaves the poles the law would
otherwise fly (the aircraft's configured poles or the default rule's).

Where it acts: when the law is designed at the flight's trim (:class:`~autopilot.laws.direct.six_dof.
HostDirectAutopilot`, the same design-at-trim as the law's identified derivatives). The scales are constants of a
flight: the per-step law (and its compiled C form) is unchanged. A flight that moves far in dynamic pressure flies
the scales of its start; the configured aircraft's flights (turns and climbs at one airspeed under the
autothrottle) change qbar by a few percent.

The knots are chosen from the stability margins at the grid points (:mod:`autopilot.margins.schedule`,
``autopilot margins --derive-schedule``), not per point by hand; they are stated in the aircraft's
``jsbsim_models/<aircraft>/config.toml`` ``[autopilot.pole_schedule]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot.errors import UserInputError

CHANNELS: tuple[str, ...] = ("gamma", "psi", "rudder", "autothrottle")
"""The scaled pole sets: the gamma and psi error poles, the sideslip rudder's poles; and the autothrottle's PI
(both gains times the scale: its zero kept, its crossover moved by about the scale)."""

SCALE_RANGE: tuple[float, float] = (0.25, 2.0)
"""Allowed pole-radius scales (a schedule that moves a crossover by more than a factor 4 is a redesign)."""


@dataclass(frozen=True)
class PoleSchedule:
    """Pole-radius scales per channel at knots of dynamic pressure (psf), linearly interpolated, clamped outside.

    ``gamma``, ``psi``, ``rudder``, ``autothrottle``: one scale per knot, or None (that channel unscaled)."""

    qbar_psf: tuple[float, ...]
    gamma: tuple[float, ...] | None = None
    psi: tuple[float, ...] | None = None
    rudder: tuple[float, ...] | None = None
    autothrottle: tuple[float, ...] | None = None

    def __post_init__(self):
        q = self.qbar_psf
        if len(q) < 1 or any(not (isinstance(v, float) and v > 0.0) for v in q) \
                or any(b <= a for a, b in zip(q, q[1:])):
            raise UserInputError(f"pole_schedule: qbar_psf = {list(q)!r} must be positive and increasing")
        for ch in CHANNELS:
            v = getattr(self, ch)
            if v is None:
                continue
            if len(v) != len(q):
                raise UserInputError(f"pole_schedule: {ch} has {len(v)} scales for {len(q)} qbar_psf knots")
            lo, hi = SCALE_RANGE
            bad = [s for s in v if not lo <= s <= hi]
            if bad:
                raise UserInputError(f"pole_schedule: {ch} scale {bad[0]!r}; allowed: {lo:g} to {hi:g}")

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> PoleSchedule | None:
        """From an ``[autopilot.pole_schedule]`` table (``qbar_psf`` and any of :data:`CHANNELS`, lists
        of numbers); an empty table is no schedule (None: what a run folder's ``flight.toml`` records, its poles
        being those that flew)."""
        table = dict(table)
        if not table:
            return None
        keys = ("qbar_psf",) + CHANNELS
        for k in table:
            if k not in keys:
                raise UserInputError(f"pole_schedule: unknown key {k!r}; allowed: {', '.join(keys)}")
        if "qbar_psf" not in table:
            raise UserInputError("pole_schedule: qbar_psf (the knots, psf) is missing")
        if not any(ch in table for ch in CHANNELS):
            raise UserInputError(f"pole_schedule: no channel to scale; give any of {', '.join(CHANNELS)}")

        def floats(k):
            v = table[k]
            if not isinstance(v, (list, tuple)) or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                       for x in v):
                raise UserInputError(f"pole_schedule: {k} = {v!r} must be a list of numbers")
            return tuple(float(x) for x in v)

        return cls(qbar_psf=floats("qbar_psf"), **{ch: floats(ch) for ch in CHANNELS if ch in table})

    def as_table(self) -> dict[str, list[float]]:
        out = {"qbar_psf": list(self.qbar_psf)}
        out.update({ch: list(getattr(self, ch)) for ch in CHANNELS if getattr(self, ch) is not None})
        return out

    def scales_at(self, qbar_psf: float) -> dict[str, float]:
        """The scale of each channel at ``qbar_psf`` (1 for a channel the schedule does not name)."""
        out = {}
        for ch in CHANNELS:
            v = getattr(self, ch)
            out[ch] = 1.0 if v is None else float(np.interp(qbar_psf, self.qbar_psf, v))
        return out


def scaled(poles: Sequence[complex], scale: float) -> tuple[complex, ...]:
    """``poles`` with their radius times ``scale`` (the pattern, i.e. the damping, kept)."""
    return tuple(complex(z) * scale for z in poles)
