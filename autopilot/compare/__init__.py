"""The same flight with several autopilots, side by side: this autopilot, the classical baseline, and the
aircraft's own JSBSim autopilot where it ships one.

Rows (:data:`AUTOPILOTS`):

* ``decoupling``: this package's law as ``autopilot fly`` flies it (:func:`autopilot.host.wiring.prepare`: the
  flight file's choice, else the aircraft's configured law, e.g. the f16's direct law, else the zero-dynamics
  selection: the paper's two loops where Eq. 21's zero dynamics are stable, the direct law where they are not);
* ``classical``: :mod:`autopilot.laws.baseline.classical` (bank-to-heading, gamma PI with roll-to-pitch compensation, yaw
  damper, the same autothrottle);
* ``stock``: :mod:`autopilot.host.stock_autopilot` (JSBSim's own autopilot through ``ap/``; c172x only).

All rows fly the same flight file on the same airframe: the aircraft's configured variant (c172x: ``bare``, whose
generated FCS chains keep the stock autopilot's summing points), or ``variant`` (``original``: the stock FCS with
its actuator lag, bias and hysteresis, for every row). Every row is measured against the same Eq. 31 reference (the decoupling law's), so
``psi_dev_deg`` and ``gamma_dev_deg`` mean the same thing in each; ``altitude_dev_ft`` is |h - h_ref| with h_ref
the altitude of the commanded flight path.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from autopilot.errors import UserInputError
from autopilot.output import logs

AUTOPILOTS: tuple[str, ...] = ("decoupling", "classical", "stock")
TABLE_KEYS: tuple[str, ...] = (
    "altitude_dev_ft", "gamma_dev_deg", "gamma_per_bank", "psi_dev_deg", "psi_lag_s", "max_abs_bank_deg", "max_abs_beta_deg",
    "airspeed_dev_kt", "saturated_s", "completed", "stop_reason",
)
"""Columns of the printed table (``compare.json`` rows carry the whole summary)."""


@dataclass
class CompareResult:
    rows: list[dict[str, Any]]
    logs: dict[str, pd.DataFrame]
    skipped: dict[str, str]


def _fly(plan, kind: str, variant: str | None, reference):
    from autopilot.host import flight, stock_autopilot
    from autopilot.host.jsbsim_adapter import FDM

    if kind == "stock":
        host = stock_autopilot.prepare(plan, config=stock_autopilot.StockConfig(reference=reference)
                                       if reference else None, variant=variant)
    else:
        from autopilot.host import wiring

        fdm = FDM(plan.aircraft, variant=variant, dt_s=plan.dt_s)
        if kind == "classical":
            from autopilot.laws.baseline import classical

            cfg = classical.ClassicalConfig(reference=reference) if reference else classical.ClassicalConfig()
            host = flight.prepare(plan, fdm=fdm, law_factory=wiring.classical_factory(cfg))
        else:
            # the law ``autopilot fly`` flies: the flight file's choice, else the aircraft's configured law, else
            # the zero-dynamics selection (autopilot.host.aircraft_law)
            host = wiring.prepare(plan, fdm=fdm)
    return flight.fly(host), host


def with_altitude_deviation(log: pd.DataFrame) -> pd.DataFrame:
    """``log`` with ``h_dev_ft = h_ft - h_ref_ft`` (the overlay plot's altitude panel), in place; returns it."""
    log["h_dev_ft"] = log["h_ft"] - log["h_ref_ft"]
    return log


def compare_perturbed(plan, perturbations_path, autopilots: tuple[str, ...] = AUTOPILOTS, seed: int | None = None,
                      draw_index: int = 0) -> CompareResult:
    """:func:`compare` in the air of a campaign draw: the ``[perturbations]`` table of ``perturbations_path`` (a
    campaign file, or any TOML file with that table), draw ``draw_index`` of ``seed`` (default: the file's seed),
    every autopilot through the campaign's own flight runner (:func:`autopilot.campaign.flights.fly_draw`), so the
    rows fly the same gusts, wind, sensor noise and derivative errors as that campaign flight.
    ``incremental`` (the measured-acceleration form) may be asked for too."""
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw
    from autopilot.campaign.spec import AUTOPILOTS as CAMPAIGN_AUTOPILOTS
    from autopilot.campaign.spec import parse_campaign
    from autopilot.scenarios.flight_file import read_toml_file

    for a in autopilots:
        if a not in CAMPAIGN_AUTOPILOTS:
            raise UserInputError(f"autopilot {a!r} unknown; allowed: {', '.join(CAMPAIGN_AUTOPILOTS)}")
    if not plan.source:
        raise UserInputError("compare --perturbations needs a flight file on disk")
    data, p = read_toml_file(perturbations_path, "perturbations file")
    if not isinstance(draw_index, int) or draw_index < 0:
        raise UserInputError(f"--draw {draw_index!r}; allowed: an integer >= 0")
    spec = parse_campaign({"flights": [str(Path(plan.source).resolve())], "n_per_flight": draw_index + 1,
                           "seed": data.get("seed", 0) if seed is None else seed,
                           "perturbations": data.get("perturbations", {})}, name="compare", source=str(p))
    from dataclasses import replace

    spec = replace(spec, duration_s=plan.duration_s)   # --duration of the CLI (the flight file's otherwise)
    d = draw(spec, draw_index)
    fplan = F.plan_for(spec, d)
    kinds, skipped = _autopilots_to_fly(plan.aircraft, autopilots, CAMPAIGN_AUTOPILOTS)
    rows, logs = [], {}
    reference = None
    try:
        for kind in kinds:
            res, host = F.fly_draw(spec, d, fplan, kind, reference=reference)
            if kind == "decoupling":
                reference = host.law.config.reference_coefficients()
            row = {"autopilot": kind, **res.summary, "seed": spec.seed, "draw": draw_index}
            row["law"] = F.law_kind(host.law, kind)
            rows.append(row)
            logs[kind] = with_altitude_deviation(res.log)
    finally:
        if plan.aircraft in F._FDMS:  # noqa: SLF001 - the campaign's FDM cache: no wind or gusts left behind
            F._set_atmosphere(F._FDMS[plan.aircraft], None, False)  # noqa: SLF001
    if "decoupling" not in autopilots:
        rows = [r for r in rows if r["autopilot"] != "decoupling"]
        logs.pop("decoupling", None)
    return CompareResult(rows, logs, skipped)


def compare(plan, autopilots: tuple[str, ...] = AUTOPILOTS, variant: str | None = None) -> CompareResult:
    """Fly ``plan`` with each of ``autopilots`` (``stock`` is skipped, with the reason, where none ships).

    Parameters
    ----------
    plan : autopilot.scenarios.flight_file.FlightPlan
    autopilots : tuple of str
        From :data:`AUTOPILOTS`; ``decoupling`` is always flown first (its reference is everyone's).
    variant : {"original", "bare"} or None
        Airframe of every row; None: the aircraft's configured variant.
    """

    for a in autopilots:
        if a not in AUTOPILOTS:
            raise UserInputError(f"autopilot {a!r} unknown; allowed: {', '.join(AUTOPILOTS)}")
    kinds, skipped = _autopilots_to_fly(plan.aircraft, autopilots, AUTOPILOTS)
    rows, logs = [], {}
    reference = None
    from autopilot.campaign.flights import law_kind

    for kind in kinds:
        res, host = _fly(plan, kind, variant, reference)
        if kind == "decoupling":
            reference = host.law.config.reference_coefficients()
        row = {"autopilot": kind, **res.summary}
        row["law"] = law_kind(host.law, kind)
        rows.append(row)
        logs[kind] = with_altitude_deviation(res.log)
    if "decoupling" not in autopilots:
        rows = [r for r in rows if r["autopilot"] != "decoupling"]
        logs.pop("decoupling", None)
    return CompareResult(rows, logs, skipped)


def format_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a fixed-width text table (one row per autopilot)."""
    head = ["autopilot", "law", "variant"] + list(TABLE_KEYS)
    cells = [head]
    for r in rows:
        line = []
        for k in head:
            v = r.get(k, "")
            line.append(f"{v:.4g}" if isinstance(v, float) else str(v))
        cells.append(line)
    widths = [max(len(c[i]) for c in cells) for i in range(len(head))]
    return "\n".join("  ".join(c[i].ljust(widths[i]) for i in range(len(head))) for c in cells)


def write(result: CompareResult, plan, out_dir: str | Path) -> dict[str, Path]:
    """``compare.json`` (list of rows), ``compare.csv``, one log per autopilot and the overlay plot in ``out_dir``."""
    from autopilot.compare.plots import plot_overlay

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for stale in [f"log_{kind}.csv" for kind in AUTOPILOTS] + ["skipped.json"]:  # an earlier run's rows: replaced
        (out / stale).unlink(missing_ok=True)
    paths = {"json": out / "compare.json", "csv": out / "compare.csv", "plot": out / "compare.png"}
    paths["json"].write_text(json.dumps(result.rows, indent=1, default=float))
    pd.DataFrame(result.rows).to_csv(paths["csv"], index=False)
    for kind, log in result.logs.items():  # read with pd.read_parquet(out / f"log_{kind}.parquet")
        logs.write_log(log, out, degrees=False, stem=f"log_{kind}")
    (out / "flight.toml").write_text(plan.dumps())
    if result.skipped:
        (out / "skipped.json").write_text(json.dumps(result.skipped, indent=1))
    plot_overlay(result.logs, paths["plot"], f"{plan.name}: {plan.aircraft}")
    return paths


__all__ = ["compare", "compare_perturbed", "format_table", "write", "with_altitude_deviation", "AUTOPILOTS",
           "CompareResult"]


def _autopilots_to_fly(aircraft: str, asked, known) -> tuple[list[str], dict[str, str]]:
    """The autopilots of ``known`` to fly (ours always), in that order, and those skipped with the reason (the
    stock autopilot where JSBSim ships none for this aircraft)."""
    from autopilot.host import stock_autopilot
    from autopilot.host.jsbsim_adapter import resolve_config

    cfg = resolve_config(aircraft)
    skipped: dict[str, str] = {}
    kinds = [a for a in known if a in asked or a == "decoupling"]
    if "stock" in kinds and stock_autopilot.stock_autopilot_for(cfg.base) is None:
        kinds.remove("stock")
        skipped["stock"] = (f"JSBSim {cfg.base!r} ships no autopilot driven here (stock autopilots: "
                            f"{', '.join(sorted(stock_autopilot.STOCK_AUTOPILOTS))})")
    return kinds, skipped
