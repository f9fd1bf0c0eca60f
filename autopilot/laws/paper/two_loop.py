"""The paper's flight-path autopilot (Fig. 1): rudder law, inner loop Eq. 21, outer loop Eq. 29, composed.

:meth:`PaperAutopilot.step` is a pure function: a measured :class:`Snapshot`, the controller state (a tuple of floats
named by :attr:`PaperAutopilot.state_names`) and the commands go in; the surface commands, the controller-state
derivative and the internal signals come out. Integrating the controller state is the host's business (the 5-DOF
simulation integrates it with the plant; a sampled host would integrate it per frame).

Controller state:

* ``elevator_int_rad``: the elevator integrator of Fig. 1 (its input is Eq. 21's ``de_dot``);
* ``w1_rad_s2`` (Eq. 29 outer loop): the dynamic extension of Eq. 24, ``w1_dot = w3``;
* ``w4_filt_rad_s`` (alternative outer loop): the approximate differentiator's state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from autopilot.errors import UserInputError
from autopilot.laws.paper import alternative_outer, inner_loop, outer_loop, rudder
from autopilot.laws.paper.alternative_outer import AltGains
from autopilot.laws.paper.inner_loop import QFeedback
from autopilot.laws.paper.outer_loop import OuterGains, ZeroGGuard
from autopilot.laws.interface import SingularityReached, Snapshot
from autopilot.models.derivatives import Derivatives, IdealConstants

OUTER_LOOPS: tuple[str, ...] = ("eq29", "alternative")
NO_SIDE_FORCE = ("the paper's design needs rudder side force (Eq. A4/A6 divide by Y_dr), but this derivative set "
                 "has Y_dr = 0; allowed: a set with Y_dr != 0, e.g. jsbsim_models/f16/derivatives.toml")


@dataclass(frozen=True)
class ControlOutput:
    """One evaluation of the autopilot."""

    elevator_rad: float
    aileron_rad: float
    rudder_rad: float
    elevator_rate_rad_s: float
    """Eq. 21's de_dot (the integrator input; the q-feedback part of the elevator is not included)."""
    w1_rad_s2: float
    w2_rad_s2: float
    w3_rad_s3: float
    n_rad_s: float
    """``q_w + (g/V0) cos(phi)`` (= -|D| of Eq. 27)."""
    guard_active: bool
    w2_unlimited_rad_s2: float
    w3_unlimited_rad_s3: float
    state_dot: tuple[float, ...]


@dataclass(frozen=True)
class AutopilotConfig:
    """Choices of the two-loop design.

    Parameters
    ----------
    q_feedback : bool
        Add ``k_q q`` to the elevator (the paper's Fig. 3 uses it); ``k_q`` gives the internal q/delta_e mode the
        damping ratio ``q_feedback_zeta`` on the ideal model (:meth:`QFeedback.for_damping`).
    rudder : {"beta-hold", "A4", "none"}
        Rudder law (:mod:`autopilot.laws.paper.rudder`); ``"none"`` holds the rudder at trim.
    k_beta_1_s : float
        Sideslip decay rate of the beta-hold rudder, 1/s.
    outer : {"eq29", "alternative"}
        Outer loop: Eq. 29 after the extension of w1, or the ``phi_dot = w4`` form with a differentiator.
    gains, alt_gains
        Outer-loop gains (Eq. 28) for the two forms.
    differentiator_tau_s : float
        Time constant of the approximate differentiator (alternative outer loop), s.
    guard : ZeroGGuard or None
        The zero-g guard; None disables it.
    singular_tol_g : float
        The law refuses to run (raises :class:`SingularityReached`) when ``|n| < singular_tol_g * g/V0``.
    """

    q_feedback: bool = True
    q_feedback_zeta: float = 0.7
    rudder: str = "beta-hold"
    k_beta_1_s: float = 5.0
    outer: str = "eq29"
    gains: OuterGains = field(default_factory=OuterGains.from_poles)
    alt_gains: AltGains = field(default_factory=AltGains.from_poles)
    differentiator_tau_s: float = 0.05
    guard: ZeroGGuard | None = field(default_factory=ZeroGGuard)
    singular_tol_g: float = 0.02

    def __post_init__(self):
        if self.rudder not in rudder.RUDDER_LAWS:
            raise UserInputError(f"rudder law {self.rudder!r} unknown; allowed: {', '.join(rudder.RUDDER_LAWS)}")
        if self.outer not in OUTER_LOOPS:
            raise UserInputError(f"outer loop {self.outer!r} unknown; allowed: {', '.join(OUTER_LOOPS)}")
        if self.k_beta_1_s <= 0 or self.differentiator_tau_s <= 0:
            raise UserInputError("k_beta_1_s and differentiator_tau_s must be > 0")


class PaperAutopilot:
    """Fig. 1 with the law's constants from the *nominal* derivatives.

    Parameters
    ----------
    nominal : Derivatives
        What the designer believes; the ideal constants are ``nominal.ideal(rudder="A4")`` (Eq. A6 as printed, A7).
    config : AutopilotConfig
    """

    def __init__(self, nominal: Derivatives, config: AutopilotConfig | None = None):
        self.config = config = config or AutopilotConfig()
        self.nominal = nominal
        if nominal.Y_dr == 0.0:
            raise UserInputError(NO_SIDE_FORCE)
        self.constants: IdealConstants = nominal.ideal(rudder="A4")
        self.gV = self.constants.g_over_V
        self.q_feedback = (QFeedback.for_damping(self.constants, config.q_feedback_zeta) if config.q_feedback
                           else QFeedback())
        self._rudder_coeffs = (rudder.RudderCoefficients.from_derivatives(nominal) if config.rudder != "none"
                               else None)
        self._inner = inner_loop.inner_law(self.constants)
        if config.outer == "eq29":
            self._outer = outer_loop.outer_law(self.constants, config.gains)
            self.state_names: tuple[str, ...] = ("elevator_int_rad", "w1_rad_s2")
        else:
            self._outer = alternative_outer.alt_law(self.constants, config.alt_gains)
            self.state_names = ("elevator_int_rad", "w4_filt_rad_s")

    def initial_state(self) -> tuple[float, ...]:
        """Controller state at trim (zeros)."""
        return (0.0,) * len(self.state_names)

    def elevator_position(self, state: tuple[float, ...], q_rad_s: float) -> float:
        """Elevator command, rad: the integrator plus the q feedback. Needed before the snapshot (q_w uses it)."""
        return state[0] + self.q_feedback.k_q_s * q_rad_s

    def rudder_position(self, s: Snapshot) -> float:
        c = self._rudder_coeffs
        if self.config.rudder == "beta-hold":
            return rudder.rudder_beta_hold(c, self.config.k_beta_1_s, s.beta_rad, s.p_rad_s, s.r_rad_s, s.phi_rad)
        if self.config.rudder == "A4":
            return rudder.rudder_a4(c, s.beta_rad, s.p_rad_s, s.r_rad_s)
        return 0.0

    def step(self, s: Snapshot, state: tuple[float, ...], gamma_cmd_rad: float, psi_cmd_rad: float) -> ControlOutput:
        """Evaluate the autopilot (pure). Raises :class:`SingularityReached` on the zero-g surface."""
        gV = self.gV
        n = outer_loop.normal_term(gV, s.q_w_rad_s, s.phi_rad)
        if abs(n) < self.config.singular_tol_g * gV:
            raise SingularityReached(f"zero-g singularity: |q_w + (g/V0) cos(phi)| = {abs(n):.3g} rad/s "
                                     f"< {self.config.singular_tol_g:g} g/V0 (Eq. 27 |D| -> 0)")
        v = (gamma_cmd_rad, psi_cmd_rad)
        if self.config.outer == "eq29":
            w1 = state[1]
            w2u, w3u = self._outer((s.phi_rad, s.p_rad_s, s.q_w_rad_s, w1, s.gamma_rad, s.psi_rad), v)
            w2, w3, active = w2u, w3u, False
            if self.config.guard is not None:
                w2, w3, active = self.config.guard.limit(gV, s.phi_rad, s.p_rad_s, s.q_w_rad_s, w1, w2u, w3u)
            ctrl_tail = (w3,)
        else:
            w1, w4 = self._outer((s.phi_rad, s.q_w_rad_s, s.gamma_rad, s.psi_rad), v)
            z_dot = (w4 - state[1]) / self.config.differentiator_tau_s
            w2 = w2u = z_dot
            w3 = w3u = float("nan")
            active = False
            ctrl_tail = (z_dot,)
        de_int = state[0]
        de_dot, da = self._inner((s.q_w_rad_s, s.q_rad_s, s.p_rad_s, s.phi_rad, de_int), (w1, w2))
        de = de_int + self.q_feedback.k_q_s * s.q_rad_s
        dr = self.rudder_position(s) if self._rudder_coeffs is not None else 0.0
        return ControlOutput(elevator_rad=de, aileron_rad=float(da), rudder_rad=dr,
                             elevator_rate_rad_s=float(de_dot), w1_rad_s2=w1, w2_rad_s2=w2, w3_rad_s3=w3,
                             n_rad_s=n, guard_active=active, w2_unlimited_rad_s2=w2u, w3_unlimited_rad_s3=w3u,
                             state_dot=(float(de_dot),) + ctrl_tail)
