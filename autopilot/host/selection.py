"""Automatic choice of the inner-loop representation from the zero-dynamics check at trim (reported, overridable).

Two representations of the ideal aircraft are available to the engine:

* ``"paper"``: Eq. 18 (states q_w, q, p, phi, delta_e; inputs de_dot, delta_a; y = [q_w, phi]), d = (0, 1), inverted
  by Eq. 21, with the outer loop Eq. 29 on top (:class:`~autopilot.laws.paper.two_loop.PaperAutopilot`). It leaves two
  internal states (q, delta_e) whose zero dynamics are the zeros of the elevator -> q_w map.
* ``"direct"``: :func:`~autopilot.models.ideal_aircraft.direct_system` (Z_de out of the inversion), d = (2, 2),
  no zero dynamics (:class:`~autopilot.laws.direct.law.DirectAutopilot`).

:func:`select_inner_loop` computes the zero dynamics of Eq. 18 at the trim point with the engine
(:func:`autopilot.theory.zero_dynamics.zero_dynamics`) and, with ``requested="auto"``, keeps the paper's
representation where they are stable and takes the direct one where they are not. On the project aircraft: f16
stable (-0.66 +- 17.9j 1/s), c172p (+15.1), 737 (+6.8) and T38 (+9.8) unstable. An explicit ``requested="paper"``
on an aircraft where they are unstable is honoured with an :class:`UnstableInnerLoopWarning` (issued before any
flight) and the same text in :attr:`Selection.warning`.

The zero dynamics at a trim point are numbers: they are cached on disk (:func:`autopilot.theory.codecache.stored`,
keyed on the ideal-aircraft constants and the sources of the theory, models and laws), so a flight at a trim
point met before neither imports sympy for them nor decouples Eq. 18 again (about 0.5 s each).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives
from autopilot.theory import codecache

if TYPE_CHECKING:
    from autopilot.theory.numeric import ZeroDynamics

REPRESENTATIONS: tuple[str, ...] = ("auto", "paper", "direct")


class UnstableInnerLoopWarning(UserWarning):
    """The paper's inner loop (Eq. 21) was asked for on an aircraft where its zero dynamics are unstable."""


@dataclass(frozen=True)
class Selection:
    """The inner-loop representation that flies, and the evidence."""

    representation: str
    """``"paper"`` or ``"direct"``."""
    requested: str
    paper_zero_dynamics: ZeroDynamics
    report: str
    warning: str | None = None


@functools.lru_cache(maxsize=1)
def _paper_analysis():
    from autopilot.models import ideal_aircraft

    return ideal_aircraft.inner_loop_system().decoupling()


def _analyse(c) -> dict:
    """The engine's zero dynamics of Eq. 18 at wings-level trim for the constants ``c``, as JSON numbers."""
    from autopilot.models import ideal_aircraft

    an = _paper_analysis()
    zd = an.zero_dynamics([0.0] * an.system.n, params=ideal_aircraft.param_values(c, tuple(an.system.params)))
    eig = np.asarray(zd.eigenvalues, dtype=complex)
    return {"eigenvalues": [[float(e.real), float(e.imag)] for e in eig], "matrix": np.asarray(zd.matrix).tolist(),
            "basis": np.asarray(zd.basis).tolist(), "verdict": zd.verdict, "state_names": list(zd.state_names)}


def _result(v: dict):
    from autopilot.theory.numeric import ZeroDynamics

    eig = np.array([complex(re, im) for re, im in v["eigenvalues"]])
    if not np.any(eig.imag):
        eig = eig.real  # numpy's eigvals gives real eigenvalues as a real array
    return ZeroDynamics(eig, np.array(v["matrix"], dtype=float), np.array(v["basis"], dtype=float), v["verdict"],
                        tuple(v["state_names"]))


def paper_zero_dynamics(derivs: Derivatives) -> ZeroDynamics:
    """Zero dynamics of Eq. 18 under Eq. 21 at wings-level trim (all perturbation states 0), from the engine
    (cached on disk per set of constants, module docstring)."""
    c = derivs.ideal(rudder="auto")
    if c.Z_de == 0.0:
        raise UserInputError("Eq. 21 divides by Z_de, which is 0 for this derivative set; use the direct law")
    key = (tuple(sorted(c.as_dict().items())), _builder_digest())
    return _result(codecache.stored("eq18_zero_dynamics", key, lambda: _analyse(c)))


@functools.lru_cache(maxsize=1)
def _builder_digest() -> str:
    """Digest of the host code that builds and reads the cached analysis (:func:`_analyse`, :func:`_result`): the
    code cache's own key covers theory/, models/ and laws/ only, so an edit here must change the key too."""
    import hashlib
    import inspect

    return hashlib.sha256((inspect.getsource(_analyse) + inspect.getsource(_result)).encode()).hexdigest()[:16]


def select_inner_loop(derivs: Derivatives, requested: str = "auto", warn: bool = True) -> Selection:
    """Choose the representation (module docstring).

    Parameters
    ----------
    derivs : Derivatives
        Identified derivatives at the trim point the flight starts from.
    requested : {"auto", "paper", "direct"}
    warn : bool
        Issue :class:`UnstableInnerLoopWarning` when the paper's loop is forced on an unstable airframe.
    """
    if requested not in REPRESENTATIONS:
        raise UserInputError(f"inner loop {requested!r} unknown; allowed: {', '.join(REPRESENTATIONS)}")
    zd = paper_zero_dynamics(derivs)
    unstable = zd.verdict == "unstable"
    check = f"zero-dynamics check of Eq. 21 at trim: {zd.describe()}"
    if requested == "auto":
        rep = "direct" if unstable else "paper"
        why = ("unstable: exact inversion of elevator -> q_w would diverge; using the direct law (Z_de out of the "
               "inversion, d = (2, 2), no zero dynamics)" if unstable else
               "stable: using the paper's inner loop (Eq. 21) and outer loop (Eq. 29)")
        return Selection(rep, requested, zd, f"{check}; {why} (auto)")
    if requested == "direct":
        return Selection("direct", requested, zd, f"{check}; using the direct law (requested)")
    warning = None
    if unstable:
        warning = (f"the paper's inner loop (Eq. 21) was requested but its zero dynamics at trim are unstable "
                   f"({zd.describe()}): the elevator integrator will diverge within seconds; the direct law "
                   "(inner loop 'direct' or 'auto') is internally stable on this aircraft")
        if warn:
            warnings.warn(warning, UnstableInnerLoopWarning, stacklevel=2)
    return Selection("paper", requested, zd, f"{check}; using the paper's inner loop (requested)", warning)


def build_autopilot(derivs: Derivatives, selection: Selection, **kwargs):
    """The law object for ``selection``: :class:`~autopilot.laws.direct.law.DirectAutopilot` or
    :class:`~autopilot.laws.paper.two_loop.PaperAutopilot` (``kwargs`` go to its constructor)."""
    if selection.representation == "direct":
        from autopilot.laws.direct.law import DirectAutopilot

        return DirectAutopilot(derivs, **kwargs)
    from autopilot.laws.paper.two_loop import PaperAutopilot

    return PaperAutopilot(derivs, **kwargs)
