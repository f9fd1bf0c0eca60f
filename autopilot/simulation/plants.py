"""Plants the closed-loop runner can fly: each maps its state to the autopilot's :class:`Snapshot` and takes the
autopilot's :class:`ControlOutput` as input.

* :class:`RealPlant` wraps the 5-DOF real aircraft (Eqs. A1-A3, :mod:`autopilot.models.real_aircraft`); the law's
  ``q_w`` is measured as ``q - alpha_dot`` with alpha_dot from A1b at the current elevator.
* :class:`IdealPlant` is the ideal aircraft of Eqs. 16-17 (barred constants), state
  ``(q_w, q, p, phi, gamma, psi)``, driven by ``de`` (q_dot row) and ``de_dot`` (q_w_dot row); it has no sideslip
  and no rudder. Used to show that the closed loop obeys Eq. 31 exactly. Supports no q feedback (its ``de_dot``
  input is the integrator input only).
"""

from __future__ import annotations

import math

from autopilot.laws.paper.two_loop import ControlOutput

from autopilot.laws.interface import Snapshot
from autopilot.models.derivatives import IdealConstants
from autopilot.models.real_aircraft import RealAircraft

IDEAL_STATES: tuple[str, ...] = ("q_w_rad_s", "q_rad_s", "p_rad_s", "phi_rad", "gamma_rad", "psi_rad")


class RealPlant:
    """The real aircraft as a closed-loop plant."""

    def __init__(self, aircraft: RealAircraft):
        self.aircraft = aircraft
        self.state_names = aircraft.state_names

    def initial_state(self) -> tuple[float, ...]:
        return self.aircraft.trim_state()

    def q_rad_s(self, x: tuple[float, ...]) -> float:
        return x[3]

    def snapshot(self, x: tuple[float, ...], elevator_rad: float) -> Snapshot:
        beta, _alpha, p, q, r, phi, gamma, psi = x[:8]
        return Snapshot(q_w_rad_s=self.aircraft.q_w(x, elevator_rad), q_rad_s=q, p_rad_s=p, r_rad_s=r,
                        phi_rad=phi, beta_rad=beta, gamma_rad=gamma, psi_rad=psi)

    def derivatives(self, x: tuple[float, ...], out: ControlOutput) -> tuple[float, ...]:
        return self.aircraft.derivatives(x, (out.elevator_rad, out.aileron_rad, out.rudder_rad))

    def surfaces_derivatives(self, x: tuple[float, ...], surfaces: tuple[float, float, float]) -> tuple[float, ...]:
        return self.aircraft.derivatives(x, surfaces)


class IdealPlant:
    """Eqs. 16-17 (errata: ``q_w_dot = Z_alpha (q - q_w) - Z_de de_dot + (g/V0) p sin(phi)``)."""

    def __init__(self, c: IdealConstants):
        self.c = c
        self.state_names = IDEAL_STATES

    def initial_state(self) -> tuple[float, ...]:
        return (0.0,) * 6

    def q_rad_s(self, x: tuple[float, ...]) -> float:
        return x[1]

    def snapshot(self, x: tuple[float, ...], elevator_rad: float) -> Snapshot:
        q_w, q, p, phi, gamma, psi = x
        return Snapshot(q_w_rad_s=q_w, q_rad_s=q, p_rad_s=p, r_rad_s=self.c.g_over_V * math.sin(phi),
                        phi_rad=phi, beta_rad=0.0, gamma_rad=gamma, psi_rad=psi)

    def derivatives(self, x: tuple[float, ...], out: ControlOutput) -> tuple[float, ...]:
        c = self.c
        q_w, q, p, phi, _gamma, _psi = x
        s, co = math.sin(phi), math.cos(phi)
        q_w_dot = c.Z_alpha * (q - q_w) - c.Z_de * out.elevator_rate_rad_s + c.g_over_V * p * s
        q_dot = c.Mbar_q * q + c.Mbar_qw * q_w + c.Mbar_phi * (co - 1.0) + c.Mbar_de * out.elevator_rad
        p_dot = c.Lbar_p * p + c.Lbar_phi * s + c.Lbar_da * out.aileron_rad
        return (q_w_dot, q_dot, p_dot, p, q_w * co - c.g_over_V * s * s, q_w * s + c.g_over_V * s * co)
