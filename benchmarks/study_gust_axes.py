"""What the turn-minus-twin gamma difference in turbulence is made of: the law's coupling or the gust's geometry.

Each draw of the moderate campaign's perturbations (``runs/campaigns/turbulence_moderate.toml``: 10 % derivative
errors, wind, sensor noise and delay, IC spread, moderate host Dryden gusts) is flown as the turn90 and its
straight twin (``twins``) in these variants, the same draws in every one:

* ``calm``: no gusts, everything else the same: the coupling the turn causes by itself;
* ``<axes>:<components>``: the gusts in ``ned`` (fixed, u along the initial track), ``path`` (u along the current
  track, level) or ``body`` axes (``gust_axes``), with all three components (``uvw``) or one alone (``u``, ``v``,
  ``w``; the others zeroed in the series before it is applied, so the one kept is the same as in ``uvw``).

Printed per aircraft and variant, over the draws: coupling_gamma_per_bank p50 / max and coupling_gamma_deg p50
(the turn-minus-twin gamma difference), and the twin's own gamma deviation p50 (the gust response). Run:

    nice -n 10 .venv/bin/python benchmarks/study_gust_axes.py [--draws 8] [--aircraft c172p,f16,737]
        [--autopilot decoupling|incremental] [--variants calm,ned:uvw,...] [--workers 2]
        [--tweak psi_radius_fraction=0.5,gamma_zero_fraction=0.45,bank_margin_deg=5,calm_speed_protection=1,
                 alpha_blend_tau_s=0.5,gamma_error_radius=3.5,gamma_error_zeta=0.7,no_turbulence_table=1]

``--tweak`` changes the direct law's robust configuration for a trial (the psi error-pole radius fraction
``PSI_RADIUS_FRACTION``, ``gamma_zero_fraction``, the bank protection's margin, the calm configuration's speed
protection instead of the turbulence one, the direct law's alpha blend, a configured aircraft's gamma error poles as
two pairs of that radius and damping, the aircraft's ``[autopilot.turbulence]`` keys left out); measured against the same twins. ``--aircraft NAME=FLIGHT.toml`` adds a
flight file under a name of its own (e.g. the f16 with ``inner_loop = "paper"``).

The component masking is done here (by wrapping :func:`autopilot.campaign.flights.gust_series` in the worker
processes); it is a study, not a campaign option.
"""

from __future__ import annotations

import argparse
import math
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FLIGHTS = {"c172p": "runs/compare/c172p_turn90.toml", "f16": "runs/turn90.toml", "737": "runs/737-turn90.toml",
           "T38": "runs/T38-turn90.toml", "c172x": "runs/compare/c172x_turn90.toml",
           "A320": "runs/fleet/A320-turn90.toml", "global5000": "runs/fleet/global5000-turn90.toml",
           "t6texan2": "runs/fleet/t6texan2-turn90.toml"}
VARIANTS = ("calm",) + tuple(f"{a}:{c}" for a in ("ned", "path", "body") for c in ("uvw", "u", "v", "w"))


MODERATE = ROOT / "runs/campaigns/turbulence_moderate.toml"


def moderate_data(aircraft: list[str], draws: int, autopilot: str, name: str) -> dict:
    """The moderate campaign file's table, flown by one ``autopilot`` on ``aircraft`` (``draws`` each) as ``name``."""
    data = tomllib.loads(MODERATE.read_text())
    data.pop("autopilots", None)
    data["autopilot"] = autopilot
    data["flights"] = [str(ROOT / FLIGHTS[a]) for a in aircraft]
    data["n_per_flight"] = draws
    data["name"] = name
    return data


def spec_for(variant: str, aircraft: list[str], draws: int, autopilot: str):
    from autopilot.campaign.spec import parse_campaign

    data = moderate_data(aircraft, draws, autopilot, f"study_gust_axes_{variant}")
    pt = data["perturbations"]
    if variant == "calm":
        pt["turbulence"] = "none"
    else:
        pt["gust_axes"] = variant.split(":")[0]
    return parse_campaign(data, name=data["name"], source=str(MODERATE))


_COMPONENTS = "uvw"


def _masked_series(orig):
    def gust_series(spec, d, plan, host):
        g = orig(spec, d, plan, host)
        u = g.u_fps if "u" in _COMPONENTS else np.zeros_like(g.u_fps)
        v = g.v_fps if "v" in _COMPONENTS else np.zeros_like(g.v_fps)
        w = g.down_fps if "w" in _COMPONENTS else np.zeros_like(g.down_fps)
        c, s = math.cos(math.radians(plan.heading_deg)), math.sin(math.radians(plan.heading_deg))
        return replace(g, u_fps=u, v_fps=v, down_fps=w, north_fps=c * u - s * v, east_fps=s * u + c * v)

    return gust_series


def _apply_tweaks(tweaks: dict[str, float]) -> None:
    from autopilot.laws.direct import law as direct_law
    from autopilot.laws.direct import six_dof

    if getattr(six_dof, "_study_tweaked", None) == tweaks:
        return
    if "psi_radius_fraction" in tweaks:
        direct_law.PSI_RADIUS_FRACTION = tweaks["psi_radius_fraction"]
    changes: dict = {}
    for key in ("gamma_zero_fraction", "alpha_blend_tau_s"):
        if key in tweaks:
            changes[key] = tweaks[key]
    if "bank_margin_deg" in tweaks:
        from autopilot.laws.common.track_fade import TrackFade

        changes["track_fade"] = TrackFade(bank_margin_deg=tweaks["bank_margin_deg"])
    if tweaks.get("calm_speed_protection"):
        from autopilot.laws.common.speed_protection import SpeedProtection

        changes["speed_protection"] = SpeedProtection()   # the calm configuration's, not the turbulence one
    if tweaks.get("no_turbulence_table"):
        # the aircraft's [autopilot.turbulence] keys left out (the turbulence configuration before them)
        from autopilot.host import aircraft_law

        aircraft_law.turbulence_table = lambda aircraft: {}
    if "gamma_error_radius" in tweaks:
        # the aircraft's configured gamma error poles (its config.toml [autopilot]) replaced by two pairs at this
        # radius and damping gamma_error_zeta (a trial of the turbulence configuration)
        from autopilot.host import aircraft_law

        r, z = tweaks["gamma_error_radius"], tweaks.get("gamma_error_zeta", 0.7)
        pair = [[-r * z, r * math.sqrt(1 - z * z)], [-r * z, -r * math.sqrt(1 - z * z)]]
        orig_table = aircraft_law.aircraft_table

        def aircraft_table(aircraft):
            t = orig_table(aircraft)
            return {**t, "gamma_error_poles": pair + pair} if t.get("inner_loop") == "direct" else t

        aircraft_law.aircraft_table = aircraft_table
    if changes:
        orig = six_dof.DirectHostConfig.robust.__func__

        def robust(cls, **kw):
            return orig(cls, **{**changes, **kw})

        six_dof.DirectHostConfig.robust = classmethod(robust)
    six_dof._study_tweaked = tweaks


def _job(args):
    variant, aircraft, draws, autopilot, index, tweaks = args
    global _COMPONENTS
    from autopilot.campaign import flights as F

    _apply_tweaks(tweaks)

    if not hasattr(F, "_study_orig_gust_series"):
        F._study_orig_gust_series = F.gust_series
        F.gust_series = _masked_series(F._study_orig_gust_series)
    _COMPONENTS = variant.split(":")[1] if ":" in variant else "uvw"
    spec = spec_for(variant, aircraft, draws, autopilot)
    row = F.fly_job(spec, index)
    row["variant"] = variant
    row["aircraft"] = aircraft[index // draws]   # the study's name (two flight files may fly one aircraft)
    return row


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=8)
    ap.add_argument("--aircraft", default="c172p,f16,737")
    ap.add_argument("--autopilot", default="decoupling")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="write the rows as CSV here")
    ap.add_argument("--tweak", default="", help="name=value,... (module docstring)")
    a = ap.parse_args(argv)
    tweaks = {k: float(v) for k, v in (kv.split("=") for kv in a.tweak.split(",") if kv)}
    aircraft = a.aircraft.split(",")
    for ac in aircraft:
        if "=" in ac:   # NAME=flight file (e.g. f16paper=runs/turn90_paper.toml)
            FLIGHTS[ac.split("=")[0]] = str(Path(ac.split("=")[1]).resolve())
    aircraft = [ac.split("=")[0] for ac in aircraft]
    variants = a.variants.split(",")
    jobs = [(v, aircraft, a.draws, a.autopilot, i, tweaks) for v in variants for i in range(a.draws * len(aircraft))]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(_job, jobs, chunksize=4))
    import pandas as pd

    df = pd.DataFrame(rows)
    if a.out:
        df.to_csv(a.out, index=False)
    print(f"{len(rows)} jobs (flight + twin each) in {time.perf_counter() - t0:.0f} s; autopilot {a.autopilot}, "
          f"{a.draws} draws per aircraft" + (f", tweaks {tweaks}" if tweaks else ""))
    print("| aircraft | variant | completed | coupling_gamma_per_bank p50 / max | coupling_gamma_deg p50 | "
          "twin gamma_dev_deg p50 |")
    print("|---|---|---|---|---|---|")
    for ac in aircraft:
        for v in variants:
            g = df[(df.aircraft == ac) & (df.variant == v)]
            ok = g[g.status == "completed"]
            c = ok.coupling_gamma_per_bank
            print(f"| {ac} | {v} | {len(ok)}/{len(g)} | {c.median():.2g} / {c.max():.2g} | "
                  f"{ok.coupling_gamma_deg.median():.2g} | {ok.twin_gamma_dev_deg.median():.2g} |")


if __name__ == "__main__":
    main()
