"""The law ``autopilot fly`` builds for an aircraft at a condition against the one the plugin builds when engaged at
the same trimmed condition (``autopilot.attach(fdm).engage()`` on the user's FGFDMExec trimmed there): every
parameter that differs (law class, selection, configuration, gains and poles, speed protection and its stall speed,
pole schedule scales, trim commands, limits, the pole rule's record), relative differences, and the engagement time.

    python benchmarks/compare_plugin_law.py [AIRCRAFT:ALT_FT:KCAS ...] [--fleet] [--turbulence] [--method=auto]

Default: c172p and f16 (configured), A320, t6texan2 and pa28 (not configured) at their fleet cruise conditions;
``--fleet``: every fleet aircraft at its cruise (:mod:`autopilot.host.fleet_catalog`).
``--turbulence``: the user's FDM in JSBSim's Milspec moderate turbulence, against the robust configuration (what a
campaign in turbulence flies, ``wiring.prepare(..., turbulence=True)`` with the robust bases). ``--method``: the
plugin's ``method`` (default ``central``; ``auto``: fly's own, the stored file at its condition).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import autopilot
from autopilot.conventions import KT_TO_FPS
from autopilot.scenarios.flight_file import FlightPlan

CASES = (("c172p", 4000.0, 100.0), ("f16", 10000.0, 400.0), ("A320", 30000.0, 300.0),
         ("t6texan2", 10000.0, 180.0), ("pa28", 5000.0, 105.0))


def flatten(obj, prefix: str = "", out: dict | None = None) -> dict:
    """Scalars of a (nested) dataclass / tuple of numbers, by dotted name."""
    out = {} if out is None else out
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            flatten(getattr(obj, f.name), f"{prefix}{f.name}.", out)
    elif isinstance(obj, (tuple, list)) and all(isinstance(v, (int, float, complex)) for v in obj):
        out[prefix[:-1]] = tuple(complex(v) for v in obj)
    elif isinstance(obj, list) and all(isinstance(v, list) and len(v) == 2 for v in obj):  # poles in a meta table
        out[prefix[:-1]] = tuple(complex(*v) for v in obj)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            flatten(v, f"{prefix}{k}.", out)
    else:
        out[prefix[:-1]] = obj
    return out


def parameters(law) -> dict:
    """What defines the law: class, configuration, poles, speed protection, schedule scales, trim, limits."""
    law = getattr(law, "inner", law)
    p: dict = {"class": type(law).__name__,
               "selection": getattr(getattr(law, "selection", None), "representation", None)}
    flatten(law.config, "config.", p)
    inner = getattr(law, "law", None)
    if inner is not None and hasattr(inner, "gains"):
        flatten(inner.gains, "gains.", p)
    for name in ("outer_gains", "k_q_s"):
        if hasattr(law, name):
            flatten(getattr(law, name), f"{name}.", p)
    sp = getattr(law, "_speed_protection", None)
    flatten(sp, "speed_protection(flies).", p) if sp is not None else p.update({"speed_protection(flies)": None})
    flatten(getattr(law, "pole_scales", None) or {}, "pole_scales.", p)
    for k in ("vt_fps", "gamma_rad", "alpha_rad", "qbar_psf", "stall_speed_fps", "phi_rad", "altitude_ft"):
        p[f"trim.{k}"] = getattr(law.trim, k)
    for axis, lim in zip(("elevator", "aileron", "rudder"), law.limits):
        flatten(lim, f"limits.{axis}.", p)
    meta = law.nominal.meta
    for k in sorted(meta):
        if k in ("pole_rule", "inner_loop", "alpha_dot", "alpha_blend_tau_s") or k.startswith(
                ("gamma_error", "psi_error", "autothrottle")):
            p[f"meta.{k}"] = meta[k]
    return p


def _differs(a, b, rel: float) -> tuple[bool, str]:
    if isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b):
        d = max((abs(x - y) / max(abs(x), 1e-12) for x, y in zip(a, b)), default=0.0)
        return d > rel, f"{100 * d:.2g} %"
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if a == b or (math.isinf(a) and a == b):
            return False, ""
        d = abs(a - b) / max(abs(a), 1e-12)
        return d > rel, f"{100 * d:.2g} %"
    return a != b, "differs" if a != b else ""


def show(x) -> str:
    if isinstance(x, tuple):
        return "(" + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if z.imag else f"{z.real:.4g}" for z in x) + ")"
    if isinstance(x, float):
        return f"{x:.6g}"
    s = str(x)
    return s if len(s) < 70 else s[:67] + "..."


def fly_law(aircraft: str, h_ft: float, kcas: float, turbulence: bool):
    from autopilot.host import wiring

    plan = FlightPlan(name="compare", aircraft=aircraft, duration_s=1.0, altitude_ft=h_ft, speed_kcas=kcas)
    kw = {}
    if turbulence:
        from autopilot.laws.direct.six_dof import DirectHostConfig
        from autopilot.laws.paper.six_dof import HostConfig

        kw = {"config": HostConfig.robust(), "direct_config": DirectHostConfig.robust(), "turbulence": True}
    t0 = time.perf_counter()
    host = wiring.prepare(plan, **kw)
    return host.law, time.perf_counter() - t0


def plugin_law(aircraft: str, h_ft: float, kcas: float, turbulence: bool, method: str = "central"):
    from autopilot.host.jsbsim_adapter import FDM

    # the project's variant (the bare airframe where the stock FCS has feedback: the f16), so that both laws are
    # built on the same airframe; the user's session is its FGFDMExec (IC, engine, run_ic, JSBSim's do_trim), handed
    # in as the adapter (FDM.wrap of a variant's exec would describe the package's own model: the f22's surface
    # ranges are those of its FCS there)
    user = FDM(aircraft)
    fdm = user.raw
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"], fdm["ic/gamma-deg"], fdm["ic/psi-true-deg"] = h_ft, kcas, 0.0, 0.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    try:
        fdm.do_trim(1)
    except Exception:  # noqa: BLE001 - JSBSim's own trim fails on some (L410, c310, f22, ...): the project's trim
        print(f"  ({aircraft}: JSBSim's do_trim failed; the user's FDM trimmed by the adapter's FDM.trim instead)")
        user = FDM(aircraft)
        user.trim(h_ft, kcas, 0.0, 0.0)
        fdm = user.raw
    if turbulence:
        fdm["atmosphere/turb-type"] = 3
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = 30.0 * KT_TO_FPS  # a campaign's moderate
        fdm["atmosphere/turbulence/milspec/severity"] = 4
    ap = autopilot.attach(user, method=method)
    t0 = time.perf_counter()
    if not ap.engage():
        raise SystemExit(f"{aircraft}: {ap.status_reason}")
    return ap.law, time.perf_counter() - t0, ap


def main(argv: list[str]) -> None:
    turbulence = "--turbulence" in argv
    method = next((a.split("=", 1)[1] for a in argv if a.startswith("--method=")), "central")
    args = [a for a in argv if not a.startswith("--")]
    cases = [(a.split(":")[0], float(a.split(":")[1]), float(a.split(":")[2])) for a in args] or CASES
    fleet = "--fleet" in argv
    if fleet:
        from autopilot.host.fleet_catalog import cruise_condition, fleet_aircraft

        cases = []
        for name in fleet_aircraft():
            try:
                cases.append((name, *cruise_condition(name)))
            except Exception as exc:  # noqa: BLE001 - an aircraft without a cruise condition is reported, not compared
                print(f"-- {name}: no cruise condition ({str(exc).splitlines()[0][:100]})")
    same = []
    for aircraft, h, v in cases:
        try:
            lf, tf = fly_law(aircraft, h, v, turbulence)
            lf = getattr(lf, "inner", lf)
            lp, tp, ap = plugin_law(aircraft, h, v, turbulence, method)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - reported per aircraft
            print(f"-- {aircraft} {h:g} ft {v:g} KCAS: {type(exc).__name__}: {str(exc).splitlines()[0][:140]}")
            continue
        pf, pp = parameters(lf), parameters(lp)
        print(f"== {aircraft} {h:g} ft {v:g} KCAS{' turbulence' if turbulence else ''}: fly {pf['class']} "
              f"(prepare {tf:.2f} s), plugin {pp['class']} (engage {tp:.2f} s, identification "
              f"{ap.identify_s[0]:.2f} s)")
        n = 0
        for key in sorted(set(pf) | set(pp)):
            a, b = pf.get(key, "<absent>"), pp.get(key, "<absent>")
            bad, how = _differs(a, b, 0.02)
            # the trim's bank preset is None in the plugin by design (not a trim: engagement offsets), its gamma the
            # measured one (a trim residual, 1e-7 rad)
            if bad and key not in ("trim.phi_rad", "trim.gamma_rad"):
                n += 1
                print(f"  {key:45s} fly {show(a):34s} plugin {show(b):34s} {how}")
        worst, wkey = 0.0, ""
        for key in set(pf) & set(pp):
            a, b = pf[key], pp[key]
            if key.startswith("trim.") or isinstance(a, (bool, str)) or a is None or b is None:
                continue  # the trim commands: the measured state of the user's trim (alpha below), not the law's
            if isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b):
                d = max((abs(x - y) / max(abs(x), 1e-12) for x, y in zip(a, b)), default=0.0)
            elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and a != b:
                d = abs(a - b) / max(abs(a), 1e-12)
            else:
                continue
            if d > worst:
                worst, wkey = d, key
        same_d = all(getattr(lf.nominal, k) == getattr(lp.nominal, k) for k in lf.nominal.field_names())
        if n == 0 and worst < 0.01:
            same.append(aircraft)
        da = abs(pp["trim.alpha_rad"] - pf["trim.alpha_rad"]) / max(abs(pf["trim.alpha_rad"]), 1e-12)
        print(f"  {n} parameters differ by more than 2 % (of {len(set(pf) | set(pp))}); largest difference of the law's "
              f"{worst:.2g} ({wkey or '-'}); trim alpha {da:.2g}; derivatives identical: {same_d}; stall speed fly "
              f"{pf['trim.stall_speed_fps']:.2f} / plugin {pp['trim.stall_speed_fps']:.2f} ft/s; "
              f"{getattr(ap, 'configuration', '(no configuration attribute)')}")
        sys.stdout.flush()
    print(f"the same law (no parameter > 2 % off, the largest < 1 %) on {len(same)} of {len(cases)}")


if __name__ == "__main__":
    main(sys.argv[1:])
