"""The one interface every law in :mod:`autopilot.laws` shares with its host.

A law is a pure function of a measured snapshot and its explicit controller state::

    outputs, state_dot = law.step(snapshot, state, gamma_cmd_rad, psi_cmd_rad)

* ``snapshot``: a float tuple in the order of :data:`SNAPSHOT_NAMES` (radians, seconds, feet where JSBSim speaks
  them); the 5-DOF study uses the :class:`Snapshot` record instead.
* ``state``: a float tuple in the order of ``law.state_names``; ``law.initial_state()`` gives it at trim.
* ``outputs``: a tuple in the order of ``law.output_names``, whose first four entries are always the elevator,
  aileron and rudder commands (rad of deflection, or normalized position where the law's derivatives are per norm-position) and
  the throttle (0..1); ``state_dot`` is the state's time derivative. Integrating it per frame is the host's job.

What the host hands a law at construction: the identified :class:`~autopilot.models.derivatives.Derivatives`, the
:class:`TrimCommands` (what the law must output at t = 0 to start in trim) and one :class:`SurfaceLimits` per
surface (elevator, aileron, rudder). Tuples, not dataclasses, in the per-step call: it runs every 1/120 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.errors import FlightStopped, UserInputError

SNAPSHOT_NAMES: tuple[str, ...] = (
    "phi_rad", "p_rad_s", "q_rad_s", "r_rad_s", "alpha_rad", "alpha_dot_rad_s", "beta_rad", "beta_dot_rad_s",
    "gamma_rad", "psi_rad", "vt_fps", "h_ft",
)
"""Order of the snapshot tuple. ``psi_rad`` is the ground track, *unwrapped* by the host (continuous)."""


@dataclass(frozen=True)
class SurfaceLimits:
    """Throws (rad of deflection) and actuator rate (rad/s) of one surface."""

    min_rad: float
    max_rad: float
    rate_rad_s: float = math.inf

    def __post_init__(self):
        if not self.min_rad < self.max_rad or self.rate_rad_s <= 0:
            raise UserInputError(f"surface limits {self} need min_rad < max_rad and rate_rad_s > 0")


@dataclass(frozen=True)
class TrimCommands:
    """What the law must output at t = 0 to start in trim: total surface positions (rad) and throttle (0..1)."""

    elevator_rad: float = 0.0
    aileron_rad: float = 0.0
    rudder_rad: float = 0.0
    throttle_norm: float = 0.0
    vt_fps: float = 0.0
    gamma_rad: float = 0.0
    psi_rad: float = 0.0
    alpha_rad: float = 0.0
    phi_rad: float | None = None
    """Bank of the trimmed straight flight, rad (None: the law is not started from a trim, e.g. the plugin's
    engagement in the user's own flight). Where it is given, a law may preset its integrators to hold that trim
    (:meth:`autopilot.laws.direct.six_dof.HostDirectAutopilot.initial_state`)."""
    beta_rad: float = 0.0
    altitude_ft: float = 0.0
    qbar_psf: float | None = None
    """Dynamic pressure at trim, psf (None: not known; a scheduled law then flies unscaled,
    :mod:`autopilot.laws.direct.pole_schedule`)."""
    stall_speed_fps: float = 0.0
    """1-g stall speed at the trim (true airspeed, ft/s), measured on the model's lift curve when the law asks for
    it (:meth:`autopilot.host.jsbsim_adapter.FDM.stall_point`; a speed protection on the stall margin); 0: not
    measured."""


class SingularityReached(FlightStopped):
    """``|q_w + (g/V0) cos(phi)|`` fell below the tolerance: Eq. 29 would divide by (nearly) zero."""


@dataclass(frozen=True)
class Snapshot:
    """What the law measures, radians and seconds. ``q_w_rad_s = q - alpha_dot`` (Eq. A3a)."""

    q_w_rad_s: float
    q_rad_s: float
    p_rad_s: float
    r_rad_s: float
    phi_rad: float
    beta_rad: float
    gamma_rad: float
    psi_rad: float


def clip(value: float, lo: float, hi: float) -> tuple[float, bool]:
    """``(value clipped to [lo, hi], whether it was clipped)``: a surface at its throw."""
    clipped = False
    if value > hi:
        value, clipped = hi, True
    elif value < lo:
        value, clipped = lo, True
    return value, clipped


def polynomial_from_poles(poles, what: str = "poles") -> tuple[float, ...]:
    """``(k_0, ..., k_{n-1})`` of the monic ``s^n + k_{n-1} s^(n-1) + ... + k_0`` whose roots are ``poles`` (1/s):
    the Eq. 15 gains of one channel (:func:`autopilot.theory.control_law.gains_from_poles`), for a *stable* design.

    Raises :class:`UserInputError` naming ``what`` for a non-finite pole, a pole with real part >= 0, or complex
    poles without their conjugates."""
    from autopilot.theory.numeric import gains_from_poles

    poles = tuple(complex(z) for z in poles)
    shown = [complex(z) if complex(z).imag else complex(z).real for z in poles]
    if not all(math.isfinite(z.real) and math.isfinite(z.imag) for z in poles):
        raise UserInputError(f"{what} = {shown}: every pole must be a finite number")
    if any(z.real >= 0.0 for z in poles):
        raise UserInputError(f"{what} = {shown}: every pole must have a negative real part")
    try:
        return gains_from_poles(poles).coefficients
    except ValueError as exc:
        raise UserInputError(f"{what} = {shown}: {exc}") from None


class LawWrapper:
    """Base of a law that wraps another (``inner``): same state, outputs and initial state, and every other
    attribute (config, nominal, trim, limits, selection, ...) read through to the wrapped law; a subclass
    overrides :meth:`step` (and ``output_names`` where it adds outputs)."""

    def __init__(self, inner):
        self.inner = inner
        self.state_names = inner.state_names
        self.output_names = inner.output_names

    def __getattr__(self, name: str):
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def initial_state(self):
        return self.inner.initial_state()

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        return self.inner.step(s, x, gamma_cmd_rad, psi_cmd_rad)
