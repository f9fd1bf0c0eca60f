"""Closed-loop flights on JSBSim: the per-step loop between the adapter and a control law.

:func:`prepare` loads the aircraft (through :class:`~autopilot.host.jsbsim_adapter.FDM`, the only jsbsim user),
gets the bare-airframe derivatives (from ``jsbsim_models/<aircraft>/derivatives.toml`` when it is for the initial
condition, else identified there), trims, measures the surface gains and builds the law with the trim folded into
its state. :func:`fly` runs the loop, per frame of ``dt_s``:

1. read the snapshot through cached property nodes (ground track unwrapped to a continuous angle);
2. evaluate the law (pure: snapshot, controller state and commands in; commands, signals, state derivative out);
3. write ``fcs/*-cmd-norm`` (surface rad / the surface gain at trim; trim commands are zeroed, the law's
   outputs are total positions) and the throttle; steps 1-3 and the controller state's forward Euler step are
   the frame stepper shared with the plugin (:func:`autopilot.host.frame.frame_stepper`);
4. pack the log row (every ``log_every``-th frame: the flight file's ``[output] log_rate_hz``) into the
   :class:`~autopilot.output.recorder.LogRecorder`'s float64 chunk (streamed to a file when ``spill`` is
   given); check for divergence; adopt the integrated controller state; ``fdm.run()`` (``controller_every``
   times: the controller and the log may run at a fraction of the FDM rate).

A law is any object with ``state_names``, ``output_names`` (starting with ``elevator_cmd_rad, aileron_cmd_rad,
rudder_cmd_rad, throttle_cmd_norm``; ``n_rad_s`` if it has the zero-g singularity), ``initial_state()`` and
``step(snapshot, state, gamma_cmd_rad, psi_cmd_rad) -> (outputs, state_dot)`` with the snapshot in the order of
:data:`autopilot.laws.paper.six_dof.SNAPSHOT_NAMES` (e.g. :class:`~autopilot.laws.paper.six_dof.HostAutopilot`).
A law may also have ``property_outputs`` (output name -> property path): those outputs are written to those
properties every frame, after the surface commands (the stock-autopilot driver sets ``ap/`` setpoints this way).

A flight stops early (``completed = False``, the reason in ``stop_reason``) on a non-finite signal, alpha above
the stall limit, the altitude above ground below its limit, ``|det D|`` below the law's singular tolerance (for longer than
the law's ``config.zero_g_persist_s``, default 0: at once; only where the law inverts D, not where a track fade has
taken the track's authority, :func:`~autopilot.host.monitor.zero_g_stop_band`), a loss of control found by
:class:`~autopilot.host.monitor.LossOfControlMonitor` (attitude upset, bank or sideslip beyond what the commands
need, gamma or track lost, a saturated channel; checked first), or Ctrl-C (or SIGTERM under :func:`autopilot.host.interrupts.handling`, as ``autopilot fly`` runs); the log up to
that moment is kept, and so is the frame where the flight stopped (also between two logged frames). The
summary's ``held`` says whether the commands were held within :data:`~autopilot.host.monitor.HELD_TOLERANCES`.
"""

from __future__ import annotations

import gc
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from autopilot import metrics
from autopilot.conventions import DEG_PER_RAD, KT_TO_FPS, NORM_POSITION, RAD_PER_DEG
from autopilot.errors import FlightStopped, UserInputError
from autopilot.host import derivatives_provider, interrupts
from autopilot.host.derivatives_provider import DerivativesProvider
from autopilot.host.cframe import stepper
from autopilot.host.frame import SIGNAL_PATHS, SNAPSHOT_SIGNALS, unwrap_start
from autopilot.host.jsbsim_adapter import FDM, TrimPoint
from autopilot.host.law_backend import record as record_backend
from autopilot.host.law_backend import select_step
from autopilot.host.monitor import LossOfControlMonitor, held_verdict, reference_coefficients, zero_g_stop_band
from autopilot.host.variants import MODELS_DIR
from autopilot.laws.paper.six_dof import HostConfig
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.laws.paper.outer_loop import ZeroGGuard
from autopilot.models.derivatives import Derivatives
from autopilot.output.recorder import DEFAULT_CHUNK_ROWS, LogRecorder, RecordedLog
from autopilot.scenarios.flight_file import FlightPlan

_AXES = ("elevator", "aileron", "rudder")
_CHANNELS = {"elevator": "Pitch", "aileron": "Roll", "rudder": "Yaw"}



@dataclass
class Host:
    """A loaded, trimmed aircraft with its law, ready to fly."""

    plan: FlightPlan
    fdm: FDM
    law: Any
    trim: TrimPoint
    derivatives: Derivatives
    derivatives_source: str
    surface_gains: dict[str, float]
    limits: tuple[SurfaceLimits, SurfaceLimits, SurfaceLimits]
    terrain_ft: float = 0.0


@dataclass
class FlightResult:
    """A flown flight: the log (with references), summary, and whether it ran to the end.

    ``log`` is a DataFrame. A flight flown with ``fly(..., spill=PATH)`` (``autopilot fly``) streamed its log to
    disk and kept only the columns its summary needs (:attr:`recorded`); ``log`` then reads the whole log back on
    first use (a one-hour flight at 120 Hz: ~250 MB), so code that does not touch it never holds it.
    """

    plan: FlightPlan
    recorded: RecordedLog
    summary: dict[str, Any]
    completed: bool
    stop_reason: str
    interrupted: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    signal_name: str = ""

    @property
    def log(self) -> pd.DataFrame:
        return self.recorded.dataframe()


# ------------------------------------------------------------------------------------------------ setup
def _derivatives(plan: FlightPlan, fdm: FDM, law_choice: str | None = None,
                 provider: DerivativesProvider | None = None) -> tuple[Derivatives, str]:
    spec = plan.derivatives
    if spec not in ("auto", "identify", "central"):
        p = Path(spec)
        if not p.is_absolute() and plan.source:
            cand = Path(plan.source).parent / p
            p = cand if cand.is_file() else p
        if not os.path.lexists(p):  # a mistyped keyword reads as a missing file: name the keywords too
            raise UserInputError(f"derivatives = {spec!r}: no such file; allowed: \"auto\", \"identify\", "
                                 f"\"central\" or the path of a derivative file (TOML/JSON)")
        return Derivatives.load(p), str(p)
    stored = MODELS_DIR / fdm.name / "derivatives.toml"
    if spec == "auto" and stored.is_file():
        d = Derivatives.load(stored)
        m = d.meta
        if (abs(float(m.get("altitude_ft", -1e9)) - plan.altitude_ft) < 1.0
                and abs(float(m.get("speed_kcas", -1e9)) - plan.speed_kcas) < 0.5
                and abs(float(m.get("gamma_deg", 0.0)) - plan.gamma_deg) < 0.01
                and m.get("variant", fdm.variant) == fdm.variant):
            return d, str(stored)
    provider = derivatives_provider.resolve(provider)  # identification's, injected from above (no upward import)

    # FGLinearization settles the engines with JSBSim's steady state, which can run for minutes on a propeller
    # (Boeing314's governors, Short S.23's manual-pitch propellers): discovered propeller aircraft use central
    # differences (autopilot.identification.fast), and so does any aircraft without a project configuration (within
    # 1 % of FGLinearization on the configured aircraft; the c310 took > 80 s of CPU in FGLinearization, 0.7 s here)
    configured = (MODELS_DIR / fdm.name / "config.toml").is_file()
    method = "central" if spec == "central" or fdm.propeller_driven or not configured else "fglinearization"
    # identification and the pole rule trim and linearize: on an FDM of their own, so that the flight's FDM starts
    # its trim from the same state whether their results come from the disk cache or not (found in review: an A320
    # flight's log differed between a cold and a warm cache, and a campaign's table between 1 and 2 workers)
    fdm = FDM(fdm.name, variant=fdm.variant_request, dt_s=fdm.dt_s)  # the same model (variant_request)
    point = provider.identify(fdm, plan.altitude_ft, plan.speed_kcas, plan.gamma_deg, method=method)
    source = (f"identified at {plan.altitude_ft:g} ft, {plan.speed_kcas:g} KCAS, gamma {plan.gamma_deg:g} deg "
              f"({point.method}, {fdm.variant})")
    if not configured:
        # the gamma error poles of an aircraft without a configuration, chosen by the elevator loop's margins at
        # trim and stored with its derivatives (the provider's pole rule, autopilot.margins.pole_rule;
        # wiring.discovered_direct_base)
        return provider.choose_gamma_poles(plan, fdm, point.derivatives, source, law_choice), source
    return point.derivatives, source


def _limits(fdm: FDM, gains: dict[str, float], control_unit: str = "rad") -> tuple[SurfaceLimits, ...]:
    """Surface limits in the law's units: rad (the channel's ``range_rad``, else +-gain) or, for derivatives per
    normalized surface position (``control_unit`` other than ``"rad"``), the command clip (``clip_norm``, else
    +-1) times the gain; rate ``|gain| / travel_time_s`` either way (infinite without a travel time)."""
    out = []
    for axis in _AXES:
        g = gains[axis]
        ch = fdm.config.channels.get(_CHANNELS[axis], {})
        if control_unit != "rad":
            lo, hi = sorted(float(v) * g for v in ch.get("clip_norm", (-1.0, 1.0)))
        elif "range_rad" in ch:
            lo, hi = (float(v) for v in ch["range_rad"])
        else:
            lo, hi = sorted((-abs(g), abs(g)))
        travel = ch.get("travel_time_s")
        rate = abs(g) / float(travel) if travel else math.inf
        out.append(SurfaceLimits(lo, hi, rate))
    return tuple(out)


def prepare(plan: FlightPlan, config: HostConfig | None = None, fdm: FDM | None = None, *,
            law_factory: Callable[..., Any], control_units: tuple[str, ...] = ("rad",),
            derivatives: tuple[Derivatives, str] | None = None, law_choice: str | None = None,
            provider: DerivativesProvider | None = None) -> Host:
    """Load, get derivatives, trim and build the law for ``plan``.

    Parameters
    ----------
    plan : FlightPlan
    config : HostConfig, optional
        Handed to the law factory (the two-loop law's base configuration, under the flight file's ``[autopilot]``
        table: :mod:`autopilot.host.wiring`).
    fdm : FDM, optional
        An already loaded aircraft to reuse (it is trimmed again).
    law_factory : callable
        ``law_factory(derivatives, trim_commands, limits, config) -> law``; which law flies is chosen in one place,
        :mod:`autopilot.host.wiring` (its ``prepare`` is what the CLI, compare and campaigns call).
    control_units : tuple of str
        Control-derivative units the law accepts (``Derivatives.meta["control_unit"]``): ``"rad"`` (default), or
        also ``"norm-position"`` for a law that works in normalized surface positions (the T38's aero model has no rad
        deflection; :func:`autopilot.host.wiring.prepare`). The trim commands, the limits and the law's
        outputs are then normalized positions, converted by the same surface gains.
    derivatives : (Derivatives, source), optional
        The law's derivatives and where they come from, in place of the plan's ``derivatives`` (the pole rule of
        :mod:`autopilot.margins.pole_rule` evaluates the law on those it has just identified).
    law_choice : str, optional
        The resolved law choice (``"paper"``, ``"direct"`` or ``"auto"``; :func:`autopilot.host.wiring.prepare`),
        for the pole rule of an aircraft identified here (default: the flight file's ``inner_loop``).
    provider : DerivativesProvider, optional
        Identifies where no stored derivative file covers the plan (:mod:`autopilot.host.derivatives_provider`;
        default: the one the package registers, identification's).
    """
    fdm = fdm or FDM(plan.aircraft, dt_s=plan.dt_s)
    if abs(fdm.dt_s - plan.dt_s) > 1e-12:
        fdm.set_dt(plan.dt_s)
    for path in SIGNAL_PATHS.values():
        fdm.node(path)
    d, source = _derivatives(plan, fdm, law_choice, provider) if derivatives is None else derivatives
    unit = d.meta.get("control_unit", "rad")
    if unit == "cmd-norm":
        raise UserInputError(f"aircraft {plan.aircraft!r}: derivatives per normalized command (control_unit "
                             f"'cmd-norm', {source}): the host converts the law's output through the measured "
                             f"surface position gain, so they must be per {NORM_POSITION!r}; re-identify "
                             f"(autopilot identify --aircraft {plan.aircraft})")
    if unit not in control_units:
        raise UserInputError(f"aircraft {plan.aircraft!r}: derivatives are per normalized surface "
                             f"position (control_unit {unit!r}); the host law needs them per rad")
    if unit != "rad":
        source = f"{source} (normalized surface units: control_unit {unit!r})"
    trim = fdm.trim(plan.altitude_ft, plan.speed_kcas, plan.gamma_deg, plan.heading_deg)
    gains = fdm.surface_gains()
    for axis, g in gains.items():
        if not (math.isfinite(g) and abs(g) > 1e-9):
            raise UserInputError(f"aircraft {plan.aircraft!r}: {axis} gain d(position)/d(command) = {g!r} at trim")
    # fold the trim commands into the law: total command norm = pilot + trim, then zero the trim inputs
    surf = fdm.config.surfaces
    total = {}
    for axis in _AXES:
        s = surf[axis]
        v = fdm.get(s.command) + (fdm.get(s.trim) if s.trim else 0.0)
        total[axis] = v
    for axis in _AXES:
        s = surf[axis]
        if s.trim:
            fdm.set(s.trim, 0.0)
        fdm.set(s.command, total[axis])
    tc = TrimCommands(elevator_rad=total["elevator"] * gains["elevator"],
                      aileron_rad=total["aileron"] * gains["aileron"],
                      rudder_rad=total["rudder"] * gains["rudder"], throttle_norm=trim.throttle_norm,
                      vt_fps=trim.vt_fps, gamma_rad=float(fdm.get("flight-path/gamma-rad")),
                      psi_rad=plan.heading_deg * RAD_PER_DEG, alpha_rad=trim.alpha_rad,
                      phi_rad=float(fdm.get("attitude/phi-rad")), beta_rad=float(fdm.get("aero/beta-rad")),
                      altitude_ft=float(fdm.get("position/h-sl-ft")), qbar_psf=float(fdm.get("aero/qbar-psf")),
                      stall_speed_fps=_stall_speed(fdm, law_factory))
    limits = _limits(fdm, gains, unit)
    law = with_guidance(law_factory(d, tc, limits, config), plan, fdm, tc.psi_rad)
    terrain = fdm.get("position/terrain-elevation-asl-ft") if fdm.has_property(
        "position/terrain-elevation-asl-ft") else 0.0
    return Host(plan, fdm, law, trim, d, source, gains, limits, terrain)


def _stall_speed(fdm: FDM, law_factory: Callable[..., Any]) -> float:
    """The trim's 1-g stall speed (ft/s, :meth:`FDM.stall_point`) for a law factory that asks for it
    (``law_factory.wants_stall_speed``: a speed protection on the stall margin), else 0. Only then: the measurement
    runs the model at dt = 0 away from trim, which leaves ``aero/alphadot`` up to 1e-4 rad/s off its trim value
    (c172x) for the first frame, and every other flight stays bit-identical."""
    if not getattr(law_factory, "wants_stall_speed", False):
        return 0.0
    return fdm.stall_point().stall_speed_fps


def with_guidance(law: Any, plan: FlightPlan, fdm: FDM, psi0_rad: float) -> Any:
    """``law`` behind the flight file's ``[guidance]`` (altitude hold/select, heading select), if it has one."""
    if not plan.guidance:
        return law
    from autopilot.laws.common.guidance import GuidedLaw, from_table

    alt, hdg = from_table(plan.guidance)
    return GuidedLaw(law, alt, hdg, h0_ft=float(fdm.get("position/h-sl-ft")), psi0_rad=psi0_rad)


# ------------------------------------------------------------------------------------------------ the loop
LOG_SIGNALS: tuple[str, ...] = (
    "phi_rad", "p_rad_s", "q_rad_s", "r_rad_s", "alpha_rad", "alpha_dot_rad_s", "beta_rad", "beta_dot_rad_s",
    "gamma_rad", "psi_rad", "vt_fps", "h_ft",
)


def log_columns(law: Any) -> tuple[str, ...]:
    """Column order of the flight log for ``law`` (after ``time_s``)."""
    return (("time_s",) + LOG_SIGNALS + ("vc_kts", "theta_rad", "q_w_rad_s", "gamma_cmd_rad", "psi_cmd_rad")
            + tuple(law.output_names)
            + ("elevator_rad", "aileron_rad", "rudder_rad", "elevator_cmd_norm", "aileron_cmd_norm",
               "rudder_cmd_norm", "throttle_pos_norm")
            + tuple(f"ctl_{n}" for n in law.state_names))


_MISC = ("vc_kts", "theta_rad", "elevator_rad", "aileron_rad", "rudder_rad", "elevator_cmd_norm", "aileron_cmd_norm",
         "rudder_cmd_norm", "throttle_pos_norm", "_frame")
"""Columns of the loop's fourth row tuple (``_frame``, the controller frame index, is not logged: time, q_w and the
commands are derived from it per chunk, :func:`_derived`)."""

_DERIVED = ("time_s", "q_w_rad_s", "gamma_cmd_rad", "psi_cmd_rad")

SUMMARY_COLUMNS = ("time_s", "gamma_rad", "psi_rad", "phi_rad", "beta_rad", "alpha_rad", "vt_fps", "h_ft",
                   "gamma_cmd_rad", "psi_cmd_rad", "gamma_guidance_cmd_rad", "psi_guidance_cmd_rad", "n_rad_s",
                   "guard_active", "saturated")
"""The log columns :func:`summarize_flight` reads: all a streamed flight keeps in memory."""

_FLAGS = ("guard_active", "saturated")


def _derived(dt: float, gcmd: np.ndarray, pcmd: np.ndarray) -> Callable[[dict, int], dict]:
    """Per chunk: ``time_s = k * dt``, ``q_w = q - alpha_dot`` and the commands at frame ``k`` (the same operations
    as ``k * dt`` and ``q - alpha_dot`` per step in the loop, so the same floats)."""
    def derive(cols: dict, _row0: int) -> dict:
        k = cols["_frame"].astype(np.int64)
        return {"time_s": k * dt, "q_w_rad_s": cols["q_rad_s"] - cols["alpha_dot_rad_s"],
                "gamma_cmd_rad": gcmd[k], "psi_cmd_rad": pcmd[k]}
    return derive


def fly(host: Host, progress: Callable[[float, float], None] | None = None,
        progress_every_s: float = 2.0, *, spill: str | Path | None = None, hold_after: bool = False,
        chunk_rows: int = DEFAULT_CHUNK_ROWS, pacer=None) -> FlightResult:
    """Fly ``host.plan`` from the trim of :func:`prepare`; returns the log, summary and stop reason.

    ``progress(t_s, duration_s)`` is called at the first frame, then at most every ``progress_every_s`` of wall
    time. ``spill``: stream the log to this file (raw float64 rows, see :mod:`autopilot.output.recorder`) and keep
    only :data:`SUMMARY_COLUMNS` in memory. ``hold_after``: once the loop has ended, hold SIGINT/SIGTERM until
    :func:`autopilot.host.interrupts.release` (``autopilot fly``, after writing the log and summary). ``pacer``
    (:class:`autopilot.host.pacing.Pacer`, step = the FDM step) paces every FDM step to the wall clock.
    """
    plan, fdm, law = host.plan, host.fdm, host.law
    every = plan.controller_every
    dt = fdm.dt_s * every            # controller frame; the FDM runs `every` steps of fdm.dt_s per frame
    steps = int(round(plan.duration_s / dt))
    t_grid = np.arange(steps + 1) * dt
    gprof, pprof = plan.gamma_profile_rad(), plan.psi_profile_rad()
    gcmd_arr = np.interp(t_grid, gprof.times_s, gprof.values)
    pcmd_arr = np.interp(t_grid, pprof.times_s, pprof.values)
    # the commands as floats, one per frame, converted 4096 at a time (a one-hour flight's lists: 28 MB)
    next_gcmd, next_pcmd = (chain.from_iterable(map(np.ndarray.tolist, np.split(a, range(4096, a.size, 4096))))
                            .__next__ for a in (gcmd_arr, pcmd_arr))
    log_every = plan.log_every
    rd = {k: fdm.node(p).get_double_value for k, p in SIGNAL_PATHS.items()}
    r_vc, r_th, r_thr = rd["vc_kts"], rd["theta_rad"], rd["throttle_pos_norm"]
    surf = fdm.config.surfaces
    r_pe, r_pa, r_pr = (fdm.node(surf[a].position_rad or surf[a].position_norm).get_double_value for a in _AXES)
    outn = law.output_names
    i_n = outn.index("n_rad_s") if "n_rad_s" in outn else -1
    # a law may route some of its outputs to properties of its own (e.g. a stock autopilot's ap/ setpoints)
    prop_w = [(outn.index(name), fdm.node(path).set_double_value)
              for name, path in (getattr(law, "property_outputs", None) or {}).items()]
    # |n| in (zg_lo, tol): where the law inverts D (autopilot.host.monitor.zero_g_stop_band; not below a track
    # fade's lo_g, where the track has no authority and D is not inverted)
    zg_lo, tol = zero_g_stop_band(law) if i_n >= 0 else (-1.0, 0.0)
    # a zero-g stop needs |n| below tol for more than zero_g_persist_s (the law's config; 0: the first frame)
    zg_frames = int(round(float(getattr(getattr(law, "config", None), "zero_g_persist_s", 0.0) or 0.0) / dt))
    zg_count = 0
    alpha_max = plan.alpha_max_deg * RAD_PER_DEG
    h_min = host.terrain_ft + plan.min_altitude_agl_ft
    # loss-of-control stops (attitude upset every frame; sideslip, lost gamma/track, saturated channel every 0.1 s):
    # LossOfControlMonitor.check, the one source of those comparisons
    monitor = LossOfControlMonitor(law, host.limits, dt, gcmd_arr, pcmd_arr, host.trim.vt_fps, dict(plan.guidance))
    loss_of_control = monitor.check
    snap_reads = tuple(rd[n] for n in SNAPSHOT_SIGNALS)
    x = tuple(law.initial_state())
    psi_raw0 = rd["psi_rad"]()
    # the frame (snapshot, law, commands, Euler), shared with the plugin: autopilot.host.frame
    step, backend, backend_note = select_step(law, len(snap_reads))  # C or Python: law_backend
    advance, track, frame_backend = stepper(
        backend == "c", snap_reads, step, [fdm.node(surf[a].command).set_double_value for a in _AXES],
        [fdm.node(p).set_double_value for p in fdm.throttle_paths], [1.0 / host.surface_gains[a] for a in _AXES],
        n_states=len(x), dt_s=dt, psi_rad=unwrap_start(plan.heading_deg * RAD_PER_DEG, psi_raw0),
        psi_raw_prev_rad=psi_raw0, property_writes=prop_w)
    run = fdm.raw.run if pacer is None else pacer.wrap(fdm.raw.run)
    keep_engines = fdm.engine_state_keeper() if hasattr(fdm, "engine_state_keeper") else None
    if keep_engines is not None:  # the first step only: turboprops leave JSBSim's trim phase at idle N1
        run_steady = run

        def run():
            nonlocal run
            run_steady()
            keep_engines()
            run = run_steady
    snap = out = ()
    ce = ca = cr = 0.0
    # each logged row is packed straight into the recorder's float64 chunk (one C call: snapshot, outputs,
    # controller state, the rest); the recorder commits every full chunk
    columns = log_columns(law)
    rec = LogRecorder((LOG_SIGNALS, tuple(outn), tuple(f"ctl_{n}" for n in law.state_names), _MISC),
                      derived=_DERIVED, derive=_derived(dt, gcmd_arr, pcmd_arr), order=columns,
                      max_rows=steps // log_every + 2, chunk_rows=chunk_rows, spill=spill,
                      keep=[c for c in SUMMARY_COLUMNS if c in columns])
    pack, buf, row_bytes = rec.packer()
    filled, buf_end, off = rec.filled, len(buf), 0
    critical = interrupts.critical
    next_log = 0                 # the next frame logged
    logged = False               # whether frame k is logged
    reason, completed, interrupted = "completed", True, False
    # the loop makes no reference cycles, but its ~4 new tuples per step set off the cyclic GC every ~175 steps
    # (and its older generations walk every logged row): off for the loop (~0.6 us per step), restored after
    # (process-wide: other threads, e.g. a threaded Dask worker's, go without the cyclic GC meanwhile)
    gc_was_enabled = gc.isenabled()
    gc.disable()
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    next_progress = wall0        # a first progress call at t = 0: the flight has started
    signal_name = ""
    k = 0
    try:
        for k in range(steps + 1):
            snap, out, x_next, ce, ca, cr = advance(x, next_gcmd(), next_pcmd())
            if k == next_log:
                pack(buf, off, *snap, *out, *x, r_vc(), r_th(), r_pe(), r_pa(), r_pr(), ce, ca, cr, r_thr(), k)
                off += row_bytes
                next_log += log_every
                logged = True
                if off == buf_end:
                    with critical():
                        filled(off // row_bytes)
                        off = 0
            else:
                logged = False
            lost = loss_of_control(k, snap, out)
            if lost is not None:
                reason = lost
                break
            alpha = snap[4]
            if not alpha < alpha_max:
                reason = ("non-finite state" if alpha != alpha else
                          f"stall: alpha {alpha * DEG_PER_RAD:.1f} deg > {plan.alpha_max_deg:g} deg")
                break
            h = snap[11]
            if not h > h_min:
                reason = ("non-finite state" if h != h else
                          f"ground contact: altitude {h - host.terrain_ft:.0f} ft above ground "
                          f"< {plan.min_altitude_agl_ft:g} ft")
                break
            if i_n >= 0 and zg_lo < abs(out[i_n]) < tol:
                zg_count += 1
                if zg_count > zg_frames:
                    reason = (f"zero-g singularity: |det D| = |q_w + (g/V0) cos(phi)| = {abs(out[i_n]):.3g} rad/s "
                              f"< {tol:.3g} rad/s" + (f" for {zg_count * dt:.3g} s" if zg_frames else ""))
                    break
            elif zg_count:
                zg_count = 0
            if k == steps:
                break
            x = x_next
            if every == 1:
                run()
            else:
                for _ in range(every):
                    run()
            if progress is not None and (k & 255) == 0:
                now = time.perf_counter()
                if now >= next_progress:
                    progress(k * dt, plan.duration_s)
                    next_progress = now + progress_every_s
        if not logged and k > 0:  # the frame the flight stopped at, between two logged frames
            with critical():
                pack(buf, off, *snap, *out, *x, r_vc(), r_th(), r_pe(), r_pa(), r_pr(), ce, ca, cr, r_thr(), k)
                off += row_bytes
    except KeyboardInterrupt as exc:
        signal_name = getattr(exc, "label", "Ctrl-C")
        reason, interrupted = f"interrupted ({signal_name}) at t = {k * dt:.3f} s", True
    except FlightStopped as exc:  # a law that refuses to go on (e.g. its own zero-g check): a stop, log kept
        reason = exc.reason
        # the snapshot of the frame it stopped at (the FDM has not run since; the track as unwrapped there)
        snap = tuple(r() for r in snap_reads[:9]) + (track()[0],) + tuple(r() for r in snap_reads[10:])
    finally:
        filled(off // row_bytes)
        if gc_was_enabled:
            gc.enable()
        if hold_after:
            interrupts.hold()
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    log_cpu = rec.cpu_s           # of which moving log rows into typed chunks (and streaming them)
    if reason != "completed":
        completed = False
        if not interrupted:
            reason = f"{monitor.explain(snap, reason)} at t = {k * dt:.3f} s"  # a departure before a stall/zero-g
    try:
        recorded = rec.finish()
    except BaseException:
        rec.close()
        raise
    log = recorded.frame
    if not completed and not interrupted:
        reason = monitor.diagnose(log, reason)  # e.g. a surface command that chatters at the frame rate
    for col in _FLAGS:
        if col in log.columns:
            log[col] = log[col].astype(int)
    frames = len(log) if log_every == 1 else (k + 1 if len(log) else 0)
    summary = summarize_flight(log, host, completed, reason)
    summary["steps"] = frames
    summary["log_rows"] = len(log)
    summary["log_every"] = log_every
    summary["wall_s"] = wall
    summary["wall_us_per_step"] = 1e6 * wall / max(1, frames)
    summary["cpu_us_per_step"] = 1e6 * cpu / max(1, frames)
    summary["fdm_steps"] = max(0, frames - 1) * every + 1 if frames else 0
    summary["cpu_us_per_fdm_step"] = 1e6 * cpu / max(1, summary["fdm_steps"])
    summary["log_cpu_us_per_step"] = 1e6 * log_cpu / max(1, frames)
    summary["controller_dt_s"] = dt
    record_backend(summary, backend, backend_note, step)
    summary["frame_backend"] = frame_backend
    return FlightResult(plan, recorded, summary, completed, reason, interrupted,
                        signal_name=signal_name if interrupted else "")


def summarize_flight(log: pd.DataFrame, host: Host, completed: bool, reason: str) -> dict[str, Any]:
    """Eq. 31 references and altitude reference into ``log`` (in place), then the summary metrics."""
    kg, kp = reference_coefficients(host.law)
    if len(log):
        # the commands the law flies: a [guidance] law replaces the flight file's (its *_guidance_cmd_rad outputs)
        g_cmd = log.gamma_guidance_cmd_rad if "gamma_guidance_cmd_rad" in log.columns else log.gamma_cmd_rad
        p_cmd = log.psi_guidance_cmd_rad if "psi_guidance_cmd_rad" in log.columns else log.psi_cmd_rad
        log["gamma_ref_rad"] = metrics.reference_response(log.time_s, g_cmd, kg, y0=float(g_cmd.iloc[0]))
        log["psi_ref_rad"] = metrics.reference_response(log.time_s, p_cmd, kp, y0=float(p_cmd.iloc[0]))
        log["h_ref_ft"] = metrics.altitude_reference_ft(log.time_s, log.gamma_ref_rad, log.vt_fps,
                                                        float(log.h_ft.iloc[0]))
    else:
        for c in ("gamma_ref_rad", "psi_ref_rad", "h_ref_ft"):
            log[c] = []
    log["gamma_dev_rad"] = log.gamma_rad - log.gamma_ref_rad
    log["psi_dev_rad"] = log.psi_rad - log.psi_ref_rad
    log["det_d_rad_s"] = -log.n_rad_s if "n_rad_s" in log.columns else np.nan
    s = metrics.summarize(log, log.gamma_ref_rad, log.psi_ref_rad, completed, reason) if len(log) else {
        "completed": False, "stop_reason": reason}
    s.update(metrics.flight_extras(log, host.trim.vt_fps / KT_TO_FPS) if len(log) else {})
    s = {"flight": host.plan.name, "aircraft": host.plan.aircraft, "variant": host.fdm.variant, **s}
    s["derivatives"] = host.derivatives_source
    s["trim_method"] = host.trim.method
    s["trim_residual"] = host.trim.residual
    s.update(host.fdm.discovery_summary())
    s.update(held_verdict(s, log=log))
    return s


def stderr_progress(t_s: float, duration_s: float) -> None:
    """The progress line of long flights (stderr, overwritten in place)."""
    print(f"\r  t = {t_s:6.1f} / {duration_s:g} s", end="", file=sys.stderr, flush=True)


__all__ = ["Host", "FlightResult", "prepare", "fly", "log_columns", "SIGNAL_PATHS",
           "ZeroGGuard"]
