"""Stability-derivative identification from JSBSim trim linearizations (issue 3, ``autopilot identify``).

:func:`identify` trims an aircraft (JSBSim full trim), linearizes it (``jsbsim.FGLinearization`` or the faster
central differences of :mod:`autopilot.identification.fast`), measures the surface gains at trim and maps A and B
to the paper's derivatives (Eqs. A1, folded form, see :mod:`autopilot.identification.mapping`) and ideal-model
constants (Eqs. A6, A7). The bare-airframe variant of the aircraft is used by default (FCS feedback removed,
:mod:`autopilot.host.variants`), and the bypassed FCS elements are recorded.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from autopilot.conventions import DEG_PER_RAD, NORM_POSITION
from autopilot.errors import TrimError, UserInputError
from autopilot.host.jsbsim_adapter import FDM, JSBSIM_VERSION, Linearization, TrimPoint
from autopilot.identification.fast import linearize_central, pitch_moment_per_alphadot
from autopilot.identification.mapping import (AXIS_OF_INPUT, CONTROL_FIELDS, Mapped, derivatives_from_linearization,
                                               name_modes, separate_alphadot)
from autopilot.models.derivatives import Derivatives, IdealConstants

METHODS: tuple[str, ...] = ("fglinearization", "central")
ALPHADOT_FORMS: tuple[str, ...] = ("separated", "folded")

FOLDING_NOTE = ("Y_betadot, L_betadot, L_rdot, N_betadot, N_pdot are 0 with their effect inside the Y/L/N rows "
                "(JSBSim's rows are solved for beta_dot and the inertia cross-coupling; none of the four models has a "
                "beta_dot term). M_alphadot: 'separated' takes the model's Cm_alphadot term (its pitching-moment "
                "functions of aero/alphadot-rad_sec, divided by Iyy) out of the folded M_q, M_alpha, M_de; "
                "'folded' leaves M_alphadot = 0 with its effect inside them. Both give the same linear dynamics; of "
                "the A7 constants Mbar_qw and Mbar_de are the same in either form, Mbar_phi of the folded form lacks "
                "(g/V0) M_alphadot, Mbar_q differs by (1 - c) M_alphadot with c the alpha row's q coefficient.")


@dataclass(frozen=True)
class IdentifiedPoint:
    """Everything identified at one trim point.

    Attributes
    ----------
    aircraft, variant : str
        Project aircraft name and variant (``bare``: FCS feedback removed; ``original``: stock FCS).
    jsbsim_version : str
    method : str
        ``fglinearization`` or ``central``.
    trim : TrimPoint
    derivatives : Derivatives
        Paper form (Eqs. A1; M_alphadot separated or folded as ``meta["alphadot_form"]`` says, the other
        rate-of-change terms folded), control derivatives per rad of surface deflection (per unit of normalized
        surface position when ``control_unit == "norm-position"``): the unit the host converts the law's surface
        outputs from, through the same measured ``surface_gains`` (:mod:`autopilot.conventions`).
    per_cmd_norm : dict
        Control derivatives per unit of ``fcs/*-cmd-norm`` (``Z_de_per_norm`` ...), in the same form as
        ``derivatives`` (the raw B is in ``linearization``).
    surface_gains : dict
        Surface deflection per unit command at trim (``elevator``, ``aileron``, ``rudder``): rad, or normalized
        position (``fcs/*-pos-norm``) per unit command when ``control_unit == "norm-position"``.
    control_unit : str
        ``rad`` or ``norm-position`` (a model whose aero reads normalized positions only, e.g. T38).
    ideal : IdealConstants or None
        Eqs. A6/A7 constants with the rudder form in ``ideal.rudder_form``; None if undefined.
    ideal_note : str
        Why a form was chosen or why the constants are undefined.
    alpha_q_coefficient, beta_phi_coefficient : float
        ``A[Alpha, Q]`` (the paper assumes 1) and ``A[Beta, Phi]`` (the paper: g/V0).
    linearization : Linearization
        A, B with names and units (inputs per unit command).
    modes : dict
        Named eigenvalues (1/s): short_period, phugoid, roll, spiral, dutch_roll.
    eigenvalues : tuple of complex
        All eigenvalues of A.
    bypassed : dict
        FCS elements removed by the variant (``feedback``, ``replaced``) and kept.
    notes : tuple of str
        The aircraft configuration's notes.
    warnings : tuple of str
        Where this point's numbers should not be trusted as the paper's model (see :func:`trust_warnings`).
    elapsed_s : float
        Wall time of trim + linearization + mapping.
    """

    aircraft: str
    variant: str
    jsbsim_version: str
    method: str
    trim: TrimPoint
    derivatives: Derivatives
    per_cmd_norm: dict[str, float]
    surface_gains: dict[str, float]
    control_unit: str
    ideal: IdealConstants | None
    ideal_note: str
    alpha_q_coefficient: float
    beta_phi_coefficient: float
    linearization: Linearization
    modes: dict[str, list[complex]]
    eigenvalues: tuple[complex, ...]
    bypassed: dict[str, list[str]] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    elapsed_s: float = 0.0

    def to_statespace(self, full: bool = False) -> Any:
        """A python-control ``StateSpace`` (optional dependency ``control``).

        ``full=False``: the paper's model of Eqs. A1 from :attr:`derivatives`, states
        ``alpha q beta p r phi``, inputs ``de da dr`` (rad). ``full=True``: JSBSim's A, B (inputs per unit
        command). Outputs are the states.
        """
        try:
            import control  # noqa: PLC0415 - optional dependency
        except ImportError:
            raise UserInputError("to_statespace needs python-control: pip install 'asseo-autopilot[control]'") \
                from None
        if full:
            A, B = self.linearization.A, self.linearization.B
            x, u = self.linearization.x_names, self.linearization.u_names
        else:
            from autopilot.identification.mapping import paper_linear_model  # noqa: PLC0415
            A, B, x, u = paper_linear_model(self.derivatives, self.alpha_q_coefficient)
        n = A.shape[0]
        return control.ss(A, B, np.eye(n), np.zeros((n, B.shape[1])), states=list(x), inputs=list(u),
                          outputs=list(x), name=f"{self.aircraft}-{self.trim.altitude_ft:.0f}ft-"
                                               f"{self.trim.speed_kcas:.0f}kcas")


def trust_warnings(mapped: Mapped, lin: Linearization, trim: TrimPoint, g_plus: dict[str, float],
                   g_minus: dict[str, float], modes: dict[str, list[complex]]) -> tuple[str, ...]:
    """Reasons not to trust a point as the paper's model: one line each.

    * the surface gain differs by more than 2 % either side of the trim deflection (a kink: c172p, T38 near 0);
    * a trim command within 0.05 of its +-1 limit;
    * the alpha row's q coefficient differs from the paper's 1 by more than 3 %;
    * the aileron or rudder moves alpha/q (or the elevator p/r) by more than 2 % of the primary effect, a coupling
      the paper's model does not have (the f16 flaperons: aileron changes lift);
    * an unstable mode.
    """
    out: list[str] = []
    for a in g_plus:
        gp, gm = g_plus[a], g_minus[a]
        if abs(gp - gm) > 0.02 * max(abs(gp), abs(gm)):
            out.append(f"{a} surface gain kinks at trim: {gp:.4g} above, {gm:.4g} below per unit command")
    for path, v in trim.commands_norm.items():
        if "throttle" not in path and abs(v) > 0.95:
            out.append(f"{path} = {v:.3f} at trim, near its limit")
    if abs(mapped.alpha_q_coefficient - 1.0) > 0.03:
        out.append(f"alpha row q coefficient {mapped.alpha_q_coefficient:.3f} (the paper's A1b assumes 1)")
    B, xn, un = lin.B, lin.x_names, lin.u_names

    def b(r: str, c: str) -> float:
        return float(B[xn.index(r), un.index(c)])
    for c, prim, others in (("DaCmd", ("P", "P"), ("Q",)), ("DrCmd", ("R", "R"), ("Q",)),
                            ("DeCmd", ("Q", "Q"), ("P", "R"))):
        ref = abs(b(prim[0], c))
        for r in others:
            if ref > 0 and abs(b(r, c)) > 0.02 * ref:
                out.append(f"{c} moves {r} by {abs(b(r, c)) / ref:.1%} of its effect on {prim[0]} "
                           "(a coupling the paper's model leaves out)")
    for k, zs in modes.items():
        if any(z.real > 1e-6 for z in zs):
            out.append(f"{k} mode is unstable (eigenvalue {zs[0].real:.4g}{zs[0].imag:+.4g}j 1/s)")
    return tuple(out)


def ideal_constants(d: Derivatives) -> tuple[IdealConstants | None, str]:
    """Eqs. A6/A7 with the rudder form that is defined for ``d``, and a note saying which and why."""
    if abs(d.Y_dr) > 1e-3 * max(abs(d.Y_beta), 1e-9):
        return d.ideal(rudder="A4"), "A4/A6 as printed (errata applied): Y_dr != 0"
    note = (f"Y_dr = {d.Y_dr:.3g} (the rudder makes no side force in this model): Eqs. A4/A6 divide by Y_dr and are "
            "undefined; Lbar_* use the yaw-moment rudder form (beta held at 0 through N_dr, "
            "Derivatives.ideal(rudder='yaw-moment'))")
    if d.N_dr == 0.0:
        return None, note + "; N_dr = 0 too, so no rudder form is defined"
    return d.ideal(rudder="yaw-moment"), note


def identify(aircraft: str | FDM, altitude_ft: float, speed_kcas: float, gamma_deg: float = 0.0,
             method: str = "fglinearization", variant: str | None = None,
             alphadot: str = "separated") -> IdentifiedPoint:
    """Identify the paper's derivatives at one trim point.

    Parameters
    ----------
    aircraft : str or FDM
        Project or JSBSim aircraft name, or an already loaded :class:`FDM` (reused across a grid).
    altitude_ft : float
        Altitude, ft.
    speed_kcas : float
        Calibrated airspeed, kt.
    gamma_deg : float
        Flight-path angle, deg.
    method : {"fglinearization", "central"}
        JSBSim's ``FGLinearization`` (about 0.11 s on the jets, 0.4-1.5 s on the c172p) or central differences
        over the states the paper needs (:func:`autopilot.identification.fast.linearize_central`).
    variant : str or None
        Aircraft variant (None: the project configuration's, ``bare`` for the jets).
    alphadot : {"separated", "folded"}
        ``separated``: M_alphadot from the model's Cm_alphadot term, taken out of M_q, M_alpha, M_de (Eq. A1d as
        printed; A7's Mbar_phi then includes it). ``folded``: M_alphadot = 0, its effect inside M_q, M_alpha,
        M_de (JSBSim's rows as they come). Identical on a model without such a term (f16).

    Raises
    ------
    UserInputError
        Unknown aircraft (close names listed), bad method or condition.
    TrimError
        The trim failed (one line, with the speeds that trim at that altitude).
    """
    if method not in METHODS:
        raise UserInputError(f"method {method!r} unknown; allowed: {', '.join(METHODS)}")
    if alphadot not in ALPHADOT_FORMS:
        raise UserInputError(f"alphadot form {alphadot!r} unknown; allowed: {', '.join(ALPHADOT_FORMS)}")
    fdm = aircraft if isinstance(aircraft, FDM) else FDM(aircraft, variant=variant)
    t0 = time.perf_counter()
    trim = fdm.trim(altitude_ft, speed_kcas, gamma_deg)
    g_plus, g_minus = fdm.surface_gains_one_sided()
    gains = {a: 0.5 * (g_plus[a] + g_minus[a]) for a in g_plus}
    # the control derivatives are per unit of the measured surface position (rad, else the normalized position):
    # the host divides the law's surface outputs by these same gains to command the FCS (autopilot.conventions)
    control_unit = "rad"
    if any(fdm.config.surfaces[a].position_rad is None for a in ("elevator", "aileron", "rudder")):
        control_unit = NORM_POSITION
    if method == "fglinearization":
        lin = fdm.linearize()
    else:
        lin = linearize_central(fdm)
    meta = {"aircraft": fdm.name, "variant": fdm.variant, "jsbsim_version": JSBSIM_VERSION, "method": method,
            "altitude_ft": trim.altitude_ft, "speed_kcas": trim.speed_kcas, "control_unit": control_unit}
    meta["alphadot_form"] = alphadot
    mapped: Mapped = derivatives_from_linearization(lin.A, lin.B, lin.x_names, lin.u_names, gains,
                                                    trim.alpha_rad, trim.vt_fps, meta=meta)
    dM_dadot, iyy = pitch_moment_per_alphadot(fdm)
    if alphadot == "separated" and dM_dadot != 0.0:
        d_sep = separate_alphadot(mapped.derivatives, -dM_dadot / iyy, mapped.alpha_q_coefficient)
        per_norm = {f"{k}_per_norm": getattr(d_sep, k) * gains[AXIS_OF_INPUT[c]] for k, (_, c) in CONTROL_FIELDS.items()}
        mapped = dataclasses.replace(mapped, derivatives=d_sep, per_cmd_norm=per_norm)
    ideal, note = ideal_constants(mapped.derivatives)
    meta = fdm.variant_info.meta
    bypassed = {"feedback": list(meta.get("bypassed_feedback", [])),
                "replaced": list(meta.get("bypassed_replaced", [])), "kept": list(meta.get("kept", []))}
    modes = name_modes(lin.A, lin.x_names)
    eig = tuple(complex(z) for z in np.linalg.eigvals(lin.A))
    warnings = trust_warnings(mapped, lin, trim, g_plus, g_minus, modes)
    return IdentifiedPoint(aircraft=fdm.name, variant=fdm.variant, jsbsim_version=JSBSIM_VERSION, method=method,
                           trim=trim, derivatives=mapped.derivatives, per_cmd_norm=mapped.per_cmd_norm,
                           surface_gains=dict(gains), control_unit=control_unit, ideal=ideal, ideal_note=note,
                           alpha_q_coefficient=mapped.alpha_q_coefficient,
                           beta_phi_coefficient=mapped.beta_phi_coefficient, linearization=lin, modes=modes,
                           eigenvalues=eig, bypassed=bypassed, notes=fdm.config.notes, warnings=warnings,
                           elapsed_s=time.perf_counter() - t0)


@dataclass(frozen=True)
class GridResult:
    """Points identified over a grid and the ones that failed (``(altitude_ft, speed_kcas, message)``)."""

    points: tuple[IdentifiedPoint, ...]
    failed: tuple[tuple[float, float, str], ...]


def identify_grid(aircraft: str, altitudes_ft: Sequence[float], speeds_kcas: Sequence[float],
                  gamma_deg: float = 0.0, method: str = "fglinearization", variant: str | None = None,
                  progress: Callable[[int, int, str], None] | None = None,
                  alphadot: str = "separated") -> GridResult:
    """Identify every (altitude, speed) of a grid with one loaded aircraft; failed trims are skipped and reported.

    ``progress(done, total, label)`` is called after each point (the CLI draws a bar on stderr with it).
    """
    fdm = FDM(aircraft, variant=variant)
    pts: list[IdentifiedPoint] = []
    failed: list[tuple[float, float, str]] = []
    grid = [(h, v) for h in altitudes_ft for v in speeds_kcas]
    for k, (h, v) in enumerate(grid):
        try:
            pts.append(identify(fdm, h, v, gamma_deg, method=method, alphadot=alphadot))
        except TrimError as exc:
            failed.append((float(h), float(v), str(exc)))
        if progress is not None:
            progress(k + 1, len(grid), f"{h:g} ft {v:g} KCAS")
    return GridResult(points=tuple(pts), failed=tuple(failed))


def stderr_progress(done: int, total: int, label: str) -> None:
    """A one-line progress bar on stderr (no dependency)."""
    width = 30
    fill = int(round(width * done / max(total, 1)))
    end = "\n" if done == total else ""
    print(f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{total} {label:<24}", end=end, file=sys.stderr,
          flush=True)


def format_table(points: Sequence[IdentifiedPoint]) -> str:
    """A plain-text table of the key derivatives, ideal constants and modes, one row per point."""
    cols = [("alt_ft", lambda p: f"{p.trim.altitude_ft:.0f}"), ("KCAS", lambda p: f"{p.trim.speed_kcas:.0f}"),
            ("alpha_deg", lambda p: f"{p.trim.alpha_rad * DEG_PER_RAD:.2f}"),
            ("Z_alpha", lambda p: f"{p.derivatives.Z_alpha:.3f}"), ("Z_de", lambda p: f"{p.derivatives.Z_de:.3f}"),
            ("M_q", lambda p: f"{p.derivatives.M_q:.3f}"), ("M_alpha", lambda p: f"{p.derivatives.M_alpha:.3f}"),
            ("M_de", lambda p: f"{p.derivatives.M_de:.2f}"), ("L_p", lambda p: f"{p.derivatives.L_p:.3f}"),
            ("L_da", lambda p: f"{p.derivatives.L_da:.2f}"), ("N_beta", lambda p: f"{p.derivatives.N_beta:.3f}"),
            ("N_dr", lambda p: f"{p.derivatives.N_dr:.3f}"),
            ("Lbar_p", lambda p: _ideal(p, "Lbar_p")), ("Lbar_phi", lambda p: _ideal(p, "Lbar_phi")),
            ("Mbar_q", lambda p: _ideal(p, "Mbar_q")), ("Mbar_de", lambda p: _ideal(p, "Mbar_de")),
            ("sp_1/s", lambda p: _eig(p.modes["short_period"][0])),
            ("dutch_1/s", lambda p: _eig(p.modes["dutch_roll"][0])),
            ("roll_1/s", lambda p: _eig(p.modes["roll"][0]))]
    rows = [[c[0] for c in cols]] + [[c[1](p) for c in cols] for p in points]
    widths = [max(len(r[i]) for r in rows) for i in range(len(cols))]
    return "\n".join("  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in rows)


def _ideal(p: IdentifiedPoint, name: str) -> str:
    return "undef" if p.ideal is None else f"{getattr(p.ideal, name):.3f}"


def _eig(z: complex) -> str:
    return f"{z.real:.3f}" if abs(z.imag) < 1e-9 else f"{z.real:.3f}{z.imag:+.3f}j"

