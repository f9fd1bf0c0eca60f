"""The paper's ideal aircraft (zero sideslip) as control-affine systems: Eqs. 16-18, 23 and 24.

Parameter symbols are named after the fields of :class:`autopilot.models.derivatives.IdealConstants` (the bars of
A6/A7 omitted, as the paper does in Eq. 16); :func:`param_values` maps a constants record onto them.

States and units: ``q_w`` wind-referenced pitch rate (rad/s, Eq. A3a), ``q``, ``p`` body rates (rad/s), ``phi``
bank (rad), ``delta_e`` elevator (rad), ``gamma``, ``psi`` flight-path angles (rad), ``w1`` the inner loop's q_w
command (rad/s^2) once it is made a state.
"""

from __future__ import annotations

import sympy as sp

from autopilot.models.derivatives import IdealConstants
from autopilot.theory.system import NonlinearSystem

Z_alpha, Z_de, Mbar_q, Mbar_qw, Mbar_phi, Mbar_de, Lbar_p, Lbar_phi, Lbar_da, g_over_V = sp.symbols(
    "Z_alpha Z_de Mbar_q Mbar_qw Mbar_phi Mbar_de Lbar_p Lbar_phi Lbar_da g_over_V", real=True)
INNER_PARAMS = (Z_alpha, Z_de, Mbar_q, Mbar_qw, Mbar_phi, Mbar_de, Lbar_p, Lbar_phi, Lbar_da, g_over_V)
OUTER_PARAMS = (g_over_V,)

q_w, q, p, phi, delta_e, gamma, psi, w1 = sp.symbols("q_w q p phi delta_e gamma psi w1", real=True)
de_dot, delta_a, w2, w3 = sp.symbols("de_dot delta_a w2 w3", real=True)


def param_values(constants: IdealConstants, params: tuple[sp.Symbol, ...] = INNER_PARAMS) -> dict[sp.Symbol, float]:
    """{parameter symbol: value} for the given symbols, from an :class:`IdealConstants` record."""
    values = constants.as_dict()
    return {s: float(values[s.name]) for s in params}


def gamma_dot_expr() -> sp.Expr:
    """Eq. 17 / A9: ``gamma_dot = q_w cos(phi) - (g/V0) sin^2(phi)``."""
    return q_w * sp.cos(phi) - g_over_V * sp.sin(phi) ** 2


def psi_dot_expr() -> sp.Expr:
    """Eq. 17 / A9: ``psi_dot = q_w sin(phi) + (g/V0) sin(phi) cos(phi)`` (= (g/(2 V0)) sin(2 phi))."""
    return q_w * sp.sin(phi) + g_over_V * sp.sin(phi) * sp.cos(phi)


def inner_loop_system() -> NonlinearSystem:
    """Eq. 18: states [q_w, q, p, phi, delta_e], inputs [de_dot, delta_a], outputs y = [q_w, phi] (Eq. 19).

    Eq. 16 with the errata: ``q_w_dot = Z_alpha (q - q_w) - Z_de de_dot + (g/V0) p sin(phi)``,
    ``q_dot = Mbar_q q + Mbar_qw q_w + Mbar_phi (cos(phi) - 1) + Mbar_de delta_e``,
    ``p_dot = Lbar_p p + Lbar_phi sin(phi) + Lbar_da delta_a``, ``phi_dot = p``, ``delta_e_dot = de_dot``.
    """
    f = sp.Matrix([Z_alpha * (q - q_w) + g_over_V * p * sp.sin(phi),
                   Mbar_q * q + Mbar_qw * q_w + Mbar_phi * (sp.cos(phi) - 1) + Mbar_de * delta_e,
                   Lbar_p * p + Lbar_phi * sp.sin(phi),
                   p,
                   0])
    B = sp.Matrix([[-Z_de, 0], [0, 0], [0, Lbar_da], [0, 0], [1, 0]])
    return NonlinearSystem([q_w, q, p, phi, delta_e], [de_dot, delta_a], f, B, [q_w, phi],
                           params=INNER_PARAMS, name="inner loop (Eq. 18)")


def outer_loop_system(extended: bool = True) -> NonlinearSystem:
    """The outer loop seen through the decoupled inner loop (q_w_dot = w1, p_dot = w2; Eq. 22).

    ``extended=False``: Eq. 23 (errata), states [phi, p, q_w, gamma, psi], inputs [w1, w2]; D is singular.
    ``extended=True``: Eq. 24, the dynamic extension w1 -> w3 = w1_dot: states [phi, p, q_w, w1, gamma, psi],
    inputs [w2, w3], outputs [gamma, psi].
    """
    f = sp.Matrix([p, 0, 0, gamma_dot_expr(), psi_dot_expr()])
    B = sp.Matrix([[0, 0], [0, 1], [1, 0], [0, 0], [0, 0]])
    base = NonlinearSystem([phi, p, q_w, gamma, psi], [w1, w2], f, B, [gamma, psi], params=OUTER_PARAMS,
                           name="outer loop (Eq. 23)")
    if not extended:
        return base
    return base.dynamic_extension({w1: w3}, position="append", after={w1: q_w}, name="outer loop (Eq. 24)")


def direct_system() -> NonlinearSystem:
    """The ideal aircraft without Z_de in the inversion: gamma and psi from delta_e and delta_a in one step.

    States [q_w, q, p, phi, gamma, psi] (rad/s, rad/s, rad/s, rad, rad, rad), inputs [delta_e, delta_a] (rad of
    surface, perturbations from trim), outputs y = [gamma, psi].

    Eq. 16 with the elevator's direct lift ``-Z_de de_dot`` dropped from the q_w row (Z_de is then a model error the
    outer integral action absorbs), so the elevator reaches q_w only through the pitching moment::

        q_w_dot   = Z_alpha (q - q_w) + (g/V0) p sin(phi)
        q_dot     = Mbar_q q + Mbar_qw q_w + Mbar_phi (cos(phi) - 1) + Mbar_de delta_e
        p_dot     = Lbar_p p + Lbar_phi sin(phi) + Lbar_da delta_a
        phi_dot   = p
        gamma_dot = q_w cos(phi) - (g/V0) sin^2(phi)                      (Eq. 17 / A9)
        psi_dot   = q_w sin(phi) + (g/V0) sin(phi) cos(phi)

    Theorem 1 (derived by the engine, pinned in ``tests/test_direct_law.py``): d = (2, 2), so
    ``sum(1 + d_i) = 6 = n`` and no zero dynamics are left (the paper's Conclusions criterion), and
    ``det D = Lbar_da Mbar_de Z_alpha (q_w + (g/V0) cos(phi))``: singular only at zero g, like Eq. 27.
    The right-half-plane zero of the exact elevator -> q_w map (tail-aft aircraft, Z_de < 0) is never inverted.
    """
    f = sp.Matrix([Z_alpha * (q - q_w) + g_over_V * p * sp.sin(phi),
                   Mbar_q * q + Mbar_qw * q_w + Mbar_phi * (sp.cos(phi) - 1),
                   Lbar_p * p + Lbar_phi * sp.sin(phi),
                   p,
                   gamma_dot_expr(),
                   psi_dot_expr()])
    B = sp.Matrix([[0, 0], [Mbar_de, 0], [0, Lbar_da], [0, 0], [0, 0], [0, 0]])
    params = tuple(s for s in INNER_PARAMS if s is not Z_de)
    return NonlinearSystem([q_w, q, p, phi, gamma, psi], [delta_e, delta_a], f, B, [gamma, psi],
                           params=params, name="ideal aircraft, Z_de out of the inversion")
