"""The one module that imports :mod:`jsbsim`: loading, trim, per-step I/O, linearization.

Everything else in the package reaches JSBSim through :class:`FDM`. Signals are named once, in
:data:`STATE_NAMES` (units in the names); property paths are checked against the loaded model's property catalog
when the aircraft loads, and read through cached ``FGPropertyNode`` handles.

Facts this module relies on (``../shared/JSBSIM-NOTES.md``, measured on jsbsim 1.3.3):

* JSBSim prints banners and trim messages (through its Python logger, i.e. ``sys.stdout``, on 1.3.3; straight to
  file descriptor 1 on older builds): :func:`quiet_stdout` silences both around model loading, trim and
  linearization, on top of ``set_debug_level(0)``.
* Trim recipe: set ``ic/*``, start the engines, raise the gear, ``run_ic()``, ``do_trim(1)`` (full) or
  ``do_trim(5)`` (steady turn, with ``ic/phi-deg``). Failure raises ``jsbsim.TrimFailureError``.
* ``FGLinearization`` leaves dt = 0 and integration suspended: :meth:`FDM.linearize` restores both.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import io
import math
import os
import re
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsbsim
import numpy as np

from autopilot.conventions import DEG_PER_RAD, G_FTPS2, RAD_PER_DEG
from autopilot.errors import TrimError, UserInputError
from autopilot.host import aircraft_xml as _xml
from autopilot.host import variants as _variants
from autopilot.host.variants import AircraftConfig, VariantInfo

JSBSIM_VERSION: str = jsbsim.__version__
"""Version of the installed jsbsim package."""

DEFAULT_DT_S: float = 1.0 / 120.0
"""Integration step used by the project (120 Hz)."""

PISTON_MIXTURE_EFFICIENCY: tuple[tuple[float, float], ...] = (
    (0.05, 0.0), (0.05137, 0.00862), (0.05179, 0.21552), (0.0543, 0.48276), (0.05842, 0.7069),
    (0.06312, 0.83621), (0.06942, 0.93103), (0.07786, 1.0), (0.08845, 1.0), (0.0927, 0.98276),
    (0.1012, 0.93103), (0.11455, 0.72414), (0.12158, 0.4569), (0.12435, 0.23276), (0.125, 0.0))
"""JSBSim's piston-engine mixture efficiency over the fuel/air mass ratio (``FGPiston``'s
``Mixture_Efficiency_Correlation``, jsbsim 1.3); the indicated power is fuel flow times this efficiency."""

BEST_POWER_FUEL_AIR: float = max(PISTON_MIXTURE_EFFICIENCY, key=lambda p: p[0] * p[1])[0]
"""Fuel/air ratio of best power in JSBSim's piston model: the breakpoint where fuel flow x efficiency, i.e.
(fuel/air) x efficiency at a given air flow, is largest (0.1012)."""


_PROPERTY_NAME = re.compile(r"^/?[a-z][A-Za-z0-9_\-]*(/[A-Za-z0-9_\-]+(\[[0-9]+\])?)+$")
_MISSING = re.compile(r"[Tt]he property (\S+) does not exist")


def jsbsim_root_dir() -> Path:
    """Root folder of the installed jsbsim package (``aircraft/``, ``engine/``, ``systems/``)."""
    return Path(jsbsim.get_default_root_dir())


def package_aircraft_names() -> tuple[str, ...]:
    """Aircraft shipped with the jsbsim package."""
    return _variants.package_aircraft_names(jsbsim_root_dir())


try:
    _LIBC = ctypes.CDLL(None)
except OSError:  # pragma: no cover - no C library to flush
    _LIBC = None


def _flush_c_stdio() -> None:
    """``fflush(NULL)``: JSBSim's ``std::cout`` goes through C stdio, fully buffered when fd 1 is a file or pipe."""
    if _LIBC is not None:
        _LIBC.fflush(None)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence JSBSim's banners and messages: both Python's ``sys.stdout`` and file descriptor 1.

    Measured on jsbsim 1.3.3: its messages (banner, "Sorry, udot doesn't appear to be trimmable") go through the
    Python module's default logger, i.e. ``sys.stdout``, which is swapped for a discarding buffer here; any text
    written by C/C++ straight to fd 1 goes to /dev/null (C stdio buffers are flushed before fd 1 is restored).
    """
    saved_py = sys.stdout
    try:
        saved_py.flush()
    except (AttributeError, ValueError):
        pass
    sys.stdout = io.StringIO()
    try:
        saved = os.dup(1)
    except OSError:  # no fd 1 (embedded interpreter)
        saved = None
    devnull = os.open(os.devnull, os.O_WRONLY) if saved is not None else None
    _flush_c_stdio()
    try:
        if devnull is not None:
            os.dup2(devnull, 1)
        yield
    finally:
        _flush_c_stdio()
        sys.stdout = saved_py
        if saved is not None and devnull is not None:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(devnull)


def resolve_config(aircraft: str) -> AircraftConfig:
    """Project configuration ``jsbsim_models/<aircraft>/config.toml``, else the defaults of a JSBSim aircraft.

    Raises
    ------
    UserInputError
        Neither exists; the message lists close names from both places.
    """
    if not isinstance(aircraft, str) or not aircraft.strip():
        raise UserInputError(f"aircraft name {aircraft!r} is empty")
    cfg = _variants.load_config(aircraft)
    if cfg is not None:
        return cfg
    if (jsbsim_root_dir() / "aircraft" / aircraft / f"{aircraft}.xml").is_file():
        kind, reason = _xml.classify_xml(_xml.read(aircraft, jsbsim_root_dir()))
        if kind not in _xml.FIXED_WING_KINDS:
            raise UserInputError(f"aircraft {aircraft!r} is not a powered fixed-wing airplane ({kind}: {reason}); "
                                 "the autopilot flies the fleet of `autopilot.host.fleet_catalog.fleet_aircraft()`")
        return _variants.fleet_config(aircraft, kind)
    raise _variants.unknown_aircraft_error(aircraft, jsbsim_root_dir())


# ------------------------------------------------------------------------------------------------ records
STATE_NAMES: tuple[str, ...] = (
    "t_s", "phi_rad", "theta_rad", "p_rad_s", "q_rad_s", "r_rad_s", "alpha_rad", "alpha_dot_rad_s", "beta_rad",
    "beta_dot_rad_s", "gamma_rad", "psi_gt_rad", "vt_fps", "vc_kts", "h_ft",
    "elevator_pos_rad", "aileron_pos_rad", "rudder_pos_rad",
    "elevator_pos_norm", "aileron_pos_norm", "rudder_pos_norm", "throttle_pos_norm",
)
"""Order of :meth:`FDM.state_array`. Surface ``*_pos_rad`` are NaN on models without a rad position (T38)."""

_FIXED_PATHS: dict[str, str] = {
    "t_s": "simulation/sim-time-sec", "phi_rad": "attitude/phi-rad", "theta_rad": "attitude/theta-rad",
    "p_rad_s": "velocities/p-rad_sec", "q_rad_s": "velocities/q-rad_sec", "r_rad_s": "velocities/r-rad_sec",
    "alpha_rad": "aero/alpha-rad", "alpha_dot_rad_s": "aero/alphadot-rad_sec", "beta_rad": "aero/beta-rad",
    "beta_dot_rad_s": "aero/betadot-rad_sec", "gamma_rad": "flight-path/gamma-rad",
    "psi_gt_rad": "flight-path/psi-gt-rad", "vt_fps": "velocities/vt-fps", "vc_kts": "velocities/vc-kts",
    "h_ft": "position/h-sl-ft", "throttle_pos_norm": "fcs/throttle-pos-norm",
}


_IC_PATHS: tuple[str, ...] = (
    "ic/h-sl-ft", "ic/vc-kts", "ic/gamma-deg", "ic/psi-true-deg", "ic/phi-deg", "ic/beta-deg", "ic/p-rad_sec",
    "ic/q-rad_sec", "ic/r-rad_sec", "ic/u-fps", "ic/v-fps", "ic/w-fps", "ic/theta-rad", "ic/phi-rad",
    "ic/psi-true-rad", "propulsion/set-running", "gear/gear-cmd-norm",
)
"""Initial-condition and setup properties the adapter writes (checked at load)."""


@dataclass(frozen=True)
class State:
    """One snapshot of the aircraft (field order = :data:`STATE_NAMES`). Angles rad, rates rad/s."""

    t_s: float
    phi_rad: float
    theta_rad: float
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float
    alpha_rad: float
    alpha_dot_rad_s: float
    beta_rad: float
    beta_dot_rad_s: float
    gamma_rad: float
    psi_gt_rad: float
    vt_fps: float
    vc_kts: float
    h_ft: float
    elevator_pos_rad: float
    aileron_pos_rad: float
    rudder_pos_rad: float
    elevator_pos_norm: float
    aileron_pos_norm: float
    rudder_pos_norm: float
    throttle_pos_norm: float

    @property
    def q_w_rad_s(self) -> float:
        """Wind-referenced pitch rate ``q - alpha_dot`` (Eq. A3)."""
        return self.q_rad_s - self.alpha_dot_rad_s


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed flight condition (JSBSim full trim, or steady turn when ``phi_rad`` was requested).

    Attributes
    ----------
    altitude_ft, speed_kcas, gamma_rad, heading_rad, phi_rad : float
        The requested condition (``phi_rad`` 0 for a straight trim; the bank a straight trim settles at, which
        balances the propeller's side force at zero sideslip, is ``attitude/phi-rad`` after it);
        ``speed_kcas`` as reached.
    vt_fps, mach : float
        True airspeed (ft/s) and Mach number at trim.
    alpha_rad, beta_rad, theta_rad : float
        Attitude at trim.
    throttle_norm : float
        Throttle command (mean over engines), 0..1.
    commands_norm : Mapping[str, float]
        Every pilot and trim command property at trim, e.g. ``fcs/pitch-trim-cmd-norm``.
    surfaces : Mapping[str, float]
        Surface position properties at trim (rad where the model has them, and the normalized positions).
    """

    aircraft: str
    altitude_ft: float
    speed_kcas: float
    gamma_rad: float
    heading_rad: float
    phi_rad: float
    vt_fps: float
    mach: float
    alpha_rad: float
    beta_rad: float
    theta_rad: float
    throttle_norm: float
    commands_norm: Mapping[str, float] = field(default_factory=dict)
    surfaces: Mapping[str, float] = field(default_factory=dict)
    method: str = "jsbsim"
    """``jsbsim`` (JSBSim's own trim) or ``least-squares`` (:meth:`FDM.trim_least_squares`)."""
    residual: float = math.nan
    """Largest scaled body acceleration left by the trim (:meth:`FDM.trim_residuals`), when it was computed."""

    def describe(self) -> str:
        return (f"{self.aircraft} at {self.altitude_ft:.0f} ft, {self.speed_kcas:.1f} KCAS, "
                f"gamma {self.gamma_rad * DEG_PER_RAD:.1f} deg")


@dataclass(frozen=True)
class StallPoint:
    """The stall of the aircraft as flown at a trim (:meth:`FDM.stall_point`): its measured lift curve.

    Attributes
    ----------
    alpha_rad : float
        Stall angle of attack: the first maximum of the lift coefficient above the trim alpha, or the model's own
        stall onset (``<alphalimits>`` max, ``aero/alpha-max-rad``) where that comes first, or the end of the sweep.
    cl_max, cl_trim : float
        Lift coefficient (aerodynamic lift / qbar S) at ``alpha_rad`` and at trim.
    stall_speed_fps : float
        1-g stall speed, true airspeed at the trim's altitude, weight and configuration:
        ``vt_trim sqrt(cl_trim / cl_max)`` (the trim's lift is one g times cos(gamma); the thrust's share of the lift
        is left out, so it errs high).
    """

    alpha_rad: float
    cl_max: float
    cl_trim: float
    stall_speed_fps: float


@dataclass(frozen=True)
class Linearization:
    """JSBSim's ``FGLinearization`` at a trim point: ``x_dot = A x + B u`` (inputs are ``fcs/*-cmd-norm``)."""

    A: np.ndarray
    B: np.ndarray
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    x_units: tuple[str, ...]
    u_units: tuple[str, ...]

    def index(self, name: str) -> int:
        return self.x_names.index(name)


def _nan() -> float:
    return math.nan


# ------------------------------------------------------------------------------------------------ FDM
class FDM:
    """A loaded JSBSim aircraft with checked property handles, trim, fast per-step I/O and linearization.

    Parameters
    ----------
    aircraft : str
        A project configuration name (``jsbsim_models/<aircraft>/config.toml``) or a JSBSim aircraft name.
    variant : {"original", "bare"} or None
        Override of the configuration's variant (None: the configuration's; ``"original"``: the stock FCS).
    dt_s : float
        Integration step in s (default 1/120).

    Raises
    ------
    UserInputError
        Unknown aircraft (close names listed), bad variant or dt, or a property the adapter needs is missing
        from the model's catalog (the path is named).
    """

    def __init__(self, aircraft: str, variant: str | None = None, dt_s: float = DEFAULT_DT_S):
        if not (isinstance(dt_s, (int, float)) and 0.0 < dt_s <= 0.1):
            raise UserInputError(f"dt_s = {dt_s!r} must be in (0, 0.1] s")
        self.config: AircraftConfig = resolve_config(aircraft)
        self.variant_info: VariantInfo = _variants.build_variant(self.config, jsbsim_root_dir(), variant)
        self.name: str = self.config.name
        self.variant: str = self.variant_info.meta["variant"]
        self.variant_request: str | None = variant
        """The ``variant`` this FDM was built with: ``FDM(name, variant=fdm.variant_request)`` loads the same model.
        (``variant`` names what was built: the automatic choice reports ``"original"`` for a folder with its unit
        repairs, and ``FDM(name, variant="original")`` loads the package's folder without them: the L410's 99-inch
        propeller read as 99 ft, the p51d's; neither trims there.)"""
        root = jsbsim_root_dir()
        with quiet_stdout():
            fdm = jsbsim.FGFDMExec(str(root), None)
            fdm.set_debug_level(0)
            ok = fdm.load_model_with_paths(self.variant_info.model_name, str(self.variant_info.aircraft_dir),
                                           str(root / "engine"), str(root / "systems"))
        if not ok:
            raise UserInputError(f"JSBSim could not load aircraft {aircraft!r} from {self.variant_info.aircraft_dir}")
        fdm.disable_output()
        self._bind(fdm, aircraft, dt_s, apply_properties=True)

    @classmethod
    def wrap(cls, fdm: Any, aircraft: str | None = None, apply_properties: bool = False) -> FDM:
        """An :class:`FDM` around a ``jsbsim.FGFDMExec`` the user loaded (and initialized) themselves.

        Nothing of the user's session is changed: no reload, no trim, no ``run_ic``, its dt kept; the project
        configuration's ``[properties]`` (e.g. the f16's ``fcs/fbw-override``) are only written when
        ``apply_properties`` (the plugin writes them at engagement, :mod:`autopilot.host.plugin`).

        Parameters
        ----------
        fdm : jsbsim.FGFDMExec
            A loaded model.
        aircraft : str, optional
            Project configuration or JSBSim aircraft name (default: the model's name, ``fdm.get_model_name()``).

        Raises
        ------
        UserInputError
            ``fdm`` is not an ``FGFDMExec`` with a loaded model, or the aircraft is unknown.
        """
        if not isinstance(fdm, jsbsim.FGFDMExec):
            raise UserInputError(f"attach needs a jsbsim.FGFDMExec, got {type(fdm).__name__}")
        name = aircraft or str(fdm.get_model_name() or "")
        if not name:
            raise UserInputError("the FGFDMExec has no model loaded (load_model or load_script first)")
        self = cls.__new__(cls)
        self.config = resolve_config(name)
        self.variant_info = VariantInfo(self.config.base, jsbsim_root_dir() / "aircraft", {"variant": "original"})
        self.name = self.config.name
        self.variant = "original"
        dt = float(fdm.get_delta_t())
        probe = FDM(name, variant="original") if self.config.discovered else None
        self._bind(fdm, name, dt if 0.0 < dt <= 0.1 else DEFAULT_DT_S, apply_properties=apply_properties,
                   set_dt=False, discovered_from=probe)
        return self

    def _bind(self, fdm: Any, aircraft: str, dt_s: float, apply_properties: bool, set_dt: bool = True,
              discovered_from: FDM | None = None) -> None:
        """Property handles and discovery on a loaded exec. ``discovered_from``: an aircraft without a project
        configuration wrapped on a user's exec takes its effectors, throttles and engine needs from this FDM of
        our own (discovery moves the commands: never on the user's session)."""
        self.dt_s: float = float(dt_s)
        self.last_trim_note: str = ""
        """Why the last :meth:`trim_least_squares` did not trim (or its residual when it did)."""
        self._fdm = fdm
        self._pm = fdm.get_property_manager()
        self._nodes: dict[str, Any] = {}
        self.n_engines: int = 0
        while self._pm.hasNode(f"fcs/throttle-cmd-norm[{self.n_engines}]"):
            self.n_engines += 1
        if self.n_engines == 0:
            raise UserInputError(f"aircraft {aircraft!r} has no fcs/throttle-cmd-norm property")
        root = jsbsim_root_dir()
        self._xml = _xml.read(self.variant_info.model_name, root,
                              Path(self.variant_info.aircraft_dir) / self.variant_info.model_name)
        self.created_properties: tuple[str, ...] = self._create_external_properties()
        """Properties the model reads that nothing defines (FlightGear-side names), created with value 0."""
        self.throttle_paths: tuple[str, ...] = tuple(f"fcs/throttle-cmd-norm[{i}]" for i in range(self.n_engines))
        """Per engine, the property the throttle command is written to."""
        self.engine_setup: dict[str, float] = {}
        """What each engine needs to run, set before every trim (discovered aircraft): magnetos, mixture, ..."""
        self.effectors: dict[str, dict[str, float]] = {}
        """Per axis, every effector position that moves with its command and d(position)/d(command) at 0."""
        self.interlinked_yaw: tuple[str, ...] = ()
        """Yaw effectors that follow the roll command only (no independent yaw control; the rudder law is none)."""
        if apply_properties:
            for path, value in self.config.properties.items():
                self.node(path).set_double_value(value)
        if discovered_from is not None:
            self.throttle_paths, self.engine_setup = discovered_from.throttle_paths, discovered_from.engine_setup
            self.effectors, self.config = discovered_from.effectors, discovered_from.config
        elif self.config.discovered:
            self.throttle_paths = tuple(_xml.throttle_inputs(self._xml, self.n_engines))
            for p in self.throttle_paths:
                if not self._pm.hasNode(p):
                    fdm[p] = 0.0
            self.engine_setup = self._engine_setup()
            self.config = self._discover_surfaces()
        s = self.config.surfaces
        self._cmd_paths = {axis: s[axis].command for axis in ("elevator", "aileron", "rudder")}
        self._trim_paths = {axis: s[axis].trim for axis in ("elevator", "aileron", "rudder") if s[axis].trim}
        paths = dict(_FIXED_PATHS)
        for axis in ("elevator", "aileron", "rudder"):
            paths[f"{axis}_pos_rad"] = s[axis].position_rad or ""
            paths[f"{axis}_pos_norm"] = s[axis].position_norm
        self._state_nodes = tuple(self.node(paths[n]) if paths[n] else None for n in STATE_NAMES)
        # bound getters, NaN where the model lacks the signal: one pass of calls per snapshot
        self._state_getters = tuple(n.get_double_value if n is not None else _nan for n in self._state_nodes)
        self._cmd_nodes = {axis: self.node(p) for axis, p in self._cmd_paths.items()}
        self._throttle_nodes = tuple(self.node(p) for p in self.throttle_paths)
        for p in list(self._trim_paths.values()) + list(_IC_PATHS):
            self.node(p)
        self.dt_s: float = float(dt_s)
        if set_dt:
            fdm.set_dt(self.dt_s)
        self._trim_start_throttles = tuple(n.get_double_value() for n in self._throttle_nodes)
        """The throttles of this FDM as loaded, where JSBSim's trim starts: :meth:`_set_ic` puts them back (the IC
        attitude it sets itself: wings level, alpha = beta = 0)."""

    # -------------------------------------------------------------- discovery (any aircraft)
    def _create_external_properties(self) -> tuple[str, ...]:
        """Create, with value 0, every property the model's XML reads that the loaded model does not define.

        These are FlightGear-side names (``/sim/model/pushback/position-norm``, ``/controls/engines/engine/throttle``,
        ``systems/radar/range`` ...) that JSBSim resolves late and would otherwise raise on at ``run_ic``.
        """
        created = []
        for p in sorted(_xml.referenced_properties(self._xml)):
            if not _PROPERTY_NAME.match(p) or self._pm.hasNode(p):
                continue
            try:
                self._fdm[p] = 0.0
            except Exception:  # noqa: BLE001 - a token that is not a property name after all
                continue
            created.append(p)
        return tuple(created)

    def _run_ic(self) -> None:
        """``run_ic``, creating any further missing property it names (value 0) and trying again."""
        for _ in range(20):
            try:
                with quiet_stdout():
                    self._fdm.run_ic()
                return
            except Exception as exc:  # noqa: BLE001 - JSBSim raises its own types; only this message is handled
                m = _MISSING.search(str(exc))
                if not m:
                    raise UserInputError(f"aircraft {self.name!r}: JSBSim run_ic failed: "
                                         f"{' '.join(str(exc).split())[:200]}") from None
                self._fdm[m.group(1)] = 0.0
                self.created_properties = self.created_properties + (m.group(1),)
        raise UserInputError(f"aircraft {self.name!r}: run_ic keeps naming missing properties "
                             f"({', '.join(self.created_properties[-3:])})")

    def _engine_setup(self) -> dict[str, float]:
        """What the engines need to run, from their kinds: magnetos on (piston; the mixture is set per condition by
        :meth:`_set_mixtures`), propellers not feathered, cutoff off and the propeller lever forward (turbines)."""
        out: dict[str, float] = {}
        kinds = [e.kind for e in self._xml.engines]
        thrusters = [e.thruster for e in self._xml.engines]
        for i in range(self.n_engines):
            k = kinds[i] if i < len(kinds) else ""
            t = thrusters[i] if i < len(thrusters) else ""
            if k == "piston":  # the mixture is leaned to best power at each condition (_set_mixtures)
                out[f"propulsion/engine[{i}]/magneto_cmd"] = 3.0
            if t == "propeller":  # the propeller lever is left where the model puts it (pa28: at 1 its
                out[f"fcs/feather-cmd-norm[{i}]"] = 0.0  # engine quits at the start); our trim sets it after
            if k in ("turbine", "turboprop"):
                out[f"propulsion/engine[{i}]/cutoff_cmd"] = 0.0
                if t == "propeller":  # turboprop: propeller lever forward (the highest governed rpm, full power)
                    out[f"fcs/advance-cmd-norm[{i}]"] = 1.0
        if "piston" in kinds:
            out["propulsion/magneto_cmd"] = 3.0
        return {p: v for p, v in out.items() if self._pm.hasNode(p)}

    def _discover_surfaces(self) -> AircraftConfig:
        """Find the pitch, roll and yaw effectors of a discovered aircraft from its property catalog.

        At a benign initial condition, with the FCS in trim mode (actuators pass their input through) and
        integration suspended, each command ``fcs/elevator|aileron|rudder-cmd-norm`` is set to +-0.1 and every
        effector candidate is read: the ``fcs/`` properties the aerodynamics reads and every ``fcs/*-pos-rad|norm``
        of the catalog. Those that move are the axis's effectors (:attr:`effectors`, elevons, flaperons, spoilers
        and thrust vectoring included). The axis's position is the default one (``fcs/elevator-pos-rad``,
        ``fcs/left-aileron-pos-rad``, ``fcs/rudder-pos-rad``) if it moves, else the aerodynamics-read ``*-rad``
        effector with the largest gain, else a normalized one (the derivatives are then per normalized position).
        Its throws (positions at commands -1 and +1) become the channel's ``range_rad``.
        """
        import dataclasses

        f = self._fdm
        aero = {p for p in _xml.aero_properties(self._xml) if p.startswith("fcs/") and self._pm.hasNode(p)}
        catalog = [line.split(" (")[0] for line in f.query_property_catalog("fcs/").splitlines()]
        cands = sorted(aero | {p for p in catalog if p.endswith(("-pos-rad", "-pos-norm"))})
        nodes = {p: self._pm.get_node(p, False) for p in cands}
        self._ic_raw(5000.0, 120.0, 0.0, 0.0, 0.0)
        f.set_trim_status(True)
        f.suspend_integration()
        effectors: dict[str, dict[str, float]] = {}
        throws: dict[str, dict[str, tuple[float, float]]] = {}
        try:
            for axis in ("elevator", "aileron", "rudder"):
                cmd = self._pm.get_node(f"fcs/{axis}-cmd-norm", False)
                vals = {}
                for c in (0.1, -0.1, 1.0, -1.0, 0.0):
                    cmd.set_double_value(c)
                    f.run()
                    vals[c] = {p: n.get_double_value() for p, n in nodes.items()}
                gains = {p: (vals[0.1][p] - vals[-0.1][p]) / 0.2 for p in cands}
                moved = {p: g for p, g in gains.items() if abs(g) > 1e-6 and math.isfinite(g)}
                effectors[axis] = moved
                throws[axis] = {p: tuple(sorted((vals[-1.0][p], vals[1.0][p]))) for p in moved}
        finally:
            f.set_trim_status(False)
            self.set_dt(self.dt_s)
        self.effectors = effectors
        surfaces = dict(self.config.surfaces)
        channels: dict[str, dict[str, Any]] = {}
        for axis, chan in (("elevator", "Pitch"), ("aileron", "Roll"), ("rudder", "Yaw")):
            moved = effectors[axis]
            default = _variants.DEFAULT_SURFACES[axis]
            if not moved:
                linked = sorted(p for a, e in effectors.items() if a != axis for p in e if axis in p)
                if axis == "rudder" and linked and effectors["aileron"]:
                    # the yaw surface moves with the roll command only (wrightFlyer1903: rudder = -0.25 aileron,
                    # as the 1903 Flyer's hip cradle linked warping and rudder): the combined warp/rudder is the
                    # roll control and the yaw axis has no independent effector (rudder law "none")
                    self.interlinked_yaw = tuple(linked)
                    surfaces[axis] = _variants.SurfaceConfig(command=default.command, trim=default.trim,
                                                             position_rad=None, position_norm=default.command)
                    continue
                raise UserInputError(f"aircraft {self.name!r}: no effector moves with fcs/{axis}-cmd-norm"
                                     + (f" ({', '.join(linked)} follow(s) another command: interlinked, no "
                                        f"independent {chan.lower()} control)" if linked else
                                        f" (candidates: {', '.join(cands[:8])})"))
            rad = [p for p in moved if p.endswith("-rad") and p in aero]
            if default.position_rad in moved:
                pos_rad = default.position_rad
            elif rad:
                pos_rad = max(rad, key=lambda p: abs(moved[p]))
            else:
                pos_rad = None
            norms = [p for p in moved if p.endswith("-norm")]
            if default.position_norm in moved:
                pos_norm = default.position_norm
            elif pos_rad is not None and pos_rad.replace("-rad", "-norm") in moved:
                pos_norm = pos_rad.replace("-rad", "-norm")
            elif norms:
                pos_norm = max(norms, key=lambda p: (p in aero, abs(moved[p])))
            else:
                pos_norm = pos_rad
            surfaces[axis] = _variants.SurfaceConfig(command=default.command, trim=default.trim,
                                                     position_rad=pos_rad, position_norm=pos_norm)
            if pos_rad is not None:
                channels[chan] = {"range_rad": list(throws[axis][pos_rad])}
        return dataclasses.replace(self.config, surfaces=surfaces, channels=channels)

    def discovery_summary(self) -> dict[str, Any]:
        """What was discovered or changed to fly this aircraft, for a run's ``summary.json``: its kind, the FCS
        elements the bare variant bypassed (and why it could not, for a fly-by-wire law), the external properties
        created, the effectors of each axis, the throttle inputs and the engine set-up."""
        meta = self.variant_info.meta
        return {"aircraft_kind": self.config.kind or ("configured" if self.config.path else ""),
                "configured": self.config.path is not None,
                "bypassed_feedback": list(meta.get("bypassed_feedback", [])),
                "bypassed_inputs": list(meta.get("bypassed_inputs", [])),
                "fbw_kept": list(meta.get("fbw", [])),
                "fbw_direct": list(meta.get("fbw_direct", [])),
                "flightgear_mirrors": list(meta.get("flightgear_mirrors", [])),
                "bypassed_engine_limiters": list(meta.get("bypassed_engine_limiters", [])),
                "zero_lag_actuators": list(meta.get("zero_lag_actuators", [])),
                "unit_repairs": list(meta.get("unit_repairs", [])),
                "fuel_feed_added": list(meta.get("fuel_feed_added", [])),
                "created_properties": list(self.created_properties),
                "effectors": {a: sorted(e) for a, e in self.effectors.items()},
                "surfaces": {a: s.position_rad or s.position_norm for a, s in self.config.surfaces.items()},
                "throttle_inputs": list(self.throttle_paths) if self.config.discovered else [],
                "engine_setup": dict(self.engine_setup)}

    # -------------------------------------------------------------- properties
    @property
    def raw(self) -> Any:
        """The underlying ``jsbsim.FGFDMExec`` (for what this adapter does not wrap; prefer the methods)."""
        return self._fdm

    def has_property(self, path: str) -> bool:
        return bool(self._pm.hasNode(path))

    def node(self, path: str) -> Any:
        """Cached ``FGPropertyNode`` of ``path``, checked against the model's property catalog.

        Raises
        ------
        UserInputError
            The model has no such property.
        """
        n = self._nodes.get(path)
        if n is None:
            if not self._pm.hasNode(path):
                raise UserInputError(f"aircraft {self.name!r} ({self.variant}) has no property {path!r}")
            n = self._pm.get_node(path, False)
            self._nodes[path] = n
        return n

    def create(self, path: str, value: float) -> Any:
        """The node of ``path``, created with ``value`` if the model has no such property yet (an existing one keeps
        its value: a script's ``<property value=...>`` or the user's setting wins)."""
        if not self._pm.hasNode(path):
            self._pm.get_node(path, True).set_double_value(float(value))
        self._nodes.pop(path, None)
        return self.node(path)

    @classmethod
    def from_script(cls, script: str | Path, properties: Mapping[str, float] = (),
                    aircraft: str | None = None) -> FDM:
        """A JSBSim XML script loaded into a new ``FGFDMExec`` (with its aircraft, initial condition and events),
        wrapped as by :meth:`wrap`; ``properties`` (path -> value) are created *before* the script loads, so its
        events and conditions find them. ``run_ic()`` is not called (the caller's loop does it).

        Raises
        ------
        UserInputError
            No such file, or JSBSim refused the script (one line).
        """
        path = Path(script)
        if not path.is_file():
            raise UserInputError(f"script {str(path)!r} does not exist")
        root = jsbsim_root_dir()
        with quiet_stdout():
            fdm = jsbsim.FGFDMExec(str(root), None)
            fdm.set_debug_level(0)
            pm = fdm.get_property_manager()
            for p, v in dict(properties).items():
                pm.get_node(p, True).set_double_value(float(v))
            try:
                ok = fdm.load_script(str(path.resolve()))
            except Exception as exc:  # jsbsim raises its own BaseError subclasses for a malformed script
                raise UserInputError(f"JSBSim could not load script {str(path)!r}: {exc}") from None
        if not ok:
            raise UserInputError(f"JSBSim could not load script {str(path)!r} (not a JSBSim runscript, or its "
                                 f"aircraft/initialization is missing)")
        fdm.disable_output()
        return cls.wrap(fdm, aircraft)

    def run_ic(self) -> None:
        """``FGFDMExec.run_ic()`` (quiet)."""
        with quiet_stdout():
            self._fdm.run_ic()

    def get(self, path: str) -> float:
        return self.node(path).get_double_value()

    def set(self, path: str, value: float) -> None:
        self.node(path).set_double_value(float(value))

    @property
    def surface_paths(self) -> dict[str, _variants.SurfaceConfig]:
        return dict(self.config.surfaces)

    # -------------------------------------------------------------- per step
    def state(self) -> State:
        """Snapshot of :data:`STATE_NAMES` as a frozen :class:`State`."""
        return State(*[g() for g in self._state_getters])

    def state_array(self) -> np.ndarray:
        """Snapshot as a float array in the order of :data:`STATE_NAMES` (NaN where a model lacks a signal)."""
        return np.array([g() for g in self._state_getters])

    def command(self, elevator_norm: float | None = None, aileron_norm: float | None = None,
                rudder_norm: float | None = None, throttle_norm: float | None = None) -> None:
        """Write pilot commands (``fcs/*-cmd-norm``, -1..1; throttle 0..1 to every engine). None leaves one as is.

        Trim commands (``fcs/pitch-trim-cmd-norm`` etc.) are not touched: the FCS sums them with these.
        """
        if elevator_norm is not None:
            self._cmd_nodes["elevator"].set_double_value(elevator_norm)
        if aileron_norm is not None:
            self._cmd_nodes["aileron"].set_double_value(aileron_norm)
        if rudder_norm is not None:
            self._cmd_nodes["rudder"].set_double_value(rudder_norm)
        if throttle_norm is not None:
            for n in self._throttle_nodes:
                n.set_double_value(throttle_norm)

    def engine_state_keeper(self):
        """A function that writes the turboprops' gas-generator speed (``propulsion/engine[i]/n1``) back to its
        value now, or None without turboprops. JSBSim's FGTurboProp enters its trim phase on any step with dt = 0
        (``run_ic``, trim, the FCS evaluations) and sets N1 to idle on the next real step (FGTurboProp.cpp,
        "When trimming is finished"): the DHC6 started each flight at 68 % N1 instead of its trimmed 95 %, thrust
        halved for 2 s, and the law flew through that (gamma 0.14 deg off, track 0.044 deg). The host calls it
        after the first step of a flight."""
        nodes = [self.node(f"propulsion/engine[{i}]/n1") for i, e in enumerate(self._xml.engines[: self.n_engines])
                 if e.kind == "turboprop" and self.has_property(f"propulsion/engine[{i}]/n1")]
        if not nodes:
            return None
        values = [n.get_double_value() for n in nodes]

        def restore() -> None:
            for n, v in zip(nodes, values):
                n.set_double_value(v)

        return restore

    def step(self, n: int = 1) -> None:
        """Run ``n`` integration steps of ``dt_s``."""
        run = self._fdm.run
        for _ in range(n):
            run()

    def set_dt(self, dt_s: float) -> None:
        """Set the integration step (s) and resume integration (both undone by ``FGLinearization``)."""
        if not (isinstance(dt_s, (int, float)) and 0.0 < dt_s <= 0.1):
            raise UserInputError(f"dt_s = {dt_s!r} must be in (0, 0.1] s")
        self.dt_s = float(dt_s)
        self._fdm.set_dt(self.dt_s)
        if self._fdm.integration_suspended():
            self._fdm.resume_integration()

    def stream_flightgear(self, port: int = 5550, rate_hz: float = 30.0, host: str = "localhost") -> Path:
        """Stream the state to FlightGear through JSBSim's own ``FLIGHTGEAR`` output directive (UDP).

        Writes the directive file under ``jsbsim_models/.cache/`` and enables output; returns the file's path.
        FlightGear listens with ``--fdm=null --native-fdm=socket,in,<rate>,,<port>,udp``.
        """
        if not (isinstance(port, int) and 1 <= port <= 65535) or not 0.0 < rate_hz <= 1000.0:
            raise UserInputError(f"FlightGear port {port!r} / rate {rate_hz!r}; allowed: port 1..65535, rate (0, 1000] Hz")
        path = _variants.CACHE_DIR / f"flightgear-{host}-{port}.xml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f'<?xml version="1.0"?>\n<output name="{host}" type="FLIGHTGEAR" port="{port}" '
                        f'protocol="UDP" rate="{rate_hz:g}"/>\n')
        with quiet_stdout():
            if not self._fdm.set_output_directive(str(path)):
                raise UserInputError(f"JSBSim refused the FlightGear output directive {path}")
        self._fdm.enable_output()
        return path

    @property
    def sim_time_s(self) -> float:
        return float(self._fdm.get_sim_time())

    # -------------------------------------------------------------- trim
    def _set_ic(self, altitude_ft: float, speed_kcas: float, gamma_deg: float, heading_deg: float,
                phi_deg: float, throttle_norm: float | None = None) -> None:
        for axis in ("elevator", "aileron", "rudder"):
            self._cmd_nodes[axis].set_double_value(0.0)
        for p in self._trim_paths.values():
            self.set(p, 0.0)
        # JSBSim's trim starts from the IC's attitude and velocity direction and from the current throttles. Left
        # as the last trim, flight or IC edit left them, a reused FDM failed trims a fresh one passes: the campaign
        # writes the IC's north/east velocity for the next heading before its psi, and JSBSim's IC keeps that
        # velocity direction through the later ic/vc-kts and ic/psi (A320 after a turn and a climb: ic/alpha
        # 170 deg, then no speed at 30000 ft trimmed). Start from wings level on the heading, the velocity along
        # the body x axis (alpha = beta = 0), and the throttles of the FDM as loaded.
        f = self._fdm
        for path, value in (("ic/phi-rad", 0.0), ("ic/theta-rad", 0.0), ("ic/psi-true-deg", heading_deg),
                            ("ic/u-fps", 100.0), ("ic/v-fps", 0.0), ("ic/w-fps", 0.0)):
            f[path] = value
        throttles = getattr(self, "_trim_start_throttles", ())
        for n, v in zip(self._throttle_nodes, throttles):
            n.set_double_value(throttle_norm if throttle_norm is not None else v)
        self._ic_raw(altitude_ft, speed_kcas, gamma_deg, heading_deg, phi_deg)

    CRUISE_CONFIGURATION: tuple[str, ...] = ("fcs/flap-cmd-norm", "fcs/speedbrake-cmd-norm", "fcs/spoiler-cmd-norm")
    """Commands set to 0 before every trim of a discovered aircraft (gear: ``gear/gear-cmd-norm`` = 0, always)."""

    def _ic_raw(self, altitude_ft: float, speed_kcas: float, gamma_deg: float, heading_deg: float,
                phi_deg: float) -> None:
        """Initial condition, engines started (with what they need to run), gear up, ``run_ic``."""
        f = self._fdm
        for path, value in (("ic/h-sl-ft", altitude_ft), ("ic/vc-kts", speed_kcas), ("ic/gamma-deg", gamma_deg),
                            ("ic/psi-true-deg", heading_deg), ("ic/phi-deg", phi_deg), ("ic/beta-deg", 0.0),
                            ("ic/p-rad_sec", 0.0), ("ic/q-rad_sec", 0.0), ("ic/r-rad_sec", 0.0)):
            f[path] = value
        for path, value in self.engine_setup.items():
            f[path] = value
        if self.config.discovered:  # clean for cruise: flaps, speed brakes and spoilers in (gear below)
            for path in self.CRUISE_CONFIGURATION:
                if self.has_property(path):
                    f[path] = 0.0
        if not self._turboprops_running():  # a restart puts FGTurboProp through its engine steady state
            f["propulsion/set-running"] = -1
        f["gear/gear-cmd-norm"] = 0.0
        if self.has_property("gear/gear-pos-norm"):
            f["gear/gear-pos-norm"] = 0.0
        f.set_dt(self.dt_s)
        if f.integration_suspended():
            f.resume_integration()
        self._run_ic()
        if self.config.discovered:
            # run_ic re-initializes the engines: start them again on the initialized state (c310, c182, Boeing314
            # are not running otherwise), with what they need to run
            for path, value in self.engine_setup.items():
                f[path] = value
            self._set_mixtures()
            self._spin_up()

    def _mixture_paths(self) -> list[tuple[str, str]]:
        """``(command, position)`` of every piston engine's mixture (discovered aircraft)."""
        return [(f"fcs/mixture-cmd-norm[{i}]", f"fcs/mixture-pos-norm[{i}]")
                for i, e in enumerate(self._xml.engines[: self.n_engines])
                if e.kind == "piston" and self.has_property(f"fcs/mixture-cmd-norm[{i}]")]

    def _set_mixtures(self) -> None:
        """Lean every piston mixture to best power at the current altitude (what the pilot does), as
        :data:`BEST_POWER_FUEL_AIR` defines it for JSBSim's piston model.

        FGPiston's fuel/air ratio is ``1.3 mixture p_SL / (14.7 p)`` (``doFuelFlow``), so a full-rich mixture of 1
        gives 0.088 at sea level but 0.128 at 10000 ft, beyond the end of its efficiency table (0.125): the engine
        makes no power and stops (the B17 at 10000 ft, started full rich, ran at -130 hp). Where the model's own FCS
        writes the mixture position (an automatic mixture control: c310, p51d, Camel), the command whose position
        comes nearest best power is taken, from a scan of the lever with the FCS run at dt = 0; elsewhere the
        command is the best-power mixture itself (capped at 1)."""
        paths = self._mixture_paths()
        if not paths:
            return
        f = self._fdm
        ratio = f["atmosphere/P-psf"] / f["atmosphere/P-sl-psf"]

        def fuel_air(mixture: float) -> float:
            """FGPiston's fuel/air ratio at a mixture position: 1.3 * mixture * p_SL / (14.7 p)."""
            return 1.3 * mixture / (14.7 * ratio)

        target = min(1.0, BEST_POWER_FUEL_AIR / fuel_air(1.0))
        written = {p for _, _, part in self._xml.parts for ch in part.iter("channel") for c in ch
                   for p in _xml.component_output(c)}
        auto = [(c, p) for c, p in paths if p in written or (p.endswith("[0]") and p[:-3] in written)]
        for c, _ in paths:
            f[c] = target
        if not auto:
            return
        best: dict[str, tuple[float, float]] = {}
        suspended = f.integration_suspended()
        f.suspend_integration()
        try:
            for lever in sorted({round(0.05 * k, 2) for k in range(1, 21)} | {target}, reverse=True):
                for c, _ in auto:
                    f[c] = lever
                f.run()
                for c, p in auto:
                    err = abs(fuel_air(f[p]) - BEST_POWER_FUEL_AIR)
                    if c not in best or err < best[c][1] - 1e-4:
                        best[c] = (lever, err)
        finally:
            for c, _ in auto:  # (a run that raised before any lever was scored leaves the best-power command)
                f[c] = best[c][0] if c in best else target
            if not suspended:
                self.set_dt(self.dt_s)

    def _turboprops_running(self) -> bool:
        """A discovered aircraft whose engines are all FGTurboProps, all running: they are not started again.

        ``set-running`` runs JSBSim's engine steady state (``GetSteadyState``: up to 6000 engine steps of 0.5 s),
        where a light propeller's rpm swings wildly and FGTurboProp's torque limiter (IELU), seeing those torques,
        winds its remembered throttle far below zero: afterwards the engine stays near or below idle at full
        throttle (pc7 at 12000 ft: N1 80-89 % instead of 100 % after a few trims on one FDM, every trim failing
        for thrust). A running FGTurboProp stays running through ``run_ic``."""
        if not self.config.discovered:
            return False
        engines = self._xml.engines[: self.n_engines]
        return bool(engines) and all(e.kind == "turboprop" for e in engines) and all(
            self._fdm[f"propulsion/engine[{i}]/set-running"] >= 1.0 for i in range(self.n_engines))

    def _spool_turboprops(self) -> None:
        """Put every running FGTurboProp's N1 at its steady value for the current throttle position,
        ``idle + position (max - idle)`` (``FGTurboProp::Run``), so only the propeller governor is left to settle
        when the engines are marched: N1 follows the throttle with time constants of 1 s up and 2.4 s down, and its
        slow tail left the pc7's thrust at one throttle 4 lb apart (udot 1e-3 g) from one relaxation to the next.
        The FCS is run once at dt = 0 first for the throttle position."""
        if not self.config.discovered:
            return
        f = self._fdm
        engines = [(i, e) for i, e in enumerate(self._xml.engines[: self.n_engines])
                   if e.kind == "turboprop" and e.n1_pct is not None and self.has_property(f"propulsion/engine[{i}]/n1")]
        if not engines:
            return
        self._run_ic_keeping_engines()
        for i, e in engines:
            if f[f"propulsion/engine[{i}]/set-running"] >= 1.0:
                idle, top = e.n1_pct
                pos = min(1.0, max(0.0, f[f"fcs/throttle-pos-norm[{i}]"]))
                f[f"propulsion/engine[{i}]/n1"] = idle + pos * (top - idle)

    SPIN_UP_S: float = 2.0
    """Engine spin-up before a discovered aircraft's trim (s of simulated time at full throttle)."""

    def _spin_up(self) -> None:
        """Run the engines at full throttle for :attr:`SPIN_UP_S`, then put the airframe back to the IC.

        JSBSim's engine steady state starts from the engine's current state, and a piston engine at idle rpm behind
        a coarse propeller settles on its low-rpm branch (c310: -53 lb of thrust at full throttle against 728 lb
        on the branch it reaches from a running engine). ``run_ic`` resets the airframe but not the engines.
        ``set-running`` puts every mixture back to 1 (full rich): the piston mixtures are leaned again right after
        it (:meth:`_set_mixtures`).
        """
        f = self._fdm
        nodes = [self._pm.get_node(p, False) for p in self.throttle_paths]
        saved = [n.get_double_value() for n in nodes]
        for n in nodes:
            n.set_double_value(1.0)
        f.run()  # the FCS passes the throttle on before the start: a piston engine started at idle may quit
        if not self._turboprops_running():
            f["propulsion/set-running"] = -1
            self._set_mixtures()  # set-running puts every mixture back to 1 (full rich)
        starter = self.has_property("propulsion/starter_cmd") and any(e.kind == "piston" for e in self._xml.engines)
        if starter:  # p51d, Boeing314: set-running alone leaves them stopped; magnetos and starter start them
            f["propulsion/magneto_cmd"] = 3.0
            f["propulsion/starter_cmd"] = 1.0
        for _ in range(int(round(self.SPIN_UP_S / self.dt_s))):
            f.run()
        if starter:
            f["propulsion/starter_cmd"] = 0.0
        for n, v in zip(nodes, saved):
            n.set_double_value(v)
        self._run_ic()

    @property
    def propeller_driven(self) -> bool:
        """A discovered aircraft with propellers (its identification uses central differences: FGLinearization's
        engine steady state ran for minutes on the Boeing314 and the Short S.23)."""
        return self.config.discovered and any(e.thruster == "propeller" for e in self._xml.engines[: self.n_engines])

    def _governed_propeller(self) -> bool:
        """A discovered aircraft with a constant-speed propeller: :meth:`trim_least_squares` is tried first.

        JSBSim's trim puts the engines to steady state with 0.5 s steps, which throws a propeller governor
        (``Pitch -= dRPM * dt``) from stop to stop: on such aircraft it mostly fails, and a failing attempt took
        38 s on the c310 (6000 ft / 150 KCAS) and 42 s on the pc7 (8000 ft / 150 KCAS), leaving NaN engine states
        on the c310. It was kept for the DHC6 at 8000 ft / 130 KCAS, where ours found too little thrust (measured
        again: ours trims it there now, throttle 0.904), and stays the fallback of :meth:`trim` (on turboprops only
        where the propellers hold their rpm, :meth:`_propellers_steady`)."""
        return self.config.discovered and any(e.thruster == "propeller" and e.rpm is not None and e.pitch_deg
                                              for e in self._xml.engines[: self.n_engines])

    def _try_trim(self, mode: int) -> bool:
        with quiet_stdout():
            try:
                self._fdm.do_trim(mode)
            except jsbsim.TrimFailureError:
                return False
        return True

    def trim(self, altitude_ft: float, speed_kcas: float, gamma_deg: float = 0.0, heading_deg: float = 0.0,
             phi_deg: float | None = None, hint: bool = True) -> TrimPoint:
        """Trim at a condition: JSBSim full trim (mode 1), or steady turn (mode 5) when ``phi_deg`` is given.

        Parameters
        ----------
        altitude_ft : float
            Altitude above sea level, ft.
        speed_kcas : float
            Calibrated airspeed, kt.
        gamma_deg : float
            Flight-path angle, deg (> 0 climbing).
        heading_deg : float
            True heading, deg.
        phi_deg : float or None
            Bank angle of a steady turn, deg; None for wings-level full trim.
        hint : bool
            On failure, scan ``config.trim_scan_kcas`` at the same altitude for the message (a handful of trims).

        Raises
        ------
        UserInputError
            A non-finite or out-of-range condition.
        TrimError
            JSBSim's trim failed: one line naming the condition and the speeds that trim at that altitude.
        """
        for label, v, lo, hi in (("altitude_ft", altitude_ft, -1000.0, 100000.0),
                                 ("speed_kcas", speed_kcas, 1.0, 2000.0), ("gamma_deg", gamma_deg, -60.0, 60.0),
                                 ("heading_deg", heading_deg, -360.0, 720.0),
                                 ("phi_deg", 0.0 if phi_deg is None else phi_deg, -80.0, 80.0)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise UserInputError(f"{label} = {v!r} is outside the allowed range [{lo:g}, {hi:g}]")
        mode = 1 if phi_deg is None else 5
        point = self._trim_any(altitude_ft, speed_kcas, gamma_deg, heading_deg, phi_deg)
        if point is None:
            cond = (f"{self.name} at {altitude_ft:g} ft, {speed_kcas:g} KCAS, gamma {gamma_deg:g} deg"
                    + ("" if phi_deg is None else f", phi {phi_deg:g} deg"))
            msg = (f"JSBSim {'full' if mode == 1 else 'steady-turn'} trim failed for {cond}"
                   + ("" if mode != 1 else f" (and the least-squares trim: {self.last_trim_note})"))
            if hint:
                good = self.trimmable_speeds(altitude_ft, gamma_deg)
                scan = ", ".join(f"{v:g}" for v in self.config.trim_scan_kcas)
                if good:
                    msg += (f"; trimmable band at {altitude_ft:g} ft: {min(good):g}-{max(good):g} KCAS "
                            f"(of {', '.join(f'{v:g}' for v in good)} KCAS)")
                else:
                    lower = self.trimmable_altitudes(speed_kcas, altitude_ft, gamma_deg)
                    msg += (f"; none of {scan} KCAS trims at {altitude_ft:g} ft"
                            + (f"; {speed_kcas:g} KCAS trims at {', '.join(f'{h:g}' for h in lower)} ft"
                               if lower else ""))
            raise TrimError(msg)
        return point

    def _trim_any(self, altitude_ft: float, speed_kcas: float, gamma_deg: float = 0.0, heading_deg: float = 0.0,
                  phi_deg: float | None = None, jsbsim_trim: bool = True) -> TrimPoint | None:
        """JSBSim's trim, then :meth:`trim_least_squares` (straight, zero sideslip, the bank free); None if neither
        finds a steady flight.

        On a discovered aircraft with a governed (constant-speed) propeller the order is reversed
        (:meth:`_governed_propeller`), and ``jsbsim_trim=False`` leaves JSBSim's trim out (an envelope scan)."""
        mode = 1 if phi_deg is None else 5
        ours_first = mode == 1 and self._governed_propeller()
        if ours_first:
            point = self.trim_least_squares(altitude_ft, speed_kcas, gamma_deg, heading_deg)
            if point is not None or not jsbsim_trim:
                return point
        self._set_ic(altitude_ft, speed_kcas, gamma_deg, heading_deg, 0.0 if phi_deg is None else phi_deg)
        if self._try_trim(mode):
            self.set_dt(self.dt_s)
            point = self.trim_point(altitude_ft, gamma_deg, heading_deg, phi_deg)
            if abs(point.speed_kcas - speed_kcas) < max(0.5, 0.01 * speed_kcas) and self._propellers_steady():
                return point
        if self.config.discovered:  # a failed JSBSim trim can leave the engines stopped (Concorde: every later
            with quiet_stdout():  # trim then fails) or at NaN (c310): start again from the initial conditions
                self._fdm.reset_to_initial_conditions(0)
        if mode != 1:
            self.last_trim_note = "not tried for a steady turn"
            return None
        if ours_first:
            return None
        point = self.trim_least_squares(altitude_ft, speed_kcas, gamma_deg, heading_deg)
        if point is not None or not jsbsim_trim:
            return point
        # last: JSBSim's trim from mid throttle (its throttle axis from idle missed the Short S.23 at 6000 ft /
        # 110 KCAS, udot/g 5.6e-4 left, where from 0.375 it trims; TRIM_RETRY_THROTTLE)
        note = self.last_trim_note
        self._set_ic(altitude_ft, speed_kcas, gamma_deg, heading_deg, 0.0, throttle_norm=self.TRIM_RETRY_THROTTLE)
        if self._try_trim(mode):
            self.set_dt(self.dt_s)
            point = self.trim_point(altitude_ft, gamma_deg, heading_deg, phi_deg)
            if abs(point.speed_kcas - speed_kcas) < max(0.5, 0.01 * speed_kcas) and self._propellers_steady():
                return point
        if self.config.discovered:
            with quiet_stdout():
                self._fdm.reset_to_initial_conditions(0)
        self.last_trim_note = note
        return None

    TRIM_RPM_RATE_TOL_1_S: float = 0.01
    """Largest propeller rpm rate (fraction of the rpm per second) with which a JSBSim trim of an aircraft with
    turboprops is accepted (:meth:`_propellers_steady`)."""

    def _propellers_steady(self) -> bool:
        """Whether the turboprops' propellers hold their rpm at the state JSBSim's trim left (True without
        turboprops, the FDM untouched).

        JSBSim's trim evaluates at dt = 0, where FGTurboProp makes no power: the thrust it balances is that of the
        propeller rpm left by whatever ran before, whatever the throttle, and it can accept a throttle that does not
        hold that rpm. Measured on pogo-jsbsim at 12000 ft / 235 KCAS on an FDM trimmed and identified before:
        JSBSim's trim at throttle 0.40 (N1 58 %) where ours needs 0.76 (N1 84 %); flown, the thrust fell from 1415
        to 12 lb in 1 s and the airspeed by 32 ft/s in 10 s. The rpm rate there is 2.7 /s of the rpm; on our trims
        of the pogo and the DHC6 it is 1e-5 to 1.1e-4 /s. Read over one step of 1 us with N1 kept, after one that
        leaves FGTurboProp's trim phase (:meth:`engine_state_keeper`)."""
        keep = self.engine_state_keeper()
        if keep is None:
            return True
        nodes = [self.node(f"propulsion/engine[{i}]/propeller-rpm") for i in range(self.n_engines)
                 if self.has_property(f"propulsion/engine[{i}]/propeller-rpm")]
        f, step = self._fdm, 1e-6
        f.set_dt(step)
        f.run()
        keep()
        before = [n.get_double_value() for n in nodes]
        f.run()
        keep()
        f.set_dt(self.dt_s)
        rates = [abs(b - a) / step / max(a, 1.0) for a, b in zip(before, (n.get_double_value() for n in nodes))]
        return all(r <= self.TRIM_RPM_RATE_TOL_1_S for r in rates)

    TRIM_RETRY_THROTTLE: float = 0.5
    """Throttle JSBSim's trim starts from on its second attempt (after ours failed), mid-range."""

    # -------------------------------------------------------------- our own trim
    TRIM_TOL: float = 5e-4
    """Acceptance of :meth:`trim_least_squares`: the largest body acceleration left, u/v/w dot in g and p/q/r dot in
    rad/s^2 (5e-4 g = 0.016 ft/s^2; 5e-4 rad/s^2 = 0.03 deg/s^2), after a last second of engine marching."""

    TRIM_ALPHA_DEG: tuple[float, float] = (-10.0, 20.0)
    """Alpha range searched by :meth:`trim_least_squares` (deg)."""

    def _set_condition(self, x: Any, altitude_ft: float, speed_kcas: float, gamma_rad: float,
                       heading_rad: float) -> None:
        """Write a straight-flight condition ``x = (alpha_rad, phi_rad, elevator, aileron, rudder)`` at zero
        sideslip (commands in ``fcs/*-cmd-norm``) into the IC and the command properties.

        The side force is balanced by the bank, not by a sideslip, as in JSBSim's own full trim (its ``tHmgt``
        axis holds the ground track on the heading through beta, ``tVdot`` is trimmed with phi): the laws hold
        beta = 0, so a trim with the propeller's side force in a sideslip (c182 -0.24 deg, pa28 -0.35, dr1 -0.79
        wings level) started every flight with a track step of that size as the rudder took the sideslip out."""
        f = self._fdm
        alpha, phi, de, da, dr = (float(v) for v in x)
        for path, value in (("ic/h-sl-ft", altitude_ft), ("ic/vc-kts", speed_kcas), ("ic/gamma-rad", gamma_rad),
                            ("ic/alpha-rad", alpha), ("ic/beta-rad", 0.0), ("ic/phi-rad", phi),
                            ("ic/psi-true-rad", heading_rad), ("ic/p-rad_sec", 0.0), ("ic/q-rad_sec", 0.0),
                            ("ic/r-rad_sec", 0.0)):
            f[path] = value
        self._cmd_nodes["elevator"].set_double_value(de)
        self._cmd_nodes["aileron"].set_double_value(da)
        self._cmd_nodes["rudder"].set_double_value(dr)

    def trim_residuals(self, x: Any, altitude_ft: float, speed_kcas: float, gamma_rad: float,
                       heading_rad: float) -> np.ndarray:
        """Body accelerations at a straight, zero-sideslip condition with the engines as they are
        (:meth:`_set_condition`):
        the IC is initialized and the models run once with integration suspended and the FCS in trim mode
        (actuators pass their input through), as JSBSim's FGTrim evaluates an axis.

        Returns ``(udot/g, vdot/g, wdot/g, pdot, qdot, rdot)`` (rad/s^2).

        A turboprop makes no power at dt = 0 (FGTurboProp's trim phase: HP = 0, so no torque reaction on the
        airframe; the DHC6 trimmed with 0.1 deg of aileron where it flies with 0.8): its forces are read after two
        steps of 1 us instead, the first leaving the trim phase, N1 written back after it (:meth:`engine_state_keeper`).
        """
        f = self._fdm
        self._set_condition(x, altitude_ft, speed_kcas, gamma_rad, heading_rad)
        if self._run_ic_keeping_engines():
            f.set_dt(1e-6)
            f.run()
            f.set_dt(self.dt_s)
        return np.array([f["accelerations/udot-ft_sec2"] / G_FTPS2, f["accelerations/vdot-ft_sec2"] / G_FTPS2,
                         f["accelerations/wdot-ft_sec2"] / G_FTPS2, f["accelerations/pdot-rad_sec2"],
                         f["accelerations/qdot-rad_sec2"], f["accelerations/rdot-rad_sec2"]])

    def _run_ic_keeping_engines(self) -> bool:
        """:meth:`_run_ic`; with turboprops, then a step of 1 us that takes FGTurboProp out of its trim phase, with
        N1 written back after it (:meth:`engine_state_keeper`). True where that step was taken."""
        keep = self.engine_state_keeper()
        self._run_ic()
        if keep is None:
            return False
        self._fdm.set_dt(1e-6)
        self._fdm.run()
        keep()
        self._fdm.set_dt(self.dt_s)
        return True

    ENGINE_RELAX_S: float = 0.75
    """Engine time marched per throttle iteration of :meth:`trim_least_squares` (s)."""

    def _relax_engines(self, x: Any, throttle: float, cond: tuple[float, float, float, float], seconds: float) -> None:
        """March the engines (rpm, governor, spool) in real time at a (nearly) frozen airframe: the airframe is put
        back to the condition every 15 steps (1/8 s at 120 Hz), so the engine states evolve there. At least
        ``seconds``, then on in 0.25 s chunks (up to 20 s in all) until the total thrust changes by less than 0.02 %
        over a chunk (a turbine spooling up takes seconds; dr1's rotary engine about 10 s). Turboprops march at the
        frozen airframe too, each return to the condition followed by :meth:`_run_ic_keeping_engines` (FGTurboProp
        would otherwise restart from idle N1 after every ``run_ic``)."""
        for n in self._throttle_nodes:
            n.set_double_value(throttle)
        self._set_condition(x, *cond)
        self._spool_turboprops()
        self.march_engines(seconds)

    def march_engines(self, seconds: float) -> None:
        """The march of :meth:`_relax_engines` at the initial condition as it is set (``ic/*``) and the current
        throttles: the engine states evolve in real time while the airframe goes back to the IC every 15 steps, at
        least ``seconds``, then in 0.25 s chunks (up to 20 s in all) until the total thrust changes by less than
        0.02 % over a chunk."""
        run = self._fdm.run
        thrust = [f"propulsion/engine[{i}]/thrust-lbs" for i in range(self.n_engines)
                  if self.has_property(f"propulsion/engine[{i}]/thrust-lbs")]

        def march(t_s: float) -> float:
            for k in range(max(1, int(round(t_s / self.dt_s)))):
                if k % 15 == 0:  # back to the condition every 1/8 s
                    self._run_ic_keeping_engines()
                run()
            return sum(self._fdm[p] for p in thrust)

        last = march(seconds)
        elapsed = seconds
        while elapsed < 20.0:
            now = march(0.25)
            elapsed += 0.25
            if abs(now - last) <= 0.0002 * max(abs(now), 1.0):
                break
            last = now

    def trim_least_squares(self, altitude_ft: float, speed_kcas: float, gamma_deg: float = 0.0,
                           heading_deg: float = 0.0) -> TrimPoint | None:
        """Our own straight-flight trim, where JSBSim's fails: least squares over alpha, the bank (at zero sideslip,
        as JSBSim's trim) and the three commands
        (``scipy.optimize.least_squares``, bounded trust region) with the body accelerations v/w/p/q/r dot as
        residuals (:meth:`trim_residuals`), inside a secant iteration of the throttle on u dot.

        The engines are not put to steady state by JSBSim's ``GetSteadyState`` (with its 0.5 s step a propeller
        governor, ``Pitch -= dRPM * dt``, throws the blade to a stop, and a piston engine may settle on a low-rpm
        branch): between throttle iterations they are marched in real time at the frozen airframe
        (:meth:`_relax_engines`, :attr:`ENGINE_RELAX_S`), so governors, spools and rpm settle as in flight; the
        airframe unknowns are solved with the engines frozen. Unlike JSBSim's trim (one control per axis, in turn,
        the elevator through the pitch-trim command only), the airframe unknowns move together.

        Accepted when every residual, after a final second of engine marching, is below :attr:`TRIM_TOL`; the
        condition is then left as the FDM's initial condition (commands in ``fcs/*-cmd-norm``, trim commands 0) and
        returned, else None with the reason in :attr:`last_trim_note`. Bounds: alpha :attr:`TRIM_ALPHA_DEG`,
        |phi| <= 15 deg, commands -1..1, throttle 0..1.
        """
        from scipy.optimize import least_squares

        f = self._fdm
        thrust = [f[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(self.n_engines)
                  if self.has_property(f"propulsion/engine[{i}]/thrust-lbs")]
        if not all(math.isfinite(t) for t in thrust):  # left at NaN by a failed JSBSim trim (c310)
            with quiet_stdout():
                f.reset_to_initial_conditions(0)
        self._set_ic(altitude_ft, speed_kcas, gamma_deg, heading_deg, 0.0)
        cond = (altitude_ft, speed_kcas, gamma_deg * RAD_PER_DEG, heading_deg * RAD_PER_DEG)
        lo = np.array([self.TRIM_ALPHA_DEG[0] * RAD_PER_DEG, -0.26, -1.0, -1.0, -1.0])
        hi = np.array([self.TRIM_ALPHA_DEG[1] * RAD_PER_DEG, 0.26, 1.0, 1.0, 1.0])
        x = np.array([0.05, 0.0, 0.0, 0.0, 0.0])

        def fun(z):
            return self.trim_residuals(z, *cond)[1:]

        def jac(z):  # forward differences with absolute steps (scipy's relative steps are 1e-8 at 0)
            f0 = fun(z)
            out = np.empty((5, 5))
            for j in range(5):
                h = 1e-4 if z[j] + 1e-4 <= hi[j] else -1e-4
                zj = z.copy()
                zj[j] += h
                out[:, j] = (fun(zj) - f0) / h
            return out

        def airframe(x0):
            fun(x0)  # the first evaluation after engine marching settles the FCS and engines at dt = 0
            sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf",
                                x_scale=np.array([0.05, 0.05, 0.3, 0.3, 0.3]), xtol=1e-12, ftol=1e-12, gtol=1e-12,
                                max_nfev=40)
            return sol.x

        hist: list[tuple[float, float]] = []
        thr = 0.6
        res = np.full(6, np.inf)
        f.set_trim_status(True)
        try:
            for it in range(20):
                self._relax_engines(x, thr, cond, self.ENGINE_RELAX_S * (2.0 if it == 0 else 1.0))
                x = airframe(x)
                res = self.trim_residuals(x, *cond)
                hist.append((thr, float(res[0])))
                if np.max(np.abs(res[1:])) > 40.0 * self.TRIM_TOL:
                    break  # no alpha and surfaces hold the airframe (below its stall speed, beyond an authority)
                if it == 0 and res[0] < -10.0 * self.TRIM_TOL and thr < 1.0:
                    thr = 1.0  # is there thrust enough at all? one look at full throttle before the secant
                    continue
                if it == 1 and hist[0][1] < 0.0 and res[0] < -10.0 * self.TRIM_TOL and thr == 1.0:
                    break  # not enough thrust at full throttle
                if np.max(np.abs(res)) < self.TRIM_TOL:
                    self._relax_engines(x, thr, cond, 1.0)
                    res = self.trim_residuals(x, *cond)
                    if np.max(np.abs(res)) < self.TRIM_TOL:
                        break
                    continue
                # u dot rises with throttle: keep the bracket, take the secant step inside it, else bisect
                below = [t for t, u in hist if u < 0.0]
                above = [t for t, u in hist if u > 0.0]
                if below and above and max(below) >= min(above):
                    # an earlier point was measured before its engines had settled (dr1's rotary engine takes
                    # about 10 s at the frozen airframe): keep the latest one only
                    hist = hist[-1:]
                    below, above = ([thr], []) if res[0] < 0.0 else ([], [thr])
                a_thr = max(below) if below else 0.0
                b_thr = min(above) if above else 1.0
                if len(hist) >= 2 and abs(hist[-1][0] - hist[-2][0]) > 1e-9 and hist[-1][1] != hist[-2][1]:
                    (t0, u0), (t1, u1) = hist[-2], hist[-1]
                    new = t1 - u1 * (t1 - t0) / (u1 - u0)
                else:
                    new = thr + (0.15 if res[0] < 0.0 else -0.15) * (1.0 if len(hist) > 1 or it < 2 else 0.1)
                if not a_thr <= new <= b_thr:
                    new = 0.5 * (a_thr + b_thr)
                new = min(1.0, max(0.0, new))
                if abs(new - thr) < 1e-12:  # at a throttle stop and still accelerating the wrong way
                    break
                thr = new
        except UserInputError:
            raise
        except Exception as exc:  # noqa: BLE001 - a model raising inside JSBSim at a trial state
            self.last_trim_note = f"raised {type(exc).__name__}: {' '.join(str(exc).split())[:80]}"
            return None
        finally:
            f.set_trim_status(False)
            self.set_dt(self.dt_s)
        r = float(np.max(np.abs(res)))
        names = ("udot/g", "vdot/g", "wdot/g", "pdot", "qdot", "rdot")
        if not r < self.TRIM_TOL:
            worst = int(np.argmax(np.abs(res)))
            at = [f"{n} {v:.3g}" for i, (n, v) in enumerate(zip(("alpha_rad", "phi_rad", "elevator", "aileron",
                                                                   "rudder"), x))
                  if abs(v - lo[i]) < 1e-6 or abs(v - hi[i]) < 1e-6]
            if hist and all(u < 0.0 for _, u in hist) and thr > 0.95:
                at.append("throttle (not enough thrust at full throttle)")
            elif hist and all(u > 0.0 for _, u in hist) and thr < 0.05:
                at.append("throttle (too much thrust at idle)")
            self.last_trim_note = (f"{names[worst]} = {res[worst]:.3g} left"
                                   + (f", at its limit: {', '.join(at)}" if at else ""))
            return None
        self.last_trim_note = f"residual {r:.2g}"
        self._set_condition(x, *cond)
        self._run_ic()
        # banked at zero sideslip, the track is off the heading by about sin(phi) tan(alpha) (dr1: 0.011 deg): turn
        # the heading so that the track is the one asked for (JSBSim's trim holds it with its tHmgt axis)
        off = math.remainder(float(f["flight-path/psi-gt-rad"]) - cond[3], 2.0 * math.pi)
        self._set_condition(x, *cond[:3], cond[3] - off)
        self._run_ic()
        point = self.trim_point(altitude_ft, gamma_deg, heading_deg, None)
        return dataclasses.replace(point, method="least-squares", residual=r)

    def trimmable_speeds(self, altitude_ft: float, gamma_deg: float = 0.0) -> tuple[float, ...]:
        """Speeds of ``config.trim_scan_kcas`` (KCAS) at which a full trim succeeds at ``altitude_ft``."""
        good = []
        for v in self.config.trim_scan_kcas:
            if self._trim_any(altitude_ft, v, gamma_deg, jsbsim_trim=not self._governed_propeller()) is not None:
                good.append(v)
        return tuple(good)

    def trimmable_altitudes(self, speed_kcas: float, altitude_ft: float, gamma_deg: float = 0.0) -> tuple[float, ...]:
        """Altitudes (ft) of a short scan below ``altitude_ft`` (3/4, 1/2, 1/4 of it, and 1000 ft) that trim."""
        good = []
        for h in sorted({round(altitude_ft * f, -2) for f in (0.75, 0.5, 0.25)} | {1000.0}, reverse=True):
            if h >= altitude_ft:
                continue
            if self._trim_any(h, speed_kcas, gamma_deg, jsbsim_trim=not self._governed_propeller()) is not None:
                good.append(h)
        return tuple(good)

    def trim_point(self, altitude_ft: float, gamma_deg: float = 0.0, heading_deg: float = 0.0,
                   phi_deg: float | None = None) -> TrimPoint:
        """The current (trimmed) condition as a :class:`TrimPoint`."""
        f = self._fdm
        cmds = {p: self.get(p) for p in list(self._cmd_paths.values()) + list(self._trim_paths.values())}
        thr = [n.get_double_value() for n in self._throttle_nodes]
        for i, v in enumerate(thr):
            cmds[f"fcs/throttle-cmd-norm[{i}]"] = v
        surf = {}
        for s in self.config.surfaces.values():
            for p in (s.position_rad, s.position_norm):
                if p:
                    surf[p] = self.get(p)
        return TrimPoint(aircraft=self.name, altitude_ft=float(f["position/h-sl-ft"]),
                         speed_kcas=float(f["velocities/vc-kts"]), gamma_rad=gamma_deg * RAD_PER_DEG,
                         heading_rad=heading_deg * RAD_PER_DEG,
                         phi_rad=0.0 if phi_deg is None else phi_deg * RAD_PER_DEG,
                         vt_fps=float(f["velocities/vt-fps"]), mach=float(f["velocities/mach"]),
                         alpha_rad=float(f["aero/alpha-rad"]), beta_rad=float(f["aero/beta-rad"]),
                         theta_rad=float(f["attitude/theta-rad"]), throttle_norm=float(np.mean(thr)),
                         commands_norm=cmds, surfaces=surf)

    def stall_point(self, alpha_end_rad: float = 25.0 * RAD_PER_DEG, step_rad: float = 0.25 * RAD_PER_DEG) -> StallPoint:
        """The stall at the current (trimmed) condition, measured on the model's own aerodynamics.

        With integration suspended the air's vertical motion (``atmosphere/gust-down-fps``) sets the angle of attack
        from the trim alpha to ``alpha_end_rad`` in ``step_rad`` steps (the surfaces, airspeed and rates as trimmed);
        at each, JSBSim's aerodynamic lift ``forces/fwz-aero-lbs`` over ``aero/qbar-psf`` x ``metrics/Sw-sqft``
        gives C_L. The lift's alpha_dot term sees the acceleration the change of alpha gives (each point is
        run three times, so the accelerations belong to it): measured on the c172x, 1 % of C_L at 16 deg. The gust and
        the integration are restored and the model run three times at the trim state; the state is the trim's but
        ``aero/alphadot`` is left 1.0e-4 (c172x) to 1.2e-4 rad/s (c172p) off its trim value for the first frame,
        which is why the host measures it only for a law that asks (``law_factory.wants_stall_speed``, the
        turbulence configurations): calm-air flights never run it. A model whose lift keeps rising to
        ``alpha_end_rad`` (the c172x's table plus its linear C_L_alpha term) gets its ``<alphalimits>`` max or the
        end of the sweep."""
        f = self._fdm
        suspended = f.integration_suspended()
        gust = self.node("atmosphere/gust-down-fps")
        w0 = gust.get_double_value()
        alpha = self.node("aero/alpha-rad")
        vt = self.node("velocities/vt-fps")
        lift, qbar = self.node("forces/fwz-aero-lbs"), self.node("aero/qbar-psf")
        area = self.get("metrics/Sw-sqft")
        a_model = self.get("aero/alpha-max-rad") if self.has_property("aero/alpha-max-rad") else 0.0
        a_end = min(alpha_end_rad, a_model) if a_model > 0.0 else alpha_end_rad

        def cl_at(target: float) -> tuple[float, float]:
            w = gust.get_double_value()
            for _ in range(3):
                w -= (target - alpha.get_double_value()) * vt.get_double_value()
                gust.set_double_value(w)
                f.run()
            q = qbar.get_double_value()
            return alpha.get_double_value(), lift.get_double_value() / (q * area) if q > 0 else math.nan

        try:
            f.suspend_integration()
            a_trim = alpha.get_double_value()
            f.run()
            cl_trim = lift.get_double_value() / (qbar.get_double_value() * area)
            best_a, best_cl = a_trim, cl_trim
            n = max(1, int(math.ceil((a_end - a_trim) / step_rad)))
            for i in range(1, n + 1):
                a, cl = cl_at(min(a_end, a_trim + i * step_rad))
                if not cl > best_cl:
                    break  # the first maximum of the lift curve
                best_a, best_cl = a, cl
        finally:
            gust.set_double_value(w0)
            for _ in range(3):  # the accelerations (and alpha_dot, computed from them) back to the trim's
                f.run()
            if not suspended:
                f.resume_integration()
        vs = self.get("velocities/vt-fps") * math.sqrt(cl_trim / best_cl) if best_cl > 0 and cl_trim > 0 else 0.0
        return StallPoint(alpha_rad=float(best_a), cl_max=float(best_cl), cl_trim=float(cl_trim),
                          stall_speed_fps=float(vs))

    # -------------------------------------------------------------- linearization helpers
    def linearize(self) -> Linearization:
        """``jsbsim.FGLinearization`` at the current (trimmed) state; dt and integration are restored after.

        The FCS runs while JSBSim differentiates: use the ``bare`` variant for bare-airframe derivatives.
        """
        with quiet_stdout():
            lin = jsbsim.FGLinearization(self._fdm)
        self.set_dt(self.dt_s)
        return Linearization(A=np.array(lin.system_matrix, dtype=float), B=np.array(lin.input_matrix, dtype=float),
                             x_names=tuple(lin.x_names), u_names=tuple(lin.u_names), x_units=tuple(lin.x_units),
                             u_units=tuple(lin.u_units))

    def surface_gains(self, delta_norm: float = 0.01) -> dict[str, float]:
        """Surface deflection per unit command at the current trim, ``d position / d cmd`` (rad, or norm for T38).

        Measured by central difference, setting the command ``+-delta_norm`` away from trim and running
        the FCS once with integration suspended and the trim flag set (so rate limiters pass the input through).
        The state is not advanced; commands are restored afterwards.
        """
        plus, minus = self.surface_gains_one_sided(delta_norm)
        return {a: 0.5 * (plus[a] + minus[a]) for a in plus}

    def surface_gains_one_sided(self, delta_norm: float = 0.01) -> tuple[dict[str, float], dict[str, float]]:
        """Forward and backward surface gains at trim (they differ at a kink, e.g. c172p or T38 near zero)."""
        f = self._fdm
        plus: dict[str, float] = {}
        minus: dict[str, float] = {}
        f.suspend_integration()
        f.set_trim_status(True)
        try:
            for axis in ("elevator", "aileron", "rudder"):
                s = self.config.surfaces[axis]
                pos = self.node(s.position_rad or s.position_norm)
                cmd = self._cmd_nodes[axis]
                c0 = cmd.get_double_value()
                vals = []
                for d in (delta_norm, -delta_norm):
                    cmd.set_double_value(c0 + d)
                    f.run()
                    vals.append(pos.get_double_value())
                cmd.set_double_value(c0)
                f.run()
                p0 = pos.get_double_value()
                plus[axis] = (vals[0] - p0) / delta_norm
                minus[axis] = (p0 - vals[1]) / delta_norm
        finally:
            f.set_trim_status(False)
            self.set_dt(self.dt_s)
        return plus, minus
