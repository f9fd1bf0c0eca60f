"""Margins at a condition, over a grid and over the fleet: the host prepared as ``autopilot fly`` prepares it,
the loop at trim (:mod:`autopilot.margins.loop`), its margins (:mod:`autopilot.margins.analysis`), and the
records written by ``autopilot margins`` (``margins.json``, ``grid.csv``)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from autopilot.errors import TrimError, UserInputError
from autopilot.margins.analysis import Margins, margins
from autopilot.margins.loop import ACTUATORS, LoopAtTrim, loop_at_trim

REQUIREMENTS: dict[str, float] = {"gain_margin_db": 6.0, "phase_margin_deg": 45.0, "delay_margin_s": 0.1}
"""MIL-F-9490D / SAE AS94900 single-loop gain and phase margins, and the issue's delay margin."""


@dataclass
class MarginPoint:
    """Margins of one aircraft at one trim condition."""

    aircraft: str
    altitude_ft: float
    speed_kcas: float
    law: str
    margins: Margins
    loop: LoopAtTrim
    elapsed_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    def shortfalls(self) -> list[str]:
        """Each loop and requirement of :data:`REQUIREMENTS` it misses (one line each)."""
        out = []
        for a, lm in self.margins.loops.items():
            gm = min(lm.gain_margin_db, -lm.gain_reduction_margin_db)
            if gm < REQUIREMENTS["gain_margin_db"]:
                out.append(f"{a}: gain margin {gm:.1f} dB < 6 dB")
            if lm.phase_margin_deg < REQUIREMENTS["phase_margin_deg"]:
                out.append(f"{a}: phase margin {lm.phase_margin_deg:.1f} deg < 45 deg at "
                           f"{_first(lm.gain_crossover_rad_s):.3g} rad/s")
            if lm.delay_margin_s < REQUIREMENTS["delay_margin_s"]:
                out.append(f"{a}: delay margin {lm.delay_margin_s:.3f} s < 0.1 s")
        sm = self.margins.simultaneous
        if sm.delay_margin_s < REQUIREMENTS["delay_margin_s"]:
            out.append(f"all loops: delay margin {sm.delay_margin_s:.3f} s < 0.1 s "
                       f"at {sm.delay_crossover_rad_s:.3g} rad/s")
        return out

    def as_dict(self) -> dict:
        d = {"aircraft": self.aircraft, "altitude_ft": self.altitude_ft, "speed_kcas": self.speed_kcas,
             "law": self.law, **self.margins.as_dict(), "worst": self.margins.worst(),
             "shortfalls": self.shortfalls(), "elapsed_s": self.elapsed_s,
             "model": {"controller_dt_s": self.loop.dt_s, "states": len(self.loop.state_names),
                       "plant_states": list(self.loop.plant.state_names),
                       "jsbsim_integrators": self.loop.plant.integrators,
                       "engine_lag": self.loop.plant.engine,
                       "law_states": list(self.loop.law.state_names)}}
        d.update(self.extra)
        return d

    def row(self) -> dict:
        """One flat row of the grid table."""
        r = {"aircraft": self.aircraft, "altitude_ft": self.altitude_ft, "speed_kcas": self.speed_kcas,
             "law": self.law}
        for a, lm in self.margins.loops.items():
            r[f"{a}_gm_db"] = lm.gain_margin_db
            r[f"{a}_gm_low_db"] = lm.gain_reduction_margin_db
            r[f"{a}_pm_deg"] = lm.phase_margin_deg
            r[f"{a}_dm_s"] = lm.delay_margin_s
            r[f"{a}_wc_rad_s"] = _first(lm.gain_crossover_rad_s)
        s = self.margins.simultaneous
        r.update({"disk_gm_db": s.disk_gain_margin_db, "disk_pm_deg": s.disk_phase_margin_deg,
                  "delay_margin_s": s.delay_margin_s})
        w = self.margins.worst()
        r.update({"worst_gm_db": w["gain_margin_db"], "worst_pm_deg": w["phase_margin_deg"],
                  "worst_dm_s": w["delay_margin_s"], "elapsed_s": self.elapsed_s})
        return r


def _first(v) -> float:
    return float(v[0]) if len(v) else math.nan


def condition_plan(aircraft: str, altitude_ft: float | None = None, speed_kcas: float | None = None,
                   controller_every: int = 1):
    """A flight plan at a trim condition (default: the aircraft's reference condition)."""
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.scenarios.flight_file import parse_flight

    cfg = resolve_config(aircraft)
    ref = cfg.reference
    h = altitude_ft if altitude_ft is not None else ref.get("altitude_ft")
    v = speed_kcas if speed_kcas is not None else ref.get("speed_kcas")
    if h is None or v is None:
        raise UserInputError(f"aircraft {aircraft!r} has no reference condition: give --altitude-ft and --speed-kcas")
    return parse_flight({"aircraft": aircraft, "duration_s": 10.0, "controller_every": controller_every,
                         "initial": {"altitude_ft": float(h), "speed_kcas": float(v)}},
                        name=f"margins-{aircraft}")


def margins_at(plan, inner_loop: str | None = None, fdm=None, omega=None, robust: bool = False) -> MarginPoint:
    """The host for ``plan`` (:func:`autopilot.host.wiring.prepare`, as ``autopilot fly``; ``robust``: the laws'
    robust configurations, as a campaign in turbulence flies them), its loop at trim and its margins."""
    from autopilot.host import wiring

    t0 = time.perf_counter()
    host = wiring.prepare(plan, fdm=fdm, inner_loop=law_choice(inner_loop, robust), **law_configs(plan, robust))
    loop = loop_at_trim(host)
    m = margins(loop, omega)
    return MarginPoint(aircraft=plan.aircraft, altitude_ft=plan.altitude_ft, speed_kcas=plan.speed_kcas,
                       law=loop.law_name, margins=m, loop=loop, elapsed_s=time.perf_counter() - t0,
                       extra={"derivatives": host.derivatives_source, "robust": robust, "fdm": host.fdm,
                              **({"pole_rule": host.derivatives.meta["pole_rule"]}
                                 if "pole_rule" in host.derivatives.meta else {})})


def law_choice(inner_loop: str | None, robust: bool) -> str | None:
    """The law choice for :func:`autopilot.host.wiring.prepare`: ``inner_loop`` when given, else None: the
    aircraft's configured law or the zero-dynamics selection (:mod:`autopilot.host.aircraft_law`), as ``autopilot
    fly`` and, with ``robust``, as a campaign in turbulence flies (:func:`autopilot.campaign.flights.base_factory`:
    on the f16 its configured direct law)."""
    return inner_loop


def law_configs(plan, robust: bool) -> dict:
    """``config`` / ``direct_config`` of :func:`autopilot.host.wiring.prepare` (the bases the flight file's
    ``[autopilot]`` table goes on): the defaults (as ``autopilot fly``), or the robust ones (as a campaign)."""
    if not robust:
        return {}
    from autopilot.host.wiring import robust_bases

    host_base, direct_base = robust_bases()
    # the aircraft's [autopilot.turbulence] keys too, as campaigns fly them (autopilot.host.aircraft_law)
    return {"config": host_base, "direct_config": direct_base, "turbulence": True}


def margins_grid(aircraft: str, altitudes_ft, speeds_kcas, inner_loop: str | None = None,
                 controller_every: int = 1, progress=None, robust: bool = False,
                 derivatives: str = "central") -> tuple[list[MarginPoint], list[tuple[float, float, str]]]:
    """:func:`margins_at` over ``altitudes_ft x speeds_kcas`` on one loaded aircraft; points that do not trim
    (or whose closed loop is unstable at trim) are returned as ``(altitude, speed, reason)``.

    ``derivatives``: the law's derivatives at each point (the flight plan's ``derivatives``): ``"central"``
    (default; identified by central differences, :mod:`autopilot.identification.fast`, a few ms per point) or
    ``"auto"`` (as ``autopilot fly``: the stored file at the reference condition, FGLinearization elsewhere, 0.1-4 s
    per point). The margins agree (measured: c172p 0.7 deg, 0.02 dB, 4 % of the delay margin, the throttle loop's
45-dB gain margin 3 dB lower; the jets to 1e-6; ``tests/test_margins.py``)."""
    from autopilot.host.jsbsim_adapter import FDM

    base = replace(condition_plan(aircraft, altitudes_ft[0], speeds_kcas[0], controller_every),
                   derivatives=derivatives)
    fdm = FDM(aircraft, dt_s=base.dt_s)
    points, failed = [], []
    n, k = len(altitudes_ft) * len(speeds_kcas), 0
    for h in altitudes_ft:
        for v in speeds_kcas:
            k += 1
            plan = replace(base, altitude_ft=float(h), speed_kcas=float(v), name=f"margins-{aircraft}")
            try:
                pt = margins_at(plan, inner_loop, fdm=fdm, robust=robust)
                pt.extra.pop("fdm", None)
                points.append(pt)
            except (TrimError, UserInputError) as exc:
                failed.append((float(h), float(v), str(exc)))
            if progress is not None:
                progress(k, n)
    return points, failed


def worst_over(points: list[MarginPoint]) -> dict:
    """The smallest of every margin over ``points`` (per loop and simultaneous), with where it occurs."""
    loops = {}
    for a in ACTUATORS:
        entry = {}
        for key in ("gain_margin_db", "phase_margin_deg", "delay_margin_s"):
            vals = [(getattr(p.margins.loops[a], key), p) for p in points]
            v, p = min(vals, key=lambda t: t[0])
            entry[key] = v
            entry[f"{key}_at"] = f"{p.aircraft} {p.altitude_ft:g} ft {p.speed_kcas:g} KCAS"
        v, p = max(((p.margins.loops[a].gain_reduction_margin_db, p) for p in points), key=lambda t: t[0])
        entry["gain_reduction_margin_db"] = v
        entry["gain_reduction_margin_db_at"] = f"{p.aircraft} {p.altitude_ft:g} ft {p.speed_kcas:g} KCAS"
        # the crossovers where the smallest phase margin (gain crossovers) and gain margin (phase crossovers) are
        p_pm = min(points, key=lambda q: q.margins.loops[a].phase_margin_deg)
        p_gm = min(points, key=lambda q: q.margins.loops[a].gain_margin_db)
        entry["gain_crossover_rad_s"] = p_pm.margins.loops[a].gain_crossover_rad_s
        entry["phase_crossover_rad_s"] = p_gm.margins.loops[a].phase_crossover_rad_s
        loops[a] = entry
    sim = {}
    for key in ("disk_gain_margin_db", "disk_phase_margin_deg", "delay_margin_s"):
        v, p = min(((getattr(p.margins.simultaneous, key), p) for p in points), key=lambda t: t[0])
        sim[key] = v
        sim[f"{key}_at"] = f"{p.aircraft} {p.altitude_ft:g} ft {p.speed_kcas:g} KCAS"
    return {"loops": loops, "simultaneous": sim}


def frequency_data(point: MarginPoint) -> dict[str, dict[str, np.ndarray]]:
    """Per loop: ``omega_rad_s``, ``magnitude_db``, ``phase_deg`` (unwrapped, starting within (-360, 0]) of
    ``L_i``: what the Bode and Nichols plots draw."""
    out = {}
    w = point.margins.omega_rad_s
    for a, L in point.margins.responses.items():
        mag = 20.0 * np.log10(np.maximum(np.abs(L), 1e-300))
        ph = np.degrees(np.unwrap(np.angle(L)))
        ph -= 360.0 * np.ceil(ph[0] / 360.0)
        out[a] = {"omega_rad_s": w, "magnitude_db": mag, "phase_deg": ph}
    return out
