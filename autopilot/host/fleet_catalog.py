"""The fleet: every powered fixed-wing aircraft of the installed jsbsim package, and where each one cruises.

Stable API (used by ``autopilot fleet`` and the fleet tests):

``fleet_aircraft() -> list[str]``
    Powered fixed-wing aircraft of the installed jsbsim package, classified from their own XML (about 40 at
    jsbsim 1.3.3), sorted by name. Project configurations (``jsbsim_models/<name>/``) are not excluded; use
    :func:`has_configuration` to tell them apart (the fleet figures are for aircraft that have none).
``classify(name) -> (kind, reason)``
    ``kind`` is one of :data:`autopilot.host.aircraft_xml.FIXED_WING_KINDS` (``piston-single``, ``piston-twin``,
    ``piston-multi``, ``turboprop``, ``jet-light``, ``jet-transport``, ``fighter``, ``elevon-delta``) or a refusal
    (``glider``, ``rotorcraft``, ``airship``, ``balloon``, ``launch-vehicle``, ``store``, ``paraglider``,
    ``ornithopter``); ``reason`` is one line naming the evidence in the XML. The rule is in
    :mod:`autopilot.host.aircraft_xml`.
``cruise_condition(name) -> (altitude_ft, speed_kcas)``
    The aircraft's own cruise, found from its trimmable envelope by :data:`CRUISE_RULE` (cached per XML hash).
``bank_turn_rate_deg_s(speed_kcas, altitude_ft, bank_deg=30) -> float``
    The ground-track rate of a level turn at that bank (the fleet's turn rate for about 30 deg of bank).

A shipped scenario at a fleet aircraft's cruise: ``autopilot.scenarios.flight_file.at_condition(load_scenario(s,
name), *cruise_condition(name), bank_turn_rate_deg_s(speed, altitude))`` (what ``autopilot fly --aircraft NAME
--scenario S`` flies; ``benchmarks/fleet_survey.py`` does it for the whole fleet).

Any fleet aircraft loads with ``FDM(name)`` and flies with ``autopilot.host.wiring.prepare`` without a
``jsbsim_models/<name>/`` folder: effectors, engines, external properties and the bare airframe are discovered
when it loads (:class:`autopilot.host.jsbsim_adapter.FDM`).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

from autopilot.conventions import G_FTPS2, rough_tas_fps
from autopilot.errors import TrimError, UserInputError
from autopilot.host import aircraft_xml as _xml
from autopilot.host import variants as _variants

CRUISE_RULE = """\
Cruise condition of a fleet aircraft (documented rule, version 4):
1. Start altitude by kind: piston-single 5000 ft, piston-twin 8000, piston-multi 10000, turboprop 12000,
   jet-light 15000, fighter 20000, jet-transport 30000, elevon-delta 35000 ft.
2. At that altitude, trim straight (zero sideslip, the bank free) at the speeds of the fleet scan (45-480 KCAS, about 15 % apart; JSBSim's
   trim, else our least-squares trim; ours only for constant-speed propellers). The trimmable band is [v_min, v_max] of the speeds that trim with
   alpha <= 12 deg. If fewer than three speeds trim, or none with a throttle at or below 0.85 (no power margin
   there), try 0.6 times the altitude (down to 2000 ft); if none qualifies, take the altitude with the most
   trimmed speeds.
3. Preferred speed: the speed where the trimmed throttle reaches 0.75 (linear between scan speeds), capped at the
   top of the band and at Mach 0.85 (jets), 0.6 (turboprops) or 0.45 (pistons), floored at 1.3 v_min; rounded to
   5 KCAS.
4. Thrust margin (the scenarios' needs): at the altitude the climb ends, h + V sin(3 deg) 28 s (25 s at 3 deg
   after the 6-s ramp), a level trim, the throttle to full and the engines marched at the frozen airframe (2-8 s):
   the along-path acceleration gives the steady climb angle at full throttle, sin(gamma_full) = (T_max - D) / W.
   The speed is accepted when gamma_full >= 3 deg (the climb scenario's gamma) and >= the climb angle that pays
   for a 30-deg-bank level turn's extra drag, asin((D(V sqrt(cos 30 deg)) / cos 30 deg - D(V)) / W) (the turn
   at V flies the lift coefficient of level flight at V sqrt(cos 30 deg); both drags from level trims at h).
   Tried: the preferred speed, then the band's speeds strictly inside the band and at least 1.3 v_min,
   nearest the preferred speed first. None at this altitude: the next altitude of
   step 2 (0.6 times, down to 2000 ft) with a band. None anywhere: the speed measured with the most margin,
   recorded as without margin (the flight then stops with its reason); nothing measured (no altitude with a
   qualifying band): the preferred speed at the altitude with the most trimmed speeds.
"""

_START_ALT_FT = {"piston-single": 5000.0, "piston-twin": 8000.0, "piston-multi": 10000.0, "turboprop": 12000.0,
                 "jet-light": 15000.0, "fighter": 20000.0, "jet-transport": 30000.0, "elevon-delta": 35000.0}
_MACH_CAP = {"piston-single": 0.45, "piston-twin": 0.45, "piston-multi": 0.45, "turboprop": 0.6}
_CRUISE_THROTTLE = 0.75
_ALPHA_MAX_DEG = 12.0
_ALT_THROTTLE_MAX = 0.85
_RULE_VERSION = 6  # the cache key: v4 of the rule with the engine set-up of fleet-power (5), the thrust margin at the trim's bank (6)
_CLIMB_MARGIN_DEG = 3.0
"""Full-throttle climb angle a cruise speed must give (the climb scenario's gamma, deg)."""
CLIMB_HOLD_S = 28.0
"""Time at the climb's gamma counted for its altitude gain (the fleet climb: 25 s at 3 deg after a 6-s ramp)."""
_TURN_BANK_DEG = 30.0


def _root() -> Path:
    from autopilot.host.jsbsim_adapter import jsbsim_root_dir

    return jsbsim_root_dir()


def classify(name: str) -> tuple[str, str]:
    """``(kind, reason)`` of a package aircraft from its own XML (see the module docstring).

    Raises
    ------
    UserInputError
        ``name`` is not an aircraft folder of the installed jsbsim package (close names listed).
    """
    root = _root()
    if not (root / "aircraft" / str(name) / f"{name}.xml").is_file():
        raise _variants.unknown_aircraft_error(str(name), root)
    try:
        return _xml.classify_xml(_xml.read(name, root))
    except Exception as exc:  # noqa: BLE001 - an XML the package ships broken
        return "unreadable", f"XML not readable: {type(exc).__name__}: {exc}"


def package_aircraft() -> list[str]:
    """Every aircraft folder of the installed jsbsim package."""
    return list(_variants.package_aircraft_names(_root()))


def fleet_aircraft() -> list[str]:
    """Powered fixed-wing aircraft of the installed jsbsim package, classified from their own XML, by name."""
    return [n for n in package_aircraft() if classify(n)[0] in _xml.FIXED_WING_KINDS]


def has_configuration(name: str) -> bool:
    """True when ``jsbsim_models/<name>/config.toml`` exists (a documented override, not a fleet figure)."""
    return (_variants.MODELS_DIR / name / "config.toml").is_file()


def bank_turn_rate_deg_s(speed_kcas: float, altitude_ft: float, bank_deg: float = 30.0) -> float:
    """Ground-track rate (deg/s) of a level turn at ``bank_deg`` (psi_dot = g tan(phi) / V, V the true airspeed
    from the standard atmosphere below 36089 ft)."""
    vt_fps = rough_tas_fps(altitude_ft, speed_kcas)
    return math.degrees(G_FTPS2 * math.tan(math.radians(bank_deg)) / vt_fps)


def _cache_path(name: str) -> Path:
    root = _root()
    h = hashlib.sha256((root / "aircraft" / name / f"{name}.xml").read_bytes())
    h.update(f"cruise v{_RULE_VERSION}".encode())
    return _variants.CACHE_DIR / f"cruise-{name}-{h.hexdigest()[:16]}.json"


def envelope(name: str, altitude_ft: float, fdm=None) -> list[dict]:
    """Wings-level trims over the fleet speed scan at ``altitude_ft``: ``[{speed_kcas, alpha_deg, throttle,
    method}]`` of the speeds that trim with alpha <= 12 deg (the scan stops two failed speeds above the band)."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = fdm or FDM(name)
    out = []
    misses = 0
    for v in _variants.FLEET_TRIM_SCAN_KCAS:
        if out and misses >= 2:  # two speeds above the band failed: the band has ended
            break
        p = fdm._trim_any(altitude_ft, v, 0.0, jsbsim_trim=not fdm._governed_propeller())
        if p is None or math.degrees(p.alpha_rad) > _ALPHA_MAX_DEG:
            misses += 1 if out else 0
            continue
        misses = 0
        out.append({"speed_kcas": v, "alpha_deg": math.degrees(p.alpha_rad), "throttle": p.throttle_norm,
                    "method": p.method, "mach": p.mach})
    return out


def preferred_speed(band: list[dict], kind: str) -> float:
    """Step 3 of :data:`CRUISE_RULE`: the speed (KCAS, a multiple of 5) where the band's trimmed throttle reaches
    0.75, capped at the band's top and the kind's Mach cap, floored at 1.3 v_min. ``band`` is :func:`envelope`'s
    list (speed_kcas, throttle, mach), sorted by speed, not empty."""
    v_min, v_max = band[0]["speed_kcas"], band[-1]["speed_kcas"]
    v = v_max
    for a, b in zip(band, band[1:]):
        if a["throttle"] <= _CRUISE_THROTTLE <= b["throttle"] and b["throttle"] > a["throttle"]:
            w = (_CRUISE_THROTTLE - a["throttle"]) / (b["throttle"] - a["throttle"])
            v = a["speed_kcas"] + w * (b["speed_kcas"] - a["speed_kcas"])
            break
    else:
        if band[0]["throttle"] > _CRUISE_THROTTLE:
            v = v_min
    mach_cap = _MACH_CAP.get(kind, 0.85)
    for p in band:  # KCAS of the Mach cap from the scan's own Mach numbers (CAS/Mach is nearly constant at h)
        if p["mach"] > mach_cap:
            v = min(v, p["speed_kcas"] * mach_cap / p["mach"])
            break
    v = max(min(v, v_max), min(1.3 * v_min, v_max))
    return 5.0 * round(v / 5.0)


def turn_need_deg(drag_lbs: float, drag_at_turn_cl_lbs: float, weight_lbs: float,
                  bank_deg: float = _TURN_BANK_DEG) -> float:
    """The full-throttle climb angle (deg) that pays for a level turn at ``bank_deg``: the turn at V flies the lift
    coefficient of level flight at V sqrt(cos(bank)), so its drag is ``D(V sqrt(cos bank)) / cos(bank)`` (both
    measured by level trims); the extra over level flight at V, over the weight, is ``sin(gamma)``."""
    extra = drag_at_turn_cl_lbs / math.cos(math.radians(bank_deg)) - drag_lbs
    return math.degrees(math.asin(max(-1.0, min(1.0, extra / max(weight_lbs, 1e-6)))))


def required_climb_deg(turn_need: float) -> float:
    """Step 4 of :data:`CRUISE_RULE`: the full-throttle climb angle (deg) a cruise speed must give, the larger of
    the climb scenario's 3 deg and what the 30-deg-bank turn needs (:func:`turn_need_deg`)."""
    return max(_CLIMB_MARGIN_DEG, float(turn_need))


def margin_candidates(band: list[dict], v_pref: float) -> list[float]:
    """Speeds step 4 tries at one altitude: ``v_pref``, then the band's scan speeds strictly inside the band and
    at least 1.3 v_min, nearest ``v_pref`` first."""
    v_min, v_max = band[0]["speed_kcas"], band[-1]["speed_kcas"]
    inside = [p["speed_kcas"] for p in band if v_min < p["speed_kcas"] < v_max
              and p["speed_kcas"] >= min(1.3 * v_min, v_max) and p["speed_kcas"] != v_pref]
    return [v_pref] + sorted(inside, key=lambda v: (abs(v - v_pref), v))


def _band_qualifies(band: list[dict]) -> bool:
    return len(band) >= 3 and min(p["throttle"] for p in band) <= _ALT_THROTTLE_MAX


def choose_cruise(kind: str, envelope_at, margin_at) -> dict:
    """:data:`CRUISE_RULE` over two measurements, for any aircraft (pure; the JSBSim side is in
    :func:`cruise_condition`).

    Parameters
    ----------
    kind : str
        The aircraft's kind (start altitude, Mach cap).
    envelope_at : callable
        ``envelope_at(altitude_ft) -> band`` as :func:`envelope` returns it.
    margin_at : callable
        ``margin_at(altitude_ft, speed_kcas) -> (gamma_full_deg, turn_need_deg)``, or None where the level trim
        fails.

    Returns
    -------
    dict
        ``altitude_ft``, ``speed_kcas``, ``band_kcas``, ``envelope`` (the chosen altitude's band), ``tried``
        (altitude, band size), ``margins`` (every speed tried: altitude, speed, gamma_full_deg, required_deg, ok),
        ``thrust_margin`` (True when step 4 accepted the speed).

    Raises
    ------
    UserInputError
        No altitude of the rule has a trimmable band (``tried`` named).
    """
    h = _START_ALT_FT[kind]
    tried, bands, margins = [], {}, []
    first = None  # step 2's altitude (version 2 stopped here)
    while True:
        band = envelope_at(h)
        tried.append((h, len(band)))
        bands[h] = band
        if _band_qualifies(band):
            first = h if first is None else first
            v_pref = preferred_speed(band, kind)
            for v in margin_candidates(band, v_pref):
                m = margin_at(h, v)
                if m is None:
                    margins.append({"altitude_ft": h, "speed_kcas": v, "gamma_full_deg": None, "ok": False})
                    continue
                need = required_climb_deg(m[1])
                ok = m[0] >= need
                margins.append({"altitude_ft": h, "speed_kcas": v, "gamma_full_deg": round(m[0], 3),
                                "turn_need_deg": round(m[1], 3), "required_deg": round(need, 3), "ok": ok})
                if ok:
                    return {"altitude_ft": h, "speed_kcas": v, "band_kcas": [band[0]["speed_kcas"],
                            band[-1]["speed_kcas"]], "envelope": band, "tried": tried, "margins": margins,
                            "thrust_margin": True}
        if h <= 2000.0:
            break
        h = max(2000.0, round(0.6 * h, -2))
    # no speed with the thrust margin: the one measured with the most, recorded as without margin
    best = max((m for m in margins if m["gamma_full_deg"] is not None), key=lambda m: m["gamma_full_deg"],
               default=None)
    if best is not None:
        band = bands[best["altitude_ft"]]
        return {"altitude_ft": best["altitude_ft"], "speed_kcas": best["speed_kcas"],
                "band_kcas": [band[0]["speed_kcas"], band[-1]["speed_kcas"]], "envelope": band, "tried": tried,
                "margins": margins, "thrust_margin": False}
    # nothing measured (no band qualified): version 2's choice
    if first is not None:
        h = first
    else:  # no altitude met the rule: the one with the most trimmed speeds (then the lowest throttle)
        h = max(bands, key=lambda a: (len(bands[a]), -min((p["throttle"] for p in bands[a]), default=9.0)))
    band = bands[h]
    if not band:
        raise UserInputError(f"no trimmable band at {', '.join(f'{a:g}' for a, _ in tried)} ft; no cruise condition")
    v = preferred_speed(band, kind)
    if not any(m["altitude_ft"] == h and m["speed_kcas"] == v and m["gamma_full_deg"] is not None
               for m in margins) and margin_at(h, v) is None:
        v = min((p["speed_kcas"] for p in band), key=lambda s: abs(s - v))
    return {"altitude_ft": h, "speed_kcas": v, "band_kcas": [band[0]["speed_kcas"], band[-1]["speed_kcas"]],
            "envelope": band, "tried": tried, "margins": margins, "thrust_margin": False}


def thrust_margin(fdm, altitude_ft: float, speed_kcas: float) -> tuple[float, float] | None:
    """Step 4's measurement: ``(gamma_full_deg, turn_need_deg)``, or None where a straight-flight trim fails.

    ``gamma_full_deg`` is the steady climb angle at full throttle at ``speed_kcas`` at the altitude the climb
    scenario ends at, ``altitude_ft + V sin(3 deg) * CLIMB_HOLD_S`` (the engines lapse on the way up: A320 at
    30000 ft / 260 KCAS 3.04 deg, 2.85 at 31000 ft, where its climb was not held). There, after a straight trim (zero sideslip, the bank free),
    the throttle goes to full and the engines are marched at the frozen airframe (``FDM._relax_engines``: rpm,
    governors, spools settle in real time, 2-8 s); the body accelerations at the trim attitude give the along-path
    acceleration ``vt_dot / g = sin(gamma_full)`` (the quantity the speed protection computes in flight).
    ``turn_need_deg`` (:func:`turn_need_deg`) from the wind-axis drag of level trims at ``speed_kcas`` and at
    ``speed_kcas sqrt(cos 30 deg)`` at ``altitude_ft``; where the slower one does not trim, all drag is taken as
    induced (``asin((1/cos^2 30 deg - 1) D / W)``)."""
    import numpy as np

    gov = fdm._governed_propeller()
    p = fdm._trim_any(altitude_ft, speed_kcas, 0.0, jsbsim_trim=not gov)
    if p is None:
        return None
    drag, weight = abs(fdm.get("forces/fwx-aero-lbs")), fdm.get("inertia/weight-lbs")
    top_ft = altitude_ft + p.vt_fps * math.sin(math.radians(_CLIMB_MARGIN_DEG)) * CLIMB_HOLD_S
    c = math.cos(math.radians(_TURN_BANK_DEG))
    slow = fdm._trim_any(altitude_ft, speed_kcas * math.sqrt(c), 0.0, jsbsim_trim=not gov)
    if slow is not None:
        need = turn_need_deg(drag, abs(fdm.get("forces/fwx-aero-lbs")), weight)
    else:
        need = math.degrees(math.asin(min(1.0, (1.0 / c ** 2 - 1.0) * drag / max(weight, 1e-6))))
    p = fdm._trim_any(top_ft, speed_kcas, 0.0, jsbsim_trim=not gov)
    if p is None:
        return None
    # the state as the trim left it, in the layout FDM._set_condition writes (alpha, bank, surfaces) at zero
    # sideslip: the bank that balances the side force is the FDM's (TrimPoint.phi_rad is the *requested* bank)
    x = np.array([p.alpha_rad, fdm.get("attitude/phi-rad")] + [p.commands_norm[fdm._cmd_paths[a]]
                                                                for a in ("elevator", "aileron", "rudder")])
    cond = (top_ft, speed_kcas, 0.0, 0.0)
    fdm.raw.set_trim_status(True)
    try:
        fdm._relax_engines(x, 1.0, cond, 2.0)
        r = fdm.trim_residuals(x, *cond)
    finally:
        fdm.raw.set_trim_status(False)
        fdm.set_dt(fdm.dt_s)
    a = p.alpha_rad  # body accelerations to the along-path one at beta = 0 (the condition written)
    vt_dot_g = math.cos(a) * r[0] + math.sin(a) * r[2]
    return math.degrees(math.asin(max(-1.0, min(1.0, float(vt_dot_g))))), float(need)


def cruise_condition(name: str, refresh: bool = False) -> tuple[float, float]:
    """``(altitude_ft, speed_kcas)`` of the aircraft's own cruise by :data:`CRUISE_RULE`.

    A project configuration's ``[reference]`` condition is its cruise. For a fleet aircraft the result is cached
    in ``jsbsim_models/.cache/cruise-<name>-<hash>.json`` with the envelope and the thrust margins it came from
    (``refresh`` recomputes; :func:`cruise_record` reads it).

    Raises
    ------
    UserInputError
        Not a fleet aircraft (the refusal names its kind), or no altitude of the rule has a trimmable band.
    """
    d = cruise_record(name, refresh)
    return float(d["altitude_ft"]), float(d["speed_kcas"])


def margin_note(name: str) -> str:
    """``"; thrust margin: full-throttle climb 4.4 deg (3 needed)"`` from the cached record (:func:`cruise_record`),
    or what the rule found instead; empty for a configured aircraft."""
    d = cruise_record(name)
    if d.get("configured"):
        return ""
    ok = [m for m in d.get("margins", []) if m.get("ok")]
    if d.get("thrust_margin") and ok:
        m = ok[-1]
        return f"; thrust margin: full-throttle climb {m['gamma_full_deg']:.1f} deg ({m['required_deg']:g} needed)"
    return "; no speed of the rule has the thrust margin (full-throttle climb >= 3 deg): see autopilot fleet --cruise-rule"


def cruise_record(name: str, refresh: bool = False) -> dict:
    """The cached record of :func:`cruise_condition` (``altitude_ft``, ``speed_kcas``, ``band_kcas``, ``margins``,
    ``thrust_margin``, ...); for a configured aircraft only its ``[reference]`` condition."""
    cfg = _variants.load_config(name)
    if cfg is not None and cfg.reference:
        return {"aircraft": name, "altitude_ft": float(cfg.reference["altitude_ft"]),
                "speed_kcas": float(cfg.reference["speed_kcas"]), "configured": True}
    kind, reason = classify(name)
    if kind not in _xml.FIXED_WING_KINDS:
        raise UserInputError(f"aircraft {name!r} is not a powered fixed-wing airplane ({kind}: {reason})")
    path = _cache_path(name)
    if path.is_file() and not refresh:
        return json.loads(path.read_text())
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM(name)
    try:
        d = choose_cruise(kind, lambda h: envelope(name, h, fdm), lambda h, v: thrust_margin(fdm, h, v))
    except UserInputError as exc:
        scan = _variants.FLEET_TRIM_SCAN_KCAS
        ax = _xml.read(name, _root())  # an engine model that cannot give the power is named
        why = _xml.turbine_propeller_mismatch(ax, _root()) + _xml.unboosted_piston_notes(ax, _root())
        raise UserInputError(f"aircraft {name!r}: {exc} (speeds {scan[0]:g}-{scan[-1]:g} KCAS, level trim with "
                             f"alpha <= {_ALPHA_MAX_DEG:g} deg)" + (f"; {'; '.join(why)}" if why else "")) from None
    d = {"aircraft": name, "kind": kind, **d, "rule": CRUISE_RULE}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(d, indent=1))
    return d


__all__ = ["fleet_aircraft", "classify", "cruise_condition", "bank_turn_rate_deg_s", "has_configuration",
           "package_aircraft", "envelope", "CRUISE_RULE", "TrimError", "cruise_record", "choose_cruise",
           "preferred_speed", "required_climb_deg", "turn_need_deg", "margin_candidates", "thrust_margin", "margin_note"]
