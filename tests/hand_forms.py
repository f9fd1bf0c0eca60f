"""Independent hand-typed forms of Eq. 21, Eq. 29 (errata applied) and the alternative outer law, for the tests.

The package derives each of them once, with the theory engine (:mod:`autopilot.laws.paper`); these are the
corrected paper text typed out, the check the engine's compiled laws are compared with on random states.
"""

from __future__ import annotations

import math


def eq21(c, x: tuple[float, ...], v: tuple[float, ...]) -> tuple[float, float]:
    """Eq. 21 typed by hand: ``(de_dot [rad/s], delta_a [rad])`` from ``x = (q_w, q, p, phi, delta_e)``,
    ``v = (w1 [rad/s^2], w2 [rad/s^2])``."""
    q_w, q, p, phi, _de = x
    w1, w2 = v
    de_dot = (c.Z_alpha * (q - q_w) + c.g_over_V * p * math.sin(phi) - w1) / c.Z_de
    da = -(c.Lbar_p * p + c.Lbar_phi * math.sin(phi) - w2) / c.Lbar_da
    return de_dot, da



def eq29(gV: float, g, x: tuple[float, ...], v: tuple[float, ...]) -> tuple[float, float]:
    """Eq. 29 typed by hand: ``(w2 [rad/s^2], w3 [rad/s^3])``; ``gV`` is g/V0 in 1/s."""
    phi, p, q_w, w1, gamma, psi = x
    gamma_c, psi_c = v
    s, c = math.sin(phi), math.cos(phi)
    s2, c2 = math.sin(2.0 * phi), math.cos(2.0 * phi)
    xi = q_w * s + gV * s2
    zeta = q_w * c + gV * c2
    mu = (q_w * c + 2.0 * gV * c2) * p + w1 * s
    nu = -(q_w * s + 2.0 * gV * s2) * p + w1 * c
    gamma_d = q_w * c - gV * s * s
    psi_d = q_w * s + gV * s * c
    gamma_dd = -xi * p + w1 * c
    psi_dd = zeta * p + w1 * s
    G, P = g.gamma, g.psi
    r1 = -(G.a * gamma + G.b * gamma_d + G.c * gamma_dd - G.a * gamma_c) + mu * p + p * w1 * s
    r2 = -(P.a * psi + P.b * psi_d + P.c * psi_dd - P.a * psi_c) - nu * p - p * w1 * c
    det = -(q_w + gV * c)
    return (s * r1 - c * r2) / det, (-zeta * r1 - xi * r2) / det



def alt_law_hand(gV: float, g, x: tuple[float, ...], v: tuple[float, ...]) -> tuple[float, float]:
    """Eq. 14 on the four-state outer plant, typed by hand: ``(w1 [rad/s^2], w4 [rad/s])`` from
    ``x = (phi, q_w, gamma, psi)``, ``v = (gamma_c, psi_c)``."""
    phi, q_w, gamma, psi = x
    gamma_c, psi_c = v
    s, c = math.sin(phi), math.cos(phi)
    xi = q_w * s + gV * math.sin(2.0 * phi)
    zeta = q_w * c + gV * math.cos(2.0 * phi)
    gamma_d = q_w * c - gV * s * s
    psi_d = q_w * s + gV * s * c
    r1 = -g.a1 * (gamma - gamma_c) - g.b1 * gamma_d
    r2 = -g.a2 * (psi - psi_c) - g.b2 * psi_d
    det = q_w + gV * c
    return (zeta * r1 + xi * r2) / det, (-s * r1 + c * r2) / det
