"""Decoupling analysis of a control-affine system (Asseo 1973, Eqs. 3-11 and Theorem 1).

For ``xdot = f(x) + B(x) u, y = C x`` this module derives

* the successive-gradient matrices ``A_0 = I, A_{k+1}(x) = grad_x(A_k(x) f(x))`` (Eq. 3);
* the chain of output derivatives ``y_i^(j) = C_i A_{j-1}(x) f(x)`` for ``j = 1..d_i`` (Eq. 5);
* the relative degrees ``d_i``, the smallest j with ``C_i A_j(x) B(x)`` not identically zero;
* ``D(x)`` with rows ``D_i = C_i A_{d_i} B`` and ``f*(x)`` with ``f*_i = C_i A_{d_i} f`` (Eq. 4), so that
  ``y_i^(1+d_i) = f*_i(x) + D_i(x) u`` (Eq. 6);
* the decoupling test of Theorem 1 (D nonsingular), the set where det D vanishes, and Q(x) of Eq. 11 without the
  unsolved Qbar part.

The chain is computed row by row (``C_i A_k = grad(C_i A_{k-1} f)`` since C is constant); the full n x n matrices
A_k are available from :meth:`DecouplingAnalysis.A` for inspection and tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import sympy as sp

from autopilot.errors import NotDecouplableError
from autopilot.theory.system import NonlinearSystem

__all__ = ["DecouplingAnalysis", "SingularSet", "is_zero", "relative_degrees"]


_PROBES = (0.3141, -0.2718, 0.5772, 0.1414, -0.6931, 0.4142, 0.2236, -0.1732)


def is_zero(expr: sp.Expr) -> bool:
    """True when ``expr`` is identically zero.

    A cheap numeric probe first (the expression evaluated at three fixed, irrational-looking points: a clearly
    nonzero value proves it is not identically zero); only an expression that vanishes at every probe is handed to
    ``sympy.simplify`` to decide.
    """
    if expr == 0:
        return True
    symbols = sorted(expr.free_symbols, key=lambda s: s.name)
    if symbols:
        for shift in range(3):
            point = {s: sp.Float(_PROBES[(k + shift) % len(_PROBES)] + 0.01 * shift)
                     for k, s in enumerate(symbols)}
            try:
                value = complex(expr.xreplace(point).evalf())
            except (TypeError, ValueError, ZeroDivisionError):
                continue
            if abs(value) > 1e-9:
                return False
    return sp.simplify(expr) == 0


def _gradient_row(expr: sp.Expr, states: tuple[sp.Symbol, ...]) -> sp.Matrix:
    return sp.Matrix([[sp.diff(expr, s) for s in states]])


@dataclass(frozen=True)
class SingularSet:
    """Where det D(x) = 0 (Theorem 1 fails): the product of ``factors`` vanishes."""

    det: sp.Expr
    factors: tuple[sp.Expr, ...]
    constant: sp.Expr

    @property
    def empty(self) -> bool:
        """True when det D depends on no state (it is then nonzero for nonzero parameters)."""
        return not self.factors

    def describe(self) -> str:
        if self.empty:
            return f"det D = {sp.sstr(self.det)} does not depend on the state: D(x) is nonsingular everywhere " \
                   "(for nonzero parameters)"
        parts = " or ".join(f"{sp.sstr(fac)} = 0" for fac in self.factors)
        return f"D(x) is singular where {parts} (det D = {sp.sstr(self.det)})"

    def __str__(self) -> str:
        return self.describe()


def relative_degrees(system: NonlinearSystem) -> tuple[int | None, ...]:
    """Relative degrees d_i of each output (None for an output no input reaches within n derivatives)."""
    return DecouplingAnalysis(system, require_decouplable=False).relative_degrees


class DecouplingAnalysis:
    """Theorem 1 applied to one :class:`NonlinearSystem`.

    Attributes
    ----------
    relative_degrees : tuple of int
        d_i of each output (Eq. 4 definition).
    chains : tuple of tuple of sympy expressions
        ``chains[i][j] = y_i^(j)`` on u = 0: ``C_i x, C_i f, C_i A_1 f, ..., C_i A_{d_i} f`` (Eq. 5; the last entry
        is f*_i).
    D, f_star : sympy Matrix
        Eq. 4.
    det_D : sympy expression
        Simplified determinant of D.
    singular_set : SingularSet
        Where det D vanishes (in words: ``str(an.singular_set)``).

    Raises
    ------
    NotDecouplableError
        When an output is never reached by the input, or D(x) is singular for every x; the message names the
        outputs with dependent rows and points to dynamic extension, the paper's remedy.
    """

    def __init__(self, system: NonlinearSystem, require_decouplable: bool = True):
        self.system = system
        st = system.states
        f, B = system.f, system.B
        chains: list[tuple[sp.Expr, ...]] = []
        D_rows: list[sp.Matrix] = []
        degrees: list[int | None] = []
        for i in range(system.C.shape[0]):
            h = (system.C.row(i) * sp.Matrix(st))[0]
            chain = [h]
            d: int | None = None
            for j in range(system.n):
                grad = _gradient_row(chain[-1], st)
                row = grad * B
                chain.append(sp.expand((grad * f)[0]))
                if any(not is_zero(e) for e in row):
                    d = j
                    D_rows.append(row)
                    break
            degrees.append(d)
            chains.append(tuple(chain))
        self.relative_degrees: tuple[int | None, ...] = tuple(degrees)
        self.chains = tuple(chains)
        unreached = [system.output_names[i] for i, d in enumerate(degrees) if d is None]
        self.unreached_outputs = tuple(unreached)
        if unreached:
            self.D = self.f_star = self.det_D = None
            if require_decouplable:
                raise NotDecouplableError(
                    f"{system.name}: no input reaches output(s) {', '.join(unreached)} within n = {system.n} "
                    "derivatives (C_i A_j B = 0 for j < n): the outputs cannot be decoupled with these inputs")
            return
        self.D = sp.Matrix.vstack(*D_rows)
        self.f_star = sp.Matrix([c[-1] for c in chains])
        self.det_D = sp.factor(sp.simplify(self.D.det())) if self.D.shape[0] == self.D.shape[1] else None
        if self.D.shape[0] != self.D.shape[1]:
            if require_decouplable:
                raise NotDecouplableError(f"{system.name}: {self.D.shape[0]} outputs and {system.m} inputs; "
                                          "Theorem 1 needs as many inputs as outputs")
            return
        if is_zero(self.det_D):
            self.singular_set = SingularSet(self.det_D, (), sp.Integer(0))
            if require_decouplable:
                raise NotDecouplableError(self._singular_message())
            return
        self.singular_set = self._singular_set(self.det_D)

    # ------------------------------------------------------------------ Theorem 1 helpers
    def _singular_set(self, det: sp.Expr) -> SingularSet:
        coeff, factors = sp.factor_list(det)
        state_set = set(self.system.states)
        const = sp.Integer(coeff)
        dep: list[sp.Expr] = []
        for fac, power in factors:
            if fac.free_symbols & state_set:
                dep.append(fac)
            else:
                const *= fac ** power
        return SingularSet(det, tuple(dep), const)

    def _singular_message(self) -> str:
        D = self.D
        names = self.system.output_names
        rank = D.rank(simplify=True)
        dependent = [names[i] for i in range(D.shape[0])
                     if sp.Matrix.vstack(*[D.row(k) for k in range(D.shape[0]) if k != i]).rank(simplify=True)
                     == rank] if D.shape[0] > 1 else list(names)
        zero_cols = [self.system.inputs[j].name for j in range(D.shape[1]) if all(is_zero(e) for e in D.col(j))]
        rows = "; ".join(f"D[{names[i]}] = {sp.sstr(list(D.row(i)))}" for i in range(D.shape[0]))
        msg = (f"{self.system.name}: D(x) is singular for every x (rank {rank} < {D.shape[0]}): rows of outputs "
               f"{', '.join(dependent)} are linearly dependent ({rows})")
        if zero_cols:
            msg += f"; input(s) {', '.join(zero_cols)} do not appear in D"
        return msg + (". Remedy (Asseo 1973, Conclusions): a dynamic extension, making an input a state and its "
                      "rate the new input, e.g. NonlinearSystem.dynamic_extension({w1: w3})")

    # ------------------------------------------------------------------ Eq. 3 and Eq. 11
    def A(self, k: int) -> sp.Matrix:
        """Successive-gradient matrix A_k(x) of Eq. 3 (A_0 = I)."""
        if k < 0:
            raise ValueError(f"A_k needs k >= 0, got {k}")
        return self._A_list(k)[k]

    def _A_list(self, k: int) -> list[sp.Matrix]:
        cache = self.__dict__.setdefault("_A_cache", [sp.eye(self.system.n)])
        x = sp.Matrix(self.system.states)
        while len(cache) <= k:
            cache.append((cache[-1] * self.system.f).jacobian(x).applyfunc(sp.simplify))
        return cache

    @cached_property
    def Q(self) -> sp.Matrix:
        """Q(x) of Eq. 11 without the Qbar part (the paper's Eq. 14 form): stacked ``[C_i x, ..., y_i^(d_i)]``."""
        return sp.Matrix([e for i, c in enumerate(self.chains) for e in c[: self.relative_degrees[i] + 1]])

    @property
    def Q_blocks(self) -> tuple[tuple[sp.Expr, ...], ...]:
        """Q_i of each output (length 1 + d_i)."""
        return tuple(c[: d + 1] for c, d in zip(self.chains, self.relative_degrees))

    @property
    def order(self) -> int:
        """sum(1 + d_i): the order of the decoupled input-output dynamics (n when no zero dynamics are left)."""
        return sum(1 + d for d in self.relative_degrees)

    @property
    def has_zero_dynamics(self) -> bool:
        """True when sum(1 + d_i) < n: internal dynamics remain after decoupling (Conclusions)."""
        return self.order < self.system.n

    # ------------------------------------------------------------------ laws and zero dynamics
    def control_law(self, K: Any = None, Lambda: Any = None, poles: Any = None) -> Any:
        """The decoupling law of Eq. 14, ``u = D^-1(x) [K Q(x) - f*(x) + Lambda v]``.

        Give either ``poles`` (one sequence of 1 + d_i desired closed-loop poles per output; Eq. 15 gains with unit
        DC gain) or ``K`` (rows k_i, each of length 1 + d_i, or a full block-diagonal m x p matrix) and ``Lambda``
        (diagonal). With neither, K = 0 and Lambda = I: Eq. 7, ``y_i^(1+d_i) = v_i`` (Eq. 8).
        See :class:`autopilot.theory.control_law.ControlLaw`.
        """
        from autopilot.theory.control_law import ControlLaw

        return ControlLaw(self, K=K, Lambda=Lambda, poles=poles)

    def zero_dynamics(self, x0: Any, u0: Any = None, params: Any = None) -> Any:
        """Internal dynamics left after decoupling, linearized at an equilibrium (Conclusions of the paper).

        See :func:`autopilot.theory.zero_dynamics.zero_dynamics`.
        """
        from autopilot.theory.zero_dynamics import zero_dynamics

        return zero_dynamics(self, x0, u0=u0, params=params)

    def summary(self) -> str:
        """A few lines for people: relative degrees, D, f*, det D and where it vanishes."""
        s = self.system
        lines = [f"{s.name}: states {[x.name for x in s.states]}, inputs {[u.name for u in s.inputs]}, "
                 f"outputs {list(s.output_names)}",
                 f"  relative degrees d = {self.relative_degrees} (sum(1 + d_i) = {self.order}, n = {s.n})",
                 f"  D(x) = {sp.sstr(self.D.applyfunc(sp.simplify).tolist())}",
                 f"  f*(x) = {sp.sstr([sp.simplify(e) for e in self.f_star])}",
                 f"  {self.singular_set.describe()}"]
        lines.append("  zero dynamics: " + (f"{s.n - self.order} internal state(s) left after decoupling"
                                            if self.has_zero_dynamics else "none (sum(1 + d_i) = n)"))
        return "\n".join(lines)
