"""The alternative outer loop of the paper's last paragraph before "Simulation Results".

Replacing ``p_dot = w2`` of Eq. 23 by ``phi_dot = w4`` (with ``w4_dot = w2``) leaves the four-state outer plant
``x = (phi, q_w, gamma, psi)``, inputs ``(w1, w4)``::

    phi_dot = w4,  q_w_dot = w1,  gamma_dot = q_w cos(phi) - (g/V0) sin^2(phi),
    psi_dot = q_w sin(phi) + (g/V0) sin(phi) cos(phi)

with d = (1, 1), ``D = [[cos(phi), -xi], [sin(phi), zeta]]`` (xi, zeta of Eq. 26), ``|D| = q_w + (g/V0) cos(phi)``
(the same zero-g surface) and ``f* = 0``. Eq. 14 gives w1 and w4 directly; the inner loop needs ``w2 = w4_dot``,
which the paper obtains with an approximate differentiator: here ``w2 = (w4 - z) / tau``, ``z_dot = (w4 - z) / tau``
(``s / (tau s + 1)`` applied to w4; z is controller state). Closed loop (ideal model, tau -> 0):
``gamma'' + b1 gamma' + a1 (gamma - gamma_c) = 0`` and the same for psi.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass


from autopilot.errors import UserInputError
from autopilot.models.derivatives import IdealConstants
from autopilot.laws.interface import polynomial_from_poles
from autopilot.laws.paper.outer_loop import OuterFn

DEFAULT_ALT_POLES: tuple[tuple[complex, ...], tuple[complex, ...]] = (
    (complex(-1.5, 1.0), complex(-1.5, -1.0)), (complex(-1.5, 1.0), complex(-1.5, -1.0)))
"""Closed-loop poles (rad/s) of the two second-order channels."""


@dataclass(frozen=True)
class AltGains:
    """``y'' + b y' + a (y - y_c) = 0`` per channel: (a1, b1) for gamma, (a2, b2) for psi."""

    a1: float
    b1: float
    a2: float
    b2: float

    @classmethod
    def from_poles(cls, gamma_poles: Sequence[complex] = DEFAULT_ALT_POLES[0],
                   psi_poles: Sequence[complex] = DEFAULT_ALT_POLES[1]) -> AltGains:
        out = []
        for poles in (gamma_poles, psi_poles):
            if len(poles) != 2:
                raise UserInputError(f"alternative outer loop needs 2 stable poles per channel, got {list(poles)}")
            a, b = polynomial_from_poles(poles, "alternative outer-loop poles")
            out += [a, b]
        return cls(a1=out[0], b1=out[1], a2=out[2], b2=out[3])


def alternative_outer_system():
    """The four-state outer plant above as an :class:`autopilot.theory.NonlinearSystem` (parameter ``g_over_V``)."""
    import sympy

    from autopilot.theory import NonlinearSystem

    phi, q_w, gamma, psi = sympy.symbols("phi q_w gamma psi")
    w1, w4 = sympy.symbols("w1 w4")
    gV = sympy.Symbol("g_over_V")
    f = sympy.Matrix([0, 0, q_w * sympy.cos(phi) - gV * sympy.sin(phi) ** 2,
                      q_w * sympy.sin(phi) + gV * sympy.sin(phi) * sympy.cos(phi)])
    B = sympy.Matrix([[0, 1], [1, 0], [0, 0], [0, 0]])
    C = sympy.Matrix([[0, 0, 1, 0], [0, 0, 0, 1]])
    return NonlinearSystem(states=[phi, q_w, gamma, psi], inputs=[w1, w4], f=f, B=B, C=C,
                           output_names=["gamma", "psi"], params=[gV])


@functools.lru_cache(maxsize=32)
def alt_law(c: IdealConstants, gains: AltGains) -> OuterFn:
    """The alternative outer law as ``fn((phi, q_w, gamma, psi), (gamma_c, psi_c)) -> (w1, w4)``, derived by the
    engine."""
    import sympy

    system = alternative_outer_system()
    analysis = system.decoupling()
    K = sympy.Matrix([[-gains.a1, -gains.b1, 0, 0], [0, 0, -gains.a2, -gains.b2]])
    law = analysis.control_law(K=K, Lambda=sympy.diag(gains.a1, gains.a2))
    return law.bind({system.params[0]: c.g_over_V})
