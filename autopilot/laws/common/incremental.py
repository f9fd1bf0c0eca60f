"""Measured-acceleration (incremental, INDI-like) form of the decoupling laws: the pure part.

The laws invert the ideal aircraft's rotational rows (Eq. 16; :func:`autopilot.models.ideal_aircraft.direct_system`)::

    q_dot = f_q(x) + Mbar_de de,   f_q = Mbar_q q + Mbar_qw q_w + Mbar_phi (cos(phi) - 1)
    p_dot = f_p(x) + Lbar_da da,   f_p = Lbar_p p + Lbar_phi sin(phi)

and take q_w (hence det D and the flight-path rates) from the lift model at the measured alpha. What the model
gets wrong there - gust moments, the gusts' lift, derivative errors, the rudder's and the inertia's roll/pitch
coupling - the outer integrators take up at the outer loop's bandwidth. The incremental form measures it instead:

* **moments**: the residual of the measured angular accelerations against the model at the applied surfaces,
  in surface units, ``r_e = (f_q(x) + Mbar_de de_applied - q_dot_meas) / Mbar_de`` (``r_a`` likewise with p), is
  the unmodelled pitching (rolling) moment; the law's surfaces are corrected by its low-pass
  ``c' = w_f (r - c)`` (``w_f`` :attr:`IncrementalConfig.filter_rad_s`), ``de = de_law + c_e``. Since
  ``de_law = (q_dot_des - f_q(x)) / Mbar_de``, this is ``de = de_applied + (q_dot_des - q_dot_meas) / Mbar_de``
  filtered: Eq. 14 in its incremental form, where only the control effectiveness Mbar_de, Lbar_da is modelled;
* **lift**: q_w from the measured normal load, ``q_w = L / (m V) - (g/V0) cos(phi)`` with L the aerodynamic lift
  (JSBSim ``forces/fwz-aero-lbs`` = +L, the accelerometer's normal specific force less thrust), so
  ``n = q_w + (g/V0) cos(phi)`` of det D is the measured load, gusts included.

The correction is a state of the controller (two filter states), so the law stays a pure function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from autopilot.models.derivatives import IdealConstants


@dataclass(frozen=True)
class IncrementalConfig:
    """Parameters of the measured-acceleration form."""

    filter_rad_s: float = 40.0
    """Bandwidth of the residual's low-pass (above the outer loops' 3-6 1/s, below the 120 Hz frame rate)."""
    moments: bool = True
    """Correct the surfaces by the measured moment residual."""
    lift: bool = True
    """q_w (and det D's load n) from the measured lift instead of the lift model."""


@lru_cache(maxsize=1)
def _rows():
    """``(f_q, f_p)`` of the direct system's f (the engine's model, not retyped) as float functions of
    ``(q_w, q, p, phi, *params)``, the parameter names, and ``(B[1, 0], B[2, 1])`` as float functions of the
    params (all cached on disk, :mod:`autopilot.theory.codecache`: a flight that finds them needs no sympy)."""
    from autopilot.theory.codecache import compiled, stored

    def system():
        from autopilot.models.ideal_aircraft import direct_system

        return direct_system()

    def row(build_expr):
        def build():
            import sympy as sp

            sys = system()
            return sp.lambdify(list(sys.states[:4]) + list(sys.params), build_expr(sys), modules="math")
        return build

    def entry(i, j):
        def build():
            import sympy as sp

            sys = system()
            return sp.lambdify(list(sys.params), sys.B[i, j], modules="math")
        return build

    fq = compiled("incremental_f_q", (), row(lambda sys: sys.f[1]))
    fp = compiled("incremental_f_p", (), row(lambda sys: sys.f[2]))
    names = tuple(stored("incremental_params", (), lambda: [x.name for x in system().params]))
    return fq, fp, names, (compiled("incremental_b_e", (), entry(1, 0)), compiled("incremental_b_a", (), entry(2, 1)))


class MomentResidual:
    """``residual(q_w, q, p, phi, de, da, q_dot, p_dot) -> (r_e, r_a)`` on the law's ideal constants (surfaces
    as perturbations from trim, in the law's control unit)."""

    def __init__(self, constants: IdealConstants):
        fq, fp, names, (b_e, b_a) = _rows()
        c = constants.as_dict()
        self._params = tuple(float(c[n]) for n in names)
        self._fq, self._fp = fq, fp
        self.M_de = float(b_e(*self._params))
        self.L_da = float(b_a(*self._params))
        if not (math.isfinite(self.M_de) and math.isfinite(self.L_da) and self.M_de != 0 and self.L_da != 0):
            raise ValueError(f"incremental form needs Mbar_de, Lbar_da != 0 (got {self.M_de}, {self.L_da})")

    def residual(self, q_w: float, q: float, p: float, phi: float, de: float, da: float, q_dot: float,
                 p_dot: float) -> tuple[float, float]:
        P = self._params
        r_e = (self._fq(q_w, q, p, phi, *P) + self.M_de * de - q_dot) / self.M_de
        r_a = (self._fp(q_w, q, p, phi, *P) + self.L_da * da - p_dot) / self.L_da
        return r_e, r_a


def measured_q_w(lift_lbs: float, mass_slugs: float, vt_fps: float, phi_rad: float, g_over_V: float) -> float:
    """The flight path's inertial pitch rate from the measured lift: ``L / (m V) - (g/V0) cos(phi)``, rad/s."""
    return lift_lbs / (mass_slugs * max(vt_fps, 1.0)) - g_over_V * math.cos(phi_rad)
