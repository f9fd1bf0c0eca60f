"""The autopilot as a plugin of a user's own JSBSim session (issue 15): ``ap = autopilot.attach(fdm)``.

The user owns the ``jsbsim.FGFDMExec``: they loaded it, set its initial condition, maybe trimmed it, and they run
its loop. :class:`Autopilot` wraps it (:meth:`autopilot.host.jsbsim_adapter.FDM.wrap`: nothing reloaded, nothing
trimmed) and adds, per frame, the law between the state and the ``fcs/*-cmd-norm`` inputs.

**The per-frame hook.** JSBSim's Python API has no callback inside ``FGFDMExec.run()``, and an ``FGFDMExec`` is a
Cython object whose ``run`` cannot be replaced. So the hook is :meth:`Autopilot.run`, a drop-in for
``fdm.run()`` (same return value): the law, then ``fdm.run()``. A loop that called ``fdm.run()`` calls
``ap.run()`` instead; nothing else changes. Everything a script or another system wants from the autopilot goes
through properties (below), which :meth:`run` reads every frame, so a JSBSim XML script's ``<event>`` engages and
commands it exactly as it does JSBSim's own autopilots (``autopilot fly SCRIPT.xml`` runs that loop).

**Properties** (under :data:`PREFIX`, created when attaching; an existing value is kept):

========================  ==============================================================================
``engage``                1 engages (rising edge), 0 disengages
``gamma-cmd-deg``         flight-path angle command, deg (set to the current gamma at engagement)
``psi-cmd-deg``           ground-track command, deg 0..360 (the short way round from the current command)
``gamma-rate-deg_sec``    ramp rate of the gamma command, deg/s (default 1)
``psi-rate-deg_sec``      ramp rate of the track command, deg/s (default 3)
``altitude-hold``         1: gamma follows the altitude select of ``altitude-cmd-ft``
``altitude-cmd-ft``       selected altitude, ft (:func:`autopilot.laws.common.guidance.altitude_gamma_cmd_rad`)
``active``                1 while the law flies (read-only for the user)
``status``                :data:`STATUS` code (0 standby, 1 engaged, -1 engagement refused, -2 stopped)
========================  ==============================================================================

**Engagement** (:meth:`Autopilot.engage`): no trim of the user's state. The law is the one ``autopilot fly`` builds
for the flight file at the measured condition (:func:`identification_plan`: rounded to
:data:`IDENTIFICATION_GRID`), by the same code: :func:`autopilot.host.wiring.law_factory` (the aircraft's configured
law, else the zero-dynamics selection; the turbulence configuration in JSBSim's turbulence or a steady wind,
:meth:`Autopilot._atmosphere`) and :func:`autopilot.host.flight._derivatives` (identified on a freshly loaded FDM of
the same aircraft, the project's variant: the bare airframe where the FCS has feedback; on an aircraft without a
configuration with the law shape the pole rule chooses at trim, cached under fly's key), the surface gains and the
stall speed (where the law asks) on a fresh FDM trimmed there (``identification = "trim-copy"``); or the law shape
of that trim with the derivatives linearized about the user's exact state copied into the trimmed FDM without a
trim (``"state-copy"``). The law is built with :class:`~autopilot.laws.interface.TrimCommands`
taken from the measured state (surface positions from the current commands and the measured surface gains,
throttle, airspeed, gamma, track, alpha) and its reference models start from the measured gamma, track and their
rates. Gamma is held where its ongoing motion comes to rest without reversing, ``gamma + (c/b) gamma_dot`` (c, b
of its Eq. 31 reference); a bank beyond ``turn_bank_min_deg`` is a turn in progress: it goes on at the coordinated
rate of that bank, ``g tan(phi) / V``, until a track is commanded (the track command leads the reference by its
ramp lag, ``(b/a) rate``); the sideslip at engagement is handed to the rudder law over ``beta_fade_s`` (the law
sees ``beta - beta0 exp(-t / beta_fade_s)``). Inputs other than the command and trim summed into a channel (a stock
autopilot's, e.g. the c172x's ``ap/aileron_cmd``) move into the command; the configuration's ``[properties]``
(the f16's ``fcs/fbw-override``) are set at engagement, from the measured surface positions. One law evaluation at
the engagement state then gives the offsets that make the first commands equal the current ones exactly
(bumpless); the offsets stay constant. Refused, with one line in :attr:`Autopilot.status_reason`: inverted, a bank beyond
``bank_max_deg``, alpha above ``alpha_engage_max_deg`` (near stall), below ``min_altitude_agl_ft``, or a
condition where the copy does not trim (outside the identified envelope).

**Re-identification.** Every second while engaged, when the calibrated airspeed or the altitude has drifted more than
``reidentify_kcas`` / ``reidentify_ft`` from the identified condition, the derivatives are identified again there and
the law is rebuilt the same bumpless way (its reference states carried over by name).

**The summary** (:meth:`Autopilot.summary`) has the flight-file figures per engagement and the worst over them,
fly's ``held`` verdict (:func:`autopilot.host.monitor.held_verdict`), the ``configuration`` that flew (``calm`` or
``turbulence (why)``) and the pole rule's record per segment.

**Disengagement** leaves every command where it is (the surfaces stay put, the throttle too); a flight that loses
control (stall, ground, zero-g singularity below the tolerance for longer than the law's ``zero_g_persist_s``,
non-finite state) disengages with status -2 and its reason; so does one that :class:`autopilot.host.monitor.LossOfControlMonitor`
finds departed, with ``flight.fly``'s criteria and tolerances (attitude upset, bank beyond what the commands need,
sideslip departure, lost gamma / track command, a saturated channel) in its live mode: against the Eq. 31 references
of the live commands as given (their ramps included, not a speed protection's limit), integrated by the monitor
from the law's reference states at engagement (:class:`~autopilot.host.monitor.CommandReference`), the law's own
limited reference only fly's alternative within what the air explains; the bank needed the largest of a
coordinated turn at the reference's track rate so far (a turn in progress at engagement included). The summary's
``held`` is scored against the same references. A stall, ground or zero-g stop names the departure that led to it
(:meth:`~autopilot.host.monitor.LossOfControlMonitor.explain`), as fly's does.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from autopilot import metrics
from autopilot.conventions import DEG_PER_RAD, KT_TO_FPS, RAD_PER_DEG
from autopilot.errors import FlightStopped, TrimError, UserInputError
from autopilot.host import derivatives_provider, flight
from autopilot.host.frame import frame_stepper
from autopilot.host.law_backend import select_step
from autopilot.host.jsbsim_adapter import FDM
from autopilot.laws.common.guidance import altitude_gamma_cmd_rad, bank_limited_rate_rad_s
from autopilot.laws.interface import TrimCommands
from autopilot.scenarios.flight_file import FlightPlan

PREFIX = "ap/decoupling"
"""Property prefix of the plugin."""

PROPERTY_DEFAULTS: dict[str, float] = {
    "engage": 0.0, "gamma-cmd-deg": 0.0, "psi-cmd-deg": 0.0, "gamma-rate-deg_sec": 1.0, "psi-rate-deg_sec": 3.0,
    "altitude-hold": 0.0, "altitude-cmd-ft": 0.0, "active": 0.0, "status": 0.0,
}
"""Every property under :data:`PREFIX` and the value it is created with."""

WIND_MIN_FPS = 0.1
"""A steady wind beyond this (ft/s, 0.06 kt) is a wind the user set: the turbulence configuration flies
(:meth:`Autopilot._atmosphere`). Below it, what JSBSim's trim leaves in ``atmosphere/wind-*-fps`` (measured:
2e-13 ft/s on the pa28 after ``do_trim``)."""

STATUS: dict[int, str] = {0: "standby", 1: "engaged", -1: "engagement refused", -2: "stopped (loss of control)"}

_AXES = ("elevator", "aileron", "rudder")
_CHANNEL_OF = {"elevator": "Pitch", "aileron": "Roll", "rudder": "Yaw"}
_TWO_PI = 2.0 * math.pi


def property_defaults(prefix: str = PREFIX) -> dict[str, float]:
    """``{full path: default}`` of the plugin's properties (to create before a script loads its events)."""
    return {f"{prefix}/{k}": v for k, v in PROPERTY_DEFAULTS.items()}


class EngagementRefused(UserInputError):
    """The law cannot take the aircraft in its current state; the message is the one-line reason."""


@dataclass(frozen=True)
class AttachConfig:
    """What :func:`attach` accepts as keywords (units in the names).

    ``inner_loop``: None (default: the aircraft's configured law, ``jsbsim_models/<aircraft>/config.toml``
    ``[autopilot]``, as ``autopilot fly`` flies it, :mod:`autopilot.host.aircraft_law`; else ``auto``), ``auto``
    (the zero-dynamics selection of :mod:`autopilot.host.wiring`), ``paper`` or ``direct``. ``identification``: ``trim-copy`` or ``state-copy`` (module docstring); ``method``: the
    derivatives as a flight file's ``derivatives`` keyword gets them (:func:`autopilot.host.flight.prepare`):
    ``central`` (default: central differences, 15 ms; what ``autopilot fly`` uses on every aircraft without a
    configuration), ``auto`` (``autopilot fly``'s own choice: the aircraft's stored file at its condition, else
    FGLinearization on the configured aircraft, which settles a propeller in JSBSim's steady state: 1.2-1.5 s on
    the c172p, 0.1 s on the jets, at every engagement and re-identification; the derivatives agree with central
    differences to 7.4e-4, the c172p's Z_alpha at its stored 4000 ft / 100 KCAS, 1.9e-5 on the f16) or
    ``identify`` (``auto`` without the stored file).
    ``turbulence``: None (default: the turbulence configuration where the user's FDM has JSBSim's turbulence or a
    steady wind at engagement, :meth:`Autopilot._atmosphere`), True or False (that configuration, or the calm one,
    whatever the atmosphere).
    ``turn_rate``: the rate a turn in progress goes on at: ``bank`` (default, ``g tan(phi) / V``), ``measured``
    (the track rate at engagement), ``arrest`` (the measured rate less ``gamma_dot tan(phi)``, what arresting the
    gamma rate at constant bank leaves; the reference then starts at the measured rate). Measured on the c172p: bank
    transient 1.26 / 2.34 / 2.06 deg in a held 30-deg bank, 2.76 / 1.13 / 1.17 deg rolling into 28 deg.
    ``derivatives_provider``: what identifies on the copy (a
    :class:`~autopilot.host.derivatives_provider.DerivativesProvider`; default None: the registered one,
    identification's).
    """

    inner_loop: str | None = None
    identification: str = "trim-copy"
    method: str = "central"
    host_config: Any = None
    direct_config: Any = None
    alpha_engage_max_deg: float = 15.0
    bank_max_deg: float = 60.0
    alpha_stop_deg: float = 25.0
    min_altitude_agl_ft: float = 50.0
    reidentify_kcas: float = 10.0
    reidentify_ft: float = 2000.0
    turn_bank_min_deg: float = 2.0
    copy_variant: str | None = None
    beta_fade_s: float = 2.0
    turn_rate: str = "bank"
    prefix: str = PREFIX
    derivatives_provider: Any = None
    turbulence: bool | None = None

    def __post_init__(self):
        for name, allowed in (("inner_loop", (None, "auto", "paper", "direct")),
                              ("identification", ("trim-copy", "state-copy")),
                              ("method", ("central", "auto", "identify")),
                              ("turn_rate", ("bank", "measured", "arrest")),
                              ("turbulence", (None, True, False))):
            if getattr(self, name) not in allowed:
                raise UserInputError(f"{name} = {getattr(self, name)!r}; allowed: {', '.join(map(str, allowed))}")
        for name in ("alpha_engage_max_deg", "bank_max_deg", "alpha_stop_deg", "reidentify_kcas", "reidentify_ft"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise UserInputError(f"{name} = {v!r}; allowed: a positive number")
        p = self.derivatives_provider
        if p is not None and not isinstance(p, derivatives_provider.DerivativesProvider):
            raise UserInputError(f"derivatives_provider = {p!r}; allowed: None or an object with identify, "
                                 f"linearize_here and choose_gamma_poles (autopilot.host.derivatives_provider)")


class Autopilot:
    """The decoupling autopilot attached to a user's ``FGFDMExec`` (module docstring). Build it with :func:`attach`."""

    def __init__(self, fdm: Any, aircraft: str | None = None, **config):
        self.config = cfg = AttachConfig(**config)
        self.fdm: FDM = fdm if isinstance(fdm, FDM) else FDM.wrap(fdm, aircraft)
        f = self.fdm
        for path in flight.SIGNAL_PATHS.values():
            f.node(path)
        self._p = {k: f.create(f"{cfg.prefix}/{k}", v) for k, v in PROPERTY_DEFAULTS.items()}
        g = {k: n.get_double_value for k, n in self._p.items()}
        (self._r_engage, self._r_gcmd, self._r_pcmd, self._r_grate, self._r_prate, self._r_ahold,
         self._r_acmd) = (g[k] for k in ("engage", "gamma-cmd-deg", "psi-cmd-deg", "gamma-rate-deg_sec",
                                         "psi-rate-deg_sec", "altitude-hold", "altitude-cmd-ft"))
        self._reads = tuple(f.node(p).get_double_value for p in flight.SIGNAL_PATHS.values())
        self._r_agl = f.node("position/h-agl-ft").get_double_value
        self._r_time = f.node("simulation/sim-time-sec").get_double_value
        surf = f.config.surfaces
        self._cmd_nodes = tuple(f.node(surf[a].command) for a in _AXES)
        self._trim_nodes = tuple(f.node(surf[a].trim) if surf[a].trim else None for a in _AXES)
        self._pos_reads = tuple(f.node(surf[a].position_rad or surf[a].position_norm).get_double_value for a in _AXES)
        self._thr_nodes = tuple(f.node(f"fcs/throttle-cmd-norm[{i}]") for i in range(f.n_engines))
        self._run = f.raw.run
        self._copy: FDM | None = None
        self._engage_prev = self._r_engage()
        self.active = False
        self.status = 0
        self.status_reason = "standby"
        self.law: Any = None
        self.derivatives_source = ""
        self.configuration = ""
        self.identified_at: dict[str, float] = {}
        self.identify_s: list[float] = []
        self._segments: list[dict[str, Any]] = []
        self._seg: dict[str, Any] | None = None
        self._engagements: list[dict[str, Any]] = []
        self._prev = self._measure_prev()
        self._frame = 0

    # ------------------------------------------------------------------ properties
    def _set(self, key: str, value: float) -> None:
        self._p[key].set_double_value(float(value))

    def _measure_prev(self) -> tuple[float, float, float, float]:
        r = self._reads
        return self._r_time(), r[8](), r[9](), r[0]()  # t, gamma, psi (raw), phi

    # ------------------------------------------------------------------ identification
    def _copy_fdm(self) -> FDM:
        if self._copy is None:
            self._copy = FDM(self.fdm.name, variant=self.config.copy_variant, dt_s=self.fdm.dt_s)
        return self._copy

    def _identify(self, h_ft: float, vc_kts: float, gamma_rad: float, psi_rad: float, choice: str,
                  make: Any) -> tuple[Any, str, dict[str, float], float]:
        """Derivatives, their source line, the surface gains and the stall speed at the measured condition (module
        docstring), got the way ``autopilot fly`` gets them for a flight file at that condition
        (:func:`identification_plan`): :func:`autopilot.host.flight._derivatives` (the stored file at its
        condition, else identified on a freshly loaded FDM; on an aircraft without a configuration the law shape
        chosen at trim by the stability margins, :mod:`autopilot.margins.pole_rule`, cached on disk under the
        same key), then a fresh FDM trimmed there as fly's flight FDM is: its surface gains, and its stall speed
        where the law asks for it (``make.wants_stall_speed``, :func:`autopilot.host.flight._stall_speed`)."""
        cfg = self.config
        provider = derivatives_provider.resolve(cfg.derivatives_provider)  # identification's, injected from above
        copy = self._copy_fdm()  # the aircraft, variant and frame every FDM below is loaded as
        t0 = time.perf_counter()
        plan = identification_plan(copy.name, h_ft, vc_kts, gamma_rad, psi_rad, copy.dt_s, cfg.method)

        def at(plan):
            d, src = flight._derivatives(plan, copy, choice, provider)
            trimmed = FDM(copy.name, variant=copy.variant_request, dt_s=copy.dt_s)
            trimmed.trim(plan.altitude_ft, plan.speed_kcas, plan.gamma_deg, plan.heading_deg)
            return d, src, trimmed.surface_gains(), flight._stall_speed(trimmed, make), trimmed

        try:
            try:
                d, src, gains, stall_fps, trimmed = at(plan)
            except TrimError:
                # the thrust may not give that gamma
                plan = dataclasses.replace(plan, gamma_deg=0.0)
                d, src, gains, stall_fps, trimmed = at(plan)
        except TrimError as exc:
            raise EngagementRefused(f"outside the identified envelope: {exc}") from None
        src = (f"{src}, for the measured {h_ft:.0f} ft, {vc_kts:.1f} KCAS, gamma {gamma_rad * DEG_PER_RAD:.2f} deg "
               f"(plugin)")
        if cfg.identification == "state-copy":
            # on the trimmed FDM: its engines run as at a trim (a freshly loaded one's do not: N_dr 18 % off)
            d, gains = self._identify_state_copy(trimmed, d.meta, provider)
            src = (f"linearized about the measured state at {h_ft:.0f} ft, {vc_kts:.1f} KCAS on a copy, no trim "
                   f"({copy.variant}; the law shape of {plan.altitude_ft:g} ft, {plan.speed_kcas:g} KCAS)")
        self.identify_s.append(time.perf_counter() - t0)
        self.identified_at = {"h_ft": h_ft, "vc_kts": vc_kts}
        return d, src, gains, stall_fps

    def _identify_state_copy(self, copy: FDM, meta: dict[str, Any], provider: Any) -> tuple[Any, dict[str, float]]:
        """The user's exact state and commands copied into ``copy`` (no trim) and linearized there."""
        f = self.fdm
        for src, dst in (("velocities/u-aero-fps", "ic/u-fps"), ("velocities/v-aero-fps", "ic/v-fps"),
                         ("velocities/w-aero-fps", "ic/w-fps"), ("attitude/theta-rad", "ic/theta-rad"),
                         ("attitude/phi-rad", "ic/phi-rad"), ("attitude/psi-rad", "ic/psi-true-rad"),
                         ("velocities/p-rad_sec", "ic/p-rad_sec"), ("velocities/q-rad_sec", "ic/q-rad_sec"),
                         ("velocities/r-rad_sec", "ic/r-rad_sec"), ("position/h-sl-ft", "ic/h-sl-ft")):
            copy.set(dst, f.get(src))
        for n_user, a in zip(self._cmd_nodes, _AXES):
            copy.set(copy.config.surfaces[a].command, n_user.get_double_value())
        for n_user, a in zip(self._trim_nodes, _AXES):
            if n_user is not None and copy.config.surfaces[a].trim:
                copy.set(copy.config.surfaces[a].trim, n_user.get_double_value())
        copy.command(throttle_norm=self._thr_nodes[0].get_double_value())
        copy.run_ic()
        gains = copy.surface_gains()
        # the law shape the rule chose at the trim (meta) goes with them
        d = provider.linearize_here(copy, gains, dict(meta, identification="state-copy"))
        return d, gains

    # ------------------------------------------------------------------ engagement
    def _atmosphere(self) -> tuple[bool, str]:
        """Whether the law flies its turbulence configuration, and why (``configuration`` of the summary).
        ``turbulence`` of the configuration when given; else read from the user's FDM at this (re-)engagement:
        JSBSim's turbulence on (``atmosphere/turb-type`` 1-2 with ``turb-gain`` > 0, 3-4 with a MIL-F-8785C
        severity or 20-ft wind > 0) or a steady wind (``atmosphere/wind-*-fps``, beyond :data:`WIND_MIN_FPS`), as a campaign flies its robust
        configuration in turbulence or wind (:func:`autopilot.campaign.flights.robust_environment`). Sensor noise
        and delays are not visible here: ``turbulence=True`` asks for that configuration."""
        given = self.config.turbulence
        if given is not None:
            return given, "turbulence (asked for)" if given else "calm (asked for)"
        f = self.fdm
        get = (lambda k: f.get(k) if f.has_property(k) else 0.0)
        kind = int(round(get("atmosphere/turb-type")))
        why = []
        if kind in (1, 2) and get("atmosphere/turb-gain") > 0.0:
            why.append(f"JSBSim turbulence turb-type {kind}, turb-gain {get('atmosphere/turb-gain'):g}")
        elif kind in (3, 4) and (get("atmosphere/turbulence/milspec/severity") > 0.0
                                 or get("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps") > 0.0):
            why.append(f"JSBSim turbulence turb-type {kind}, severity "
                       f"{get('atmosphere/turbulence/milspec/severity'):g}, 20-ft wind "
                       f"{get('atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps'):g} ft/s")
        wind = math.sqrt(sum(get(f"atmosphere/wind-{a}-fps") ** 2 for a in ("north", "east", "down")))
        if wind > WIND_MIN_FPS:
            why.append(f"steady wind {wind:.3g} ft/s")
        return (True, "turbulence (" + "; ".join(why) + ")") if why else (False, "calm")

    def _refusal(self) -> str | None:
        cfg = self.config
        r = self._reads
        phi, alpha, vc, h = r[0](), r[4](), r[12](), r[11]()
        vals = (phi, alpha, vc, h, r[8](), r[10]())
        if not all(math.isfinite(v) for v in vals):
            return "non-finite state"
        agl = self._r_agl()
        if agl < cfg.min_altitude_agl_ft:
            return f"too low: {agl:.0f} ft above ground < {cfg.min_altitude_agl_ft:g} ft"
        if abs(phi) > 0.5 * math.pi:
            return f"inverted: bank {phi * DEG_PER_RAD:.1f} deg (|bank| must be < 90 deg)"
        if abs(phi) > cfg.bank_max_deg * RAD_PER_DEG:
            return f"bank {phi * DEG_PER_RAD:.1f} deg outside the envelope (|bank| <= {cfg.bank_max_deg:g} deg)"
        if alpha > cfg.alpha_engage_max_deg * RAD_PER_DEG:
            return (f"near stall: alpha {alpha * DEG_PER_RAD:.1f} deg > {cfg.alpha_engage_max_deg:g} deg "
                    f"(alpha_engage_max_deg)")
        return None

    def _rates(self) -> tuple[float, float, float]:
        """gamma_dot, psi_dot, phi_dot (rad/s) from the previous frame (finite differences of measured angles)."""
        t0, g0, p0, f0 = self._prev
        t, g, p, f = self._measure_prev()
        dt = t - t0
        if not dt > 0:
            return 0.0, 0.0, 0.0
        dpsi = (p - p0 + math.pi) % _TWO_PI - math.pi
        return (g - g0) / dt, dpsi / dt, (f - f0) / dt

    def engage(self) -> bool:
        """Take over from the current state, holding the current gamma and ground track (in a bank beyond
        ``turn_bank_min_deg`` the turn goes on at the coordinated rate of that bank until a track is commanded). Returns True when engaged; False when refused, with the one-line
        reason in :attr:`status_reason` (also status -1)."""
        if self.active:
            return True
        self._set("engage", 1.0)
        self._engage_prev = 1.0
        reason = self._refusal()
        if reason is None:
            try:
                self._build(carry=None)
            except EngagementRefused as exc:
                reason = str(exc)
        if reason is not None:
            self.status, self.status_reason = -1, f"engagement refused: {reason}"
            self._set("status", -1)
            self._set("active", 0)
            return False
        self.active = True
        self.status, self.status_reason = 1, "engaged"
        self._set("active", 1)
        self._set("status", 1)
        return True

    def _build(self, carry: dict[str, float] | None) -> None:
        """Identify (or re-identify), build the law at the measured state, set its state and the command offsets
        so the first commands equal the current ones; open a new log segment."""
        from autopilot.host import wiring

        f, cfg = self.fdm, self.config
        r = self._reads
        phi, p, q, rr, alpha, ad, beta, bd, gamma, psi_raw, vt, h, vc, _th, _thr = (g() for g in r)
        gamma_dot, psi_dot, _ = self._rates()
        # the law autopilot fly flies (wiring.law_factory: the aircraft's configured law where inner_loop is None),
        # the flight file's table being none here; in JSBSim's turbulence or a steady wind, the turbulence
        # configuration a campaign there flies (the robust bases and the aircraft's [autopilot.turbulence] keys)
        turbulent, self.configuration = self._atmosphere()
        host_base, direct_base = cfg.host_config, cfg.direct_config
        if turbulent:
            robust_host, robust_direct = wiring.robust_bases()
            host_base = host_base if host_base is not None else robust_host
            direct_base = direct_base if direct_base is not None else robust_direct
        choice, make, units = wiring.law_factory(f.name, {}, cfg.inner_loop, direct_base, turbulence=turbulent)
        d, src, gains, stall_fps = self._identify(h, vc, gamma, carry["psi_rad"] if carry else psi_raw, choice, make)
        for a, g in gains.items():
            if not (math.isfinite(g) and abs(g) > 1e-9):
                raise EngagementRefused(f"{a} gain d(position)/d(command) = {g!r} at this condition")
        unit = d.meta.get("control_unit", "rad")
        if unit not in units:
            raise EngagementRefused(f"derivatives per normalized surface position (control_unit {unit!r}); the paper's law "
                                    "needs them per rad")
        limits = flight._limits(f, gains, unit)
        trim_norm = tuple(n.get_double_value() if n is not None else 0.0 for n in self._trim_nodes)
        cmd_now = tuple(n.get_double_value() for n in self._cmd_nodes)
        # other inputs summed into a channel (e.g. the c172x's own autopilot, ap/aileron_cmd): their share moves into
        # our command at engagement, so the surface stays where it is when that autopilot lets go
        extra = []
        for a in _AXES:
            sc = f.config.surfaces[a]
            ins = f.config.channels.get(_CHANNEL_OF[a], {}).get("inputs", ())
            extra.append(sum(f.get(i) for i in ins if i not in (sc.command, sc.trim) and f.has_property(i)))
        cmd_now = tuple(c + e for c, e in zip(cmd_now, extra))
        thr_now = self._thr_nodes[0].get_double_value()
        pos = {a: gains[a] * (c + t) for a, c, t in zip(_AXES, cmd_now, trim_norm)}
        # the project configuration's [properties] (e.g. the f16's fcs/fbw-override = 1: *-cmd-norm drive the
        # surfaces, not its fly-by-wire) change what a command means: then start from the measured surface positions
        switch = {k: v for k, v in f.config.properties.items() if f.get(k) != v}
        if switch and carry is None:
            # in the law's units already: rad, or the normalized position on models without rad (conventions)
            pos = {a: r_pos() for a, r_pos in zip(_AXES, self._pos_reads)}
            for k, v in switch.items():
                f.set(k, v)
            cmd_now = tuple(pos[a] / gains[a] - t for a, t in zip(_AXES, trim_norm))
            self.switched_properties = switch
        psi = carry["psi_rad"] if carry is not None else psi_raw
        vt_hold = carry["vt_fps"] if carry is not None else vt  # the autothrottle holds the engagement's airspeed
        # phi_rad None: not a trim (the engagement offsets below make it bumpless, not integrator presets)
        tc = TrimCommands(elevator_rad=pos["elevator"], aileron_rad=pos["aileron"], rudder_rad=pos["rudder"],
                          throttle_norm=thr_now, vt_fps=vt_hold, gamma_rad=gamma, psi_rad=psi, alpha_rad=alpha,
                          beta_rad=beta, altitude_ft=h, qbar_psf=float(f.get("aero/qbar-psf")),
                          stall_speed_fps=stall_fps)
        law = make(d, tc, limits, host_base)
        names = tuple(law.state_names)
        x = list(law.initial_state())
        # a bank beyond turn_bank_min_deg is a turn in progress: it goes on at the coordinated rate of that bank,
        # g tan(phi) / V (the sideslip the rudder removes then changes neither the bank nor gamma)
        turn_rate = 0.0
        if abs(phi) > cfg.turn_bank_min_deg * RAD_PER_DEG:
            if cfg.turn_rate == "bank":
                turn_rate = bank_limited_rate_rad_s(vt, phi)
            elif cfg.turn_rate == "arrest":
                turn_rate = psi_dot - gamma_dot * math.tan(phi)
            else:
                turn_rate = psi_dot
        if carry is None:
            start = {"gamma_ref_rate_rad_s": gamma_dot,
                     "psi_ref_rate_rad_s": psi_dot if (turn_rate and cfg.turn_rate == "arrest") else turn_rate}
            track_fade = getattr(getattr(law, "config", None), "track_fade", None)
            if track_fade is not None:  # the roll-disturbance observer's estimate starts at zero, not at L p
                start["roll_observer_rad_s2"] = track_fade.roll_observer_state(p)
            for k, v in start.items():
                if k in names:
                    x[names.index(k)] = v
            self._gcmd = gamma
            self._pcmd = psi
            self._turn_rate = turn_rate
            self._psi_cont = psi
            self._psi_raw_prev = psi_raw
            self._set("gamma-cmd-deg", gamma * DEG_PER_RAD)
            self._write_pcmd()
            self._set("altitude-cmd-ft", h)
            self._engagements.append({"t_s": self._r_time(), "gamma_rad": gamma, "gamma_dot_rad_s": gamma_dot,
                                      "phi_rad": phi, "phi_dot_rad_s": self._rates()[2], "psi_dot_rad_s": psi_dot,
                                      "segment": len(self._segments)})
        else:
            for k, v in carry["state"].items():
                if k in names and not k.startswith(("throttle", "elevator_int")):
                    x[names.index(k)] = v
        if carry is None and gamma_dot:
            # gamma moving at engagement: hold the gamma where the Eq. 31 reference started at (gamma, gamma_dot, 0)
            # comes to rest without reversing, gamma + (c/b) gamma_dot (the constant term of its error's numerator
            # vanishes), instead of pulling it back to the engagement value
            c_g, b_g, _a = law.config.reference_coefficients()[0]
            self._gcmd = gamma + c_g / b_g * gamma_dot
            self._set("gamma-cmd-deg", self._gcmd * DEG_PER_RAD)
        if carry is None:
            self._uncommanded = True
            self._gt0 = self._r_gcmd() * RAD_PER_DEG if self._r_ahold() < 0.5 else math.nan
        if carry is None and turn_rate:
            # a turn in progress goes on: the track command leads the reference by the steady ramp lag (b/a) rate,
            # so the Eq. 31 reference (y''' + c y'' + b y' + a (y - y_c) = 0) keeps the measured rate exactly
            _c, b_p, a_p = law.config.reference_coefficients()[1]
            self._pcmd = psi + b_p / a_p * turn_rate
            self._write_pcmd()
        if carry is None:
            fade = cfg.beta_fade_s
            self._beta_off = beta if fade > 0 else 0.0
            self._beta_fade_k = 1.0 / fade if fade > 0 else 0.0
            self._beta_decay = math.exp(-f.dt_s / fade) if fade > 0 else 0.0
        x = tuple(x)
        snap = (phi, p, q, rr, alpha, ad, beta - self._beta_off, bd + self._beta_off * self._beta_fade_k, gamma,
                self._psi_cont, vt, h)
        out, _ = law.step(snap, x, self._gcmd, self._pcmd)
        self._offsets = tuple(c - (o / gains[a] - t) for c, o, a, t in zip(cmd_now, out[:3], _AXES, trim_norm))
        self._thr_offset = thr_now - out[3]
        self._inv_gains = tuple(1.0 / gains[a] for a in _AXES)
        self._trim_norm = trim_norm
        self.law = law
        self._x = x
        self._dt = f.dt_s
        self._step, self.law_backend, _note = select_step(law, 12)  # C or Python (autopilot.host.law_backend)
        outn = law.output_names
        self._i_n = outn.index("n_rad_s") if "n_rad_s" in outn else -1
        from autopilot.host.monitor import LossOfControlMonitor, zero_g_stop_band

        # |n| in (lo, tol): where the law inverts D (not below a track fade's lo_g)
        self._n_lo, self._n_tol = zero_g_stop_band(law) if self._i_n >= 0 else (-1.0, 0.0)
        # fly's loss-of-control stops against the references the law tracks (the live mode); one per engagement,
        # carried over a re-identification
        monitor = LossOfControlMonitor.live(law, limits, f.dt_s, vt_hold, state0=x)
        if carry is not None and getattr(self, "_monitor", None) is not None:
            monitor.continue_from(self._monitor)
        self._monitor = monitor
        self.derivatives_source = src
        self._seg = {"law": law, "monitor": monitor, "rows": [], "src": src, "vt_fps": vt_hold, "engagement": len(self._engagements) - 1,
                     "selection": getattr(getattr(law, "selection", None), "report", ""),
                     "configuration": self.configuration, "pole_rule": d.meta.get("pole_rule", "")}
        self._segments.append(self._seg)
        self._last_check_t = self._r_time()
        self._frame_fn = self._compile_frame()

    def _write_pcmd(self) -> None:
        self._pcmd_written = (self._pcmd * DEG_PER_RAD) % 360.0
        self._set("psi-cmd-deg", self._pcmd_written)

    def disengage(self, reason: str = "disengaged") -> None:
        """Stop flying; every command stays where it is (surfaces and throttle hold their last values)."""
        if self.active:
            self.active = False
        self._set("engage", 0.0)
        self._engage_prev = 0.0
        self._set("active", 0.0)
        if self.status != -2:
            self.status, self.status_reason = 0, reason
        self._set("status", self.status)
        self._seg = None

    def _stop(self, reason: str) -> None:
        self.status, self.status_reason = -2, f"stopped at t = {self._r_time():.3f} s: {reason}"
        self._set("status", -2)
        if self._seg is not None:
            self._seg["stop_reason"] = reason
        self.disengage(self.status_reason)

    # ------------------------------------------------------------------ commands
    def command(self, gamma_deg: float | None = None, psi_deg: float | None = None, rate_deg_s: float | None = None,
                altitude_ft: float | None = None) -> None:
        """Command gamma (deg), the ground track (deg, the short way round from the current command) and/or an
        altitude select (ft; ``altitude_ft`` sets ``altitude-hold``), each ramped at ``rate_deg_s`` (deg/s, for the
        channels given) -- the same as writing the properties."""
        for name, v in (("gamma_deg", gamma_deg), ("psi_deg", psi_deg), ("rate_deg_s", rate_deg_s),
                        ("altitude_ft", altitude_ft)):
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise UserInputError(f"{name} = {v!r}; allowed: a finite number")
        if gamma_deg is not None and not -20.0 <= gamma_deg <= 20.0:
            raise UserInputError(f"gamma_deg = {gamma_deg!r}; allowed: [-20, 20] deg")
        if rate_deg_s is not None and not 0.0 < rate_deg_s <= 60.0:
            raise UserInputError(f"rate_deg_s = {rate_deg_s!r}; allowed: (0, 60] deg/s")
        if gamma_deg is not None:
            self._set("altitude-hold", 0.0)
            self._set("gamma-cmd-deg", gamma_deg)
            if rate_deg_s is not None:
                self._set("gamma-rate-deg_sec", rate_deg_s)
        if psi_deg is not None:
            self._set("psi-cmd-deg", psi_deg % 360.0)
            if rate_deg_s is not None:
                self._set("psi-rate-deg_sec", rate_deg_s)
        if altitude_ft is not None:
            self._set("altitude-cmd-ft", altitude_ft)
            self._set("altitude-hold", 1.0)

    # ------------------------------------------------------------------ the frame
    def run(self) -> bool:
        """One frame: the autopilot (when engaged), then ``fdm.run()``; returns what ``fdm.run()`` returns."""
        e = self._r_engage()
        if e != self._engage_prev:
            if e >= 0.5 and not self.active:
                self.engage()
            elif e < 0.5 and self.active:
                self.disengage()
            self._engage_prev = e
        if self.active:
            return self._frame_fn()
        self._prev = self._measure_prev()
        return self._run()

    step = run
    """Alias of :meth:`run` (one frame: law, then ``fdm.run()``)."""

    def _sync(self, psi_cont, psi_raw_prev, gcmd, pcmd, pcmd_written, turn_rate, beta_off, uncommanded, x) -> None:
        """The frame's local state back onto the object (before a rebuild, a stop, or a read from outside)."""
        (self._psi_cont, self._psi_raw_prev, self._gcmd, self._pcmd, self._pcmd_written, self._turn_rate,
         self._beta_off, self._uncommanded, self._x) = (psi_cont, psi_raw_prev, gcmd, pcmd, pcmd_written, turn_rate,
                                                        beta_off, uncommanded, x)

    def _compile_frame(self):
        """The engaged frame as a closure over local names (the flight-file loop's technique: bound methods and
        constants as locals, state as closure variables; about 2x cheaper than attribute lookups per frame). The
        snapshot, the law, the command writes and the Euler step are the frame stepper the flight-file loop uses
        (:func:`autopilot.host.frame.frame_stepper`); this adds the property commands, the sideslip fade-in, the
        log row, the stops and the re-identification."""
        cfg = self.config
        (r_phi, r_p, r_q, r_r, r_al, r_ald, r_be, r_bed, r_ga, r_psi, r_vt, r_h, r_vc, r_th,
         r_thr) = self._reads
        r_time = self._r_time
        r_gcmd, r_pcmd, r_grate, r_prate, r_ahold, r_acmd = (self._r_gcmd, self._r_pcmd, self._r_grate,
                                                             self._r_prate, self._r_ahold, self._r_acmd)
        w_pcmd = self._p["psi-cmd-deg"].set_double_value
        r_pe, r_pa, r_pr = self._pos_reads
        fade_k, decay = self._beta_fade_k, self._beta_decay
        advance, track = frame_stepper(
            self._reads[:12], self._step, [n.set_double_value for n in self._cmd_nodes],
            [n.set_double_value for n in self._thr_nodes], self._inv_gains, n_states=len(self._x), dt_s=self._dt,
            psi_rad=self._psi_cont, psi_raw_prev_rad=self._psi_raw_prev, trim_norm=self._trim_norm,
            offsets=self._offsets, throttle_offset=self._thr_offset, beta_fade_k=fade_k)
        dt, run = self._dt, self._run
        rows = self._seg["rows"]
        app = rows.append
        i_n, n_lo, n_tol = self._i_n, self._n_lo, self._n_tol
        # a zero-g stop needs |n| below tol for more than the law's zero_g_persist_s (0: the first frame), as in
        # flight.fly (the turbulence configurations: 0.5 s)
        zg_frames = int(round(float(getattr(getattr(self.law, "config", None), "zero_g_persist_s", 0.0) or 0.0)
                              / self._dt))
        zg = 0
        k = 0
        monitor = self._monitor
        loss_of_control, explain = monitor.check, monitor.explain
        alpha_max = cfg.alpha_stop_deg * RAD_PER_DEG
        agl_min = cfg.min_altitude_agl_ft
        gt0 = self._gt0
        pi, two_pi, d2r, r2d = math.pi, _TWO_PI, RAD_PER_DEG, DEG_PER_RAD
        vc_id, h_id = self.identified_at["vc_kts"], self.identified_at["h_ft"]
        dv_id, dh_id = cfg.reidentify_kcas, cfg.reidentify_ft
        gcmd, pcmd, pcmd_written, turn_rate, off, uncommanded, x, t_check = (
            self._gcmd, self._pcmd, self._pcmd_written, self._turn_rate, self._beta_off, self._uncommanded, self._x,
            self._last_check_t)
        h_min = self.fdm.get("position/terrain-elevation-asl-ft") + agl_min  # checked on h (one read less)
        me = self

        def export() -> tuple:
            return (*track(), gcmd, pcmd, pcmd_written, turn_rate, off, uncommanded, x)

        def frame() -> bool:
            nonlocal gcmd, pcmd, pcmd_written, turn_rate, off, uncommanded, x, t_check, zg, k
            # commands: gamma (or the altitude select) and the track, ramped at their rates
            if r_ahold() >= 0.5:
                gt = altitude_gamma_cmd_rad(r_h(), r_acmd(), r_vt(), 8.0, 5.0 * d2r)
            else:
                gt = r_gcmd() * d2r
            if gt != gcmd:
                gcmd = _toward(gcmd, gt, r_grate() * d2r * dt)
            pc = r_pcmd()
            if uncommanded and (gt != gt0 or pc != pcmd_written):
                uncommanded = False  # the first command after engagement ends the transient's window
                me._engagements[-1]["t_command_s"] = r_time()
            if pc != pcmd_written:
                turn_rate = 0.0
                target = pcmd + ((pc * d2r - pcmd + pi) % two_pi - pi)
                pcmd = _toward(pcmd, target, r_prate() * d2r * dt)
                if pcmd == target:
                    pcmd_written = pc
            elif turn_rate:
                pcmd += turn_rate * dt
                pcmd_written = (pcmd * r2d) % 360.0
                w_pcmd(pcmd_written)
            # sideslip fade-in: the law sees beta - beta0 exp(-t / beta_fade_s), so an uncoordinated state at
            # engagement is coordinated over beta_fade_s instead of by the rudder law's own (fast) dynamics; the
            # log keeps the measured snapshot
            try:
                snap, out, x_next, ce, ca, cr = advance(x, gcmd, pcmd, off)
            except FlightStopped as exc:
                me._stop(exc.reason)
                return run()
            if off:
                off *= decay
                if -1e-7 < off < 1e-7:
                    off = 0.0
            t = r_time()
            app((t, snap, out, x, (r_vc(), r_th(), r_pe(), r_pa(), r_pr(), ce, ca, cr, r_thr(), gcmd, pcmd)))
            # fly's loss-of-control stops (autopilot.host.monitor), against the Eq. 31 reference of the commands as
            # given (the monitor integrates it; the law's own, limited one in x is fly's alternative in gusts)
            lost = loss_of_control(k, snap, out, x, gcmd, pcmd)
            k += 1
            if lost is not None:
                me._stop(lost)
                return run()
            alpha = snap[4]
            if not alpha < alpha_max:
                me._stop("non-finite state" if alpha != alpha else
                         explain(snap, f"stall: alpha {alpha * r2d:.1f} deg > {cfg.alpha_stop_deg:g} deg"))
                return run()
            h = snap[11]
            if not h > h_min:
                me._stop("non-finite state" if h != h else
                         explain(snap, f"ground contact: below {agl_min:g} ft above ground"))
                return run()
            if i_n >= 0 and n_lo < abs(out[i_n]) < n_tol:
                zg += 1
                if zg > zg_frames:
                    me._stop(explain(snap, f"zero-g singularity: |det D| = {abs(out[i_n]):.3g} rad/s < "
                                           f"{n_tol:.3g} rad/s" + (f" for {zg * dt:.3g} s" if zg_frames else "")))
                    return run()
            elif zg:
                zg = 0
            if t - t_check >= 1.0:
                t_check = t
                if abs(r_vc() - vc_id) > dv_id or abs(h - h_id) > dh_id:
                    ok = run()
                    me._sync(*export())
                    me._reidentify()
                    return ok
            x = x_next
            return run()

        frame.export = export
        return frame

    def _reidentify(self) -> None:
        carry = {"psi_rad": self._psi_cont, "vt_fps": self.law.trim.vt_fps,
                 "state": dict(zip(self.law.state_names, self._x))}
        try:
            self._build(carry)
        except EngagementRefused as exc:
            self.identified_at = {"h_ft": self._reads[11](), "vc_kts": self._reads[12]()}
            self.status_reason = f"engaged (re-identification failed, old derivatives kept: {exc})"
            self._frame_fn = self._compile_frame()

    # ------------------------------------------------------------------ results
    def log(self) -> pd.DataFrame:
        """Every engaged frame: ``time_s`` (simulation time), ``engagement`` (0, 1, ...), ``segment`` (a new one at
        each re-identification), the snapshot, the law's outputs and state (``ctl_*``), surfaces, commands."""
        frames = []
        for i, seg in enumerate(self._segments):
            if seg["rows"]:
                frames.append(_segment_frame(seg, i))
        if not frames:
            return pd.DataFrame(columns=["time_s", "engagement", "segment"] + list(flight.LOG_SIGNALS))
        log = pd.concat(frames, ignore_index=True)
        h_ref = np.empty(len(log))
        for _, idx in log.groupby("engagement").indices.items():
            part = log.iloc[idx]
            h_ref[idx] = metrics.altitude_reference_ft(part.time_s, part.gamma_ref_rad, part.vt_fps,
                                                       float(part.h_ft.iloc[0]))
        log["h_ref_ft"] = h_ref
        return log

    def summary(self) -> dict[str, Any]:
        """Figures per engagement (``engagements``) and the worst over them at the top level: the flight-file
        metrics (gamma/psi deviation from the Eq. 31 references of the commands as given, gamma/bank, max beta, altitude and
        airspeed deviation) and the engagement transient (:func:`engagement_transient`)."""
        log = self.log()
        per = []
        for k, eng in enumerate(self._engagements):
            part = log[log.engagement == k] if len(log) else log
            per.append(summarize_engagement(part, eng, self, k))
        out: dict[str, Any] = {"aircraft": self.fdm.name, "variant": self.fdm.variant, "status": self.status,
                               "status_reason": self.status_reason, "engagements": per,
                               "derivatives": self.derivatives_source,
                               "identify_s": [float(v) for v in self.identify_s], "frames": int(len(log))}
        out["law_backend"] = getattr(self, "law_backend", "python")
        out["configuration"] = self.configuration
        for key in ("gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg", "max_abs_bank_deg",
                    "altitude_dev_ft", "airspeed_dev_kt", "engage_gamma_dev_deg", "engage_bank_dev_deg"):
            vals = [e[key] for e in per if key in e and e[key] == e[key]]
            if vals:
                out[key] = float(max(vals))
        out["completed"] = bool(per) and all(e.get("completed", False) for e in per)
        out["held"] = bool(per) and all(e.get("held", False) for e in per)
        out["held_reason"] = "; ".join(f"engagement {k}: {e.get('held_reason', '')}" for k, e in enumerate(per)
                                       if not e.get("held", False)) or ("" if per else "no engagement")
        return out


def _segment_frame(seg: dict[str, Any], index: int) -> pd.DataFrame:
    law = seg["law"]
    rows = seg["rows"]
    n = len(rows)
    t = np.array([r[0] for r in rows])
    parts: dict[str, Any] = {"time_s": t, "engagement": np.full(n, seg["engagement"]), "segment": np.full(n, index)}
    for j, names in ((1, flight.LOG_SIGNALS), (2, tuple(law.output_names)),
                     (3, tuple(f"ctl_{c}" for c in law.state_names)),
                     (4, ("vc_kts", "theta_rad", "elevator_rad", "aileron_rad", "rudder_rad", "elevator_cmd_norm",
                          "aileron_cmd_norm", "rudder_cmd_norm", "throttle_pos_norm", "gamma_cmd_rad",
                          "psi_cmd_rad"))):
        arr = np.array([r[j] for r in rows], dtype=float).reshape(n, len(names))
        for i, c in enumerate(names):
            parts[c] = arr[:, i]
    parts["q_w_rad_s"] = parts["q_rad_s"] - parts["alpha_dot_rad_s"]
    # the Eq. 31 references of the commands as given, the monitor's (from the law's reference states at
    # engagement, so from the measured state); the law's own (after a speed protection's limit) stay in ctl_*
    ref = seg["monitor"].reference_rows
    if len(ref) == n:
        arr = np.array(ref, dtype=float).reshape(n, 6)
        parts["gamma_ref_rad"], parts["psi_ref_rad"] = arr[:, 0], arr[:, 3]
    else:  # a law without reference states (no tracking): its own columns, if any
        parts["gamma_ref_rad"] = parts.get("ctl_gamma_ref_rad", np.full(n, np.nan))
        parts["psi_ref_rad"] = parts.get("ctl_psi_ref_rad", np.full(n, np.nan))
    parts["gamma_dev_rad"] = parts["gamma_rad"] - parts["gamma_ref_rad"]
    parts["psi_dev_rad"] = parts["psi_rad"] - parts["psi_ref_rad"]
    if "n_rad_s" in parts:
        parts["det_d_rad_s"] = -parts["n_rad_s"]
    df = pd.DataFrame(parts)
    for col in ("guard_active", "saturated", "speed_limit_active"):
        if col in df.columns:
            df[col] = df[col].astype(int)
    return df


def engagement_transient(log: pd.DataFrame, eng: dict[str, Any], window_s: float = 3.0) -> dict[str, float]:
    """How far gamma and bank move in the first ``window_s`` after engagement *beyond what the aircraft was already
    doing*: at each moment, the distance of gamma(t) outside the band between gamma(0) (the motion stopped) and
    gamma(0) + gamma_dot(0) t (the motion going on as it was), max over the window; the same for bank with
    phi_dot(0). Degrees. The window ends early at the first command after engagement (``engage_window_s``):
    what a command does is not a transient of the engagement."""
    if not len(log):
        return {"engage_gamma_dev_deg": math.nan, "engage_bank_dev_deg": math.nan}
    t = log.time_s.to_numpy() - float(eng["t_s"])
    window_s = min(window_s, float(eng.get("t_command_s", math.inf)) - float(eng["t_s"]))
    m = t <= window_s + 1e-9
    out = {}
    for key, col, y0, yd0 in (("engage_gamma_dev_deg", "gamma_rad", eng["gamma_rad"], eng["gamma_dot_rad_s"]),
                              ("engage_bank_dev_deg", "phi_rad", eng["phi_rad"], eng["phi_dot_rad_s"])):
        y = log[col].to_numpy()[m]
        a = y0 + yd0 * t[m]
        lo, hi = np.minimum(y0, a), np.maximum(y0, a)
        dev = np.maximum(0.0, np.maximum(y - hi, lo - y))
        out[key] = float(np.max(dev) * DEG_PER_RAD)
        out[key.replace("_dev_", "_move_")] = float(np.max(np.abs(y - y0)) * DEG_PER_RAD)
    out["engage_window_s"] = float(max(0.0, window_s))
    return out


def summarize_engagement(log: pd.DataFrame, eng: dict[str, Any], ap: Autopilot, index: int) -> dict[str, Any]:
    """The flight-file figures of one engagement, scored as fly scores a flight: against the Eq. 31 references of
    the commands as given (``gamma_ref_rad``, ``psi_ref_rad``: the live monitor's, started from the law's reference
    states at engagement, so from the measured state), plus the transient."""
    segs = [s for s in ap._segments if s["engagement"] == index]
    stop = next((s["stop_reason"] for s in segs if "stop_reason" in s), None)
    completed = stop is None
    reason = "completed" if completed else stop
    if not len(log):
        return {"completed": False, "stop_reason": reason or "no engaged frame", "t_engage_s": float(eng["t_s"]),
                "held": False, "held_reason": "no engaged frame"}
    g_ref = log.gamma_ref_rad.to_numpy()
    p_ref = log.psi_ref_rad.to_numpy()
    s = metrics.summarize(log, g_ref, p_ref, completed, reason)
    s["altitude_dev_ft"] = float(np.max(np.abs(log.h_ft.to_numpy() - log.h_ref_ft.to_numpy())))
    s["airspeed_dev_kt"] = float(np.max(np.abs(log.vt_fps.to_numpy() - segs[0]["vt_fps"])) / KT_TO_FPS)
    s.update(engagement_transient(log, eng))
    from autopilot.host.monitor import held_verdict

    s.update(held_verdict(s, log=log))  # as flight.fly's summary: completed and within HELD_TOLERANCES
    s["t_engage_s"] = float(eng["t_s"])
    s["derivatives"] = [seg["src"] for seg in segs]
    s["selection"] = segs[0]["selection"] if segs else ""
    s["configuration"] = [seg["configuration"] for seg in segs]
    s["pole_rule"] = [seg["pole_rule"] for seg in segs]
    return s


IDENTIFICATION_GRID: dict[str, float] = {"altitude_ft": 10.0, "speed_kcas": 0.5, "gamma_deg": 0.05,
                                         "heading_deg": 1.0}
"""The steps the measured condition is rounded to before identifying (:func:`identification_plan`): far inside the
re-identification thresholds (2000 ft, 10 KCAS), and an engagement at a flight file's condition (a round altitude,
airspeed, gamma and heading, as a user's own trim holds it) is identified as ``autopilot fly`` identifies it there:
on an aircraft without a configuration the same central differences on a fresh FDM, so the same derivatives and the
same cache key of the pole rule's law shape (a cache hit after fly, or after an earlier engagement there); on a
configured one the same too with ``method="auto"``."""


def identification_plan(aircraft: str, h_ft: float, vc_kts: float, gamma_rad: float, psi_rad: float, dt_s: float,
                        derivatives: str = "central") -> FlightPlan:
    """The flight file ``autopilot fly`` would fly at the measured condition: altitude, calibrated airspeed,
    gamma (within +-10 deg) and ground track rounded to :data:`IDENTIFICATION_GRID`, the FDM's frame, no
    ``[autopilot]`` table (the plugin's law has none), ``derivatives`` as :class:`AttachConfig`'s ``method``."""
    g = IDENTIFICATION_GRID

    def grid(v: float, step: float) -> float:
        return round(v / step) * step if step >= 1.0 else round(v * round(1.0 / step)) / round(1.0 / step)

    gamma_deg = max(-10.0, min(10.0, gamma_rad * DEG_PER_RAD))
    return FlightPlan(name="plugin", aircraft=aircraft, duration_s=1.0, altitude_ft=grid(h_ft, g["altitude_ft"]),
                      speed_kcas=grid(vc_kts, g["speed_kcas"]), gamma_deg=grid(gamma_deg, g["gamma_deg"]) + 0.0,
                      heading_deg=grid((psi_rad * DEG_PER_RAD) % 360.0, g["heading_deg"]) % 360.0, dt_s=dt_s,
                      derivatives=derivatives)


def attach(fdm: Any, aircraft: str | None = None, **config) -> Autopilot:
    """Attach the decoupling autopilot to a loaded, initialized ``jsbsim.FGFDMExec`` (or an adapter
    :class:`~autopilot.host.jsbsim_adapter.FDM`); ``config``: the fields of :class:`AttachConfig`.

    Then ``ap.engage()``, ``ap.command(gamma_deg=..., psi_deg=..., rate_deg_s=...)``, ``ap.run()`` instead of
    ``fdm.run()`` each frame, ``ap.disengage()``, ``ap.log()``, ``ap.summary()`` (module docstring)."""
    return Autopilot(fdm, aircraft, **config)


__all__ = ["attach", "Autopilot", "AttachConfig", "EngagementRefused", "PREFIX", "PROPERTY_DEFAULTS", "STATUS",
           "property_defaults", "engagement_transient", "summarize_engagement"]


def _toward(value: float, target: float, step: float) -> float:
    """``value`` moved toward ``target`` by at most ``step`` (a command ramped at its rate, one frame)."""
    e = target - value
    if e > step:
        return value + step
    if e < -step:
        return value - step
    return target
