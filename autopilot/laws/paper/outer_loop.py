"""Outer loop (Eqs. 23-31): decouples gamma from psi after the dynamic extension of w1.

On the closed inner loop (Eq. 22) the outer plant is Eq. 23 (inputs w1, w2), whose D(x) is singular; treating w1 as a
state with ``w1_dot = w3`` gives Eq. 24 (state ``phi, p, q_w, w1, gamma, psi``; inputs ``w2, w3``; d = (2, 2)).
Eq. 29 (errata applied)::

    xi = q_w sin(phi) + (g/V0) sin(2 phi),   zeta = q_w cos(phi) + (g/V0) cos(2 phi)
    mu = (q_w cos(phi) + 2 (g/V0) cos(2 phi)) p + w1 sin(phi)
    nu = -(q_w sin(phi) + 2 (g/V0) sin(2 phi)) p + w1 cos(phi)
    [w2, w3] = (1/|D|) [[sin(phi), -cos(phi)], [-zeta, -xi]] [r1, r2],   |D| = -(q_w + (g/V0) cos(phi))
    r1 = -(a1 gamma + b1 gamma_dot + c1 gamma_ddot - a1 gamma_c) + mu p + p w1 sin(phi)
    r2 = -(a2 psi + b2 psi_dot + c2 psi_ddot - a2 psi_c) - nu p - p w1 cos(phi)

with gamma_dot, psi_dot from Eq. 17 and gamma_ddot, psi_ddot from Eq. 30; the closed loop obeys Eq. 31,
``gamma''' + c1 gamma'' + b1 gamma' + a1 (gamma - gamma_c) = 0`` (and the same for psi).

Gains (Eq. 28) come from chosen poles, three per channel (:meth:`OuterGains.from_poles`). The default,
:data:`DEFAULT_POLES`, puts the gamma channel at ``-3, -3 +- 3j`` rad/s and the psi channel at ``-1, -1 +- 1j``
rad/s. Why: the coupling into gamma on the real aircraft comes from the inner-loop mismatch during roll (the 10 %
gain errors on w1, w2 and the q feedback), so it shrinks with a *stiff* gamma regulator and with a *gentle* roll
(a slower psi channel asks for smaller p); measured on the f16 derivative set with +-10 % offsets, the pair above
gives gamma/phi about 0.0003-0.0008 against 0.0014-0.0023 with both channels at -1.5, -1.5 +- 1.5j. Both sets are
well damped (a few percent overshoot), a decade below the q/delta_e internal mode (about 18 rad/s on the f16).

The zero-g guard (:class:`ZeroGGuard`) keeps ``n = q_w + (g/V0) cos(phi)`` (``|D|``, proportional to the normal
load factor) away from zero by limiting the pair (w2, w3), as the paper proposes ("limiting w2 as a function of w3").
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from autopilot.errors import UserInputError
from autopilot.laws.interface import polynomial_from_poles
from autopilot.models.derivatives import IdealConstants

OuterFn = Callable[[tuple[float, ...], tuple[float, ...]], tuple[float, ...]]
"""``fn((phi, p, q_w, w1, gamma, psi), (gamma_c, psi_c)) -> (w2, w3)``: the state order of Eq. 24."""

DEFAULT_POLES: tuple[tuple[complex, ...], tuple[complex, ...]] = (
    (-3.0, complex(-3.0, 3.0), complex(-3.0, -3.0)),
    (-1.0, complex(-1.0, 1.0), complex(-1.0, -1.0)),
)
"""Closed-loop poles of Eq. 31 (rad/s): gamma channel, psi channel."""


@dataclass(frozen=True)
class ChannelGains:
    """Gains of one channel of Eq. 28/31: ``y''' + c y'' + b y' + a (y - y_c) = 0``."""

    a: float
    b: float
    c: float

    @classmethod
    def from_poles(cls, poles: Sequence[complex]) -> ChannelGains:
        poles = list(poles)
        if len(poles) != 3:
            raise UserInputError(f"an outer-loop channel needs 3 poles (d = 2), got {len(poles)}")
        a, b, c = polynomial_from_poles(poles, "outer-loop poles")
        return cls(a=a, b=b, c=c)

    def poles(self) -> np.ndarray:
        return np.roots([1.0, self.c, self.b, self.a])


@dataclass(frozen=True)
class OuterGains:
    """Eq. 28: gamma channel (a1, b1, c1) and psi channel (a2, b2, c2)."""

    gamma: ChannelGains
    psi: ChannelGains

    @classmethod
    def from_poles(cls, gamma_poles: Sequence[complex] = DEFAULT_POLES[0],
                   psi_poles: Sequence[complex] = DEFAULT_POLES[1]) -> OuterGains:
        return cls(ChannelGains.from_poles(gamma_poles), ChannelGains.from_poles(psi_poles))


def engine_outer_law(c: IdealConstants, gains: OuterGains) -> OuterFn:
    """Eq. 29 derived by the theory engine from Eq. 24 (``outer_loop_system(extended=True)``) with Eq. 28 gains."""
    import sympy

    from autopilot.models import ideal_aircraft

    analysis = _eq24_analysis()
    system = analysis.system
    G, P = gains.gamma, gains.psi
    K = sympy.Matrix([[-G.a, -G.b, -G.c, 0, 0, 0], [0, 0, 0, -P.a, -P.b, -P.c]])
    Lam = sympy.diag(G.a, P.a)
    law = analysis.control_law(K=K, Lambda=Lam)
    return law.bind(ideal_aircraft.param_values(c, tuple(system.params)))


@functools.lru_cache(maxsize=32)
def outer_law(c: IdealConstants, gains: OuterGains) -> OuterFn:
    """Eq. 29 as a compiled float function (derived by the engine, :func:`engine_outer_law`)."""
    return engine_outer_law(c, gains)


@functools.lru_cache(maxsize=1)
def _eq24_analysis():
    """Theorem 1 on Eq. 24 (symbolic, once per process)."""
    from autopilot.models import ideal_aircraft

    return ideal_aircraft.outer_loop_system(extended=True).decoupling()


ERROR_FORM_ARGS: tuple[str, ...] = (
    "phi", "p", "q_w", "w1", "gamma_rate", "psi_rate", "gamma_err", "psi_err", "gamma_err_int", "psi_err_int",
    "gamma_ref_rate", "gamma_ref_acc", "gamma_ref_jerk", "psi_ref_rate", "psi_ref_acc", "psi_ref_jerk", "det_D",
    "g_over_V",
)
"""Arguments of :func:`error_form_law`'s compiled function, in order (rad, rad/s, ..., 1/s)."""


@functools.lru_cache(maxsize=32)
def error_form_law(gamma_gains: tuple[float, float, float, float], psi_gains: tuple[float, float, float, float]):
    """Eq. 29 in error form with integral action, generated by the theory engine from Eq. 24 and compiled.

    The outputs follow a reference model ``y_ref`` (Eq. 31, integrated by the caller) with the error
    ``e = y - y_ref`` obeying ``e''' + k3 e'' + k2 e' + k1 e + k0 int(e) = 0``: Eq. 14's inversion
    (:func:`autopilot.theory.control_law.inversion`) with the top derivative
    ``y''' = y_ref''' - k3 (y'' - y_ref'') - k2 (y' - y_ref') - k1 e - k0 int(e)``, where ``y''`` is the engine's
    ``C A_1 f`` (Eq. 30) and ``y'`` the caller's estimate of the flight-path rate (Eq. 17, or Eq. A2 with measured
    rates). With ``k0 = 0`` and ``(k1, k2, k3) = (a, b, c)`` this is Eq. 29 algebraically
    (``c y'' + b y' + a (y - y_c) = c e'' + b e' + a e - y_ref'''`` on Eq. 31's reference).
    ``det_D`` is an argument (the engine's det D is ``-(q_w + (g/V0) cos(phi))``) so the caller can saturate it.

    Parameters
    ----------
    gamma_gains, psi_gains : (k3, k2, k1, k0)
        Error-dynamics coefficients per channel.

    Returns
    -------
    callable
        ``fn(*args)`` with :data:`ERROR_FORM_ARGS` -> ``(w2, w3)`` (rad/s^2, rad/s^3).
    """
    from autopilot.theory.codecache import compiled

    return compiled("eq29_error_form", (tuple(gamma_gains), tuple(psi_gains)),
                    lambda: _error_form_build(gamma_gains, psi_gains))


def _error_form_build(gamma_gains, psi_gains):
    import sympy

    from autopilot.theory.control_law import inversion

    an = _eq24_analysis()
    s = dict(zip(ERROR_FORM_ARGS, sympy.symbols(ERROR_FORM_ARGS, real=True)))
    states = {v.name: v for v in an.system.states}
    (gv,) = an.system.params
    sub = {states[k]: s[k] for k in ("phi", "p", "q_w", "w1")}
    sub[gv] = s["g_over_V"]
    gdd, pdd = (blk[2] for blk in an.Q_blocks)
    top = []
    for ch, ydd, (k3, k2, k1, k0) in (("gamma", gdd, gamma_gains), ("psi", pdd, psi_gains)):
        top.append(s[f"{ch}_ref_jerk"] - k3 * (ydd - s[f"{ch}_ref_acc"])
                   - k2 * (s[f"{ch}_rate"] - s[f"{ch}_ref_rate"]) - k1 * s[f"{ch}_err"] - k0 * s[f"{ch}_err_int"])
    w = inversion(an, sympy.Matrix(top), det=s["det_D"]).xreplace(sub)
    return sympy.lambdify([s[k] for k in ERROR_FORM_ARGS], [w[0], w[1]], modules="math", cse=True)


@functools.lru_cache(maxsize=1)
def flight_path_rates():
    """Eq. 17 (A9) compiled from the ideal model (:mod:`autopilot.models.ideal_aircraft`):
    ``fn(phi, q_w, g_over_V) -> (gamma_dot, psi_dot)`` in rad/s."""
    from autopilot.theory.codecache import compiled

    def build():
        import sympy

        from autopilot.models import ideal_aircraft as ia

        return sympy.lambdify([ia.phi, ia.q_w, ia.g_over_V], [ia.gamma_dot_expr(), ia.psi_dot_expr()],
                              modules="math", cse=True)

    return compiled("eq17_rates", (), build)


def normal_term(gV: float, q_w: float, phi: float) -> float:
    """``n = q_w + (g/V0) cos(phi)`` in rad/s: ``-|D|`` of Eq. 27, ``g/V0`` times the normal load factor."""
    return q_w + gV * math.cos(phi)


@dataclass(frozen=True)
class ZeroGGuard:
    """Keeps ``n = q_w + (g/V0) cos(phi)`` at or above ``n_min_g`` g by limiting (w2, w3).

    On the ideal model ``n_dot = w1 - (g/V0) p sin(phi)`` and ``n_ddot = w3 - (g/V0)(w2 sin(phi) + p^2 cos(phi))``.
    The guard enforces the barrier ``n_ddot >= -omega^2 (n - n_min) - 2 omega n_dot`` (critically damped approach to
    ``n_min``): when Eq. 29's (w2, w3) violate it, they are moved onto the constraint by the smallest change in the
    metric ``diag(weight_w2, 1)``. At wings level only w3 acts on n (the change is all in w3); in a bank w2 is limited
    too (rolling towards wings level raises n), which is the paper's "limiting w2 as a function of w3".

    Parameters
    ----------
    n_min_g : float
        Smallest normal load factor allowed, g (0 < n_min_g < 1).
    omega_rad_s : float
        Bandwidth of the barrier, rad/s.
    weight_w2 : float
        Relative share of the correction carried by w2 (0: w3 only).
    """

    n_min_g: float = 0.25
    omega_rad_s: float = 3.0
    weight_w2: float = 1.0

    def __post_init__(self):
        if not 0.0 < self.n_min_g < 1.0:
            raise UserInputError(f"zero-g guard n_min_g = {self.n_min_g!r}; allowed: 0 < n_min_g < 1")
        if self.omega_rad_s <= 0.0 or self.weight_w2 < 0.0:
            raise UserInputError("zero-g guard needs omega_rad_s > 0 and weight_w2 >= 0")

    def limit(self, gV: float, phi: float, p: float, q_w: float, w1: float, w2: float,
              w3: float) -> tuple[float, float, bool]:
        """Return ``(w2, w3, active)`` with the barrier enforced."""
        s, c = math.sin(phi), math.cos(phi)
        n = q_w + gV * c
        n_dot = w1 - gV * p * s
        om = self.omega_rad_s
        bound = gV * p * p * c - om * om * (n - self.n_min_g * gV) - 2.0 * om * n_dot
        a2, a3 = -gV * s, 1.0
        lhs = a2 * w2 + a3 * w3
        active = lhs < bound
        if active:
            wa2, wa3 = self.weight_w2 * a2, a3
            lam = (bound - lhs) / (a2 * wa2 + a3 * wa3)
            w2, w3 = w2 + lam * wa2, w3 + lam * wa3
        return w2, w3, active
