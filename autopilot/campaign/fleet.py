"""The fleet run (issue 10 item 7): turn90 and climb on every powered fixed-wing JSBSim aircraft at its own cruise,
on the campaign machinery (:mod:`autopilot.campaign.backends` workers, :func:`autopilot.campaign.runner.run_campaign`
for ``results.jsonl``, progress and ``--resume``).

The fleet, each aircraft's kind and its cruise condition come from :mod:`autopilot.host.fleet_catalog`
(``fleet_aircraft()``, ``classify(name)``, ``cruise_condition(name)``). The flights are built in code
(:func:`fleet_plan`), in the worker that flies them (the cruise condition is found there, next to the FDM that
flies it):

* ``turn90``: heading 30 -> 120 deg (left: 120 -> 30 deg) from t = 5 s at the ground-track rate of a 30-deg-bank
  level turn at the trim true airspeed, ``psi_dot = g tan(30 deg) / V``; 15 s after the command ends;
* ``climb``: gamma 0 -> 3 deg at 0.5 deg/s from t = 5 s, heading 30 deg, 25 s after the ramp ends.

Condition sets (``conditions``): ``cruise`` (turn90 right and climb at cruise) and ``varied`` (also a left turn at
cruise, turn90 and climb at 60 % of the cruise altitude (at least 2000 ft) at the cruise KCAS, and turn90 at the
cruise altitude at 85 % of the cruise KCAS).

A flight *meets the targets* (:data:`TARGETS`, issue 10) when it completed, held its commands
(:func:`autopilot.host.monitor.held_verdict`) and: turn90 gamma/bank <= 0.002, altitude deviation <= 3 ft, max
|beta| <= 0.5 deg; climb psi deviation <= 0.02 deg. An aircraft *flies* when every one of its flights meets them.
Outputs beside the campaign's: ``fleet.csv`` (one row per flight), ``fleet.json`` (per aircraft, counts, the
fraction of the fleet that flies, every failure's reason) and ``fleet.png`` (coupling per aircraft).
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from autopilot.conventions import G_FTPS2, rough_tas_fps
from autopilot.errors import UserInputError

SCENARIOS: tuple[str, ...] = ("turn90", "climb")
CONDITION_SETS: tuple[str, ...] = ("cruise", "varied")
TURN_BANK_DEG: float = 30.0
CLIMB_GAMMA_DEG: float = 3.0
CLIMB_RATE_DEG_S: float = 0.5

TARGETS: dict[str, dict[str, float]] = {
    "turn90": {"gamma_per_bank": 0.002, "altitude_dev_ft": 3.0, "max_abs_beta_deg": 0.5},
    "climb": {"psi_dev_deg": 0.02},
}
"""Issue 10's targets per scenario (each figure at most its value), on top of completed and held."""

ROW_KEYS: tuple[str, ...] = (
    "gamma_per_bank", "gamma_dev_deg", "psi_dev_deg", "altitude_dev_ft", "max_abs_bank_deg", "max_abs_beta_deg",
    "max_abs_alpha_deg", "airspeed_dev_kt", "saturated_s", "duration_s", "steps",
)


@dataclass(frozen=True)
class FleetFlight:
    """One fleet flight: ``scenario`` on ``aircraft``, at its cruise scaled by the two factors, turning
    ``direction`` (+1 right, -1 left)."""

    aircraft: str
    scenario: str
    altitude_factor: float = 1.0
    speed_factor: float = 1.0
    direction: int = 1

    @property
    def condition(self) -> str:
        parts = []
        if self.altitude_factor != 1.0:
            parts.append(f"alt x{self.altitude_factor:g}")
        if self.speed_factor != 1.0:
            parts.append(f"KCAS x{self.speed_factor:g}")
        if self.direction < 0:
            parts.append("left")
        return ", ".join(parts) or "cruise"


def condition_flights(aircraft: str, conditions: str) -> tuple[FleetFlight, ...]:
    """The flights of one aircraft for a condition set (:data:`CONDITION_SETS`)."""
    if conditions not in CONDITION_SETS:
        raise UserInputError(f"conditions {conditions!r} unknown; allowed: {', '.join(CONDITION_SETS)}")
    fl = [FleetFlight(aircraft, "turn90"), FleetFlight(aircraft, "climb")]
    if conditions == "varied":
        fl += [FleetFlight(aircraft, "turn90", direction=-1), FleetFlight(aircraft, "turn90", altitude_factor=0.6),
               FleetFlight(aircraft, "climb", altitude_factor=0.6), FleetFlight(aircraft, "turn90", speed_factor=0.85)]
    return tuple(fl)


@dataclass(frozen=True)
class FleetSpec:
    """A fleet run as the campaign runner sees it (``name``, ``n_flights``, ``as_dict()``, ...) plus the job its
    workers fly (``fly_job(index)``); picklable."""

    flights: tuple[FleetFlight, ...]
    conditions: str = "cruise"
    name: str = "fleet"
    source: str = ""
    autopilot: str = "decoupling"
    seed: int = 0
    kinds: tuple[tuple[str, str], ...] = field(default=())

    twins: bool = False

    @property
    def n_flights(self) -> int:
        return len(self.flights)

    @property
    def flown_autopilots(self) -> tuple[str, ...]:
        return (self.autopilot,)

    @property
    def aircraft(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(f.aircraft for f in self.flights))

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "conditions": self.conditions, "autopilot": self.autopilot,
                "aircraft": list(self.aircraft), "flights": [asdict(f) for f in self.flights], "perturbations": {}}

    def fly_job(self, index: int) -> dict[str, Any]:
        return fly_fleet_flight(self.flights[index], index, dict(self.kinds).get(self.flights[index].aircraft, ""))


def catalog():
    """The fleet catalog module (:mod:`autopilot.host.fleet_catalog`)."""
    from autopilot.host import fleet_catalog

    return fleet_catalog


def make_spec(aircraft: list[str] | None = None, conditions: str = "cruise") -> FleetSpec:
    """The fleet (or the named aircraft, each checked: a non-fleet aircraft is a one-line error) and its flights."""
    cat = catalog()
    fleet = tuple(cat.fleet_aircraft())
    names = fleet if not aircraft else tuple(aircraft)
    kinds = []
    for n in names:
        c = cat.classify(n)  # an unknown name: one-line error with the close names
        kind = _kind(c)
        if n not in fleet:  # gliders, rotorcraft, airships, balloons, launch vehicles, stores: refused (exit 2)
            why = f": {c[1]}" if isinstance(c, tuple) and len(c) > 1 else ""
            raise UserInputError(f"aircraft {n!r} is not a powered fixed-wing airplane ({kind}{why}); the fleet has "
                                 f"{len(fleet)} aircraft (autopilot fleet without --aircraft flies them all)")
        kinds.append((n, kind))
    # flight j of every aircraft before flight j + 1 of any: the workers never find one aircraft's cruise condition
    # at the same time (it is cached once found), and an aircraft's FDM is loaded once per worker at most
    per = [condition_flights(n, conditions) for n in names]
    flights = tuple(fl[j] for j in range(max((len(fl) for fl in per), default=0)) for fl in per if j < len(fl))
    return FleetSpec(flights, conditions, kinds=tuple(kinds))


def _kind(c: Any) -> str:
    """The kind from whatever ``classify`` returns (a string, a (kind, why) pair or a record with ``kind``)."""
    if isinstance(c, str):
        return c
    if isinstance(c, tuple):
        return str(c[0])
    return str(getattr(c, "kind", c))


def _cruise(aircraft: str) -> tuple[float, float]:
    c = catalog().cruise_condition(aircraft)
    if isinstance(c, tuple):
        return float(c[0]), float(c[1])
    return float(c.altitude_ft), float(c.speed_kcas)


def _tas_fps(altitude_ft: float, kcas: float) -> float:
    """True airspeed of a calibrated airspeed (the flight file's own rough estimate; the flight's rates use it)."""
    return rough_tas_fps(altitude_ft, kcas)


def fleet_plan(f: FleetFlight, altitude_ft: float, speed_kcas: float, vt_fps: float | None = None):
    """The :class:`~autopilot.scenarios.flight_file.FlightPlan` of ``f`` at that condition (``vt_fps``: the trim
    true airspeed for the turn rate, else estimated from the condition)."""
    from autopilot.scenarios.flight_file import parse_flight

    vt = vt_fps or _tas_fps(altitude_ft, speed_kcas)
    if f.scenario == "turn90":
        rate = math.degrees(G_FTPS2 * math.tan(math.radians(TURN_BANK_DEG)) / vt)
        h0, h1 = (30.0, 120.0) if f.direction > 0 else (120.0, 30.0)
        cmd = [{"t_s": 5.0, "psi_deg": h1, "rate_deg_s": round(rate, 4)}]
        duration = 5.0 + 90.0 / round(rate, 4) + 15.0
    elif f.scenario == "climb":
        h0 = 30.0
        cmd = [{"t_s": 5.0, "gamma_deg": CLIMB_GAMMA_DEG, "rate_deg_s": CLIMB_RATE_DEG_S}]
        duration = 5.0 + CLIMB_GAMMA_DEG / CLIMB_RATE_DEG_S + 25.0
    else:
        raise UserInputError(f"fleet scenario {f.scenario!r} unknown; allowed: {', '.join(SCENARIOS)}")
    name = f"{f.aircraft}-{f.scenario}" + ("" if f.condition == "cruise" else "-" + f.condition.replace(", ", "-")
                                           .replace(" ", ""))
    return parse_flight({"aircraft": f.aircraft, "duration_s": round(duration, 2), "name": name,
                         "description": f"fleet: {f.scenario} on {f.aircraft} ({f.condition})",
                         "initial": {"altitude_ft": round(altitude_ft, 1), "speed_kcas": round(speed_kcas, 2),
                                     "heading_deg": h0},
                         "command": cmd}, name=name)


def meets_targets(scenario: str, row: dict[str, Any]) -> tuple[bool, str]:
    """Whether a result row meets :data:`TARGETS` (completed and held first); the figures that miss, named."""
    if row.get("status") != "completed":
        return False, str(row.get("reason", ""))
    if not row.get("held", False):
        return False, f"not held: {row.get('held_reason', '')}"
    miss = [f"{k} {float(row.get(k, math.nan)):.3g} > {v:g}" for k, v in TARGETS[scenario].items()
            if not float(row.get(k, math.nan)) <= v]
    return not miss, "; ".join(miss)


CPU_LIMIT_S: float = 120.0
"""CPU seconds a fleet flight may take (cruise search, loading, trim, identification and the flight together;
measured: 0.3-11 s per flight); beyond it the flight is recorded as a timeout naming the phase it was in."""


class FlightTimeout(BaseException):
    """A fleet flight over :data:`CPU_LIMIT_S` (raised from the SIGPROF handler, inside the worker; a BaseException so
    that no `except Exception` on the way swallows it)."""


def fly_fleet_flight(f: FleetFlight, index: int, kind: str = "") -> dict[str, Any]:
    """Fly fleet flight ``f`` (in a worker: the FDM is kept per process); never raises for the flight's own
    failure (the row's ``reason`` says why, one line)."""
    from autopilot.campaign import flights as cf
    from autopilot.host import flight, wiring

    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"index": index, "status": "failed", "reason": "", "pid": os.getpid(),
                           "aircraft": f.aircraft, "kind": kind, "flight": f.scenario, "condition": f.condition,
                           "direction": f.direction}
    phase = ["cruise search"]

    def _timeout(signum, frame):
        raise FlightTimeout(f"timeout: more than {CPU_LIMIT_S:g} s of CPU in the {phase[0]}")

    old_handler = signal.signal(signal.SIGPROF, _timeout) if CPU_LIMIT_S else None
    if CPU_LIMIT_S:
        signal.setitimer(signal.ITIMER_PROF, CPU_LIMIT_S)
    try:
        alt, kcas = _cruise(f.aircraft)
        if f.altitude_factor != 1.0:
            alt = max(2000.0, alt * f.altitude_factor)
        kcas *= f.speed_factor
        row["altitude_ft"], row["speed_kcas"] = alt, kcas
        plan = fleet_plan(f, alt, kcas)
        # a fresh FDM per flight, as the campaigns' (campaign.flights.REUSE_FDM): a reused one (reset, refilled) made
        # a flight's figures depend on what its worker flew before (measured: c172p turn90 after the climb vs
        # before it, gamma_per_bank 1.7151242438628622e-4 vs ...604157e-4), so the fleet's on the number of workers
        # and the order; it could also fail a trim a fresh one passes (the c172r's left turn at 5000 ft / 85 KCAS
        # after two flights in the same worker, once retried on a fresh FDM as `fdm_reloaded`)
        fdm = cf._fdm(plan.aircraft, plan.dt_s, fresh=not cf.REUSE_FDM)  # noqa: SLF001
        cf._set_atmosphere(fdm, None, False)  # noqa: SLF001
        cf._clean_ic(fdm, plan)  # noqa: SLF001
        phase[0] = "load, trim and identification"
        host = wiring.prepare(plan, fdm=fdm)
        if abs(host.trim.vt_fps - _tas_fps(alt, kcas)) > 0.01 * host.trim.vt_fps and f.scenario == "turn90":
            # the turn rate for 30 deg of bank at the trim's own true airspeed
            plan = fleet_plan(f, alt, kcas, host.trim.vt_fps)
            host.plan = plan
        phase[0] = "flight"
        res = flight.fly(host)
        s = res.summary
        for k in ROW_KEYS:
            if k in s:
                row[k] = float(s[k])
        row["held"] = bool(s.get("held", False))
        row["held_reason"] = s.get("held_reason", "")
        row["status"] = "completed" if res.completed else "failed"
        row["reason"] = "completed" if res.completed else f"stopped: {res.stop_reason}"
        row["variant"] = s.get("variant", "")
        sel = getattr(host.law, "selection", None)
        row["law"] = sel.representation if sel is not None else ""
    except FlightTimeout as exc:
        row["reason"] = str(exc)
    except UserInputError as exc:  # a named refusal (e.g. TrimError: no trim, with the band that trims)
        row["reason"] = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    except Exception as exc:  # noqa: BLE001 - what would be a traceback: recorded as 'error:', the run goes on
        msg = str(exc).splitlines()[0] if str(exc) else ""
        row["reason"] = f"error: {type(exc).__name__}: {msg}"
    finally:
        if CPU_LIMIT_S:
            signal.setitimer(signal.ITIMER_PROF, 0.0)
            signal.signal(signal.SIGPROF, old_handler)
    row["meets_targets"], row["target_miss"] = meets_targets(f.scenario, row)
    row["wall_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.process_time() - c0  # the worker's CPU: cruise search, load, identification, trim, flight
    return row


# ------------------------------------------------------------------------------------------------ the report
def fleet_report(spec: FleetSpec, table: pd.DataFrame) -> dict[str, Any]:
    """``fleet.json``: per aircraft its flights and whether it flies, the fraction of the fleet that flies, the
    failures with their reasons."""
    per: dict[str, Any] = {}
    kinds = dict(spec.kinds)
    for ac in spec.aircraft:
        g = table[table["aircraft"] == ac] if len(table) else table
        flights = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
                   for r in g.to_dict("records")]
        done = len(g) == sum(1 for f in spec.flights if f.aircraft == ac)
        flies = bool(done and len(g) and g["meets_targets"].astype(bool).all())
        why = [f"{r['flight']} ({r['condition']}): {r['target_miss'] or r['reason']}" for r in flights
               if not r.get("meets_targets")]
        per[ac] = {"kind": kinds.get(ac, ""), "flies": flies, "failures": why, "flights": flights}
    n = len(per)
    n_ok = sum(1 for v in per.values() if v["flies"])
    n_flights = int(len(table))
    return {"conditions": spec.conditions, "targets": TARGETS, "aircraft_count": n, "aircraft_flying": n_ok,
            "fraction_flying": n_ok / n if n else math.nan, "flights": n_flights,
            "flights_meeting_targets": int(table["meets_targets"].astype(bool).sum()) if n_flights else 0,
            "tracebacks": int(table["reason"].astype(str).str.startswith("error: ").sum()) if n_flights else 0,
            "completed_and_held_with_gamma_dev_over_0.5_deg": int(
                ((table["status"] == "completed") & table.get("held", False).astype(bool)
                 & (table.get("gamma_dev_deg", 0.0) > 0.5)).sum()) if n_flights else 0,
            "aircraft": per}


TABLE_COLUMNS: tuple[str, ...] = (
    "aircraft", "kind", "flight", "condition", "altitude_ft", "speed_kcas", "status", "held", "held_reason", "meets_targets",
    "gamma_per_bank", "altitude_dev_ft", "max_abs_beta_deg", "psi_dev_deg", "gamma_dev_deg", "max_abs_bank_deg",
    "law", "variant", "reason", "target_miss", "steps", "wall_s", "cpu_s",
)


def fleet_table(rows: dict[int, dict[str, Any]]) -> pd.DataFrame:
    """One row per flight, in :data:`TABLE_COLUMNS` order (a column a row lacks is empty)."""
    t = pd.DataFrame([rows[i] for i in sorted(rows)])
    for c in TABLE_COLUMNS:
        if c not in t.columns:
            t[c] = np.nan if c not in ("meets_targets", "held") else False
    return t[list(TABLE_COLUMNS)]


def format_table(report: dict[str, Any]) -> str:
    """The printed table: one line per aircraft (turn90 and climb at cruise first), then the verdict."""
    head = (f"{'aircraft':12s} {'kind':13s} {'cruise':>13s} {'t90 g/bank':>10s} {'alt ft':>7s} {'beta':>6s} "
            f"{'climb psi':>9s}  verdict")
    lines = [head]

    def fmt(v, spec):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)

    for ac, e in report["aircraft"].items():
        fl = e["flights"]
        t = next((r for r in fl if r["flight"] == "turn90" and r["condition"] == "cruise"), {})
        c = next((r for r in fl if r["flight"] == "climb" and r["condition"] == "cruise"), {})
        cond = (f"{fmt(t.get('altitude_ft') or c.get('altitude_ft'), '.0f')}/"
                f"{fmt(t.get('speed_kcas') or c.get('speed_kcas'), '.0f')}")
        verdict = "flies" if e["flies"] else ("FAILS: " + " | ".join(e["failures"]))
        lines.append(f"{ac:12s} {e['kind']:13s} {cond:>13s} {fmt(t.get('gamma_per_bank'), '.1e'):>10s} "
                     f"{fmt(t.get('altitude_dev_ft'), '.2f'):>7s} {fmt(t.get('max_abs_beta_deg'), '.3f'):>6s} "
                     f"{fmt(c.get('psi_dev_deg'), '.1e'):>9s}  {verdict}")
    lines.append(f"{report['aircraft_flying']}/{report['aircraft_count']} aircraft fly every flight within the "
                 f"targets ({100 * report['fraction_flying']:.0f} %); {report['flights_meeting_targets']}/"
                 f"{report['flights']} flights; tracebacks: {report['tracebacks']}; completed and held with gamma_dev "
                 f"> 0.5 deg: {report['completed_and_held_with_gamma_dev_over_0.5_deg']}")
    return "\n".join(lines)


def write_fleet_outputs(out: Path, spec: FleetSpec, rows: dict[int, dict[str, Any]]) -> dict[str, Any]:
    """``fleet.csv``, ``fleet.json``, ``fleet.png`` in ``out``; returns the report."""
    table = fleet_table(rows)
    table.to_csv(out / "fleet.csv", index=False)
    report = fleet_report(spec, table)
    (out / "fleet.json").write_text(json.dumps(report, indent=1, default=float))
    if len(table):
        from autopilot.campaign.plots import plot_fleet

        plot_fleet(table, out / "fleet.png", f"fleet ({spec.conditions}): {report['aircraft_flying']}/"
                   f"{report['aircraft_count']} aircraft within the targets", TARGETS)
    return report


def run_fleet(spec: FleetSpec, out_dir: str | Path, workers: int = 2, resume: bool = False,
              progress: bool = True) -> tuple[dict[str, Any], Path]:
    """Fly ``spec`` on the campaign runner (local workers) into ``out_dir``, then the fleet outputs."""
    from autopilot.campaign.runner import read_results, run_campaign

    res = run_campaign(spec, out_dir, workers=workers, backend="local", resume=resume, progress=progress)
    report = write_fleet_outputs(res.out_dir, spec, read_results(res.out_dir / "results.jsonl"))
    return report, res.out_dir
