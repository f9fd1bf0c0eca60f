"""Inner loop (Eqs. 18-22): decouples q_w from phi on the ideal aircraft, elevator behind an integrator.

Eq. 21 (errata applied)::

    de_dot = (1/Z_de)  [Z_alpha (q - q_w) + (g/V0) p sin(phi) - w1]
    da     = -(1/L_da) [L_p p + L_phi sin(phi) - w2]

so that, on Eq. 18, ``q_w_dot = w1`` and ``p_dot = w2`` (Eq. 22). The constants are the barred ones of A6/A7
(:class:`~autopilot.models.derivatives.IdealConstants`).

The law is derived by the theory engine from :func:`autopilot.models.ideal_aircraft.inner_loop_system` with
``K = 0, Lambda = I`` (Eq. 7: the inner loop only inverts, the outer loop places the poles); ``tests/hand_forms.py`` types it out
from the corrected paper text, the check the derived law is compared with (STYLE habit 3).

Internal (zero) dynamics: holding q_w and phi leaves q and delta_e, with characteristic polynomial
``s^2 - (Mbar_q + Mbar_de k_q) s - Mbar_de Z_alpha / Z_de`` (k_q: the q feedback below). It is stable when
``Mbar_q < 0`` and ``Mbar_de / Z_de < 0`` (true for the JSBSim f16, where Z_de > 0) but lightly damped without q
feedback: the "underdamped oscillation in q and delta_e" of the paper.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.errors import UserInputError
from autopilot.models.derivatives import IdealConstants

InnerFn = Callable[[tuple[float, ...], tuple[float, ...]], tuple[float, ...]]
"""``fn((q_w, q, p, phi, delta_e), (w1, w2)) -> (de_dot, delta_a)``: the state order of Eq. 18."""


@functools.lru_cache(maxsize=1)
def _analysis():
    """Theorem 1 on Eq. 18 (symbolic, once per process: the constants enter only when the law is bound)."""
    from autopilot.models import ideal_aircraft

    return ideal_aircraft.inner_loop_system().decoupling()


def engine_inner_law(c: IdealConstants) -> InnerFn:
    """Eq. 21 derived by the theory engine (Eq. 14 with K = 0, Lambda = I on Eq. 18) and compiled for ``c``: the
    engine's law with the ideal constants as run-time arguments (compiled once, its source cached on disk,
    :mod:`autopilot.theory.codecache`), ``c``'s values bound to it (a campaign flight on perturbed derivatives
    compiles nothing)."""
    from autopilot.theory.numeric import as_fast
    from autopilot.theory.specialize import bind_leading

    fn, names = _generic()
    values = c.as_dict()
    return as_fast(bind_leading(fn, tuple(float(values[n]) for n in names)))


@functools.lru_cache(maxsize=1)
def _generic():
    """Eq. 21 as ``fn(*params, *x, *v)`` (params in the order of Eq. 18's parameters) and the parameter names."""
    from autopilot.theory.codecache import compiled

    def build():
        import sympy

        analysis = _analysis()
        system = analysis.system
        m = len(system.inputs)
        dims = [1 + d for d in analysis.relative_degrees]
        law = analysis.control_law(K=sympy.zeros(m, sum(dims)), Lambda=sympy.eye(m))
        args = list(system.params) + list(law.states) + list(law.commands)
        return sympy.lambdify(args, list(law.expr), modules="math", cse=True)

    from autopilot.theory.codecache import stored

    def names():
        from autopilot.models import ideal_aircraft

        return [s.name for s in ideal_aircraft.inner_loop_system().params]

    # the names from the system itself, cached beside the law (neither needs sympy when both are on disk)
    return compiled("eq21_generic", (), build), tuple(stored("eq21_generic_params", (), names))


@functools.lru_cache(maxsize=32)
def inner_law(c: IdealConstants) -> InnerFn:
    """Eq. 21 as a compiled float function (derived by the engine, :func:`engine_inner_law`)."""
    if c.Z_de == 0.0 or c.Lbar_da == 0.0:
        raise UserInputError("Eq. 21 divides by Z_de and Lbar_da; both must be nonzero")
    return engine_inner_law(c)


@dataclass(frozen=True)
class QFeedback:
    """The q feedback to the elevator the paper adds for damping: ``delta_e = integrator + k_q q``.

    Feeding q to the elevator *position* (not its rate) adds ``Mbar_de k_q`` to the q damping of the internal mode
    and leaves its frequency ``sqrt(-Mbar_de Z_alpha / Z_de)`` unchanged; it couples the inner loop slightly because
    ``q_w_dot`` then also sees ``-Z_de k_q q_dot`` (the "small coupling" the paper reports).
    """

    k_q_s: float = 0.0
    """Gain, rad of elevator per rad/s of pitch rate."""

    @classmethod
    def for_damping(cls, c: IdealConstants, zeta: float = 0.7) -> QFeedback:
        """The gain that gives the internal q/delta_e mode the damping ratio ``zeta`` (on the ideal model)."""
        wn = internal_mode_frequency(c)
        if not 0.0 < zeta < 5.0:
            raise UserInputError(f"q-feedback damping ratio {zeta!r} out of range; allowed: 0 < zeta < 5")
        return cls(k_q_s=-(2.0 * zeta * wn + c.Mbar_q) / c.Mbar_de)


def internal_mode_frequency(c: IdealConstants) -> float:
    """Natural frequency of the inner loop's q/delta_e internal mode, ``sqrt(-Mbar_de Z_alpha / Z_de)`` rad/s.

    Raises :class:`UserInputError` when the mode is not oscillatory-stable (``Mbar_de Z_alpha / Z_de >= 0``): the
    inner loop of Eq. 21 then has unstable internal dynamics on this aircraft.
    """
    k = -c.Mbar_de * c.Z_alpha / c.Z_de
    if k <= 0.0:
        raise UserInputError(f"inner loop internal dynamics are unstable on this aircraft (Mbar_de Z_alpha / Z_de = "
                             f"{-k:.4g} >= 0); allowed: a derivative set with Mbar_de / Z_de < 0")
    return math.sqrt(k)


def internal_mode_damping(c: IdealConstants, q_feedback: QFeedback = QFeedback()) -> float:
    """Damping ratio of the internal q/delta_e mode (ideal model) with the given q feedback."""
    return -(c.Mbar_q + c.Mbar_de * q_feedback.k_q_s) / (2.0 * internal_mode_frequency(c))
