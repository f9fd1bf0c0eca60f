"""Scripted flights: the TOML flight-file schema, its validation and the command profiles it defines.

A flight file (``runs/*.toml``)::

    aircraft = "f16"              # project configuration (jsbsim_models/<name>/) or JSBSim aircraft name
    duration_s = 60               # > 0, <= 3600
    # optional:
    name = "turn90"               # default: the file name without .toml
    description = "..."
    dt_s = 0.008333333            # JSBSim integration step (default 1/120 s)
    controller_every = 1          # the law (and the log) run every Nth FDM step (1..8)
    derivatives = "auto"          # "auto" (jsbsim_models/<aircraft>/derivatives.toml if it is for this initial
                                  # condition, else identified), "identify", "central" (identified by central
                                  # differences, autopilot.identification.fast), or a path to a derivative file

    [initial]                     # trim condition (wings level, steady)
    altitude_ft = 10000
    speed_kcas = 400
    heading_deg = 0               # also the initial ground track
    gamma_deg = 0

    [[command]]                   # from t_s, ramp to the value at rate_deg_s (deg/s)
    t_s = 5
    psi_deg = 90                  # absolute ground track, deg (unwrapped: 450 means one more turn)
    rate_deg_s = 3
    [[command]]
    t_s = 30
    gamma_deg = 3
    rate_deg_s = 0.5

    [autopilot]                   # optional; configures whichever law flies (autopilot.host.wiring.LAW_KEYS)
    inner_loop = "auto"           # auto (zero dynamics at trim) | paper | direct
    rudder = "yaw-moment-pd"      # paper: yaw-moment-pd | beta-hold | A4; direct: auto | yaw-moment-pid | beta-hold | none
    integral = true
    rates = "kinematic"            # RATE_SOURCES; alpha_dot = "blend" (ALPHA_DOT_SOURCES)
    q_feedback = true
    limits = true
    autothrottle = true
    zero_g_guard = true
    gamma_poles = [[-3, 0], [-3, 3], [-3, -3]]   # [re, im] pairs, rad/s
    psi_poles = [[-1, 0], [-1, 1], [-1, -1]]
    # direct law only: its error poles (4 per channel: d = 2 plus the integrator) and the sideslip rudder's (3)
    gamma_error_poles = [[-2, 3.464], [-2, -3.464], [-2, 3.464], [-2, -3.464]]
    psi_error_poles = [-2, -2, -2, -2]
    rudder_poles = [[-3, 0], [-3, 3], [-3, -3]]

    [stop]                        # optional divergence limits
    alpha_max_deg = 25
    min_altitude_agl_ft = 50

    [guidance]                    # optional modes on top of gamma/psi (autopilot.laws.common.guidance)
    altitude_hold = true          # gamma command from the altitude error (or altitude_ft = 4500: select)
    gamma_max_deg = 5
    heading_select = true         # the psi commands become the selected track, ramped at the bank limit
    bank_max_deg = 30

    [output]                      # optional
    flightgear = false            # stream to FlightGear through JSBSim's own output directive
    flightgear_port = 5550
    flightgear_rate_hz = 30
    log_rate_hz = 120             # log every k-th controller frame (default: every frame; must divide its rate)
    log_format = "parquet"        # run-folder log: "parquet" (log.parquet) or "csv" (log.csv)

Each ``[[command]]`` sets one channel (``psi_deg`` or ``gamma_deg``; both in one entry ramp both at the same rate).
A new command starts from the channel's commanded value at ``t_s``, so overlapping ramps chain. Every key is
checked (unknown key: the error names it and lists the allowed ones), and so are types and ranges; a command that
asks for more than the envelope (|gamma| > 20 deg; a flight path that needs a normal load factor outside
0.5 .. 2 g, i.e. a psi rate needing more than 60 deg of bank, a push-over or a pull-up too fast for the airspeed,
gamma and psi ramps that overlap taken together) is refused before anything flies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import tomli_w

from autopilot.conventions import G_FTPS2, RAD_PER_DEG, rough_tas_fps
from autopilot.errors import UserInputError
from autopilot.laws.interface import polynomial_from_poles
from autopilot.laws.paper.six_dof import ALPHA_DOT_SOURCES, RATE_SOURCES, RUDDER_FORMS
from autopilot.scenarios.paper_profiles import Ramp

RUNS_DIR: Path = Path(__file__).resolve().parents[2] / "runs"
"""The shipped flight files."""

DEFAULT_DT_S: float = 1.0 / 120.0
GAMMA_MAX_DEG: float = 20.0
BANK_MAX_DEG: float = 60.0
PSI_RATE_MAX_DEG_S: float = 30.0
LOAD_FACTOR_MAX_G: float = 1.0 / math.cos(math.radians(BANK_MAX_DEG))
"""Most normal load factor a command may need (2 g: a level turn at 60 deg of bank, the bank limit)."""
LOAD_FACTOR_MIN_G: float = 0.5
"""Least normal load factor a command may need: a push-over unloads the wing, and the laws' det D is proportional
to the load factor (singular at 0 g; the zero-g guard holds 0.25 g, the direct law stops below 0.1 g)."""

_TOP = {"aircraft": str, "duration_s": (int, float), "name": str, "description": str, "dt_s": (int, float),
        "controller_every": int,
        "derivatives": str, "initial": dict, "command": list, "autopilot": dict, "stop": dict, "output": dict,
        "guidance": dict}
_INITIAL = {"altitude_ft": (int, float), "speed_kcas": (int, float), "heading_deg": (int, float),
            "gamma_deg": (int, float)}
_COMMAND = {"t_s": (int, float), "psi_deg": (int, float), "gamma_deg": (int, float), "rate_deg_s": (int, float)}
_AUTOPILOT = {"inner_loop": str, "rudder": str, "integral": bool, "rates": str, "alpha_dot": str, "q_feedback": bool,
              "limits": bool, "autothrottle": bool, "zero_g_guard": bool, "gamma_poles": list, "psi_poles": list,
              "rate_blend_tau_s": (int, float), "k_beta_1_s": (int, float), "gamma_integral_pole_rad_s": (int, float),
              "psi_integral_pole_rad_s": (int, float), "speed_protection": bool, "alpha_blend_tau_s": (int, float),
              "gamma_error_poles": list, "psi_error_poles": list, "rudder_poles": list, "pole_schedule": dict,
              "gamma_zero_fraction": (int, float), "bank_margin_deg": (int, float)}
"""Every key of the [autopilot] table; which of them the law that flies takes is checked when it is built
(:data:`autopilot.host.wiring.LAW_KEYS`: a key of the other law is a one-line error)."""
_STOP = {"alpha_max_deg": (int, float), "min_altitude_agl_ft": (int, float)}
_OUTPUT = {"flightgear": bool, "flightgear_port": int, "flightgear_rate_hz": (int, float),
           "log_rate_hz": (int, float), "log_format": str}
LOG_FORMATS = ("parquet", "csv")
_REQUIRED_TOP = ("aircraft", "duration_s", "initial")
_REQUIRED_INITIAL = ("altitude_ft", "speed_kcas")


@dataclass(frozen=True)
class Command:
    """One ``[[command]]``: from ``t_s``, ramp the channel(s) to the value(s) at ``rate_deg_s``."""

    t_s: float
    rate_deg_s: float
    psi_deg: float | None = None
    gamma_deg: float | None = None


@dataclass(frozen=True)
class FlightPlan:
    """A validated flight file."""

    name: str
    aircraft: str
    duration_s: float
    altitude_ft: float
    speed_kcas: float
    heading_deg: float = 0.0
    gamma_deg: float = 0.0
    commands: tuple[Command, ...] = ()
    description: str = ""
    dt_s: float = DEFAULT_DT_S
    controller_every: int = 1
    derivatives: str = "auto"
    autopilot: Mapping[str, Any] = field(default_factory=dict)
    alpha_max_deg: float = 25.0
    min_altitude_agl_ft: float = 50.0
    flightgear: bool = False
    flightgear_port: int = 5550
    flightgear_rate_hz: float = 30.0
    guidance: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    log_rate_hz: float | None = None
    log_format: str = "parquet"

    @property
    def log_every(self) -> int:
        """Controller frames per logged row (``[output] log_rate_hz``; 1 without it)."""
        if self.log_rate_hz is None:
            return 1
        return max(1, int(round(1.0 / (self.dt_s * self.controller_every * self.log_rate_hz))))

    # ------------------------------------------------------------ profiles
    def gamma_profile_rad(self) -> Ramp:
        """Commanded gamma (rad) as a piecewise-linear ramp."""
        return _profile(self.gamma_deg, [(c.t_s, c.gamma_deg, c.rate_deg_s) for c in self.commands
                                         if c.gamma_deg is not None])

    def psi_profile_rad(self) -> Ramp:
        """Commanded ground track (rad, unwrapped, starting at the initial heading)."""
        return _profile(self.heading_deg, [(c.t_s, c.psi_deg, c.rate_deg_s) for c in self.commands
                                           if c.psi_deg is not None])

    def as_dict(self) -> dict[str, Any]:
        """The resolved flight file (every default filled in), as written to the run folder."""
        d: dict[str, Any] = {"name": self.name, "aircraft": self.aircraft, "duration_s": self.duration_s,
                             "description": self.description, "dt_s": self.dt_s,
                             "controller_every": self.controller_every, "derivatives": self.derivatives,
                             "initial": {"altitude_ft": self.altitude_ft, "speed_kcas": self.speed_kcas,
                                         "heading_deg": self.heading_deg, "gamma_deg": self.gamma_deg}}
        cmds = []
        for c in self.commands:
            e: dict[str, Any] = {"t_s": c.t_s}
            if c.psi_deg is not None:
                e["psi_deg"] = c.psi_deg
            if c.gamma_deg is not None:
                e["gamma_deg"] = c.gamma_deg
            e["rate_deg_s"] = c.rate_deg_s
            cmds.append(e)
        if cmds:
            d["command"] = cmds
        if self.autopilot:
            d["autopilot"] = dict(self.autopilot)
        if self.guidance:
            d["guidance"] = dict(self.guidance)
        d["stop"] = {"alpha_max_deg": self.alpha_max_deg, "min_altitude_agl_ft": self.min_altitude_agl_ft}
        d["output"] = {"flightgear": self.flightgear, "flightgear_port": self.flightgear_port,
                       "flightgear_rate_hz": self.flightgear_rate_hz, "log_format": self.log_format}
        if self.log_rate_hz is not None:
            d["output"]["log_rate_hz"] = self.log_rate_hz
        return d

    def dumps(self) -> str:
        return tomli_w.dumps(self.as_dict())

    def with_duration(self, duration_s: float) -> FlightPlan:
        """A copy with another duration, unchecked (tests and harnesses that cut a flight short on purpose);
        a user's override goes through :meth:`override_duration`."""
        return replace(self, duration_s=duration_s)

    def override_duration(self, duration_s: float, flag: str = "--duration") -> FlightPlan:
        """A copy with ``duration_s`` from the command line, validated exactly as ``duration_s`` in the file is
        (its range, and every ``[[command]]`` must start within the flight: a duration that ends before a command
        would report a flight that never flew it as completed)."""
        where = f"{self.source or self.name} with {flag} {duration_s:g}"
        data = {**self.as_dict(), "duration_s": duration_s}
        return replace(parse_flight(data, name=self.name, source=where), source=self.source)


def _profile(initial_deg: float, entries: list[tuple[float, float, float]]) -> Ramp:
    ts = [0.0]
    vs = [initial_deg * RAD_PER_DEG]
    for t, value_deg, rate in sorted(entries, key=lambda e: e[0]):
        ramp = Ramp(tuple(ts), tuple(vs))
        v0 = ramp(t)
        keep = [(a, b) for a, b in zip(ts, vs) if a < t]
        ts, vs = [a for a, _ in keep], [b for _, b in keep]
        target = value_deg * RAD_PER_DEG
        if not ts or ts[-1] < t:
            ts.append(t)
            vs.append(v0)
        dur = abs(target - v0) / (rate * RAD_PER_DEG)
        if dur > 0:
            ts.append(t + dur)
            vs.append(target)
    return Ramp(tuple(ts), tuple(vs))


# ---------------------------------------------------------------- validation
def _check_keys(table: Mapping[str, Any], schema: Mapping[str, Any], where: str) -> None:
    for key, value in table.items():
        if key not in schema:
            raise UserInputError(f"{where}: unknown key {key!r}; allowed: {', '.join(schema)}")
        typ = schema[key]
        ok = isinstance(value, typ) and not (isinstance(value, bool) and typ in ((int, float), int))
        if not ok:
            names = typ.__name__ if isinstance(typ, type) else " or ".join(t.__name__ for t in typ)
            raise UserInputError(f"{where}: key {key!r} = {value!r} has type {type(value).__name__}; "
                                 f"allowed: {names}")


def _range(where: str, key: str, v: float, lo: float, hi: float, lo_open: bool = False) -> float:
    v = float(v)
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
        left = "(" if lo_open else "["
        raise UserInputError(f"{where}: {key} = {v:g} is out of range; allowed: {left}{lo:g}, {hi:g}]")
    return v


POLE_COUNTS: dict[str, int] = {"gamma_poles": 3, "psi_poles": 3, "gamma_error_poles": 4, "psi_error_poles": 4,
                               "rudder_poles": 3}
"""The pole lists of the [autopilot] table and how many poles each takes (Eq. 31 references: 3; the direct law's
error dynamics, d = 2 plus the integrator: 4; the sideslip rudder's beta loop with its integrator: 3)."""


def _poles(where: str, key: str, value: list) -> tuple[complex, ...]:
    n = POLE_COUNTS.get(key, 3)
    try:
        poles = tuple(complex(float(p[0]), float(p[1])) if isinstance(p, list) else complex(float(p), 0.0)
                      for p in value)
    except (TypeError, ValueError, IndexError):
        raise UserInputError(f"{where}: {key} = {value!r}; allowed: a list of {n} [re, im] pairs (rad/s)") from None
    if any(not (math.isfinite(p.real) and math.isfinite(p.imag)) for p in poles):
        raise UserInputError(f"{where}: {key} = {value!r} holds a non-finite number; allowed: {n} finite [re, im] "
                             "pairs (rad/s)")
    if len(poles) != n or any(p.real >= 0 for p in poles):
        raise UserInputError(f"{where}: {key} = {value!r}; allowed: {n} poles with negative real parts")
    try:
        polynomial_from_poles(poles, what=key)  # the laws' own check: a complex pole needs its conjugate
    except UserInputError as exc:
        raise UserInputError(f"{where}: {exc}; allowed: real poles and conjugate pairs") from None
    return poles


def load_factor_g(gamma_rad: float, gamma_rate_rad_s: float, psi_rate_rad_s: float,
                  vt_fps: float) -> tuple[float, float]:
    """Normal load factor a flight path needs, ``(n cos(mu), n)`` in g (point mass in wind axes, bank mu):
    ``V gamma_dot = g (n cos(mu) - cos(gamma))`` and ``V cos(gamma) psi_dot = g n sin(mu)``."""
    n_vert = math.cos(gamma_rad) + vt_fps * gamma_rate_rad_s / G_FTPS2
    n_lat = vt_fps * math.cos(gamma_rad) * psi_rate_rad_s / G_FTPS2
    return n_vert, math.hypot(n_vert, n_lat)


def check_load_factor(gamma0_deg: float, heading_deg: float, commands: tuple[Command, ...], vt_fps: float,
                      kcas: float, where: str) -> None:
    """Refuse commands whose flight path needs a normal load factor outside
    [:data:`LOAD_FACTOR_MIN_G`, :data:`LOAD_FACTOR_MAX_G`] (:func:`load_factor_g` along the commanded ramps, with the
    gamma and psi ramps that overlap taken together), naming the command and the rate that would be allowed.

    ``vt_fps`` is a rough true airspeed of the initial condition (the commands do not change it)."""
    if not commands:
        return
    gp = _profile(gamma0_deg, [(c.t_s, c.gamma_deg, c.rate_deg_s) for c in commands if c.gamma_deg is not None])
    pp = _profile(heading_deg, [(c.t_s, c.psi_deg, c.rate_deg_s) for c in commands if c.psi_deg is not None])
    times = sorted(set(gp.times_s) | set(pp.times_s))

    def active(t: float, channel: str) -> int:
        """1-based index of the command of ``channel`` that ramps at ``t`` (the latest one started by then)."""
        idx = [i for i, c in enumerate(commands) if getattr(c, channel) is not None and c.t_s <= t + 1e-9]
        return idx[-1] + 1 if idx else 0

    for ta, tb in zip(times, times[1:]):
        ga, gb = gp(ta), gp(tb)
        g_rate = (gb - ga) / (tb - ta)
        p_rate = (pp(tb) - pp(ta)) / (tb - ta)
        for gam in ((ga, gb, 0.0) if ga * gb < 0 else (ga, gb)):
            n_vert, n = load_factor_g(gam, g_rate, p_rate, vt_fps)
            if n_vert >= LOAD_FACTOR_MIN_G and n <= LOAD_FACTOR_MAX_G:
                continue
            _, n_turn = load_factor_g(gam, 0.0, p_rate, vt_fps)
            if n_turn > LOAD_FACTOR_MAX_G:  # the turn alone: the bank it needs
                i = active(ta, "psi_deg")
                bank = math.degrees(math.atan(vt_fps * abs(p_rate) / G_FTPS2))
                top = G_FTPS2 * math.tan(BANK_MAX_DEG * RAD_PER_DEG) / vt_fps / RAD_PER_DEG
                raise UserInputError(
                    f"{where} [[command]] #{i}: rate_deg_s = {commands[i - 1].rate_deg_s:g} for psi_deg needs about "
                    f"{bank:.0f} deg of bank ({n_turn:.2f} g) at {kcas:g} KCAS; allowed: (0, {top:.2f}] deg/s "
                    f"({BANK_MAX_DEG:g} deg bank, {LOAD_FACTOR_MAX_G:.3g} g)")
            i = active(ta, "gamma_deg")
            c = commands[i - 1]
            if n_vert < LOAD_FACTOR_MIN_G:
                top = (math.cos(gam) - LOAD_FACTOR_MIN_G) * G_FTPS2 / vt_fps / RAD_PER_DEG
                what = f"a load factor of {n_vert:.2f} g (push-over)"
            else:
                n_side = n * n - n_vert * n_vert
                top = ((math.sqrt(max(0.0, LOAD_FACTOR_MAX_G ** 2 - n_side)) - math.cos(gam)) * G_FTPS2 / vt_fps
                       / RAD_PER_DEG)
                what = f"a load factor of {n:.2f} g (pull-up" + (" in the turn)" if p_rate else ")")
            raise UserInputError(
                f"{where} [[command]] #{i}: rate_deg_s = {c.rate_deg_s:g} for gamma_deg needs {what} at {kcas:g} "
                f"KCAS, outside the envelope; allowed: a load factor in [{LOAD_FACTOR_MIN_G:g}, "
                f"{LOAD_FACTOR_MAX_G:.3g}] g, here (0, {max(0.0, top):.2f}] deg/s")


def check_autopilot_table(ap: Mapping[str, Any], where: str) -> None:
    """Validate an ``[autopilot]`` table (a flight file's, or an aircraft configuration's default law): known keys
    of the right types, pole lists (:data:`POLE_COUNTS`), the choices of ``inner_loop``, ``rudder``, ``rates`` and
    ``alpha_dot``. Which keys the law that flies takes is checked when it is built (:mod:`autopilot.host.wiring`)."""
    _check_keys(ap, _AUTOPILOT, where)
    for k in POLE_COUNTS:
        if k in ap:
            _poles(where, k, ap[k])
    rudders = RUDDER_FORMS
    if "rudder" in ap:  # the direct law's forms too; imported only here (the module imports sympy, ~1 s)
        from autopilot.laws.direct.sideslip_rudder import RUDDER_FORMS as DIRECT_RUDDER_FORMS

        rudders = RUDDER_FORMS + tuple(f for f in DIRECT_RUDDER_FORMS if f not in RUDDER_FORMS)
    for key, choices in (("inner_loop", ("auto", "paper", "direct")), ("rudder", rudders), ("rates", RATE_SOURCES),
                         ("alpha_dot", ALPHA_DOT_SOURCES)):
        if key in ap and ap[key] not in choices:
            raise UserInputError(f"{where}: {key} = {ap[key]!r}; allowed: {', '.join(choices)}")


def parse_flight(data: Mapping[str, Any], name: str = "flight", source: str = "") -> FlightPlan:
    """Validate a flight-file mapping (parsed TOML) into a :class:`FlightPlan`.

    Raises
    ------
    UserInputError
        One line naming the bad key or value and what is allowed.
    """
    where = source or name
    _check_keys(data, _TOP, where)
    for k in _REQUIRED_TOP:
        if k not in data:
            raise UserInputError(f"{where}: missing key {k!r} (required: {', '.join(_REQUIRED_TOP)})")
    aircraft = data["aircraft"].strip()
    if not aircraft:
        raise UserInputError(f"{where}: aircraft is empty")
    duration = _range(where, "duration_s", data["duration_s"], 0.0, 3600.0, lo_open=True)
    dt = _range(where, "dt_s", data.get("dt_s", DEFAULT_DT_S), 1e-4, 0.02)
    every = data.get("controller_every", 1)
    if not 1 <= every <= 8:
        raise UserInputError(f"{where}: controller_every = {every}; allowed: 1..8")
    if dt * every > 0.02 + 1e-12:
        raise UserInputError(f"{where}: dt_s * controller_every = {dt * every:g} s; allowed: <= 0.02 s (50 Hz)")
    ini = data["initial"]
    _check_keys(ini, _INITIAL, f"{where} [initial]")
    for k in _REQUIRED_INITIAL:
        if k not in ini:
            raise UserInputError(f"{where} [initial]: missing key {k!r} (required: {', '.join(_REQUIRED_INITIAL)})")
    alt = _range(where, "initial.altitude_ft", ini["altitude_ft"], 100.0, 60000.0)
    kcas = _range(where, "initial.speed_kcas", ini["speed_kcas"], 30.0, 900.0)
    heading = _range(where, "initial.heading_deg", ini.get("heading_deg", 0.0), 0.0, 360.0)
    gamma0 = _range(where, "initial.gamma_deg", ini.get("gamma_deg", 0.0), -GAMMA_MAX_DEG, GAMMA_MAX_DEG)
    # a rough g/V for the bank the psi rates ask for (TAS >= CAS below the tropopause)
    vt_fps = rough_tas_fps(alt, kcas)
    raw_cmds = data.get("command", [])
    cmds = []
    for i, c in enumerate(raw_cmds):
        w = f"{where} [[command]] #{i + 1}"
        if not isinstance(c, dict):
            raise UserInputError(f"{w}: must be a table with keys {', '.join(_COMMAND)}")
        _check_keys(c, _COMMAND, w)
        if "t_s" not in c or "rate_deg_s" not in c:
            raise UserInputError(f"{w}: needs t_s and rate_deg_s")
        if "psi_deg" not in c and "gamma_deg" not in c:
            raise UserInputError(f"{w}: needs psi_deg or gamma_deg")
        t = _range(w, "t_s", c["t_s"], 0.0, duration)
        rate = _range(w, "rate_deg_s", c["rate_deg_s"], 0.0, PSI_RATE_MAX_DEG_S, lo_open=True)
        psi = _range(w, "psi_deg", c["psi_deg"], -720.0, 1080.0) if "psi_deg" in c else None
        gam = _range(w, "gamma_deg", c["gamma_deg"], -GAMMA_MAX_DEG, GAMMA_MAX_DEG) if "gamma_deg" in c else None
        cmds.append(Command(t_s=t, rate_deg_s=rate, psi_deg=psi, gamma_deg=gam))
    check_load_factor(gamma0, heading, tuple(cmds), vt_fps, kcas, where)
    guid = dict(data.get("guidance", {}))
    if guid:
        from autopilot.laws.common.guidance import from_table

        from_table(guid, f"{where} [guidance]")  # validates
    ap = dict(data.get("autopilot", {}))
    check_autopilot_table(ap, f"{where} [autopilot]")
    stop = data.get("stop", {})
    _check_keys(stop, _STOP, f"{where} [stop]")
    out = data.get("output", {})
    _check_keys(out, _OUTPUT, f"{where} [output]")
    port = out.get("flightgear_port", 5550)
    if not 1 <= port <= 65535:
        raise UserInputError(f"{where} [output]: flightgear_port = {port}; allowed: 1..65535")
    log_rate = _log_rate(where, out.get("log_rate_hz"), 1.0 / (dt * every))
    log_format = out.get("log_format", "parquet")
    if log_format not in LOG_FORMATS:
        raise UserInputError(f"{where} [output]: log_format = {log_format!r}; allowed: {', '.join(LOG_FORMATS)}")
    return FlightPlan(
        name=data.get("name", name), aircraft=aircraft, duration_s=duration, altitude_ft=alt, speed_kcas=kcas,
        heading_deg=heading, gamma_deg=gamma0, commands=tuple(cmds), description=data.get("description", ""),
        dt_s=dt, controller_every=every, derivatives=data.get("derivatives", "auto"), autopilot=ap,
        alpha_max_deg=_range(where, "stop.alpha_max_deg", stop.get("alpha_max_deg", 25.0), 1.0, 90.0),
        min_altitude_agl_ft=_range(where, "stop.min_altitude_agl_ft", stop.get("min_altitude_agl_ft", 50.0),
                                   0.0, 50000.0),
        flightgear=out.get("flightgear", False), flightgear_port=port,
        flightgear_rate_hz=_range(where, "output.flightgear_rate_hz", out.get("flightgear_rate_hz", 30.0), 1.0, 120.0),
        guidance=guid, source=source, log_rate_hz=log_rate, log_format=log_format)


def _log_rate(where: str, value: Any, controller_hz: float) -> float | None:
    """``[output] log_rate_hz``: the controller rate divided by a whole number of frames (None: every frame)."""
    if value is None:
        return None
    v = float(value)
    k = controller_hz / v if math.isfinite(v) and v > 0.0 else math.nan
    if not (math.isfinite(k) and k >= 1.0 - 1e-9 and abs(k - round(k)) <= 1e-6 * k):
        raise UserInputError(f"{where} [output]: log_rate_hz = {value!r}; allowed: the controller rate "
                             f"{controller_hz:g} Hz divided by a whole number (e.g. {controller_hz:g}, "
                             f"{controller_hz / 2:g}, {controller_hz / 4:g}, {controller_hz / 12:g} Hz)")
    return v


def read_toml_file(path: str | Path, kind: str) -> tuple[dict[str, Any], Path]:
    """A TOML file's table, or a one-line :class:`UserInputError` naming the ``kind`` of file and what is wrong
    (:func:`autopilot.files.read_toml_file`: missing, a folder, a device, not UTF-8, not TOML)."""
    from autopilot.files import read_toml_file as _read

    return _read(path, kind), Path(path)


def load_flight(path: str | Path) -> FlightPlan:
    """Read and validate a flight file."""
    data, p = read_toml_file(path, "flight file")
    return parse_flight(data, name=p.stem, source=str(p))


def scenario_names() -> tuple[str, ...]:
    """Names of the shipped flight files in ``runs/``."""
    return tuple(sorted(p.stem for p in RUNS_DIR.glob("*.toml")))


def at_condition(plan: FlightPlan, altitude_ft: float, speed_kcas: float, psi_rate_deg_s: float) -> FlightPlan:
    """``plan`` flown from another trim condition, every ground-track ramp at ``psi_rate_deg_s`` (the fleet's
    cruise: :func:`autopilot.host.fleet_catalog.cruise_condition`, with the rate for about 30 deg of bank).

    Gamma commands, their rates and the timing of every command are kept; a psi ramp that now lasts longer
    ends later (``duration_s`` grows to keep the time the original left after the last ramp ended)."""
    cmds = tuple(replace(c, rate_deg_s=psi_rate_deg_s) if c.psi_deg is not None and c.gamma_deg is None else c
                 for c in plan.commands)
    old_end = max(plan.psi_profile_rad().times_s[-1], plan.gamma_profile_rad().times_s[-1])
    new = replace(plan, altitude_ft=float(altitude_ft), speed_kcas=float(speed_kcas), commands=cmds)
    new_end = max(new.psi_profile_rad().times_s[-1], new.gamma_profile_rad().times_s[-1])
    return replace(new, duration_s=float(min(3600.0, plan.duration_s + max(0.0, new_end - old_end))))


def load_scenario(name: str, aircraft: str | None = None) -> FlightPlan:
    """A shipped scenario by name (``runs/<name>.toml``), optionally flown by another aircraft. A scenario's
    ``[autopilot] inner_loop`` pins the law for its own aircraft (the paper's figures ``fig3a``-``fig3c`` fly the
    paper's two loops on the f16): flown by another aircraft, the pin is dropped and that aircraft's own choice
    flies (its configured law, else the zero-dynamics selection; the paper's inner loop would diverge on a tail-aft
    aircraft)."""
    import difflib

    path = RUNS_DIR / f"{name}.toml"
    if not path.is_file():
        names = scenario_names()
        close = difflib.get_close_matches(name, names, n=3)
        raise UserInputError(f"scenario {name!r} unknown; allowed: {', '.join(names)}"
                             + (f" (close: {', '.join(close)})" if close else ""))
    plan = load_flight(path)
    if aircraft is not None and aircraft != plan.aircraft:
        plan = replace(plan, aircraft=aircraft,
                       autopilot={k: v for k, v in dict(plan.autopilot).items() if k != "inner_loop"})
    return plan
