"""The coupling target's floor (issue 12): how low coupling_gamma_per_bank goes in moderate turbulence when the
flight's imperfections are removed one at a time, and when the law's gust-rejection bandwidth is pushed beyond
issue 13's margins; the trade curve of coupling p99 against the elevator loop's and the all-loop delay margin.

Every variant flies the same draws of ``runs/campaigns/turbulence_moderate.toml`` (turn90 and its straight twin,
body-axis host gusts, the decoupling law in its turbulence configuration: the aircraft's ``[autopilot.turbulence]``
keys included). A variant is ``ENV[+ENV...][@CH=SCALE,...]``:

* ``ENV``: ``base`` (the moderate file as it is), ``no_noise`` (sensor noise 0), ``no_delay`` (sensor delay 0),
  ``exact`` (derivative error 0), ``no_wind`` (wind 0), ``ideal`` (all four); ``no_ic`` (no initial-condition
  spread) can be added;
* ``@g=..,p=..,r=..``: the gamma error poles, psi error poles and sideslip-rudder poles multiplied by that scale
  (the direct law's own ``[autopilot.pole_schedule]`` mechanism, :mod:`autopilot.laws.direct.pole_schedule`: the
  aircraft's schedule times the scale, given to margins and flights as the same ``[autopilot]`` key). The
  schedule's allowed range (0.25-2) is widened in this study's processes only, to reach 3x.

For each (aircraft, scales) the margins at the flight file's trim (:func:`autopilot.margins.run.margins_at`'s
steps, ``robust=True``, the same ``[autopilot]`` table): elevator loop's phase and delay margin, all-loop delay
margin, and the gamma / psi error poles' radius that flew (geometric mean of the four moduli). Printed: one table row per aircraft and variant with
coupling p50 / p99 / max over the draws; written to ``runs/out/study_coupling_floor/`` (rows.csv, margins.csv,
summary.csv, floor_<aircraft>.png: coupling p99 against the elevator and all-loop delay margins, 0.002 and 0.1 s
marked). Run:

    nice -n 10 .venv/bin/python benchmarks/study_coupling_floor.py [--draws 25] [--aircraft c172p,f16,737]
        [--variants base,no_noise,no_delay,exact,no_wind,ideal] [--scales 1,1.25,1.5,2,3] [--channels g,gp]
        [--workers 2]

``--scales`` with ``--channels`` adds the sweep ``ENV@g=s`` (``g``), ``ENV@g=s,p=s`` (``gp``), ``ENV@p=s`` (``p``),
``ENV@r=s`` (``r``) for ENV in ``--sweep-envs`` (default ``base,ideal``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from study_gust_axes import FLIGHTS, MODERATE, ROOT, moderate_data  # noqa: E402  (the moderate campaign's flights, one source)
ENVS = ("base", "no_noise", "no_delay", "exact", "no_wind", "ideal", "no_ic")
CHANNEL_NAMES = {"g": "gamma", "p": "psi", "r": "rudder", "a": "airframe"}
OUT = ROOT / "runs/out/study_coupling_floor"


def parse_variant(v: str) -> tuple[tuple[str, ...], dict[str, float]]:
    """``ENV+ENV@g=1.5,p=1.5`` -> (("ENV", "ENV"), {"gamma": 1.5, "psi": 1.5})."""
    env, _, sc = v.partition("@")
    envs = tuple(env.split("+"))
    for e in envs:
        if e not in ENVS:
            raise SystemExit(f"variant {v!r}: environment {e!r}; allowed: {', '.join(ENVS)}")
    scales = {}
    for kv in filter(None, sc.split(",")):
        k, _, s = kv.partition("=")
        if k not in CHANNEL_NAMES:
            raise SystemExit(f"variant {v!r}: channel {k!r}; allowed: {', '.join(CHANNEL_NAMES)}")
        scales[CHANNEL_NAMES[k]] = float(s)
    return envs, scales


def spec_for(envs: tuple[str, ...], aircraft: list[str], draws: int, autopilot: str = "decoupling"):
    from autopilot.campaign.spec import parse_campaign

    data = moderate_data(aircraft, draws, autopilot, "study_coupling_floor")
    pt = data["perturbations"]
    pt["gust_axes"] = "body"
    for e in envs:
        if e in ("no_noise", "ideal"):
            pt["sensor_noise"] = {k: 0.0 for k in pt["sensor_noise"]}
        if e in ("no_delay", "ideal"):
            pt["sensor_delay_s"] = 0.0
        if e in ("exact", "ideal"):
            pt["derivative_error"] = 0.0
        if e in ("no_wind", "ideal"):
            pt["wind_kt"] = 0.0
        if e == "no_ic":
            pt["initial"] = {k: 0.0 for k in pt["initial"]}
    return parse_campaign(data, name=data["name"], source=str(MODERATE))


_CONSTANTS: dict = {}


def _law_constants(aircraft: str):
    """The direct law's ideal constants at the flight file's trim (nominal derivatives, turbulence configuration)."""
    if aircraft not in _CONSTANTS:
        from autopilot.host import wiring
        from autopilot.margins.run import law_choice, law_configs
        from autopilot.scenarios.flight_file import load_flight

        plan = load_flight(str(ROOT / FLIGHTS[aircraft]))
        host = wiring.prepare(plan, inner_loop=law_choice(None, True), **law_configs(plan, True))
        law = host.law
        for _ in range(10):
            if hasattr(law, "constants") and hasattr(law, "gains"):
                break
            law = getattr(law, "law", None) if hasattr(getattr(law, "law", None), "gains") else getattr(law, "inner")
        _CONSTANTS[aircraft] = law.constants
    return _CONSTANTS[aircraft]


def scaled_table(aircraft: str, scales: dict[str, float]) -> dict:
    """The ``[autopilot]`` keys for ``scales``: the aircraft's pole schedule (or none) multiplied by the gamma / psi /
    rudder scales; ``airframe``: the gamma error poles of :func:`autopilot.laws.direct.law.airframe_error_poles` at
    that omega (issue 13's pattern: the model's pitch poles kept, a double real pole at omega) in place of the
    aircraft's."""
    out_table = {}
    if "airframe" in scales:
        from autopilot.laws.direct.law import airframe_error_poles

        out_table["gamma_error_poles"] = [[float(z.real), float(z.imag)] for z in
                                          airframe_error_poles(_law_constants(aircraft), scales["airframe"])]
        scales = {k: v for k, v in scales.items() if k != "airframe"}
    if not scales or all(s == 1.0 for s in scales.values()):
        return out_table
    from autopilot.host import aircraft_law

    sched = dict(aircraft_law.aircraft_table(aircraft).get("pole_schedule") or {})
    knots = list(sched.get("qbar_psf", [1.0]))
    out = {"qbar_psf": [float(q) for q in knots]}
    for ch in ("gamma", "psi", "rudder", "autothrottle"):
        base = sched.get(ch, [1.0] * len(knots))
        s = scales.get(ch, 1.0)
        if ch in sched or s != 1.0:
            out[ch] = [float(b) * s for b in base]
    return {**out_table, "pole_schedule": out}


def _widen_schedule_range() -> None:
    from autopilot.laws.direct import pole_schedule

    pole_schedule.SCALE_RANGE = (0.1, 10.0)   # this study only: 3x the poles is beyond a schedule's redesign limit


_SCALES: dict[str, float] = {}


def _install_plan_hook() -> None:
    from autopilot.campaign import flights as F

    if hasattr(F, "_floor_orig_plan_for"):
        return
    F._floor_orig_plan_for = F.plan_for

    def plan_for(spec, d):
        plan = F._floor_orig_plan_for(spec, d)
        extra = scaled_table(plan.aircraft, _SCALES)
        return replace(plan, autopilot={**dict(plan.autopilot), **extra}) if extra else plan

    F.plan_for = plan_for


def _job(args):
    global _SCALES
    variant, aircraft, draws, index, autopilot = args
    from autopilot.campaign import flights as F

    _widen_schedule_range()
    _install_plan_hook()
    envs, _SCALES = parse_variant(variant)
    row = F.fly_job(spec_for(envs, aircraft, draws, autopilot), index)
    row["variant"] = variant
    row["aircraft"] = aircraft[index // draws]
    return row


def _gains_of(law):
    for _ in range(10):
        g = getattr(law, "gains", None)
        if g is not None and hasattr(g, "gamma_error_poles"):
            return g
        inner = getattr(law, "law", None)
        if inner is not None and hasattr(getattr(inner, "gains", None), "gamma_error_poles"):
            return inner.gains
        law = getattr(law, "inner", None)
        if law is None:
            return None
    return None


def margins_row(aircraft: str, scales: dict[str, float]) -> dict:
    """The margins of the turbulence configuration at the flight file's trim, with ``scales``."""
    from autopilot.host import wiring
    from autopilot.margins.analysis import margins
    from autopilot.margins.loop import loop_at_trim
    from autopilot.margins.run import law_choice, law_configs
    from autopilot.scenarios.flight_file import load_flight

    _widen_schedule_range()
    plan = load_flight(str(ROOT / FLIGHTS[aircraft]))
    plan = replace(plan, autopilot={**dict(plan.autopilot), **scaled_table(aircraft, scales)})
    row = {"aircraft": aircraft, **{f"scale_{k}": scales.get(k, 1.0) for k in ("gamma", "psi", "rudder")},
           "airframe_omega": scales.get("airframe", 0.0)}
    try:
        host = wiring.prepare(plan, inner_loop=law_choice(None, True), **law_configs(plan, True))
        g = _gains_of(host.law)
        if g is not None:
            # the radius as the README's gust_limit table gives it: the geometric mean of the poles' moduli
            row["gamma_radius_rad_s"] = float(np.prod([abs(complex(z)) for z in g.gamma_error_poles]) ** 0.25)
            row["psi_radius_rad_s"] = float(np.prod([abs(complex(z)) for z in g.psi_error_poles]) ** 0.25)
        m = margins(loop_at_trim(host))
        for a, lm in m.loops.items():
            row[f"{a}_pm_deg"] = lm.phase_margin_deg
            row[f"{a}_gm_db"] = min(lm.gain_margin_db, -lm.gain_reduction_margin_db)
            row[f"{a}_dm_s"] = lm.delay_margin_s
            row[f"{a}_wc_rad_s"] = float(lm.gain_crossover_rad_s[0]) if len(lm.gain_crossover_rad_s) else math.nan
        row["all_dm_s"] = m.simultaneous.delay_margin_s
        row["margins_status"] = "ok"
    except Exception as exc:  # noqa: BLE001 - an unstable closed loop at trim is a result of the sweep
        row["margins_status"] = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    return row


def _margins_job(args):
    return margins_row(*args)


def pct(x, q):
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.percentile(x, q)) if len(x) else math.nan


def summarize(df, mg):
    import pandas as pd

    out = []
    for (ac, v), g in df.groupby(["aircraft", "variant"], sort=False):
        ok = g[g.status == "completed"]
        c = ok.coupling_gamma_per_bank
        envs, scales = parse_variant(v)
        r = {"aircraft": ac, "variant": v, "completed": len(ok), "flown": len(g),
             "p50": pct(c, 50), "p99": pct(c, 99), "max": float(c.max()) if len(c) else math.nan,
             "twin_gamma_dev_p50": pct(ok.twin_gamma_dev_deg, 50),
             **{f"scale_{k}": scales.get(k, 1.0) for k in ("gamma", "psi", "rudder")},
             "airframe_omega": scales.get("airframe", 0.0)}
        m = mg[(mg.aircraft == ac) & (mg.scale_gamma == r["scale_gamma"]) & (mg.scale_psi == r["scale_psi"])
               & (mg.scale_rudder == r["scale_rudder"])] if len(mg) else mg
        if len(m) and "airframe_omega" in mg:
            m = m[m.airframe_omega == r["airframe_omega"]]
        if len(m):
            m = m.iloc[0]
            for k in ("gamma_radius_rad_s", "psi_radius_rad_s", "elevator_pm_deg", "elevator_dm_s",
                      "elevator_wc_rad_s", "aileron_dm_s", "rudder_dm_s", "all_dm_s", "margins_status"):
                r[k] = m.get(k, math.nan)
        out.append(r)
    return pd.DataFrame(out)


def plot(summary, aircraft: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summary[(summary.aircraft == aircraft) & summary.variant.str.contains("@|^base$|^ideal$", regex=True)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, col, name in ((axes[0], "elevator_dm_s", "elevator loop"), (axes[1], "all_dm_s", "all loops")):
        for env in sorted({v.split("@")[0] for v in s.variant}):
            for ch, mk in (("g", "o-"), ("gp", "s--"), ("p", "^:"), ("r", "v-.")):
                rows = []
                for _, r in s.iterrows():
                    e, _, sc = r.variant.partition("@")
                    if e != env:
                        continue
                    keys = "".join(kv.split("=")[0] for kv in sc.split(",") if kv)
                    if keys == ch or (not sc and ch in ("g", "gp")):
                        rows.append(r)
                if len(rows) < 2:
                    continue
                rows.sort(key=lambda r: r.scale_gamma * 10 + r.scale_psi + r.scale_rudder)
                x = [r[col] for r in rows]
                y = [r.p99 for r in rows]
                ax.plot(x, y, mk, label=f"{env}, scale {ch}")
                for r, xi, yi in zip(rows, x, y):
                    k = max(r.scale_gamma, r.scale_psi, r.scale_rudder)
                    ax.annotate(f"{k:g}x", (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.axhline(0.002, color="k", lw=0.8, ls=":")
        ax.axvline(0.1, color="r", lw=0.8, ls=":")
        ax.set_xlabel(f"{name} delay margin at trim, s")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("coupling_gamma_per_bank p99")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{aircraft}: moderate turbulence coupling p99 against the delay margin (target 0.002, 0.1 s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _phase(log, k: int) -> str:
    """Where sample ``k`` sits in the commanded turn, by the rate of the flight's psi reference (Eq. 31) against its
    max (the bank itself is gust-driven before the turn): before, entry (rising to 90 %), turn (>= 90 %), exit
    (falling from 90 % to 2 %), after."""
    r = np.abs(np.gradient(log.psi_ref_rad.to_numpy(), log.time_s.to_numpy()))
    m = r.max()
    on = np.flatnonzero(r > 0.02 * m)
    full = np.flatnonzero(r >= 0.9 * m)
    if k < on[0]:
        return "before"
    if k < full[0]:
        return "entry"
    if k <= full[-1]:
        return "turn"
    if k <= on[-1]:
        return "exit"
    return "after"


def _turn_span(log) -> tuple[float, float]:
    r = np.abs(np.gradient(log.psi_ref_rad.to_numpy(), log.time_s.to_numpy()))
    on = np.flatnonzero(r > 0.02 * r.max())
    return float(log.time_s.iloc[on[0]]), float(log.time_s.iloc[on[-1]])


def decompose_draw(variant: str, aircraft: list[str], draws: int, index: int, autopilot: str = "decoupling") -> dict:
    """Fly campaign job ``index`` of ``variant`` (turn and twin) with all gust components and with u, v, w alone
    (body axes; the others zeroed in the same series): when and in which phase the uvw max of |dgamma_turn -
    dgamma_twin| sits, each component's share at that time and its own max, and the state differences there."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    import study_gust_axes as G
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw as make_draw

    global _SCALES
    _widen_schedule_range()
    _install_plan_hook()
    envs, _SCALES = parse_variant(variant)
    spec = spec_for(envs, aircraft, draws, autopilot)
    if not hasattr(F, "_study_orig_gust_series"):
        F._study_orig_gust_series = F.gust_series
        F.gust_series = G._masked_series(F._study_orig_gust_series)
    d = make_draw(spec, index)
    di = spec.job(index)[0]
    logs = {}
    for comp in ("uvw", "u", "v", "w"):
        G._COMPONENTS = comp
        turn, _ = F.fly_one_draw(spec, di, autopilot=autopilot)
        twin, _ = F.fly_one_draw(spec, di, twin=True, autopilot=autopilot)
        a, b = turn.log, twin.log
        n = min(len(a), len(b))
        a, b = a.iloc[:n], b.iloc[:n]
        dg = (a.gamma_rad - a.gamma_ref_rad).to_numpy() - (b.gamma_rad - b.gamma_ref_rad).to_numpy()
        logs[comp] = (a, b, dg, turn.completed and twin.completed)
    a, b, dg, ok = logs["uvw"]
    k = int(np.argmax(np.abs(dg)))
    phi = a.phi_rad.to_numpy()
    bank = float(np.max(np.abs(phi)))
    row = {"aircraft": aircraft[index // draws], "variant": variant, "autopilot": autopilot, "index": index, "draw": di, "completed": ok,
           "coupling": float(np.abs(dg[k]) / bank), "t_max_s": float(a.time_s.iloc[k]), "phase": _phase(a, k),
           "bank_at_max_deg": math.degrees(phi[k]), "max_bank_deg": math.degrees(bank),
           "t_turn_on_s": _turn_span(a)[0], "t_turn_off_s": _turn_span(a)[1],
           "dvt_at_max_fps": float(a.vt_fps.iloc[k] - b.vt_fps.iloc[k]),
           "psi_at_max_deg": math.degrees(float(a.psi_rad.iloc[k])),
           "wind_kt": d.wind_speed_kt, "wind_from_deg": d.wind_from_deg,
           "twin_dgamma_at_max_deg": math.degrees(float((b.gamma_rad - b.gamma_ref_rad).iloc[k])),
           "one_minus_cos_twin_deg": math.degrees(float((1 - math.cos(phi[k])) * (b.gamma_rad - b.gamma_ref_rad).iloc[k]))}
    for c in ("u", "v", "w"):
        row[f"gust_{c}_at_max_fps"] = float(a[f"gust_{c}_fps"].iloc[k])
    for comp in ("u", "v", "w"):
        ac, bc, dgc, okc = logs[comp]
        kk = min(k, len(dgc) - 1)
        row[f"{comp}_at_t_max"] = float(dgc[kk] / bank)
        row[f"{comp}_coupling"] = float(np.max(np.abs(dgc)) / bank)
        kc = int(np.argmax(np.abs(dgc)))
        row[f"{comp}_phase"] = _phase(ac, kc)
        row[f"{comp}_t_max_s"] = float(ac.time_s.iloc[kc])
    row["uvw_at_t_max"] = float(dg[k] / bank)
    return row


def _decompose_job(args):
    return decompose_draw(*args)


def decompose(a) -> None:
    """The top draws of ``--decompose-variant`` in rows{tag}.csv, decomposed (:func:`decompose_draw`)."""
    import pandas as pd

    tag = f"_{a.tag}" if a.tag else ""
    df = pd.read_csv(OUT / f"rows{tag}.csv")
    aircraft = a.aircraft.split(",")
    jobs = []
    for ac in aircraft:
        g = df[(df.aircraft == ac) & (df.variant == a.decompose_variant)]
        g = g.sort_values("coupling_gamma_per_bank", ascending=False).head(a.decompose_top)
        jobs += [(a.decompose_variant, aircraft, a.draws, int(i), a.autopilot) for i in g["index"]]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(_decompose_job, jobs))
    out = pd.DataFrame(rows)
    out.to_csv(OUT / f"decompose{tag}_{a.autopilot}.csv", index=False)
    print("| aircraft | draw | coupling | t of max s (turn on-off) | phase | bank there deg | u / v / w at that t | "
          "u / v / w own max (phase) | gust u/v/w there fps | dVt turn-twin fps | psi deg, wind from deg @ kt |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for _, r in out.iterrows():
        print(f"| {r.aircraft} | {r.draw} | {r.coupling:.2g} | {r.t_max_s:.1f} ({r.t_turn_on_s:.1f}-{r.t_turn_off_s:.1f}) "
              f"| {r.phase} | {r.bank_at_max_deg:.0f} | {r.u_at_t_max:.2g} / {r.v_at_t_max:.2g} / {r.w_at_t_max:.2g} "
              f"| {r.u_coupling:.2g} ({r.u_phase}) / {r.v_coupling:.2g} ({r.v_phase}) / {r.w_coupling:.2g} "
              f"({r.w_phase}) | {r.gust_u_at_max_fps:.1f} / {r.gust_v_at_max_fps:.1f} / {r.gust_w_at_max_fps:.1f} "
              f"| {r.dvt_at_max_fps:.1f} | {r.psi_at_max_deg:.0f}, {r.wind_from_deg:.0f} @ {r.wind_kt:.1f} |")


LOOPS = ("elevator", "aileron", "rudder", "throttle")


def margins_met(m) -> tuple[bool, str]:
    """Issue 13's targets at trim (every loop >= 6 dB both ways, >= 45 deg, >= 0.1 s; all loops >= 0.1 s) on a
    margins.csv row: (met, the first shortfall)."""
    if m.get("margins_status") != "ok":
        return False, str(m.get("margins_status"))
    for a in LOOPS:
        if m[f"{a}_gm_db"] < 6.0:
            return False, f"{a} {m[f'{a}_gm_db']:.1f} dB"
        if m[f"{a}_pm_deg"] < 45.0:
            return False, f"{a} {m[f'{a}_pm_deg']:.1f} deg"
        if m[f"{a}_dm_s"] < 0.1:
            return False, f"{a} {m[f'{a}_dm_s']:.3f} s"
    if m["all_dm_s"] < 0.1:
        return False, f"all loops {m['all_dm_s']:.3f} s"
    return True, ""


def conclude(a) -> None:
    """Per aircraft from summary<tag>.csv and margins<tag>.csv (and --also tags): the base p99, the best p99 with
    the margins met, with them ignored (all flights completed), the idealised floor, and the gamma radius and
    delay margins where the base sweep crosses 0.002 (log-linear between the two scales around it)."""
    import pandas as pd

    tags = [a.tag] + [t for t in a.also.split(",") if t]
    sm = pd.concat([pd.read_csv(OUT / f"summary_{t}.csv") for t in tags], ignore_index=True)
    mg = pd.concat([pd.read_csv(OUT / f"margins_{t}.csv") for t in tags], ignore_index=True)
    for d in (sm, mg):
        if "airframe_omega" not in d:
            d["airframe_omega"] = 0.0
        d["airframe_omega"] = d["airframe_omega"].fillna(0.0)
    met = {}
    for _, m in mg.iterrows():
        met[(m.aircraft, m.scale_gamma, m.scale_psi, m.scale_rudder, m.airframe_omega)] = margins_met(m)
    key = lambda r: (r.aircraft, r.scale_gamma, r.scale_psi, r.scale_rudder, r.airframe_omega)  # noqa: E731
    sm["margins_met"] = [met.get(key(r), (False, "?"))[0] for _, r in sm.iterrows()]
    sm["shortfall"] = [met.get(key(r), (False, "?"))[1] for _, r in sm.iterrows()]
    sm = sm.drop_duplicates(["aircraft", "variant"])
    print("| aircraft | base p99 (p50) | best p99, margins met (variant) | best p99, margins ignored, all completed "
          "(variant; elevator / all-loop DM s) | idealised floor p99 (variant) | 0.002 crossed at (base sweep): "
          "gamma radius rad/s, elevator / all-loop DM s |")
    print("|---|---|---|---|---|---|")
    for ac in a.aircraft.split(","):
        g = sm[sm.aircraft == ac]
        if not len(g):
            continue
        full = g[g.completed == g.flown]
        basev = g[g.variant == "base"].iloc[0]
        env = full.variant.str.split("@").str[0]
        base_env = full[env == "base"]
        ok = base_env[base_env.margins_met]
        best_ok = ok.loc[ok.p99.idxmin()] if len(ok) else None
        best_any = base_env.loc[base_env.p99.idxmin()]
        ideal = full[env != "base"]
        best_ideal = ideal.loc[ideal.p99.idxmin()] if len(ideal) else None
        cross = "not crossed"
        for ch in ("g", "gp"):
            pts = [(1.0, basev)]
            for _, r in base_env.iterrows():
                sc = r.variant.partition("@")[2]
                if sc and "".join(kv.split("=")[0] for kv in sc.split(",")) == ch:
                    pts.append((r.scale_gamma, r))
            pts.sort(key=lambda t: t[0])
            for (s0, r0), (s1, r1) in zip(pts, pts[1:]):
                if r0.p99 > 0.002 >= r1.p99:
                    w = (math.log(r0.p99) - math.log(0.002)) / (math.log(r0.p99) - math.log(r1.p99))
                    lerp = lambda k: r0[k] + w * (r1[k] - r0[k])  # noqa: E731
                    cross = (f"{ch}: {lerp('gamma_radius_rad_s'):.2g} rad/s ({s0 + w * (s1 - s0):.2g}x), "
                             f"{lerp('elevator_dm_s'):.3f} / {lerp('all_dm_s'):.3f}")
                    break
            if cross != "not crossed":
                break
        fmt = lambda r: "-" if r is None else f"{r.p99:.2g} ({r.variant})"  # noqa: E731
        print(f"| {ac} | {basev.p99:.2g} ({basev.p50:.2g}) | {fmt(best_ok)} | {best_any.p99:.2g} ({best_any.variant}; "
              f"{best_any.elevator_dm_s:.3f} / {best_any.all_dm_s:.3f}) | {fmt(best_ideal)} | {cross} |")
    sm.to_csv(OUT / f"conclusion_{a.tag}.csv", index=False)
    if a.figure:
        plot_all(sm, a.aircraft.split(","), Path(a.figure))


def _sweep_key(variant: str) -> str:
    sc = variant.partition("@")[2]
    return "".join(kv.split("=")[0] for kv in sc.split(",") if kv)


def plot_all(sm, aircraft: list[str], path: Path) -> None:
    """One column per aircraft: coupling p99 (all flights completed) against the elevator loop's (top) and the
    all-loop (bottom) delay margin at trim, one curve per lever swept from the turbulence default (the large dot);
    0.002 and 0.1 s dotted, the idealised air's p99 at the default bandwidth dashed."""
    import matplotlib
    import pandas as pd

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = {"g": "gamma poles x", "gp": "gamma + psi poles x", "p": "psi poles x", "r": "rudder poles x",
             "a": "airframe pattern, omega"}
    fig, axes = plt.subplots(2, len(aircraft), figsize=(3.6 * len(aircraft), 6.4), sharey=True, squeeze=False)
    for j, ac in enumerate(aircraft):
        g = sm[(sm.aircraft == ac)]
        full = g[g.completed == g.flown]
        base = g[g.variant == "base"]
        ideal = g[g.variant == "ideal"]
        for i, col in enumerate(("elevator_dm_s", "all_dm_s")):
            ax = axes[i][j]
            for key, style in (("g", "o-"), ("gp", "s--"), ("p", "^:"), ("r", "v-."), ("a", "D-")):
                rows = full[(full.variant.str.startswith("base@")) & (full.variant.map(_sweep_key) == key)]
                if not len(rows):
                    continue
                val = rows.variant.str.partition("@")[2].str.split(",").str[0].str.split("=").str[1].astype(float)
                rows = rows.assign(v=val).sort_values("v")
                if key != "a" and len(base):
                    rows = pd.concat([base.assign(v=1.0), rows])
                ax.plot(rows[col], rows.p99, style, ms=4, label=names[key])
                for _, r in rows.iterrows():
                    ax.annotate(f"{r.v:g}", (r[col], r.p99), fontsize=6, xytext=(2, 2), textcoords="offset points")
            if len(base):
                ax.plot(base[col], base.p99, "ko", ms=8, mfc="none")
            if len(ideal):
                ax.axhline(float(ideal.p99.iloc[0]), color="g", ls="--", lw=0.8, label="idealised air, default poles")
            ax.axhline(0.002, color="k", ls=":", lw=0.8)
            ax.axvline(0.1, color="r", ls=":", lw=0.8)
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel(("elevator loop" if i == 0 else "all loops") + " delay margin, s")
            if i == 0:
                ax.set_title(ac)
        axes[0][0].set_ylabel("coupling_gamma_per_bank p99")
        axes[1][0].set_ylabel("coupling_gamma_per_bank p99")
    axes[0][0].legend(fontsize=6)
    fig.suptitle("Moderate turbulence (25 draws, body gusts): coupling p99 against the delay margin at trim; "
                 "target 0.002, margin 0.1 s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _refly_job(args):
    path, index = args
    from autopilot.campaign import flights as F
    from autopilot.campaign.spec import load_campaign

    return F.fly_job(load_campaign(path), index)


def refly(a) -> None:
    """Fly the jobs of campaign file ``--refly`` whose flight file is ``--refly-aircraft``'s (the same draws and job
    indices as the whole campaign) and print per autopilot: completed, coupling p50 / p99, altitude_dev p99."""
    import pandas as pd

    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(a.refly)
    target = str((ROOT / FLIGHTS[a.refly_aircraft]).resolve())
    k = [str(Path(f).resolve()) for f in spec.flights].index(target)
    jobs = [(a.refly, i) for i in range(spec.n_flights) if spec.job(i)[0] // spec.n_per_flight == k]
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(_refly_job, jobs))
    df = pd.DataFrame(rows)
    tag = f"_{a.tag}" if a.tag else ""
    df.to_csv(OUT / f"refly_{spec.name}_{a.refly_aircraft}{tag}.csv", index=False)
    print(f"{spec.name}: {a.refly_aircraft}, {len(jobs)} jobs")
    print("| autopilot | completed | coupling p50 / p99 | altitude_dev_ft p99 | twin gamma_dev p50 deg | stops |")
    print("|---|---|---|---|---|---|")
    for ap_name, g in df.groupby("autopilot", sort=False):
        ok = g[g.status == "completed"]
        stops = "; ".join(g[g.status == "failed"].reason.str[:60])
        print(f"| {ap_name} | {len(ok)}/{len(g)} | {pct(ok.get('coupling_gamma_per_bank', []), 50):.2g} / "
              f"{pct(ok.get('coupling_gamma_per_bank', []), 99):.2g} | {pct(ok.get('altitude_dev_ft', []), 99):.3g} | "
              f"{pct(ok.get('twin_gamma_dev_deg', []), 50):.2g} | {stops} |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=25)
    ap.add_argument("--aircraft", default="c172p,f16,737")
    ap.add_argument("--variants", default="base,no_noise,no_delay,exact,no_wind,ideal")
    ap.add_argument("--scales", default="")
    ap.add_argument("--channels", default="g,gp")
    ap.add_argument("--sweep-envs", default="base,ideal")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--autopilot", default="decoupling", help="decoupling or incremental (campaign autopilots)")
    ap.add_argument("--tag", default="", help="suffix of the output files (several runs side by side)")
    ap.add_argument("--decompose", action="store_true",
                    help="decompose the top draws of --decompose-variant in rows<tag>.csv (same --aircraft, --draws)")
    ap.add_argument("--decompose-variant", default="base")
    ap.add_argument("--decompose-top", type=int, default=3)
    ap.add_argument("--only", default="", help="fly only these of --aircraft (the draws stay those of the list)")
    ap.add_argument("--refly", default="", help="a campaign file: fly --refly-aircraft's jobs of it")
    ap.add_argument("--refly-aircraft", default="737")
    ap.add_argument("--summarize", action="store_true", help="summary<tag>.csv from the rows written so far")
    ap.add_argument("--conclude", action="store_true", help="the per-aircraft conclusion of summary<tag>.csv")
    ap.add_argument("--also", default="", help="with --conclude: more tags to read (e.g. levers)")
    ap.add_argument("--figure", default="", help="with --conclude: the all-aircraft figure here")
    a = ap.parse_args(argv)
    if a.conclude:
        return conclude(a)
    if a.refly:
        return refly(a)
    if a.summarize:
        import pandas as pd

        tag = f"_{a.tag}" if a.tag else ""
        summarize(pd.read_csv(OUT / f"rows{tag}.csv"), pd.read_csv(OUT / f"margins{tag}.csv")).to_csv(
            OUT / f"summary{tag}.csv", index=False)
        return None
    if a.decompose:
        return decompose(a)
    aircraft = a.aircraft.split(",")
    # variants separated by ";" where one has several channels (base@g=1.25,r=1.5), else by ","
    variants = [v for v in a.variants.split(";" if ";" in a.variants else ",") if v]
    for env in filter(None, a.sweep_envs.split(",")):
        for s in filter(None, a.scales.split(",")):
            for ch in filter(None, a.channels.split(",")):
                v = f"{env}@" + ",".join(f"{c}={s}" for c in ch)
                if float(s) == 1.0:
                    v = env
                if v not in variants:
                    variants.append(v)
    for v in variants:
        parse_variant(v)
    scale_sets = []
    for v in variants:
        sc = parse_variant(v)[1]
        key = tuple(sc.get(k, 1.0) for k in ("gamma", "psi", "rudder")) + (sc.get("airframe"),)
        if key not in scale_sets:
            scale_sets.append(key)
    mjobs = [(ac, {"gamma": k[0], "psi": k[1], "rudder": k[2], **({"airframe": k[3]} if k[3] else {})})
             for ac in aircraft for k in scale_sets]
    only = set(filter(None, a.only.split(",")))
    jobs = [(v, aircraft, a.draws, i, a.autopilot) for v in variants for i in range(a.draws * len(aircraft))
            if not only or aircraft[i // a.draws] in only]
    if only:
        mjobs = [j for j in mjobs if j[0] in only]
    t0 = time.perf_counter()
    import pandas as pd

    OUT.mkdir(parents=True, exist_ok=True)
    tag = f"_{a.tag}" if a.tag else ""
    with ProcessPoolExecutor(a.workers) as ex:
        mrows = list(ex.map(_margins_job, mjobs))
        mg = pd.DataFrame(mrows)
        mg.to_csv(OUT / f"margins{tag}.csv", index=False)
        rows = []
        # the rows written as they come (a run cut short keeps what it flew; the jobs go variant by variant)
        for row in ex.map(_job, jobs, chunksize=4):
            rows.append(row)
            if len(rows) % 25 == 0:
                pd.DataFrame(rows).to_csv(OUT / f"rows{tag}.csv", index=False)
    df = pd.DataFrame(rows)
    df.to_csv(OUT / f"rows{tag}.csv", index=False)
    summary = summarize(df, mg)
    summary.to_csv(OUT / f"summary{tag}.csv", index=False)
    print(f"{len(rows)} jobs (flight + twin each), {len(mrows)} margin points in {time.perf_counter() - t0:.0f} s; "
          f"{a.draws} draws per aircraft; autopilot {a.autopilot}; written to {OUT}")
    print("| aircraft | variant | completed | coupling p50 / p99 / max | twin gamma_dev p50 deg | gamma / psi radius "
          "rad/s | elevator PM deg, DM s | all-loop DM s |")
    print("|---|---|---|---|---|---|---|---|")
    for _, r in summary.iterrows():
        print(f"| {r.aircraft} | {r.variant} | {r.completed}/{r.flown} | {r.p50:.2g} / {r.p99:.2g} / {r['max']:.2g} "
              f"| {r.twin_gamma_dev_p50:.2g} | {r.get('gamma_radius_rad_s', math.nan):.3g} / "
              f"{r.get('psi_radius_rad_s', math.nan):.3g} | {r.get('elevator_pm_deg', math.nan):.1f}, "
              f"{r.get('elevator_dm_s', math.nan):.3f} | {r.get('all_dm_s', math.nan):.3f} |"
              + ("" if r.get("margins_status", "ok") == "ok" else f" {r.get('margins_status')}"))
    if a.scales:
        for ac in aircraft:
            plot(summary, ac, OUT / f"floor_{ac}{tag}.png")


if __name__ == "__main__":
    main()
