"""Control-affine nonlinear systems ``xdot = f(x) + B(x) u, y = C x`` (Asseo 1973, Eq. 1) as data.

A :class:`NonlinearSystem` holds sympy expressions with named states, inputs, outputs and parameters (symbols whose
values are supplied later, when a law is compiled). The decoupling theory of :mod:`autopilot.theory.decoupling` is
derived from it, never typed again by hand.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import sympy as sp

__all__ = ["NonlinearSystem"]


def _symbols(items: Iterable[Any], what: str) -> tuple[sp.Symbol, ...]:
    out = []
    for item in items:
        sym = sp.Symbol(item) if isinstance(item, str) else item
        if not isinstance(sym, sp.Symbol):
            raise ValueError(f"{what}: {item!r} is not a sympy Symbol or a name")
        out.append(sym)
    names = [s.name for s in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{what}: name {dup[0]!r} appears twice")
    return tuple(out)


def _matrix(value: Any, what: str) -> sp.Matrix:
    try:
        mat = sp.Matrix(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not a matrix: {exc}") from None
    return mat


class NonlinearSystem:
    """A control-affine system ``xdot = f(x) + B(x) u``, ``y = C x`` (Eq. 1).

    Parameters
    ----------
    states, inputs : sequence of sympy Symbol or str
        Named state (n) and input (m) variables. Put the unit in the name where it has one.
    f : n x 1 sympy matrix (or list)
        Drift vector field f(x). May contain states and parameters, not inputs.
    B : n x m sympy matrix
        Input matrix B(x). May contain states and parameters, not inputs.
    C : p x n constant matrix, or a sequence of state symbols
        Output matrix (each output a constant combination of states). A sequence of states selects them.
    output_names : sequence of str, optional
        Default: the selected state names, or ``y1, y2, ...``.
    params : sequence of Symbol, optional
        Parameters whose values come later (:meth:`autopilot.theory.control_law.ControlLaw.bind`). Any other free
        symbol in f or B is an error.
    name : str, optional
        A label for messages.

    Raises
    ------
    ValueError
        Mismatched dimensions, an input inside f or B (not affine), a C of the wrong width or not constant, or a
        free symbol that is neither a state nor a declared parameter; each message names the offending item.
    """

    def __init__(self, states: Sequence[Any], inputs: Sequence[Any], f: Any, B: Any, C: Any,
                 output_names: Sequence[str] | None = None, params: Sequence[Any] = (), name: str = "system"):
        self.name = name
        self.states = _symbols(states, f"{name}: states")
        self.inputs = _symbols(inputs, f"{name}: inputs")
        self.params = _symbols(params, f"{name}: params")
        n, m = len(self.states), len(self.inputs)
        if n == 0 or m == 0:
            raise ValueError(f"{name}: needs at least one state and one input (got {n} states, {m} inputs)")
        clash = (set(self.states) & set(self.inputs)) | ((set(self.states) | set(self.inputs)) & set(self.params))
        if clash:
            raise ValueError(f"{name}: symbol {sorted(s.name for s in clash)[0]!r} is declared twice "
                             "(state, input or parameter)")
        f = _matrix(f, f"{name}: f")
        if f.shape == (1, n) and n != 1:
            f = f.T
        if f.shape != (n, 1):
            raise ValueError(f"{name}: f has shape {f.shape}, expected ({n}, 1) for {n} states")
        B = _matrix(B, f"{name}: B")
        if B.shape != (n, m):
            raise ValueError(f"{name}: B has shape {B.shape}, expected ({n}, {m}) for {n} states and {m} inputs")
        C, default_names = self._output_matrix(C, n)
        self.f, self.B, self.C = f, B, C
        self.output_names = tuple(output_names) if output_names is not None else default_names
        if len(self.output_names) != C.shape[0]:
            raise ValueError(f"{name}: {len(self.output_names)} output names for {C.shape[0]} outputs")
        for label, mat in (("f", f), ("B", B)):
            for idx, expr in enumerate(mat):
                used = expr.free_symbols & set(self.inputs)
                if used:
                    row = idx // mat.shape[1]
                    raise ValueError(f"{name}: not affine in u: {label} row {row} ({self.states[row].name}_dot) "
                                     f"contains input {sorted(s.name for s in used)[0]!r}")
                unknown = expr.free_symbols - set(self.states) - set(self.params)
                if unknown:
                    raise ValueError(f"{name}: symbol {sorted(s.name for s in unknown)[0]!r} in {label} is neither "
                                     "a state nor a declared parameter")

    def _output_matrix(self, C: Any, n: int) -> tuple[sp.Matrix, tuple[str, ...]]:
        if isinstance(C, (list, tuple)) and C and all(isinstance(c, (sp.Symbol, str)) for c in C):
            rows, names = [], []
            for c in C:
                sym = sp.Symbol(c) if isinstance(c, str) else c
                if sym not in self.states:
                    raise ValueError(f"{self.name}: output {sym.name!r} is not a state")
                rows.append([1 if s == sym else 0 for s in self.states])
                names.append(sym.name)
            return sp.Matrix(rows), tuple(names)
        C = _matrix(C, f"{self.name}: C")
        if C.shape[1] != n:
            raise ValueError(f"{self.name}: C has {C.shape[1]} columns, expected {n} (one per state)")
        if any(entry.free_symbols for entry in C):
            raise ValueError(f"{self.name}: C must be constant (Eq. 1); it contains "
                             f"{sorted(s.name for e in C for s in e.free_symbols)[0]!r}")
        return C, tuple(f"y{i + 1}" for i in range(C.shape[0]))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_equations(cls, states: Sequence[Any], inputs: Sequence[Any], xdot: Any, outputs: Any,
                       output_names: Sequence[str] | None = None, params: Sequence[Any] = (),
                       name: str = "system") -> NonlinearSystem:
        """Split ``xdot = F(x, u)`` into f(x) and B(x) with a Jacobian, checking that F is affine in u.

        Raises ``ValueError`` naming the row and input where F is not affine.
        """
        st = _symbols(states, f"{name}: states")
        inp = _symbols(inputs, f"{name}: inputs")
        F = _matrix(xdot, f"{name}: xdot")
        if F.shape[0] != len(st):
            raise ValueError(f"{name}: xdot has {F.shape[0]} rows, expected {len(st)}")
        Bm = F.jacobian(sp.Matrix(inp))
        for (row, col), entry in ((divmod(k, len(inp)), e) for k, e in enumerate(Bm)):
            dep = entry.free_symbols & set(inp)
            if dep:
                raise ValueError(f"{name}: not affine in u: d({st[row].name}_dot)/d({inp[col].name}) depends on "
                                 f"{sorted(s.name for s in dep)[0]!r}")
        f0 = F.xreplace({u: 0 for u in inp})
        return cls(st, inp, sp.simplify(f0), Bm, outputs, output_names=output_names, params=params, name=name)

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def m(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def xdot(self) -> sp.Matrix:
        """The right-hand side f(x) + B(x) u."""
        return self.f + self.B * sp.Matrix(self.inputs)

    def __repr__(self) -> str:
        return (f"NonlinearSystem({self.name!r}, states={[s.name for s in self.states]}, "
                f"inputs={[u.name for u in self.inputs]}, outputs={list(self.output_names)})")

    # ------------------------------------------------------------------ operations
    def dynamic_extension(self, extend: Mapping[Any, Any], position: str = "replace",
                          after: Mapping[Any, Any] | None = None, name: str | None = None) -> NonlinearSystem:
        """Make chosen inputs states, with their rates as new inputs (the paper's remedy for a singular D).

        The paper does it for ``delta_e -> de_dot`` (Eq. 18) and ``w1 -> w3 = w1_dot`` (Eq. 23 -> Eq. 24).

        Parameters
        ----------
        extend : mapping {old input: new input symbol (its rate)}
        position : {"replace", "append"}
            Where the new input goes in the input vector: in place of the old one, or at the end.
        after : mapping {old input: state}, optional
            Insert the new state after this state (default: at the end of the state vector).
        """
        if position not in ("replace", "append"):
            raise ValueError(f"position {position!r} unknown; allowed: replace, append")
        ext = {(_symbols([k], "extend")[0]): _symbols([v], "extend")[0] for k, v in extend.items()}
        for old in ext:
            if old not in self.inputs:
                raise ValueError(f"{self.name}: cannot extend {old.name!r}: not an input "
                                 f"(inputs: {', '.join(u.name for u in self.inputs)})")
        after = {(_symbols([k], "after")[0]): _symbols([v], "after")[0] for k, v in (after or {}).items()}
        states = list(self.states)
        f_rows = list(self.f)
        B_rows = [list(self.B.row(i)) for i in range(self.n)]
        u = list(self.inputs)
        # The old input becomes a state: its column of B joins the drift.
        for old in ext:
            j = self.inputs.index(old)
            f_rows = [fr + B_rows[i][j] * old for i, fr in enumerate(f_rows)]
        keep = [j for j, inp in enumerate(u) if inp not in ext]
        new_inputs: list[sp.Symbol] = []
        for j, inp in enumerate(u):
            if inp in ext:
                if position == "replace":
                    new_inputs.append(ext[inp])
            else:
                new_inputs.append(inp)
        if position == "append":
            new_inputs += [ext[old] for old in u if old in ext]
        B_new = [[row[j] for j in keep] for row in B_rows]
        B_cols = {inp: i for i, inp in enumerate(new_inputs)}
        full_rows: list[list[sp.Expr]] = []
        for row_old in B_new:
            row = [sp.Integer(0)] * len(new_inputs)
            for idx, j in enumerate(keep):
                row[B_cols[u[j]]] = row_old[idx]
            full_rows.append(row)
        C_cols = [list(self.C.col(i)) for i in range(self.n)]
        for old, rate in ext.items():
            pos = states.index(after[old]) + 1 if old in after else len(states)
            states.insert(pos, old)
            f_rows.insert(pos, sp.Integer(0))
            unit = [sp.Integer(0)] * len(new_inputs)
            unit[B_cols[rate]] = sp.Integer(1)
            full_rows.insert(pos, unit)
            C_cols.insert(pos, [0] * self.C.shape[0])
        C_new = sp.Matrix(C_cols).T if C_cols else self.C
        return NonlinearSystem(states, new_inputs, sp.Matrix(f_rows), sp.Matrix(full_rows), C_new,
                               output_names=self.output_names, params=self.params,
                               name=name or f"{self.name} (extended)")

    def decoupling(self) -> DecouplingAnalysis:  # noqa: F821 - defined in decoupling.py
        """Run the decoupling analysis of Theorem 1 (relative degrees, D(x), f*(x), det D)."""
        from autopilot.theory.decoupling import DecouplingAnalysis

        return DecouplingAnalysis(self)
