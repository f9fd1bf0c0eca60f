"""Rudder laws that null sideslip (the paper's premise for the ideal aircraft, Appendix).

Both are pure functions of the body-axis state and the derivatives the controller *believes* (nominal values).

* :func:`rudder_a4` is Eq. A4 as printed, ``dr = (Y_p p + Y_r r + Y_beta beta) / Y_dr``. It cancels every side force
  of A1a, and with it the fin's weathercock stiffness: the yawing moment it adds, ``N_dr Y_beta / Y_dr beta``, has the
  sign opposite to ``N_beta`` when the rudder sits behind the c.g. (``N_dr / Y_dr < 0``), so the effective stiffness
  is ``N_beta + N_dr Y_beta / Y_dr`` and the lateral motion diverges when it is negative (ERRATA A4).
* :func:`rudder_beta_hold` is Eq. 14 applied to ``y = beta`` with ``u = dr`` (relative degree 0, ``D = Y_dr / (1 +
  Y_betadot)``), with one gain: ``beta_dot = -k_beta beta``. It is A4 plus a term that vanishes on the ideal manifold
  (``beta = 0`` and A5, ``r - alpha0 p = (g/V0) sin(phi)``), so the ideal aircraft of A6 is unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives

RUDDER_LAWS: tuple[str, ...] = ("beta-hold", "A4", "none")
"""Names accepted by :func:`make_rudder_law`."""


@dataclass(frozen=True)
class RudderCoefficients:
    """The lateral numbers a rudder law needs (nominal derivatives), in the paper's sign convention."""

    Y_beta: float
    Y_p: float
    Y_r: float
    Y_dr: float
    Y_betadot: float
    alpha0_rad: float
    g_over_V: float

    @classmethod
    def from_derivatives(cls, d: Derivatives) -> RudderCoefficients:
        if d.Y_dr == 0.0:
            raise UserInputError("rudder laws A4 and beta-hold divide by Y_dr, which is 0 for this derivative set; "
                                 "allowed: a set with Y_dr != 0, or rudder law 'none'")
        return cls(d.Y_beta, d.Y_p, d.Y_r, d.Y_dr, d.Y_betadot, d.alpha0_rad, d.g_over_V)


def rudder_a4(c: RudderCoefficients, beta_rad: float, p_rad_s: float, r_rad_s: float) -> float:
    """Eq. A4: ``dr = (Y_p p + Y_r r + Y_beta beta) / Y_dr``, rad of rudder."""
    return (c.Y_p * p_rad_s + c.Y_r * r_rad_s + c.Y_beta * beta_rad) / c.Y_dr


def rudder_beta_hold(c: RudderCoefficients, k_beta_1_s: float, beta_rad: float, p_rad_s: float, r_rad_s: float,
                     phi_rad: float) -> float:
    """Eq. 14 on ``y = beta`` (d = 0): the rudder that makes A1a read ``beta_dot = -k_beta beta``.

    ``dr = A4 + [r - alpha0 p - (g/V0) sin(phi) - (1 + Y_betadot) k_beta beta] / Y_dr``

    Parameters
    ----------
    c : RudderCoefficients
        Nominal derivatives.
    k_beta_1_s : float
        Sideslip decay rate, 1/s (> 0).
    beta_rad, p_rad_s, r_rad_s, phi_rad : float
        Body state (rad, rad/s).
    """
    extra = (r_rad_s - c.alpha0_rad * p_rad_s - c.g_over_V * math.sin(phi_rad)
             - (1.0 + c.Y_betadot) * k_beta_1_s * beta_rad) / c.Y_dr
    return rudder_a4(c, beta_rad, p_rad_s, r_rad_s) + extra


def effective_weathercock_a4(d: Derivatives) -> float:
    """Yaw stiffness left under Eq. A4, ``N_beta + N_dr Y_beta / Y_dr`` in 1/s^2 (negative: divergent)."""
    return d.N_beta + d.N_dr * d.Y_beta / d.Y_dr
