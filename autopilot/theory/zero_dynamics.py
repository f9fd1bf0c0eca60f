"""Zero dynamics: the internal motion a decoupling law leaves unobserved (the paper's closing warning).

When ``sum(1 + d_i) < n`` the law of Eq. 14 fixes the outputs and their derivatives but leaves ``n - sum(1 + d_i)``
states free. Their linearized dynamics at an equilibrium decide whether the decoupled aircraft is internally
stable (on tail-aft aircraft the elevator -> q_w inversion of Eq. 21 is not).

Method. With the pure decoupling law ``u = D^-1(x) [w - f*(x)]`` and ``w = 0`` the closed loop
``F(x) = f(x) + B(x) u(x)`` satisfies ``d/dt y_i^(j) = y_i^(j+1)`` and ``d/dt y_i^(d_i) = 0`` exactly. At an
equilibrium x0 of F, the kernel of ``T = grad [Q(x)](x0)`` (the rows of the output chain) is therefore invariant
under ``A_F = grad F(x0)``, and the zero dynamics are the restriction ``N^T A_F N`` with N an orthonormal basis of
ker T. Their eigenvalues are the system's (transmission) zeros at x0; for the inner loop of Eq. 18 they are the
roots of ``s^2 - Mbar_q s - Mbar_de Z_alpha / Z_de``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from autopilot.theory.control_law import resolve_params
from autopilot.theory.decoupling import DecouplingAnalysis
from autopilot.theory.numeric import ZeroDynamics

__all__ = ["ZeroDynamics", "zero_dynamics"]

_TOL = 1e-9


def _point(names: tuple[sp.Symbol, ...], values: Any, what: str) -> dict[sp.Symbol, float]:
    if values is None:
        return {s: 0.0 for s in names}
    if isinstance(values, Mapping):
        by_name = {s.name: s for s in names}
        out = {}
        for k, v in values.items():
            name = k.name if isinstance(k, sp.Symbol) else str(k)
            if name not in by_name:
                raise ValueError(f"{what}: unknown name {name!r}; allowed: {', '.join(by_name)}")
            out[by_name[name]] = float(v)
        missing = [s.name for s in names if s not in out]
        if missing:
            raise ValueError(f"{what}: no value for {missing[0]!r}")
        return out
    vals = list(values)
    if len(vals) != len(names):
        raise ValueError(f"{what}: {len(vals)} values for {len(names)} names")
    return {s: float(v) for s, v in zip(names, vals)}


def zero_dynamics(analysis: DecouplingAnalysis, x0: Any, u0: Any = None,
                  params: Mapping[Any, float] | None = None, tol: float = 1e-7) -> ZeroDynamics:
    """Linearized zero dynamics of ``analysis`` at the equilibrium ``x0``.

    Parameters
    ----------
    x0 : mapping {state: value} or sequence in state order
        An equilibrium of the decoupled system (a trim point, outputs and their derivatives steady).
    u0 : mapping or sequence, optional
        The trim input; when given it is checked against the law's input at x0.
    params : mapping {parameter: value}
    tol : float
        Residual allowed in the equilibrium check, and the band around the imaginary axis called "marginal".

    Raises
    ------
    ValueError
        x0 is not an equilibrium of the decoupled closed loop, or u0 disagrees with the law.
    """
    sysm = analysis.system
    pvals = resolve_params(sysm.params, params, where=sysm.name)
    xs = _point(sysm.states, x0, "x0")
    names = tuple(s.name for s in sysm.states)
    n_free = sysm.n - analysis.order
    if n_free == 0:
        return ZeroDynamics(np.array([]), np.zeros((0, 0)), np.zeros((sysm.n, 0)), "none", names)
    subs = {**pvals, **xs}
    u_law = analysis.D.LUsolve(-analysis.f_star)
    u_at = np.array([float(e.xreplace(subs)) for e in u_law])
    if u0 is not None:
        u_given = np.array(list(_point(sysm.inputs, u0, "u0").values()))
        if not np.allclose(u_at, u_given, atol=tol * 10, rtol=1e-6):
            raise ValueError(f"u0 = {u_given.tolist()} disagrees with the decoupling law's input {u_at.tolist()} "
                             "at x0: is x0 a trim point?")
    F = sysm.f + sysm.B * u_law
    F0 = np.array([float(e.xreplace(subs)) for e in F])
    scale = max(1.0, float(np.max(np.abs(np.array(list(xs.values()), dtype=float)))))
    if float(np.max(np.abs(F0))) > tol * scale:
        worst = int(np.argmax(np.abs(F0)))
        raise ValueError(f"x0 is not an equilibrium of the decoupled system: d({names[worst]})/dt = "
                         f"{F0[worst]:.3g} there")
    x = sp.Matrix(sysm.states)
    A_F = np.array(F.jacobian(x).xreplace(subs).evalf(), dtype=float)
    T = np.array(analysis.Q.jacobian(x).xreplace(subs).evalf(), dtype=float)
    N = _null_space(T)
    if N.shape[1] != n_free:
        raise ValueError(f"the output chain has rank {sysm.n - N.shape[1]} at x0, expected {analysis.order}: "
                         "x0 is a singular point of the chain")
    Z = N.T @ A_F @ N
    eig = np.linalg.eigvals(Z)
    worst = float(np.max(eig.real))
    verdict = "unstable" if worst > tol else ("marginal" if worst > -tol else "stable")
    return ZeroDynamics(eig, Z, N, verdict, names)


def _null_space(a: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of ``a`` (columns), by SVD with scipy.linalg.null_space's rank rule
    (``s > max(shape) * eps * s_max``); numpy only, so a flight does not import scipy.linalg."""
    u, s, vh = np.linalg.svd(a, full_matrices=True)
    tol = max(a.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    return vh[rank:, :].T.conj()
