"""The decoupling control law of Eq. 14 and its gains from closed-loop poles (Eq. 15), compiled to floats.

``u = D^-1(x) [K Q(x) - f*(x) + Lambda v]`` with K block-diagonal (rows k_i of length 1 + d_i) and Lambda diagonal
(Eq. 13) gives each output its own linear ODE (Eq. 15, errata form)

    y_i^(1+d_i) + k_{i,d_i} y_i^(d_i) + ... + k_{i,0} y_i = lambda_i v_i

where K's row is ``-[k_i0 ... k_id_i]``. :func:`gains_from_poles` picks the k's from desired poles and
``lambda_i = k_i0`` for unit DC gain (the paper's Eq. 28 choice: ``Lambda = diag(a1, a2)``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from autopilot.theory.decoupling import DecouplingAnalysis
from autopilot.theory.numeric import ChannelGains, as_fast, gains_from_poles

__all__ = ["ChannelGains", "ControlLaw", "as_fast", "gains_from_poles", "inversion", "resolve_params"]


def inversion(analysis: DecouplingAnalysis, top: Any, det: Any = None) -> sp.Matrix:
    """Eq. 14's inversion: the inputs ``u = D^-1(x) [top - f*(x)]`` that give ``y_i^(1+d_i) = top_i`` (Eq. 8).

    ``top`` is any column of expressions (Eq. 14 takes ``K Q(x) + Lambda v``; a host may put measured or
    reference-model terms there). Up to 3 outputs the paper's form is used, ``adj(D) [top - f*] / det D``, with
    ``det`` in place of det D when given (e.g. a symbol, so that a caller can keep |det D| away from zero).
    """
    rhs = sp.Matrix(top) - analysis.f_star
    D = analysis.D
    if D.shape[0] <= 3:
        return (D.adjugate() * rhs) / (analysis.det_D if det is None else det)
    if det is not None:
        raise ValueError("a det D replacement needs the adjugate form (at most 3 outputs)")
    return sp.Matrix(D.LUsolve(rhs))


def resolve_params(params: Sequence[sp.Symbol], values: Mapping[Any, float] | None,
                   where: str = "law") -> dict[sp.Symbol, float]:
    """Map user values (keyed by Symbol or name) onto the declared parameters, naming missing and unknown ones."""
    values = dict(values or {})
    by_name = {p.name: p for p in params}
    out: dict[sp.Symbol, float] = {}
    for key, val in values.items():
        name = key.name if isinstance(key, sp.Symbol) else str(key)
        if name not in by_name:
            raise ValueError(f"{where}: unknown parameter {name!r}; declared: {', '.join(sorted(by_name)) or 'none'}")
        try:
            out[by_name[name]] = float(val)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: parameter {name!r} = {val!r} is not a number") from None
    missing = [p.name for p in params if p not in out]
    if missing:
        raise ValueError(f"{where}: parameter {missing[0]!r} has no value")
    return out


class ControlLaw:
    """Eq. 14 for one :class:`DecouplingAnalysis`: symbolic form plus compiled float callables.

    Attributes
    ----------
    commands : tuple of Symbol
        v_1..v_m, named ``<output>_cmd``.
    expr : sympy Matrix (m x 1)
        u as a function of the states, the commands and the parameters.
    gains : tuple of ChannelGains or None
        When built from poles.
    K, Lambda : sympy Matrix
    """

    def __init__(self, analysis: DecouplingAnalysis, K: Any = None, Lambda: Any = None, poles: Any = None):
        self.analysis = analysis
        sysm = analysis.system
        degrees = analysis.relative_degrees
        m = len(degrees)
        sizes = [1 + d for d in degrees]
        p = sum(sizes)
        self.gains: tuple[ChannelGains, ...] | None = None
        if poles is not None:
            if K is not None or Lambda is not None:
                raise ValueError("give either poles or K and Lambda, not both")
            if len(poles) != m:
                raise ValueError(f"poles: {len(poles)} channels given, the system has {m} outputs")
            gains = []
            for i, (pi, size) in enumerate(zip(poles, sizes)):
                if len(pi) != size:
                    raise ValueError(f"poles for output {sysm.output_names[i]!r}: {len(pi)} given, "
                                     f"1 + d_i = {size} needed")
                gains.append(gains_from_poles(pi))
            self.gains = tuple(gains)
            K = [g.k_row for g in gains]
            Lambda = [g.lam for g in gains]
        self.K = self._k_matrix(K, sizes, p)
        self.Lambda = self._lambda_matrix(Lambda, m)
        self.commands = tuple(sp.Symbol(f"{name}_cmd") for name in sysm.output_names)
        v = sp.Matrix(self.commands)
        # the paper's form (Eq. 29): D^-1 = adj(D) / det D, with det D already factored (its zero set is the
        # singularity the zero-g guard keeps away from)
        self.expr = inversion(analysis, self.K * analysis.Q + self.Lambda * v)

    @staticmethod
    def _k_matrix(K: Any, sizes: list[int], p: int) -> sp.Matrix:
        m = len(sizes)
        if K is None:
            return sp.zeros(m, p)
        if isinstance(K, sp.MatrixBase) or (isinstance(K, np.ndarray) and K.ndim == 2 and K.shape == (m, p)):
            Km = sp.Matrix(K)
            if Km.shape != (m, p):
                raise ValueError(f"K has shape {Km.shape}, expected ({m}, {p})")
            return Km
        rows = list(K)
        if len(rows) != m:
            raise ValueError(f"K: {len(rows)} rows given, expected {m} (one k_i per output)")
        Km = sp.zeros(m, p)
        col = 0
        for i, (row, size) in enumerate(zip(rows, sizes)):
            row = list(row)
            if len(row) != size:
                raise ValueError(f"K row {i}: length {len(row)}, expected 1 + d_i = {size}")
            for j, val in enumerate(row):
                Km[i, col + j] = sp.sympify(val)
            col += size
        return Km

    @staticmethod
    def _lambda_matrix(Lambda: Any, m: int) -> sp.Matrix:
        if Lambda is None:
            return sp.eye(m)
        if isinstance(Lambda, sp.MatrixBase):
            if Lambda.shape != (m, m):
                raise ValueError(f"Lambda has shape {Lambda.shape}, expected ({m}, {m})")
            return Lambda
        vals = list(Lambda)
        if len(vals) != m:
            raise ValueError(f"Lambda: {len(vals)} entries given, expected {m}")
        return sp.diag(*[sp.sympify(v) for v in vals])

    # ------------------------------------------------------------------ compilation
    @property
    def states(self) -> tuple[sp.Symbol, ...]:
        return self.analysis.system.states

    def bind(self, params: Mapping[Any, float] | None = None) -> Callable[[Sequence[float], Sequence[float]], tuple]:
        """Compile the law with parameter values baked in: ``fast(x, v) -> tuple of u`` on plain floats.

        Uses ``sympy.lambdify`` with common-subexpression elimination on the ``math`` module, so one call costs a
        few microseconds (benchmarks/bench_theory.py).
        """
        values = resolve_params(self.analysis.system.params, params, where=self.analysis.system.name)
        exprs = [e.xreplace(values) for e in self.expr]
        return as_fast(sp.lambdify(list(self.states) + list(self.commands), exprs, modules="math", cse=True))

    def __call__(self, x: Sequence[float], v: Sequence[float], params: Mapping[Any, float] | None = None) -> np.ndarray:
        """Evaluate once (compiles each call: for loops use :meth:`bind`)."""
        return np.array(self.bind(params)(x, v), dtype=float)
