"""Map a JSBSim linearization ``x_dot = A x + B u`` to the paper's derivatives (Eqs. A1) and name its modes.

Pure numpy: no JSBSim here. The state and input names are JSBSim's (``FGLinearization.x_names``/``u_names``):
states ``Vt Alpha Theta Q [Rpm0] Beta Phi P Psi R Latitude Longitude Alt`` in ft/s, rad, rad/s, ft; inputs
``ThtlCmd DaCmd DeCmd DrCmd`` in units of the normalized ``fcs/*-cmd-norm`` commands.

The rows come from the full nonlinear model, already solved for the alpha_dot, beta_dot and inertia cross-coupling
terms: this is the *folded* form of Eqs. A1 (M_alphadot = Y_betadot = L_betadot = N_betadot = L_rdot = N_pdot = 0,
their effect inside M_q, M_alpha, M_de, L_*, N_*). Term by term, with ``g`` the surface gain (rad per unit
command, measured at trim) of the input's surface:

======================  =====================================  ==============================================
paper (A1)              JSBSim entry                            mapping
======================  =====================================  ==============================================
A1b ``-Z_alpha alpha``  ``A[Alpha, Alpha]``                     ``Z_alpha = -A``
A1b ``+Z_de de``        ``B[Alpha, DeCmd]``                     ``Z_de = B / g_e``
A1b ``q``               ``A[Alpha, Q]`` (paper: 1)              recorded as ``alpha_q_coefficient``
A1d ``-M_q q``          ``A[Q, Q]``                             ``M_q = -A``
A1d ``-M_alpha alpha``  ``A[Q, Alpha]``                         ``M_alpha = -A``
A1d ``+M_de de``        ``B[Q, DeCmd]``                         ``M_de = B / g_e``
A1a ``-Y_beta beta``    ``A[Beta, Beta]``                       ``Y_beta = -A``
A1a ``alpha0 p - Y_p p``  ``A[Beta, P]``                        ``Y_p = alpha0 - A``
A1a ``-r - Y_r r``      ``A[Beta, R]``                          ``Y_r = -1 - A``
A1a ``+Y_dr dr``        ``B[Beta, DrCmd]``                      ``Y_dr = B / g_r``
A1c ``L_*``             ``A[P, Beta|P|R]``, ``B[P, Da|Dr]``     ``L_beta, L_p, L_r = A``; ``L_da, L_dr = B/g``
A1e ``N_*``             ``A[R, Beta|P|R]``, ``B[R, Da|Dr]``     ``N_beta, N_p, N_r = A``; ``N_da, N_dr = B/g``
======================  =====================================  ==============================================

``alpha0`` is the trim angle of attack (body axes, as JSBSim's p and r), ``V0`` the trim true airspeed.
:func:`separate_alphadot` then takes a known M_alphadot (from the model's Cm_alphadot term) out of the folded
M_q, M_alpha, M_de; :func:`autopilot.identification.identify` does so by default.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot.conventions import G_FTPS2
from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives

LONGITUDINAL_STATES: tuple[str, ...] = ("Vt", "Alpha", "Theta", "Q")
LATERAL_STATES: tuple[str, ...] = ("Beta", "Phi", "P", "R")
INPUTS: tuple[str, ...] = ("ThtlCmd", "DaCmd", "DeCmd", "DrCmd")
AXIS_OF_INPUT: dict[str, str] = {"DaCmd": "aileron", "DeCmd": "elevator", "DrCmd": "rudder"}
MODE_NAMES: tuple[str, ...] = ("short_period", "phugoid", "roll", "spiral", "dutch_roll")

CONTROL_FIELDS: dict[str, tuple[str, str]] = {
    "Z_de": ("Alpha", "DeCmd"), "M_de": ("Q", "DeCmd"), "Y_dr": ("Beta", "DrCmd"),
    "L_da": ("P", "DaCmd"), "L_dr": ("P", "DrCmd"), "N_da": ("R", "DaCmd"), "N_dr": ("R", "DrCmd"),
}
"""Control derivative -> (JSBSim state row, input column)."""


@dataclass(frozen=True)
class Mapped:
    """Result of :func:`derivatives_from_linearization`.

    Attributes
    ----------
    derivatives : Derivatives
        Paper form (folded), control derivatives per rad of surface (per unit command where the model has no
        rad deflection, see ``control_unit``).
    per_cmd_norm : dict
        The same control derivatives per unit of ``fcs/*-cmd-norm`` (keys ``Z_de_per_norm`` etc.).
    alpha_q_coefficient : float
        ``A[Alpha, Q]``: the q coefficient of the alpha row (the paper's A1b assumes 1).
    beta_phi_coefficient : float
        ``A[Beta, Phi]``, to compare with g/V0 (A1a) as a check.
    """

    derivatives: Derivatives
    per_cmd_norm: dict[str, float]
    alpha_q_coefficient: float
    beta_phi_coefficient: float


def _index(names: Sequence[str], name: str, what: str) -> int:
    try:
        return list(names).index(name)
    except ValueError:
        raise UserInputError(f"linearization has no {what} {name!r}; it has {', '.join(names)}") from None


def derivatives_from_linearization(A: np.ndarray, B: np.ndarray, x_names: Sequence[str], u_names: Sequence[str],
                                   surface_gains: Mapping[str, float], alpha0_rad: float, V0_fps: float,
                                   g_ftps2: float = G_FTPS2, meta: dict[str, Any] | None = None) -> Mapped:
    """Paper derivatives (Eqs. A1, folded form) from a JSBSim linearization; see the module table.

    Parameters
    ----------
    A, B : ndarray
        System and input matrices, rows/columns named by ``x_names`` and ``u_names`` (JSBSim's).
    surface_gains : mapping
        Surface deflection per unit command at trim, rad (keys ``elevator``, ``aileron``, ``rudder``).
    alpha0_rad, V0_fps : float
        Trim angle of attack (rad) and true airspeed (ft/s).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    xi = {n: _index(x_names, n, "state") for n in LONGITUDINAL_STATES + LATERAL_STATES}
    ui = {n: _index(u_names, n, "input") for n in INPUTS}
    for axis in ("elevator", "aileron", "rudder"):
        g = surface_gains.get(axis, 0.0)
        if not (math.isfinite(g) and abs(g) > 1e-9):
            raise UserInputError(f"surface gain of the {axis} is {g!r} rad per unit command; it must be non-zero")

    def a(r: str, c: str) -> float:
        return float(A[xi[r], xi[c]])

    per_norm = {f"{k}_per_norm": float(B[xi[r], ui[c]]) for k, (r, c) in CONTROL_FIELDS.items()}
    ctrl = {k: per_norm[f"{k}_per_norm"] / surface_gains[AXIS_OF_INPUT[c]] for k, (r, c) in CONTROL_FIELDS.items()}
    d = Derivatives(
        Z_alpha=-a("Alpha", "Alpha"), M_q=-a("Q", "Q"), M_alpha=-a("Q", "Alpha"),
        Y_beta=-a("Beta", "Beta"), Y_p=alpha0_rad - a("Beta", "P"), Y_r=-1.0 - a("Beta", "R"),
        L_beta=a("P", "Beta"), L_p=a("P", "P"), L_r=a("P", "R"),
        N_beta=a("R", "Beta"), N_p=a("R", "P"), N_r=a("R", "R"),
        alpha0_rad=float(alpha0_rad), V0_fps=float(V0_fps), g_ftps2=g_ftps2, meta=dict(meta or {}), **ctrl)
    return Mapped(derivatives=d, per_cmd_norm=per_norm, alpha_q_coefficient=a("Alpha", "Q"),
                  beta_phi_coefficient=a("Beta", "Phi"))


def separate_alphadot(d: Derivatives, M_alphadot: float, alpha_q_coefficient: float = 1.0) -> Derivatives:
    """Move a known M_alphadot out of the folded M_q, M_alpha, M_de (Eqs. A1b, A1d).

    The folded row ``q_dot = -M_q' q - M_alpha' alpha + M_de' de`` is A1d with A1b substituted for alpha_dot
    (``alpha_dot = c q - Z_alpha alpha + Z_de de``, c = ``alpha_q_coefficient``), so
    ``M_q = M_q' - c M_alphadot``, ``M_alpha = M_alpha' + Z_alpha M_alphadot``,
    ``M_de = M_de' + Z_de M_alphadot``. Both forms give the same linear dynamics; of the A7 constants only
    Mbar_phi differs (by ``(g/V0) M_alphadot``) and, when c != 1, Mbar_q (by ``(1 - c) M_alphadot``).
    """
    import dataclasses  # noqa: PLC0415

    if d.M_alphadot != 0.0:
        raise UserInputError("derivatives already carry a separated M_alphadot")
    return dataclasses.replace(d, M_alphadot=float(M_alphadot), M_q=d.M_q - alpha_q_coefficient * M_alphadot,
                               M_alpha=d.M_alpha + d.Z_alpha * M_alphadot, M_de=d.M_de + d.Z_de * M_alphadot,
                               meta=dict(d.meta))


def subsystem(A: np.ndarray, x_names: Sequence[str], states: Sequence[str]) -> np.ndarray:
    """The square block of ``A`` over the named states."""
    idx = [_index(x_names, s, "state") for s in states]
    return np.asarray(A, dtype=float)[np.ix_(idx, idx)]


def name_modes(A: np.ndarray, x_names: Sequence[str]) -> dict[str, list[complex]]:
    """Name the rigid-body modes among the eigenvalues of the full ``A``.

    The names come from the decoupled blocks: longitudinal ``Vt Alpha Theta Q`` (the faster pair is the short
    period, the slower the phugoid; a pair may be two real roots, as on the statically unstable f16) and lateral
    ``Beta Phi P R`` (the complex pair is the Dutch roll, the most negative real root the roll subsidence, the
    other the spiral; if all four are real, the fastest is the roll, the slowest the spiral). Each block
    eigenvalue is then replaced by the nearest unused eigenvalue of the full ``A`` (which also holds engine,
    altitude and neutral heading/position roots), so the returned values are eigenvalues of ``A`` itself.
    Returns 1/s, pairs as two entries (positive imaginary part first).
    """
    A = np.asarray(A, dtype=float)
    lon = sorted(np.linalg.eigvals(subsystem(A, x_names, LONGITUDINAL_STATES)), key=lambda z: -abs(z))
    lat = np.linalg.eigvals(subsystem(A, x_names, LATERAL_STATES))
    modes: dict[str, list[complex]] = {"short_period": list(lon[:2]), "phugoid": list(lon[2:])}
    cplx = [z for z in lat if abs(z.imag) > 1e-9]
    real = sorted((z for z in lat if abs(z.imag) <= 1e-9), key=lambda z: z.real)
    if len(cplx) == 2:
        modes["dutch_roll"], modes["roll"], modes["spiral"] = cplx, [real[0]], [real[1]]
    else:
        by_mag = sorted(lat, key=lambda z: -abs(z))
        modes["roll"], modes["spiral"], modes["dutch_roll"] = [by_mag[0]], [by_mag[-1]], list(by_mag[1:3])
    full = list(np.linalg.eigvals(A))
    out: dict[str, list[complex]] = {}
    # fastest block roots first, so a slow root does not take a fast mode's match
    order = sorted(((k, z) for k in MODE_NAMES for z in modes[k]), key=lambda kz: -abs(kz[1]))
    matched: dict[str, list[complex]] = {k: [] for k in MODE_NAMES}
    for k, z in order:
        j = int(np.argmin([abs(w - z) for w in full]))
        matched[k].append(complex(full.pop(j)))
    for k in MODE_NAMES:
        out[k] = _pair(matched[k])
    return out


def _pair(zs: Sequence[complex]) -> list[complex]:
    return sorted((complex(z) for z in zs), key=lambda z: (-z.imag, z.real))


def mode_summary(eigs: Sequence[complex]) -> dict[str, float]:
    """Natural frequency (rad/s), damping ratio and time constant (s; real roots) of one mode."""
    z = complex(eigs[0])
    if len(eigs) == 2 and abs(z.imag) > 1e-9:
        wn = abs(z)
        return {"wn_rad_s": wn, "zeta": -z.real / wn, "period_s": 2 * math.pi / abs(z.imag)}
    out: dict[str, float] = {}
    for k, e in enumerate(eigs):
        out[f"tau{k}_s" if len(eigs) > 1 else "tau_s"] = (-1.0 / e.real) if e.real != 0 else math.inf
    return out


def paper_linear_model(d: Derivatives, alpha_q_coefficient: float = 1.0) -> tuple[np.ndarray, np.ndarray,
                                                                                   tuple[str, ...], tuple[str, ...]]:
    """The linear model of Eqs. A1 (level trim, small angles) built from a derivative record.

    States ``(alpha_rad, q_rad_s, beta_rad, p_rad_s, r_rad_s, phi_rad)``, inputs
    ``(de_rad, da_rad, dr_rad)`` (surface deflections from trim, rad; per unit command where the record says so).
    A1a-A1e with the separated terms kept (M_alphadot, Y_betadot, L_betadot, L_rdot, N_betadot, N_pdot solved out
    by substitution), so a record in either form gives the same dynamics. The alpha row's q coefficient is
    ``alpha_q_coefficient`` (the paper: 1; JSBSim's rows: ``Mapped.alpha_q_coefficient``).
    """
    gV = d.g_over_V
    x = ("alpha_rad", "q_rad_s", "beta_rad", "p_rad_s", "r_rad_s", "phi_rad")
    u = ("de_rad", "da_rad", "dr_rad")
    A = np.zeros((6, 6))
    B = np.zeros((6, 3))
    # A1b: alpha_dot = cq q - Z_alpha alpha + Z_de de
    A[0, 0], A[0, 1], B[0, 0] = -d.Z_alpha, alpha_q_coefficient, d.Z_de
    # A1d: q_dot = -M_q q - M_alpha alpha - M_alphadot alpha_dot + M_de de
    A[1] = -d.M_alphadot * A[0]
    B[1] = -d.M_alphadot * B[0]
    A[1, 1] += -d.M_q
    A[1, 0] += -d.M_alpha
    B[1, 0] += d.M_de
    # A1a: (1 + Y_betadot) beta_dot = -r + alpha0 p + (g/V0) phi + Y_dr dr - Y_p p - Y_r r - Y_beta beta
    k = 1.0 + d.Y_betadot
    A[2, 2], A[2, 3], A[2, 4], A[2, 5] = -d.Y_beta / k, (d.alpha0_rad - d.Y_p) / k, (-1.0 - d.Y_r) / k, gV / k
    B[2, 2] = d.Y_dr / k
    # A1c/A1e: [1, -L_rdot; -N_pdot, 1] [p_dot, r_dot] = rhs (beta_dot terms substituted from A1a)
    rhs = np.zeros((2, 6))
    rhs_u = np.zeros((2, 3))
    rhs[0, 2], rhs[0, 3], rhs[0, 4] = d.L_beta, d.L_p, d.L_r
    rhs_u[0, 1], rhs_u[0, 2] = d.L_da, d.L_dr
    rhs[1, 2], rhs[1, 3], rhs[1, 4] = d.N_beta, d.N_p, d.N_r
    rhs_u[1, 1], rhs_u[1, 2] = d.N_da, d.N_dr
    rhs[0] += d.L_betadot * A[2]
    rhs_u[0] += d.L_betadot * B[2]
    rhs[1] += d.N_betadot * A[2]
    rhs_u[1] += d.N_betadot * B[2]
    M = np.array([[1.0, -d.L_rdot], [-d.N_pdot, 1.0]])
    A[3:5] = np.linalg.solve(M, rhs)
    B[3:5] = np.linalg.solve(M, rhs_u)
    A[5, 3] = 1.0  # phi_dot = p (+ r tan(theta), small at level trim)
    return A, B, x, u
