"""Survey of the fleet: for each powered fixed-wing aircraft of the installed jsbsim package, its classification,
whether it loads, how it trims at its cruise condition (JSBSim's trim or ours), and whether turn90 flies there.

    nice -n 10 .venv/bin/python benchmarks/fleet_survey.py [--aircraft a,b,...] [--refresh] [--out FILE.json]

Prints one row per aircraft (refusals too) as it goes and a Markdown table at the end; ``--out`` writes the rows as
JSON. turn90 is the shipped scenario at the aircraft's cruise with the ground-track rate for 30 deg of bank
(what ``autopilot fly --aircraft NAME --scenario turn90`` flies). Sequential, one process: CPU is shared.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback


def survey_one(name: str, refresh: bool = False, fly: bool = True) -> dict:
    from autopilot.host import fleet_catalog, wiring
    from autopilot.host import flight
    from autopilot.host.jsbsim_adapter import FDM, quiet_stdout
    from autopilot.scenarios.flight_file import at_condition, load_scenario

    row: dict = {"aircraft": name}
    kind, reason = fleet_catalog.classify(name)
    row.update(kind=kind, reason=reason, configured=fleet_catalog.has_configuration(name))
    if kind not in fleet_catalog._xml.FIXED_WING_KINDS:
        row["outcome"] = f"refused: {reason}"
        return row
    t0 = time.perf_counter()
    try:
        with quiet_stdout():
            fdm = FDM(name)
        row.update(loads=True, variant=fdm.variant, created=len(fdm.created_properties),
                   bypassed=len(fdm.variant_info.meta.get("bypassed_feedback", [])),
                   fbw=bool(fdm.variant_info.meta.get("fbw")))
        with quiet_stdout():
            alt, v = fleet_catalog.cruise_condition(name, refresh=refresh)
        row.update(altitude_ft=alt, speed_kcas=v, cruise_s=round(time.perf_counter() - t0, 1))
        with quiet_stdout():
            tp = fdm.trim(alt, v, hint=False)
        row.update(trim=tp.method, alpha_deg=round(math.degrees(tp.alpha_rad), 2), throttle=round(tp.throttle_norm, 3))
        if fly:
            rate = fleet_catalog.bank_turn_rate_deg_s(v, alt, 30.0)
            plan = at_condition(load_scenario("turn90", name), alt, v, rate)
            t1 = time.perf_counter()
            with quiet_stdout():
                host = wiring.prepare(plan, fdm=fdm)
                res = flight.fly(host)
            s = res.summary
            row.update(law=type(host.law).__name__, completed=res.completed, stop=res.stop_reason,
                       bank_deg=round(s.get("max_abs_bank_deg", math.nan), 1),
                       gamma_per_bank=s.get("gamma_per_bank"), altitude_dev_ft=s.get("altitude_dev_ft"),
                       max_beta_deg=s.get("max_abs_beta_deg"), fly_s=round(time.perf_counter() - t1, 1))
        row["outcome"] = "ok" if row.get("completed", True) else f"stopped: {row['stop']}"
    except Exception as exc:  # noqa: BLE001 - a survey records every failure with its reason
        row["outcome"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:240]}"
        row["traceback"] = traceback.format_exc(limit=3) if not hasattr(exc, "reason") and \
            type(exc).__name__ not in ("UserInputError", "TrimError") else ""
    row["total_s"] = round(time.perf_counter() - t0, 1)
    return row


def _fmt(v, f="{:.2g}") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return f.format(v) if isinstance(v, float) else str(v)


def table(rows: list[dict]) -> str:
    head = ("aircraft", "kind", "loads", "cruise ft / KCAS", "trim", "turn90: bank, gamma/bank, alt dev ft, beta deg",
            "outcome")
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if r["kind"] not in ("piston-single", "piston-twin", "piston-multi", "turboprop", "jet-light",
                             "jet-transport", "fighter", "elevon-delta"):
            out.append(f"| {r['aircraft']} | {r['kind']} (refused) | | | | | {r['reason']} |")
            continue
        cruise = f"{r['altitude_ft']:g} / {r['speed_kcas']:g}" if "speed_kcas" in r else ""
        fl = (f"{_fmt(r.get('bank_deg'), '{:.1f}')}, {_fmt(r.get('gamma_per_bank'))}, "
              f"{_fmt(r.get('altitude_dev_ft'))}, {_fmt(r.get('max_beta_deg'))}") if "bank_deg" in r else ""
        name = r["aircraft"] + (" (configured)" if r.get("configured") else "")
        out.append(f"| {name} | {r['kind']} | {'yes' if r.get('loads') else 'no'} | {cruise} | {r.get('trim', '')} "
                   f"| {fl} | {r['outcome']} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--aircraft", default=None, help="comma-separated names (default: every package aircraft)")
    ap.add_argument("--refresh", action="store_true", help="recompute the cached cruise conditions")
    ap.add_argument("--no-fly", action="store_true", help="classification, load, cruise and trim only")
    ap.add_argument("--out", default=None, help="write the rows as JSON")
    args = ap.parse_args(argv)
    from autopilot.host import fleet_catalog

    names = args.aircraft.split(",") if args.aircraft else fleet_catalog.package_aircraft()
    rows = []
    for n in names:
        r = survey_one(n, args.refresh, not args.no_fly)
        rows.append(r)
        print(json.dumps({k: v for k, v in r.items() if k != "traceback"}), flush=True)
        if r.get("traceback"):
            print(r["traceback"], file=sys.stderr, flush=True)
    print(table(rows))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
