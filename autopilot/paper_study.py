"""The paper's own study (issue 4): its ideal aircraft, two-loop law and Fig. 2-3 runs on the 5-DOF real aircraft.

:func:`run_figure` flies one figure and returns its log (with the Eq. 31 reference responses), its summary metrics
and the configuration; :func:`write_run` writes the run folder (``log.parquet``, ``summary.json``, ``config.json``, PNG
plots). The law is designed on the *nominal* derivatives (ideal constants of A6/A7); the real aircraft flies with
every stability and control derivative offset (:class:`Offsets`).

Offsets: each aerodynamic derivative of :class:`~autopilot.models.derivatives.Derivatives` (the Z, M, Y, L, N
fields) is multiplied by ``1 + s * fraction`` with ``s = +1`` ("plus"), ``-1`` ("minus") for all of them, or an
independent random sign per derivative drawn from ``numpy.random.default_rng(seed)`` ("random"). The flight
condition (alpha0, V0) and g are not offset: they are measured, not modelled.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from autopilot import metrics
from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError
from autopilot.laws.paper.two_loop import NO_SIDE_FORCE, AutopilotConfig, PaperAutopilot
from autopilot.laws.paper.inner_loop import internal_mode_damping, internal_mode_frequency
from autopilot.laws.paper.rudder import effective_weathercock_a4
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import DragModel, RealAircraft
from autopilot.output import logs, plots
from autopilot.scenarios.paper_profiles import FIGURES, Profile, figure_profile
from autopilot.simulation.closed_loop import (DEFAULT_DT_S, SimulationResult, closed_loop_linearization, simulate,
                                              simulate_open_loop)
from autopilot.simulation.plants import RealPlant

OFFSET_SIGNS: tuple[str, ...] = ("plus", "minus", "random")
NOT_OFFSET: frozenset[str] = frozenset({"alpha0_rad", "V0_fps", "g_ftps2"})
DEFAULT_DERIVATIVES: Path = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"
"""The identified bare-airframe f16 at 10000 ft, 400 KCAS (committed by the identification work)."""


@dataclass(frozen=True)
class Offsets:
    """Parameter offsets of the real aircraft against the nominal derivatives (module docstring)."""

    fraction: float = 0.10
    sign: str = "plus"
    seed: int = 0

    def __post_init__(self):
        if not 0.0 <= self.fraction < 1.0:
            raise UserInputError(f"offset {self.fraction!r} out of range; allowed: 0 <= offset < 1")
        if self.sign not in OFFSET_SIGNS:
            raise UserInputError(f"offset sign {self.sign!r} unknown; allowed: {', '.join(OFFSET_SIGNS)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            # numpy.random.default_rng takes non-negative integers only (a negative one is numpy's traceback)
            raise UserInputError(f"--seed {self.seed!r}; allowed: an integer >= 0")

    def factors(self, d: Derivatives) -> dict[str, float]:
        names = [n for n in d.field_names() if n not in NOT_OFFSET]
        if self.sign == "random":
            signs = np.random.default_rng(self.seed).choice([-1.0, 1.0], size=len(names))
        else:
            signs = np.full(len(names), 1.0 if self.sign == "plus" else -1.0)
        return {n: 1.0 + float(s) * self.fraction for n, s in zip(names, signs)}

    def apply(self, d: Derivatives) -> Derivatives:
        return d.scaled(self.factors(d))


@dataclass(frozen=True)
class StudyConfig:
    """Everything a figure run depends on (written to ``config.json``)."""

    figure: str = "3a"
    offsets: Offsets = field(default_factory=Offsets)
    autopilot: AutopilotConfig = field(default_factory=AutopilotConfig)
    drag: DragModel | None = None
    dt_s: float = DEFAULT_DT_S
    duration_s: float = 40.0

    def __post_init__(self):
        if self.figure not in FIGURES:
            raise UserInputError(f"figure {self.figure!r} unknown; allowed: {', '.join(FIGURES)}")


@dataclass
class FigureRun:
    """One figure: its log (with reference columns), summary and, for 3c, the part runs."""

    config: StudyConfig
    log: pd.DataFrame
    summary: dict[str, Any]
    result: SimulationResult
    parts: dict[str, FigureRun] = field(default_factory=dict)


def _reference_coefficients(cfg: AutopilotConfig) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if cfg.outer == "eq29":
        G, P = cfg.gains.gamma, cfg.gains.psi
        return (G.c, G.b, G.a), (P.c, P.b, P.a)
    g = cfg.alt_gains
    return (g.b1, g.a1), (g.b2, g.a2)


def design_figures(nominal: Derivatives, cfg: AutopilotConfig, real: Derivatives | None = None) -> dict[str, Any]:
    """Zero-dynamics and damping figures of the design: the inner loop's q/delta_e mode on the ideal model (with
    and without q feedback), the same mode in the closed-loop linearization of the real aircraft at trim, and what
    Eq. A4 does to the yaw stiffness."""
    c = nominal.ideal(rudder="A4")
    ap = PaperAutopilot(nominal, cfg)
    out: dict[str, Any] = {
        "internal_mode_frequency_rad_s": internal_mode_frequency(c),
        "internal_mode_damping_no_q_feedback": internal_mode_damping(c),
        "internal_mode_damping_with_q_feedback": internal_mode_damping(c, ap.q_feedback),
        "k_q_s": ap.q_feedback.k_q_s,
    }
    plant = RealPlant(RealAircraft(real if real is not None else nominal))
    ev = closed_loop_linearization(plant, ap)
    osc = [z for z in ev if z.imag > 1.0]
    if osc:
        z = max(osc, key=lambda e: e.imag)
        out["closed_loop_q_mode_rad_s"] = [z.real, z.imag]
        out["closed_loop_q_mode_damping"] = -z.real / abs(z)
    out["closed_loop_max_real_eigenvalue_1_s"] = float(np.max(ev.real))
    if nominal.Y_dr == 0.0:
        return out
    out["a4_effective_N_beta_1_s2"] = effective_weathercock_a4(nominal)
    A4_air = RealAircraft(nominal)
    A, B = A4_air.linearization()
    # Eq. A4 closed around the real aircraft (rudder column of B times the A4 gains on beta, p, r).
    d = nominal
    gain = np.zeros((3, A.shape[0]))
    gain[2, 0], gain[2, 2], gain[2, 4] = d.Y_beta / d.Y_dr, d.Y_p / d.Y_dr, d.Y_r / d.Y_dr
    eig = np.linalg.eigvals(A + B @ gain)
    out["a4_max_real_eigenvalue_1_s"] = float(np.max(eig.real))
    return out


def _fly(nominal: Derivatives, cfg: StudyConfig, figure: str) -> tuple[SimulationResult, Profile]:
    real = cfg.offsets.apply(nominal)
    plant = RealPlant(RealAircraft(real, cfg.drag))
    c = nominal.ideal(rudder="A4")
    profile = figure_profile(figure, c.g_over_V, L_p=nominal.L_p, L_da=nominal.L_da, duration_s=cfg.duration_s)
    if figure == "2":
        return simulate_open_loop(plant, profile, cfg.dt_s), profile
    return simulate(plant, PaperAutopilot(nominal, cfg.autopilot), profile, cfg.dt_s), profile


def finish(result: SimulationResult, cfg: AutopilotConfig | None) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Add the Eq. 31 reference responses (closed loop) and compute the summary."""
    log = result.log.copy()
    if cfg is not None:
        kg, kp = _reference_coefficients(cfg)
        log["gamma_ref_rad"] = metrics.reference_response(log.time_s, log.gamma_cmd_rad, kg)
        log["psi_ref_rad"] = metrics.reference_response(log.time_s, log.psi_cmd_rad, kp)
        g_ref, p_ref = log.gamma_ref_rad, log.psi_ref_rad
    else:
        g_ref = p_ref = np.zeros(len(log))
    log["gamma_dev_rad"] = log.gamma_rad - g_ref
    log["psi_dev_rad"] = log.psi_rad - p_ref
    summary = metrics.summarize(log, g_ref, p_ref, result.completed, result.stop_reason)
    return log, summary


def run_figure(nominal: Derivatives, cfg: StudyConfig) -> FigureRun:
    """Fly ``cfg.figure``; for 3c also 3a and 3b and the superposition deviation."""
    if nominal.Y_dr == 0.0:
        raise UserInputError(NO_SIDE_FORCE)
    res, _profile = _fly(nominal, cfg, cfg.figure)
    log, summary = finish(res, None if cfg.figure == "2" else cfg.autopilot)
    summary = {"figure": cfg.figure, **summary}
    run = FigureRun(cfg, log, summary, res)
    if cfg.figure == "2":
        A, _B = RealAircraft(cfg.offsets.apply(nominal), cfg.drag).linearization()
        ev = np.linalg.eigvals(A)
        dr = max((z for z in ev if z.imag > 0.5), key=lambda z: z.imag, default=None)
        if dr is not None:
            summary["dutch_roll_rad_s"] = [dr.real, dr.imag]
            summary["dutch_roll_damping"] = -dr.real / abs(dr)
        summary["final_bank_deg"] = float(log.phi_rad.iloc[-1] * DEG_PER_RAD)
        summary["final_gamma_deg"] = float(log.gamma_rad.iloc[-1] * DEG_PER_RAD)
        summary["final_psi_deg"] = float(log.psi_rad.iloc[-1] * DEG_PER_RAD)
        summary["min_alpha_deg"] = float(log.alpha_rad.min() * DEG_PER_RAD)
    if cfg.figure == "3c":
        for part in ("3a", "3b"):
            r, _ = _fly(nominal, cfg, part)
            plog, psum = finish(r, cfg.autopilot)
            run.parts[part] = FigureRun(dataclasses.replace(cfg, figure=part), plog, {"figure": part, **psum}, r)
        summary["superposition_dev_deg"] = metrics.superposition_dev_deg(
            log, [run.parts["3a"].log, run.parts["3b"].log])
        summary["parts_completed"] = all(p.result.completed for p in run.parts.values())
    return run


def config_record(cfg: StudyConfig, derivatives_source: str) -> dict[str, Any]:
    """``config.json``: the exact configuration of a run, enough to run it again."""
    def conv(x):
        if dataclasses.is_dataclass(x):
            return {f.name: conv(getattr(x, f.name)) for f in dataclasses.fields(x)}
        if isinstance(x, complex):
            return [x.real, x.imag]
        if isinstance(x, (list, tuple)):
            return [conv(v) for v in x]
        return x
    rec = conv(cfg)
    rec["derivatives"] = derivatives_source
    return rec


FIGURE_TITLES = {
    "2": "Fig. 2: real aircraft, open loop, pulse aileron at wings level",
    "3a": "Fig. 3a: horizontal command (right, left, right turn)",
    "3b": "Fig. 3b: vertical command (pull-up, push-over, pull-up)",
    "3c": "Fig. 3c: both commands at once",
}


def write_run(run: FigureRun, out_dir: str | Path, derivatives_source: str,
              design: dict[str, Any] | None = None) -> Path:
    """Write ``log.parquet``, ``summary.json``, ``config.json`` and the plots of ``run`` into ``out_dir``."""
    out = logs.make_run_dir(out_dir)
    logs.write_log(run.log, out)
    summary = dict(run.summary)
    if design is not None:
        summary["design"] = design
    logs.write_json(summary, out, logs.SUMMARY_FILE)
    logs.write_json(config_record(run.config, derivatives_source), out, logs.CONFIG_FILE)
    deg = logs.with_degrees(run.log)
    cfg = run.config
    tag = f"offsets {cfg.offsets.sign} {cfg.offsets.fraction:g}, " + (
        "open loop (elevator and rudder at trim)" if cfg.figure == "2" else
        f"q feedback {'on' if cfg.autopilot.q_feedback else 'off'}, rudder {cfg.autopilot.rudder}, "
        f"outer loop {cfg.autopilot.outer}")
    plots.plot_figure(deg, out / f"fig{cfg.figure}.png", f"{FIGURE_TITLES[cfg.figure]}\n{tag}")
    if cfg.figure != "2":
        plots.plot_deviation(deg, out / f"fig{cfg.figure}-deviation.png", f"{FIGURE_TITLES[cfg.figure]}: "
                             "deviation from the Eq. 31 responses")
    for name, part in run.parts.items():
        sub = logs.make_run_dir(out / f"part-{name}")
        logs.write_log(part.log, sub)
        logs.write_json(part.summary, sub, logs.SUMMARY_FILE)
    return out
