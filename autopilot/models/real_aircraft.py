"""The paper's 5-DOF "real" aircraft in turning flight (Appendix, Eqs. A1-A3), with an optional drag equation.

State order (:data:`STATE_NAMES`, perturbations from wings-level trim at airspeed V0; radians, seconds):

==============  =======  ==============================================================================
name            unit     meaning
==============  =======  ==============================================================================
``beta_rad``    rad      sideslip (A1a)
``alpha_rad``   rad      angle-of-attack perturbation from alpha0 (A1b)
``p_rad_s``     rad/s    body roll rate (A1c)
``q_rad_s``     rad/s    body pitch rate (A1d)
``r_rad_s``     rad/s    body yaw rate (A1e)
``phi_rad``     rad      bank angle, ``phi_dot = p`` (A2)
``gamma_rad``   rad      vertical flight-path angle (A2 with A3)
``psi_rad``     rad      horizontal flight-path angle (A2 with A3)
``vt_fps``      ft/s     true airspeed, only with the drag equation (:class:`DragModel`)
==============  =======  ==============================================================================

Inputs (:data:`INPUT_NAMES`): ``elevator_rad``, ``aileron_rad``, ``rudder_rad`` (perturbations from trim, paper sign
convention of :mod:`autopilot.conventions`).

Equations (errata of ``../shared/paper/ERRATA.md`` applied)::

    A1a  beta_dot = -r + alpha0 p + (g/V) sin(phi) + [Y_dr dr - Y_betadot beta_dot - Y_p p - Y_r r - Y_beta beta]
    A1b  alpha_dot = q - Z_alpha alpha - (g/V)(1 - cos(phi)) + Z_de de
    A1c  p_dot = L_p p + L_r r + L_da da + [L_betadot beta_dot + L_beta beta + L_rdot r_dot + L_dr dr]
    A1d  q_dot = -M_q q - M_alpha alpha - M_alphadot alpha_dot + M_de de
    A1e  r_dot = N_r r + N_p p + N_beta beta + N_betadot beta_dot + N_pdot p_dot + N_dr dr + N_da da
    A3   q_w = q - alpha_dot,   r_w = r - alpha0 p + beta_dot
    A2   gamma_dot = q_w cos(phi) - r_w sin(phi),  psi_dot = q_w sin(phi) + r_w cos(phi),  phi_dot = p

A1a, A1c and A1e are implicit in (beta_dot, p_dot, r_dot); they are linear in them with constant coefficients, so the
3x3 system is inverted once at construction.

The drag equation (the paper's check of airspeed variation, "Simulation Results" item 4) is not printed in the paper;
:class:`DragModel` states the form used here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives

STATE_NAMES: tuple[str, ...] = ("beta_rad", "alpha_rad", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad",
                                "gamma_rad", "psi_rad")
"""State order of the constant-airspeed model (Eqs. A1-A3)."""

DRAG_STATE: str = "vt_fps"
INPUT_NAMES: tuple[str, ...] = ("elevator_rad", "aileron_rad", "rudder_rad")


def alpha_dot_a1b(q_rad_s: float, alpha_rad: float, phi_rad: float, elevator_rad: float, Z_alpha: float,
                  Z_de: float, g_over_V: float, k_aq: float = 1.0) -> float:
    """Eq. A1b, rad/s: ``alpha_dot = k_aq q - Z_alpha alpha - (g/V)(1 - cos(phi)) + Z_de de`` with ``alpha`` and
    ``de`` perturbations from trim (rad) and ``k_aq`` the alpha row's q coefficient (1 in the paper; the identified
    one is 0.93 on the f16). The one source of A1b: the 5-DOF model and the laws' lift-model alpha_dot call it."""
    return k_aq * q_rad_s - Z_alpha * alpha_rad - g_over_V * (1.0 - math.cos(phi_rad)) + Z_de * elevator_rad


@dataclass(frozen=True)
class DragModel:
    """Airspeed equation added to A1 when airspeed is allowed to vary (thrust held at its trim value).

    ``vt_dot = -g sin(gamma) - X_u (vt - V0) - X_alpha alpha``

    Parameters
    ----------
    X_u_1_s : float
        Speed damping of drag minus thrust, 1/s (2 D0 / (m V0) for a fixed-thrust jet).
    X_alpha_fps2 : float
        Induced-drag slope, ft/s^2 per rad of alpha perturbation.
    scale_with_speed : bool
        If true the ``g/V`` terms of A1a, A1b use the current airspeed (otherwise V0). Aerodynamic derivatives are
        kept at their trim values either way.

    Defaults are an order-of-magnitude estimate for the f16 at 10000 ft, 400 KCAS (CD0 ~ 0.02, W/S ~ 100 psf), not
    identified.
    """

    X_u_1_s: float = 0.01
    X_alpha_fps2: float = 30.0
    scale_with_speed: bool = True


class RealAircraft:
    """Eqs. A1-A3 as a pure, float-only state derivative (called several times per step by the integrator).

    Parameters
    ----------
    derivs : Derivatives
        Stability derivatives of the airframe (possibly offset from the ones the control law believes).
    drag : DragModel, optional
        Adds the airspeed state ``vt_fps`` (see :class:`DragModel`).
    """

    def __init__(self, derivs: Derivatives, drag: DragModel | None = None):
        self.derivs = derivs
        self.drag = drag
        self.state_names: tuple[str, ...] = STATE_NAMES + ((DRAG_STATE,) if drag is not None else ())
        self.input_names = INPUT_NAMES
        d = derivs
        if d.Y_betadot == -1.0:
            raise UserInputError("Y_betadot = -1 makes Eq. A1a singular; allowed: any other value")
        E = np.array([[1.0 + d.Y_betadot, 0.0, 0.0],
                      [-d.L_betadot, 1.0, -d.L_rdot],
                      [-d.N_betadot, -d.N_pdot, 1.0]])
        if abs(np.linalg.det(E)) < 1e-9:
            raise UserInputError("L_rdot * N_pdot = 1: Eqs. A1c/A1e cannot be solved for p_dot, r_dot")
        self._Einv = tuple(tuple(float(v) for v in row) for row in np.linalg.inv(E))

    # ---------------------------------------------------------------- pieces used by the control-law measurements
    def g_over_V(self, x: tuple[float, ...]) -> float:
        """g/V in 1/s: g/V0, or g/vt with the drag equation and ``scale_with_speed``."""
        if self.drag is not None and self.drag.scale_with_speed:
            return self.derivs.g_ftps2 / x[8]
        return self.derivs.g_over_V

    def alpha_dot(self, x: tuple[float, ...], elevator_rad: float) -> float:
        """Eq. A1b, rad/s."""
        d = self.derivs
        return alpha_dot_a1b(x[3], x[1], x[5], elevator_rad, d.Z_alpha, d.Z_de, self.g_over_V(x))

    def q_w(self, x: tuple[float, ...], elevator_rad: float) -> float:
        """Wind-referenced pitch rate ``q_w = q - alpha_dot`` (Eq. A3a), rad/s."""
        return x[3] - self.alpha_dot(x, elevator_rad)

    def lateral_rates(self, x: tuple[float, ...], u: tuple[float, float, float]) -> tuple[float, float, float]:
        """(beta_dot, p_dot, r_dot) from the implicit Eqs. A1a, A1c, A1e, in rad/s and rad/s^2."""
        d = self.derivs
        beta, _alpha, p, _q, r, phi = x[:6]
        _de, da, dr = u
        gV = self.g_over_V(x)
        ra = -r + d.alpha0_rad * p + gV * math.sin(phi) + d.Y_dr * dr - d.Y_p * p - d.Y_r * r - d.Y_beta * beta
        rc = d.L_p * p + d.L_r * r + d.L_da * da + d.L_beta * beta + d.L_dr * dr
        re = d.N_r * r + d.N_p * p + d.N_beta * beta + d.N_dr * dr + d.N_da * da
        (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = self._Einv
        return (e00 * ra + e01 * rc + e02 * re,
                e10 * ra + e11 * rc + e12 * re,
                e20 * ra + e21 * rc + e22 * re)

    # ---------------------------------------------------------------- the model
    def derivatives(self, x: tuple[float, ...], u: tuple[float, float, float]) -> tuple[float, ...]:
        """State derivative of Eqs. A1-A3 (and the drag equation) in :attr:`state_names` order.

        Parameters
        ----------
        x : tuple of float
            State in :attr:`state_names` order.
        u : tuple of float
            ``(elevator_rad, aileron_rad, rudder_rad)``.
        """
        d = self.derivs
        _beta, alpha, p, q, r, phi, gamma, _psi = x[:8]
        de = u[0]
        beta_dot, p_dot, r_dot = self.lateral_rates(x, u)
        alpha_dot = self.alpha_dot(x, de)
        q_dot = -d.M_q * q - d.M_alpha * alpha - d.M_alphadot * alpha_dot + d.M_de * de
        q_w = q - alpha_dot
        r_w = r - d.alpha0_rad * p + beta_dot
        c, s = math.cos(phi), math.sin(phi)
        out = (beta_dot, alpha_dot, p_dot, q_dot, r_dot, p, q_w * c - r_w * s, q_w * s + r_w * c)
        if self.drag is None:
            return out
        vt_dot = (-d.g_ftps2 * math.sin(gamma) - self.drag.X_u_1_s * (x[8] - d.V0_fps)
                  - self.drag.X_alpha_fps2 * alpha)
        return out + (vt_dot,)

    def trim_state(self) -> tuple[float, ...]:
        """The wings-level trim point: all perturbations zero (and vt = V0 with the drag equation)."""
        return (0.0,) * 8 + ((self.derivs.V0_fps,) if self.drag is not None else ())

    def linearization(self, x0: tuple[float, ...] | None = None, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """Central-difference Jacobians (A, B) of :meth:`derivatives` at ``x0`` (default: trim) with zero inputs."""
        x0 = self.trim_state() if x0 is None else tuple(x0)
        u0 = (0.0, 0.0, 0.0)
        n = len(x0)
        A = np.zeros((n, n))
        B = np.zeros((n, 3))
        for j in range(n):
            xp, xm = list(x0), list(x0)
            xp[j] += eps
            xm[j] -= eps
            A[:, j] = (np.array(self.derivatives(tuple(xp), u0)) - np.array(self.derivatives(tuple(xm), u0))) / (2 * eps)
        for j in range(3):
            up, um = list(u0), list(u0)
            up[j] += eps
            um[j] -= eps
            B[:, j] = (np.array(self.derivatives(x0, tuple(up))) - np.array(self.derivatives(x0, tuple(um)))) / (2 * eps)
        return A, B
