"""Identification files: one TOML or JSON file holding every point (the extension picks the format).

Layout (read back by :meth:`autopilot.models.derivatives.Derivatives.load`, which takes ``points[i].derivatives``)::

    format = "asseo-autopilot identification 1"
    aircraft = "f16"
    failed = [{altitude_ft, speed_kcas, error}, ...]
    [[points]]
    aircraft, variant, jsbsim_version, method, control_unit, alpha_q_coefficient, beta_phi_coefficient, ...
    [points.derivatives]              # Eqs. A1, paper signs, per rad of surface (per normalized position if control_unit = norm-position)
    [points.derivatives_per_cmd_norm] # control derivatives per unit fcs/*-cmd-norm
    [points.surface_gains_rad_per_norm]
    [points.ideal]                    # Eqs. A6/A7 constants, rudder_form, note
    [points.trim]                     # condition, commands_norm, surfaces
    [points.linearization]            # x_names, x_units, u_names, u_units, A, B
    [points.modes]                    # name -> [[re, im], ...] in 1/s
    [points.fcs]                      # bypassed_feedback, bypassed_replaced, kept
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import tomli_w

from autopilot.errors import UserInputError
from autopilot.identification.identify import FOLDING_NOTE, IdentifiedPoint
from autopilot.identification.mapping import mode_summary

FORMAT = "asseo-autopilot identification 1"
SUFFIXES = (".toml", ".json")


def _c(z: complex) -> list[float]:
    return [float(z.real), float(z.imag)]


def _clean(x: Any) -> Any:
    """Replace non-finite floats by None-free strings JSON can hold ('nan', 'inf'); TOML keeps them as floats."""
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def point_record(p: IdentifiedPoint) -> dict[str, Any]:
    """A plain dict (TOML/JSON-ready) of one identified point."""
    t = p.trim
    ideal: dict[str, Any] = {"defined": p.ideal is not None, "note": p.ideal_note}
    if p.ideal is not None:
        ideal.update(p.ideal.as_dict())
        ideal["rudder_form"] = p.ideal.rudder_form
    lin = p.linearization
    return {
        "aircraft": p.aircraft, "variant": p.variant, "jsbsim_version": p.jsbsim_version, "method": p.method,
        "control_unit": p.control_unit, "altitude_ft": t.altitude_ft, "speed_kcas": t.speed_kcas,
        "alpha_q_coefficient": p.alpha_q_coefficient, "beta_phi_coefficient": p.beta_phi_coefficient,
        "g_over_V0_1_s": p.derivatives.g_over_V, "alphadot_form": p.derivatives.meta.get("alphadot_form", "folded"),
        "folding": FOLDING_NOTE, "elapsed_s": p.elapsed_s,
        "derivatives": p.derivatives.as_dict(),
        "derivatives_per_cmd_norm": dict(p.per_cmd_norm),
        "surface_gains_rad_per_norm": dict(p.surface_gains),
        "ideal": ideal,
        "trim": {"altitude_ft": t.altitude_ft, "speed_kcas": t.speed_kcas, "vt_fps": t.vt_fps, "mach": t.mach,
                 "gamma_rad": t.gamma_rad, "alpha_rad": t.alpha_rad, "theta_rad": t.theta_rad,
                 "beta_rad": t.beta_rad, "throttle_norm": t.throttle_norm,
                 "commands_norm": dict(t.commands_norm), "surfaces": dict(t.surfaces)},
        "linearization": {"x_names": list(lin.x_names), "x_units": list(lin.x_units), "u_names": list(lin.u_names),
                          "u_units": list(lin.u_units), "A": lin.A.tolist(), "B": lin.B.tolist()},
        "modes": {k: [_c(z) for z in v] for k, v in p.modes.items()},
        "mode_summary": {k: mode_summary(v) for k, v in p.modes.items()},
        "eigenvalues": [_c(z) for z in p.eigenvalues],
        "fcs": {"bypassed_feedback": p.bypassed.get("feedback", []),
                "bypassed_replaced": p.bypassed.get("replaced", []), "kept": p.bypassed.get("kept", [])},
        "notes": list(p.notes),
        "warnings": list(p.warnings),
    }


def write_points(path: str | Path, points: Sequence[IdentifiedPoint],
                 failed: Sequence[tuple[float, float, str]] = (), header: dict[str, Any] | None = None) -> Path:
    """Write every point (and the failed ones) to ``path``; ``.toml`` or ``.json`` picks the format."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise UserInputError(f"output file {str(path)!r}: extension {suffix or '(none)'!r} unknown; "
                             f"allowed: {', '.join(SUFFIXES)}")
    doc: dict[str, Any] = {"format": FORMAT}
    if points:
        doc["aircraft"] = points[0].aircraft
        doc["jsbsim_version"] = points[0].jsbsim_version
    doc.update(header or {})
    doc["failed"] = [{"altitude_ft": h, "speed_kcas": v, "error": e} for h, v, e in failed]
    doc["points"] = [point_record(p) for p in points]
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".json":
        path.write_text(json.dumps(_clean(doc), indent=1) + "\n")
    else:
        path.write_text(tomli_w.dumps(doc))
    return path
