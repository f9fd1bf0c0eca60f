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
import io
import math
import os
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsbsim
import numpy as np

from autopilot.conventions import DEG_PER_RAD, RAD_PER_DEG
from autopilot.errors import TrimError, UserInputError
from autopilot.host import variants as _variants
from autopilot.host.variants import AircraftConfig, VariantInfo

JSBSIM_VERSION: str = jsbsim.__version__
"""Version of the installed jsbsim package."""

DEFAULT_DT_S: float = 1.0 / 120.0
"""Integration step used by the project (120 Hz)."""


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
        return _variants.default_config(aircraft)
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
        The requested condition (``phi_rad`` 0 for wings-level trim); ``speed_kcas`` as reached.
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

    def describe(self) -> str:
        return (f"{self.aircraft} at {self.altitude_ft:.0f} ft, {self.speed_kcas:.1f} KCAS, "
                f"gamma {self.gamma_rad * DEG_PER_RAD:.1f} deg")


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
        self._bind(fdm, name, dt if 0.0 < dt <= 0.1 else DEFAULT_DT_S, apply_properties=apply_properties,
                   set_dt=False)
        return self

    def _bind(self, fdm: Any, aircraft: str, dt_s: float, apply_properties: bool, set_dt: bool = True) -> None:
        self._fdm = fdm
        self._pm = fdm.get_property_manager()
        self._nodes: dict[str, Any] = {}
        self.n_engines: int = 0
        while self._pm.hasNode(f"fcs/throttle-cmd-norm[{self.n_engines}]"):
            self.n_engines += 1
        if self.n_engines == 0:
            raise UserInputError(f"aircraft {aircraft!r} has no fcs/throttle-cmd-norm property")
        if apply_properties:
            for path, value in self.config.properties.items():
                self.node(path).set_double_value(value)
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
        self._throttle_nodes = tuple(self.node(f"fcs/throttle-cmd-norm[{i}]") for i in range(self.n_engines))
        for p in list(self._trim_paths.values()) + list(_IC_PATHS):
            self.node(p)
        self.dt_s: float = float(dt_s)
        if set_dt:
            fdm.set_dt(self.dt_s)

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
                phi_deg: float) -> None:
        f = self._fdm
        for path, value in (("ic/h-sl-ft", altitude_ft), ("ic/vc-kts", speed_kcas), ("ic/gamma-deg", gamma_deg),
                            ("ic/psi-true-deg", heading_deg), ("ic/phi-deg", phi_deg), ("ic/beta-deg", 0.0),
                            ("ic/p-rad_sec", 0.0), ("ic/q-rad_sec", 0.0), ("ic/r-rad_sec", 0.0)):
            f[path] = value
        for axis in ("elevator", "aileron", "rudder"):
            self._cmd_nodes[axis].set_double_value(0.0)
        for p in self._trim_paths.values():
            self.set(p, 0.0)
        f["propulsion/set-running"] = -1
        f["gear/gear-cmd-norm"] = 0.0
        if self.has_property("gear/gear-pos-norm"):
            f["gear/gear-pos-norm"] = 0.0
        f.set_dt(self.dt_s)
        if f.integration_suspended():
            f.resume_integration()
        with quiet_stdout():
            f.run_ic()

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
        self._set_ic(altitude_ft, speed_kcas, gamma_deg, heading_deg, 0.0 if phi_deg is None else phi_deg)
        if not self._try_trim(mode):
            cond = (f"{self.name} at {altitude_ft:g} ft, {speed_kcas:g} KCAS, gamma {gamma_deg:g} deg"
                    + ("" if phi_deg is None else f", phi {phi_deg:g} deg"))
            msg = f"JSBSim {'full' if mode == 1 else 'steady-turn'} trim failed for {cond}"
            if hint:
                good = self.trimmable_speeds(altitude_ft, gamma_deg)
                scan = ", ".join(f"{v:g}" for v in self.config.trim_scan_kcas)
                if good:
                    msg += f"; speeds that trim at {altitude_ft:g} ft: {', '.join(f'{v:g}' for v in good)} KCAS"
                else:
                    lower = self.trimmable_altitudes(speed_kcas, altitude_ft, gamma_deg)
                    msg += (f"; none of {scan} KCAS trims at {altitude_ft:g} ft"
                            + (f"; {speed_kcas:g} KCAS trims at {', '.join(f'{h:g}' for h in lower)} ft"
                               if lower else ""))
            raise TrimError(msg)
        self.set_dt(self.dt_s)
        return self.trim_point(altitude_ft, gamma_deg, heading_deg, phi_deg)

    def trimmable_speeds(self, altitude_ft: float, gamma_deg: float = 0.0) -> tuple[float, ...]:
        """Speeds of ``config.trim_scan_kcas`` (KCAS) at which a full trim succeeds at ``altitude_ft``."""
        good = []
        for v in self.config.trim_scan_kcas:
            self._set_ic(altitude_ft, v, gamma_deg, 0.0, 0.0)
            if self._try_trim(1):
                good.append(v)
        return tuple(good)

    def trimmable_altitudes(self, speed_kcas: float, altitude_ft: float, gamma_deg: float = 0.0) -> tuple[float, ...]:
        """Altitudes (ft) of a short scan below ``altitude_ft`` (3/4, 1/2, 1/4 of it, and 1000 ft) that trim."""
        good = []
        for h in sorted({round(altitude_ft * f, -2) for f in (0.75, 0.5, 0.25)} | {1000.0}, reverse=True):
            if h >= altitude_ft:
                continue
            self._set_ic(h, speed_kcas, gamma_deg, 0.0, 0.0)
            if self._try_trim(1):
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
