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

from autopilot.conventions import G_FTPS2, KT_TO_FPS
from autopilot.errors import TrimError, UserInputError
from autopilot.host import aircraft_xml as _xml
from autopilot.host import variants as _variants

CRUISE_RULE = """\
Cruise condition of a fleet aircraft (documented rule, version 3):
1. Start altitude by kind: piston-single 5000 ft, piston-twin 8000, piston-multi 10000, turboprop 12000,
   jet-light 15000, fighter 20000, jet-transport 30000, elevon-delta 35000 ft.
2. At that altitude, trim wings-level at the speeds of the fleet scan (45-480 KCAS, about 15 % apart; JSBSim's
   trim, else our least-squares trim; ours only for constant-speed propellers). The trimmable band is [v_min, v_max] of the speeds that trim with
   alpha <= 12 deg. If fewer than three speeds trim, or none with a throttle at or below 0.85 (no power margin
   there), try 0.6 times the altitude (down to 2000 ft); if none qualifies, take the altitude with the most
   trimmed speeds.
3. Cruise speed: the speed where the trimmed throttle reaches 0.75 (linear between scan speeds), capped at the
   top of the band and at Mach 0.85 (jets), 0.6 (turboprops) or 0.45 (pistons), floored at 1.3 v_min; rounded to
   5 KCAS and checked to trim (else the nearest band speed).
"""

_START_ALT_FT = {"piston-single": 5000.0, "piston-twin": 8000.0, "piston-multi": 10000.0, "turboprop": 12000.0,
                 "jet-light": 15000.0, "fighter": 20000.0, "jet-transport": 30000.0, "elevon-delta": 35000.0}
_MACH_CAP = {"piston-single": 0.45, "piston-twin": 0.45, "piston-multi": 0.45, "turboprop": 0.6}
_CRUISE_THROTTLE = 0.75
_ALPHA_MAX_DEG = 12.0
_ALT_THROTTLE_MAX = 0.85
_RULE_VERSION = 3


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
    sigma = (1.0 - 6.8756e-6 * min(altitude_ft, 36089.0)) ** 4.2559
    vt_fps = speed_kcas * KT_TO_FPS / math.sqrt(max(sigma, 1e-3))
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


def cruise_condition(name: str, refresh: bool = False) -> tuple[float, float]:
    """``(altitude_ft, speed_kcas)`` of the aircraft's own cruise by :data:`CRUISE_RULE`.

    A project configuration's ``[reference]`` condition is its cruise. For a fleet aircraft the result is cached
    in ``jsbsim_models/.cache/cruise-<name>-<hash>.json`` with the envelope it came from (``refresh`` recomputes).

    Raises
    ------
    UserInputError
        Not a fleet aircraft (the refusal names its kind), or no altitude of the rule has a trimmable band.
    """
    cfg = _variants.load_config(name)
    if cfg is not None and cfg.reference:
        return float(cfg.reference["altitude_ft"]), float(cfg.reference["speed_kcas"])
    kind, reason = classify(name)
    if kind not in _xml.FIXED_WING_KINDS:
        raise UserInputError(f"aircraft {name!r} is not a powered fixed-wing airplane ({kind}: {reason})")
    path = _cache_path(name)
    if path.is_file() and not refresh:
        d = json.loads(path.read_text())
        return float(d["altitude_ft"]), float(d["speed_kcas"])
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM(name)
    h = _START_ALT_FT[kind]
    tried = []
    bands = {}
    while True:
        band = envelope(name, h, fdm)
        tried.append((h, len(band)))
        bands[h] = band
        if (len(band) >= 3 and min(p["throttle"] for p in band) <= _ALT_THROTTLE_MAX) or h <= 2000.0:
            break
        h = max(2000.0, round(0.6 * h, -2))
    if not (len(band) >= 3 and min(p["throttle"] for p in band) <= _ALT_THROTTLE_MAX):
        # no altitude met the rule: the one with the most trimmed speeds (then the lowest throttle)
        h = max(bands, key=lambda a: (len(bands[a]), -min((p["throttle"] for p in bands[a]), default=9.0)))
        band = bands[h]
    if not band:
        ax = _xml.read(name, _root())
        why = _xml.turbine_propeller_mismatch(ax, _root()) + _xml.unboosted_piston_notes(ax, _root())
        raise UserInputError(f"aircraft {name!r}: no trimmable band at "
                             f"{', '.join(f'{a:g}' for a, _ in tried)} ft; no cruise condition"
                             + (f" ({'; '.join(why)})" if why else ""))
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
    v = 5.0 * round(v / 5.0)
    if fdm._trim_any(h, v, 0.0, jsbsim_trim=not fdm._governed_propeller()) is None:
        v = min((p["speed_kcas"] for p in band), key=lambda s: abs(s - v))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"aircraft": name, "kind": kind, "altitude_ft": h, "speed_kcas": v,
                                "band_kcas": [v_min, v_max], "envelope": band, "tried": tried,
                                "rule": CRUISE_RULE}, indent=1))
    return float(h), float(v)


__all__ = ["fleet_aircraft", "classify", "cruise_condition", "bank_turn_rate_deg_s", "has_configuration",
           "package_aircraft", "envelope", "CRUISE_RULE", "TrimError"]
