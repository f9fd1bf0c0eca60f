"""Autothrottle: a PI loop on true airspeed, holding the trim value (the paper assumes constant V).

``throttle = throttle_int + k_p (V_ref - V)``, ``throttle_int_dot = k_i (V_ref - V)``, clipped to [0, 1]; the
integrator stops while the output is clipped in the direction of the error (anti-windup). The integrator starts at
the trim throttle, so the loop starts in trim. Pure: state in, (command, state derivative) out.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.errors import UserInputError


@dataclass(frozen=True)
class AutothrottleGains:
    """PI gains: throttle (0..1) per ft/s of airspeed error and per ft of its integral."""

    k_p_per_fps: float = 0.02
    k_i_per_ft: float = 0.004

    def __post_init__(self):
        if self.k_p_per_fps < 0 or self.k_i_per_ft < 0:
            raise UserInputError(f"autothrottle gains {self} must be >= 0")


class Autothrottle:
    """PI airspeed hold around ``vt_ref_fps`` (true airspeed, ft/s)."""

    def __init__(self, gains: AutothrottleGains, vt_ref_fps: float, min_norm: float = 0.0, max_norm: float = 1.0):
        self.gains = gains
        self.vt_ref_fps = float(vt_ref_fps)
        self.min_norm, self.max_norm = min_norm, max_norm

    def step(self, vt_fps: float, throttle_int_norm: float) -> tuple[float, float]:
        """``(throttle_cmd_norm, throttle_int_dot_norm_s)`` at airspeed ``vt_fps``."""
        e = self.vt_ref_fps - vt_fps
        g = self.gains
        u = throttle_int_norm + g.k_p_per_fps * e
        d = g.k_i_per_ft * e
        if u >= self.max_norm:
            u = self.max_norm
            if d > 0.0:
                d = 0.0
        elif u <= self.min_norm:
            u = self.min_norm
            if d < 0.0:
                d = 0.0
        return u, d
