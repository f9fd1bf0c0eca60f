"""Zero-sideslip rudder that works where Y_dr = 0 (737, T38): beta held through the yawing moment N_dr.

The paper's premise (Appendix) is a rudder that keeps beta = 0. Eq. A4 does it through the rudder's side force and
divides by Y_dr, which is exactly 0 on the JSBSim 737 and T38 (and small on every tail-aft model: the c172p's
``Y_dr / N_dr`` is 0.024 s). This module applies Eq. 14 to ``y = beta`` with ``u = delta_r`` on the lateral rows
of Eqs. A1 *with the rudder's side force left out of the inversion* (the same move as leaving Z_de out of the pitch
inversion, :func:`autopilot.models.ideal_aircraft.direct_system`)::

    beta_dot = -(1 + Y_r) r + (alpha0 - Y_p) p + (g/V0) sin(phi) - Y_beta beta              (A1a, Y_dr dr dropped)
    p_dot    = L_p p + L_r r + L_beta beta + L_da delta_a + L_dr delta_r                       (A1c, folded form)
    r_dot    = N_r r + N_p p + N_beta beta + N_da delta_a + N_dr delta_r                       (A1e, folded form)

State ``[beta, p, r, phi, delta_a]`` (delta_a enters as a measured, held state), input ``[delta_r]``, output beta:
the engine finds d = 1 (the rudder reaches beta through the yaw rate, the "r_w loop") and
``D = (alpha0 - Y_p) L_dr - (1 + Y_r) N_dr`` (a constant: no singularity). Eq. 14 with poles
``beta'' + k1 beta' + k0 beta = k0 v`` and the integral action ``v = (k_i / k0) z, z_dot = -beta`` gives
``beta''' + k1 beta'' + k0 beta' + k_i beta = 0`` on the model; :data:`DEFAULT_POLES` puts its three poles at
-2.25, -2.25 +- 2.25j rad/s (above the roll-to-turn coupling of the outer loop, a decade below the frame rate).

:func:`choose_rudder` keeps the paper's d = 0 form (Eq. A4 plus the beta-hold term of
:func:`autopilot.laws.paper.rudder.rudder_beta_hold`) where it is defined and well conditioned: Y_dr != 0, the weathercock
stiffness left under A4 (``N_beta + N_dr Y_beta / Y_dr``) positive, and the side-force path at least as strong as the
yaw path at the loop's bandwidth (``|Y_dr| omega >= |D|``). On the four project aircraft the yaw path wins by a
factor 14 (c172p) to infinity (737, T38), and A4 would also leave the c172p and f16 with negative yaw stiffness.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from typing import TYPE_CHECKING

from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives
from autopilot.theory.numeric import gains_from_poles

if TYPE_CHECKING:
    from autopilot.theory.system import NonlinearSystem

DEFAULT_POLES: tuple[complex, ...] = (-2.25, complex(-2.25, 2.25), complex(-2.25, -2.25))
"""Closed-loop poles of the sideslip loop with its integrator, 1/s. 0.9 x the former -2.5, -2.5 +- 2.5j, together with
the psi error poles at 0.825 omega (:data:`autopilot.laws.direct.law.PSI_RADIUS_FRACTION`, was 0.85): the c172p's
all-loop delay margin (``autopilot margins``, 4000 ft / 100 KCAS), which its aileron and rudder loops set together,
0.095 -> 0.102 s (12 frames stable; disk 5.5 dB / 34.2 deg -> 5.5 / 33.8), Fig. 3c superposition psi 0.038 -> 0.043
deg (c172p), 0.036 -> 0.043 (T38), 0.024 -> 0.030 (737), limit 0.05. Measured alternatives (c172p delay margin; Fig.
3c psi): rudder 0.7 x 0.105 s but the T38's 0.057 deg and the turns' peak sideslip doubled; 0.85 x with 0.825 omega
0.104 s, T38 0.047 deg; psi radius 0.8 alone 0.102 s, c172p 0.050 deg; a slower fourth psi pole (-1, -1, -1, -0.7)
0.105 s, 0.053 deg; 1.2 x the rudder poles 0.087 s."""

RUDDER_FORMS: tuple[str, ...] = ("auto", "yaw-moment-pid", "beta-hold", "none")

_PARAM_NAMES = ("Y_beta", "Y_p", "Y_r", "L_beta", "L_p", "L_r", "L_da", "L_dr", "N_beta", "N_p", "N_r", "N_da",
                "N_dr", "alpha0_rad")


@functools.lru_cache(maxsize=1)
def _symbols() -> dict:
    """The lateral rows' sympy symbols, made on first use (importing this module does not import sympy)."""
    import sympy as sp

    names = dict(zip(("beta", "p", "r", "phi", "delta_a", "delta_r"),
                     sp.symbols("beta p r phi delta_a delta_r", real=True)))
    names["_PARAMS"] = tuple(sp.Symbol(n, real=True) for n in _PARAM_NAMES)
    names["g_over_V"] = sp.Symbol("g_over_V", real=True)
    return names


def __getattr__(name: str):
    """``beta``, ``p``, ``r``, ``phi``, ``delta_a``, ``delta_r``, ``g_over_V``, ``_PARAMS``: the symbols (PEP 562)."""
    if name in ("beta", "p", "r", "phi", "delta_a", "delta_r", "g_over_V", "_PARAMS"):
        return _symbols()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def lateral_system() -> NonlinearSystem:
    """Lateral rows of Eqs. A1 (folded form) with ``Y_dr dr`` out of the inversion; output beta (module docstring)."""
    import sympy as sp

    from autopilot.theory.system import NonlinearSystem

    y = _symbols()
    beta, p, r, phi, delta_a, g_over_V = (y[k] for k in ("beta", "p", "r", "phi", "delta_a", "g_over_V"))
    Yb, Yp, Yr, Lb, Lp, Lr, Lda, Ldr, Nb, Np, Nr, Nda, Ndr, a0 = y["_PARAMS"]
    f = sp.Matrix([-(1 + Yr) * r + (a0 - Yp) * p + g_over_V * sp.sin(phi) - Yb * beta,
                   Lp * p + Lr * r + Lb * beta + Lda * delta_a,
                   Nr * r + Np * p + Nb * beta + Nda * delta_a,
                   p,
                   0])
    B = sp.Matrix([[0], [Ldr], [Ndr], [0], [0]])
    return NonlinearSystem([beta, p, r, phi, delta_a], [y["delta_r"]], f, B, [beta],
                           params=y["_PARAMS"] + (g_over_V,),
                           name="lateral rows, Y_dr out of the inversion")


def _check_folded(d: Derivatives) -> None:
    extra = [n for n in ("Y_betadot", "L_betadot", "L_rdot", "N_betadot", "N_pdot") if getattr(d, n) != 0.0]
    if extra:
        raise UserInputError(f"the sideslip rudder uses the folded derivative form; {extra[0]} = "
                             f"{getattr(d, extra[0])!r} must be 0 (identification gives the folded form)")


def param_values(d: Derivatives) -> dict[str, float]:
    """{parameter name: value} for :func:`lateral_system` from a derivative set."""
    vals = {n: float(getattr(d, n)) for n in _PARAM_NAMES}
    vals["g_over_V"] = d.g_over_V
    return vals


def yaw_path_gain(d: Derivatives) -> float:
    """D of the d = 1 loop, ``(alpha0 - Y_p) L_dr - (1 + Y_r) N_dr`` in 1/s^2: beta_ddot per rad of rudder."""
    return (d.alpha0_rad - d.Y_p) * d.L_dr - (1.0 + d.Y_r) * d.N_dr


@dataclass(frozen=True)
class RudderChoice:
    """Which rudder law flies, and why (reported to the user)."""

    form: str
    reason: str


def choose_rudder(d: Derivatives, requested: str = "auto", poles: Sequence[complex] = DEFAULT_POLES) -> RudderChoice:
    """Pick the rudder form (module docstring); an explicit request is honoured if it is defined.

    Raises
    ------
    UserInputError
        Unknown form, or ``beta-hold`` asked for where Y_dr = 0, or ``yaw-moment-pid`` where its D is 0.
    """
    if requested not in RUDDER_FORMS:
        raise UserInputError(f"rudder form {requested!r} unknown; allowed: {', '.join(RUDDER_FORMS)}")
    D = yaw_path_gain(d)
    omega = max(abs(complex(z)) for z in poles)
    if requested == "none":
        return RudderChoice("none", "rudder held at trim (requested)")
    if requested == "beta-hold":
        if d.Y_dr == 0.0:
            raise UserInputError("rudder form 'beta-hold' (Eq. A4 + beta term) divides by Y_dr, which is 0 for this "
                                 "aircraft; allowed: auto, yaw-moment-pid, none")
        return RudderChoice("beta-hold", "Eq. A4 + beta-hold (requested)")
    if requested == "yaw-moment-pid":
        if D == 0.0:
            raise UserInputError("rudder form 'yaw-moment-pid' needs (alpha0 - Y_p) L_dr - (1 + Y_r) N_dr != 0")
        return RudderChoice("yaw-moment-pid", f"beta loop through N_dr, D = {D:.4g} 1/s^2 (requested)")
    if d.Y_dr == 0.0 and D == 0.0:  # wrightFlyer1903: the yaw surface follows the roll command only
        return RudderChoice("none", "no independent yaw effector (Y_dr = 0 and D = 0); rudder held at trim")
    if d.Y_dr == 0.0:
        return RudderChoice("yaw-moment-pid", "Y_dr = 0: Eq. A4 undefined; beta loop through N_dr "
                                          f"(D = {D:.4g} 1/s^2)")
    stiff = d.N_beta + d.N_dr * d.Y_beta / d.Y_dr
    ratio = abs(d.Y_dr) * omega / abs(D) if D != 0.0 else math.inf
    if stiff > 0.0 and ratio >= 1.0:
        return RudderChoice("beta-hold", f"Eq. A4 well conditioned (|Y_dr| omega / |D| = {ratio:.3g}, "
                                         f"yaw stiffness under A4 {stiff:.3g} 1/s^2)")
    why = (f"yaw stiffness under A4 N_beta + N_dr Y_beta / Y_dr = {stiff:.3g} 1/s^2 < 0" if stiff <= 0.0 else
           f"side-force path weak: |Y_dr| omega / |D| = {ratio:.3g} < 1")
    return RudderChoice("yaw-moment-pid", f"Eq. A4 defined but not used ({why}); beta loop through N_dr")


RudderFn = Callable[[tuple[float, ...], tuple[float, ...]], tuple[float, ...]]


@functools.lru_cache(maxsize=1)
def _analysis():
    return lateral_system().decoupling()


@dataclass(frozen=True)
class SideslipRudder:
    """The d = 1 sideslip loop with integral action, compiled for one derivative set.

    :meth:`rudder` is pure: ``(beta_rad, p_rad_s, r_rad_s, phi_rad, aileron_rad, beta_int_rad_s) ->
    (rudder_rad, beta_int_dot_rad)``, rudder as a perturbation from trim (same unit as the derivatives' control
    derivatives: rad, or normalized position on a ``norm-position`` aircraft).
    """

    fn: RudderFn
    k_int: float
    k0: float

    @classmethod
    def design(cls, d: Derivatives, poles: Sequence[complex] = DEFAULT_POLES) -> SideslipRudder:
        _check_folded(d)
        if yaw_path_gain(d) == 0.0:
            raise UserInputError("sideslip rudder: (alpha0 - Y_p) L_dr - (1 + Y_r) N_dr = 0, the rudder cannot "
                                 "reach beta through yaw")
        g = gains_from_poles(poles)
        if len(g.coefficients) != 3:
            raise UserInputError(f"sideslip rudder needs 3 poles (d = 1 plus the integrator), got {len(poles)}")
        k_int, k0, k1 = g.coefficients
        # the law with the derivatives as run-time arguments, compiled once per pole set (a perturbed campaign
        # flight binds its own values instead of compiling its own law)
        from autopilot.theory.numeric import as_fast
        from autopilot.theory.specialize import bind_leading

        fn, names = _params_first_fn(tuple(complex(z) for z in poles))
        vals = param_values(d)
        return cls(fn=as_fast(bind_leading(fn, tuple(vals[n] for n in names))), k_int=k_int, k0=k0)

    def rudder(self, beta_rad: float, p_rad_s: float, r_rad_s: float, phi_rad: float, aileron_rad: float,
               beta_int_rad_s: float) -> tuple[float, float]:
        (dr,) = self.fn.raw(beta_rad, p_rad_s, r_rad_s, phi_rad, aileron_rad, self.k_int / self.k0 * beta_int_rad_s)
        return dr, -beta_rad


@functools.lru_cache(maxsize=16)
def _params_first_fn(poles: tuple[complex, ...]):
    """The sideslip law as ``fn(*params, beta, p, r, phi, delta_a, v) -> [dr]`` and the parameter names (both
    cached on disk, :mod:`autopilot.theory.codecache`: a flight that finds them there needs no sympy)."""
    from autopilot.theory.codecache import compiled, stored

    g = gains_from_poles(poles)
    k_int, k0, k1 = g.coefficients
    key = tuple((z.real, z.imag) for z in poles)

    def build():
        import sympy as sp

        an = _analysis()
        law = an.control_law(K=[[-k0, -k1]], Lambda=[k0])
        args = list(an.system.params) + list(an.system.states) + list(law.commands)
        return sp.lambdify(args, list(law.expr), modules="math", cse=True)

    fn = compiled("sideslip_rudder_generic", key, build)
    return fn, tuple(stored("sideslip_rudder_generic_params", (), lambda: [s.name for s in _analysis().system.params]))


@functools.lru_cache(maxsize=16)
def parametric_fn(poles: tuple[complex, ...] = DEFAULT_POLES):
    """The sideslip law with the derivatives as run-time arguments (gain scheduling):
    ``fn(beta, p, r, phi, delta_a, v, *params)`` with params in the order of :func:`param_values`; also returns
    ``(k_int, k0)``. Cached on disk (:mod:`autopilot.theory.codecache`: a compiled row, which the C step
    translates)."""
    from autopilot.theory.codecache import compiled

    g = gains_from_poles(poles)
    k_int, k0, k1 = g.coefficients

    def build():
        import sympy as sp

        an = _analysis()
        law = an.control_law(K=[[-k0, -k1]], Lambda=[k0])
        args = list(an.system.states) + list(law.commands) + list(an.system.params)
        return sp.lambdify(args, law.expr[0], modules="math", cse=True)

    return compiled("sideslip_rudder_parametric", tuple((z.real, z.imag) for z in poles), build), k_int, k0
