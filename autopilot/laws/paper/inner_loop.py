"""Inner loop (Eqs. 18-22): decouples q_w from phi on the ideal aircraft, elevator behind an integrator.

Eq. 21 (errata applied)::

    de_dot = (1/Z_de)  [Z_alpha (q - q_w) + (g/V0) p sin(phi) - w1]
    da     = -(1/L_da) [L_p p + L_phi sin(phi) - w2]

so that, on Eq. 18, ``q_w_dot = w1`` and ``p_dot = w2`` (Eq. 22). The constants are the barred ones of A6/A7
(:class:`~autopilot.models.derivatives.IdealConstants`).

The law is derived by the theory engine from :func:`autopilot.models.ideal_aircraft.inner_loop_system` with
``K = 0, Lambda = I`` (Eq. 7: the inner loop only inverts, the outer loop places the poles); :func:`eq21` is the same
law typed by hand, kept as the check the tests compare the derived one against (STYLE habit 3).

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


def eq21(c: IdealConstants, x: tuple[float, ...], v: tuple[float, ...]) -> tuple[float, float]:
    """Eq. 21 typed by hand: ``(de_dot [rad/s], delta_a [rad])`` from ``x = (q_w, q, p, phi, delta_e)``,
    ``v = (w1 [rad/s^2], w2 [rad/s^2])``."""
    q_w, q, p, phi, _de = x
    w1, w2 = v
    de_dot = (c.Z_alpha * (q - q_w) + c.g_over_V * p * math.sin(phi) - w1) / c.Z_de
    da = -(c.Lbar_p * p + c.Lbar_phi * math.sin(phi) - w2) / c.Lbar_da
    return de_dot, da


def hand_inner_law(c: IdealConstants) -> InnerFn:
    """:func:`eq21` bound to the constants ``c``."""
    if c.Z_de == 0.0 or c.Lbar_da == 0.0:
        raise UserInputError("Eq. 21 divides by Z_de and Lbar_da; both must be nonzero")
    return lambda x, v: eq21(c, x, v)


def engine_inner_law(c: IdealConstants) -> InnerFn:
    """Eq. 21 derived by the theory engine (Eq. 14 with K = 0, Lambda = I on Eq. 18) and compiled for ``c``."""
    import sympy

    from autopilot.models import ideal_aircraft

    system = ideal_aircraft.inner_loop_system()
    analysis = system.decoupling()
    m = len(system.inputs)
    dims = [1 + d for d in analysis.relative_degrees]
    K = sympy.zeros(m, sum(dims))
    law = analysis.control_law(K=K, Lambda=sympy.eye(m))
    return law.bind(ideal_aircraft.param_values(c, tuple(system.params)))


@functools.lru_cache(maxsize=32)
def inner_law(c: IdealConstants, source: str = "engine") -> InnerFn:
    """Eq. 21 as a compiled float function; ``source`` is ``"engine"`` (derived) or ``"hand"`` (:func:`eq21`)."""
    if source == "engine":
        return engine_inner_law(c)
    if source == "hand":
        return hand_inner_law(c)
    raise UserInputError(f"law source {source!r} unknown; allowed: engine, hand")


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
