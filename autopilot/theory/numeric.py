"""The engine's numeric pieces, without sympy: Eq. 15 gains from poles, the float wrapper of a compiled law, the
zero-dynamics result. A flight whose generated laws and zero dynamics are all in the disk cache
(:mod:`autopilot.theory.codecache`) needs nothing else from the engine, so it does not import sympy (about 0.4 s);
:mod:`autopilot.theory.control_law` and :mod:`autopilot.theory.zero_dynamics` re-export these names.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ChannelGains", "ZeroDynamics", "as_fast", "gains_from_poles"]


@dataclass(frozen=True)
class ChannelGains:
    """Gains of one output channel (Eq. 15): ``y^(n) + c[n-1] y^(n-1) + ... + c[0] y = lam v``.

    ``coefficients[j]`` multiplies y^(j); the row of K is ``-coefficients``.
    """

    coefficients: tuple[float, ...]
    lam: float
    poles: tuple[complex, ...] = ()

    @property
    def k_row(self) -> tuple[float, ...]:
        """The row k_i of K in Eq. 14."""
        return tuple(-c for c in self.coefficients)


def gains_from_poles(poles: Sequence[complex]) -> ChannelGains:
    """Eq. 15 gains placing the closed-loop poles of one channel, with unit DC gain (lambda = k_0).

    Parameters
    ----------
    poles : sequence of complex, 1/s
        1 + d_i poles, each with negative real part for a stable channel; complex ones in conjugate pairs.

    Examples
    --------
    The paper's third-order channel ``gamma''' + c1 gamma'' + b1 gamma' + a1 (gamma - gamma_c) = 0`` (Eq. 31):

    >>> g = gains_from_poles([-2.0, -2.0, -2.0])
    >>> g.coefficients, g.lam      # (a1, b1, c1), a1
    ((8.0, 12.0, 6.0), 8.0)
    """
    poles = tuple(complex(p) for p in poles)
    if not poles:
        raise ValueError("gains_from_poles needs at least one pole")
    for p in poles:
        if abs(p.imag) > 0 and not any(abs(q - p.conjugate()) < 1e-9 * max(1.0, abs(p)) for q in poles):
            raise ValueError(f"pole {p} has no complex conjugate in {poles}")
    coeffs = np.real_if_close(np.poly(poles), tol=1e6)
    if np.iscomplexobj(coeffs):
        raise ValueError(f"poles {poles} do not give a real polynomial")
    c = tuple(float(v) for v in coeffs[::-1][:-1])  # c[0] .. c[n-1], leading 1 dropped
    if c[0] == 0.0:
        raise ValueError(f"a pole at the origin in {poles} leaves no DC gain to set (lambda = 0)")
    return ChannelGains(coefficients=c, lam=c[0], poles=poles)


def as_fast(raw: Callable) -> Callable[[Sequence[float], Sequence[float]], tuple]:
    """``fast(x, v) -> tuple of u`` around a compiled ``raw(*x, *v)`` (kept as ``fast.raw``)."""

    def fast(x: Sequence[float], v: Sequence[float]) -> tuple:
        return tuple(raw(*x, *v))

    fast.raw = raw  # type: ignore[attr-defined]
    return fast


@dataclass(frozen=True)
class ZeroDynamics:
    """Linearized zero dynamics at one operating point.

    Attributes
    ----------
    eigenvalues : ndarray of complex, 1/s
    matrix : ndarray
        The zero-dynamics matrix ``N^T A_F N`` in the basis ``basis`` (columns in state coordinates).
    verdict : {"stable", "unstable", "marginal", "none"}
        "none" when sum(1 + d_i) = n (no internal dynamics left).
    """

    eigenvalues: np.ndarray
    matrix: np.ndarray
    basis: np.ndarray
    verdict: str
    state_names: tuple[str, ...]

    def describe(self) -> str:
        if self.verdict == "none":
            return "no zero dynamics: sum(1 + d_i) = n"
        eig = ", ".join(f"{complex(e).real:+.4g}{complex(e).imag:+.4g}j" for e in self.eigenvalues)
        return f"zero dynamics {self.verdict}: eigenvalues {eig} 1/s"
