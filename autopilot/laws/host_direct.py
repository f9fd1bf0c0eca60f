"""The direct law (:mod:`autopilot.laws.direct`) in the JSBSim host's law interface (:mod:`autopilot.host.flight`).

Glue only: the snapshot tuple of :data:`autopilot.laws.host_autopilot.SNAPSHOT_NAMES` is mapped onto a
:class:`~autopilot.laws.autopilot.Snapshot` (``q_w = q - alpha_dot`` with JSBSim's measured
``aero/alphadot-rad_sec``), :class:`~autopilot.laws.direct.DirectAutopilot` computes the surface perturbations, and
this wrapper adds the trim surfaces, the throws (with the integrators frozen while a surface is saturated: anti-windup),
the teammates' autothrottle (PI on true airspeed, :mod:`autopilot.laws.autothrottle`) and the speed protection
(:mod:`autopilot.laws.speed_protection`: at full throttle the gamma command is limited to what the excess thrust
sustains; the limited command and the flag are logged as ``gamma_cmd_limited_rad``, ``speed_limit_active``).
Pure like the law.

Use as the host's ``law_factory`` (:func:`factory`), or through :func:`make_law`, which runs the inner-loop
selection (:mod:`autopilot.laws.selection`) and falls back to the host's own two-loop law where the paper's inner
loop is stable (f16) unless the direct law is asked for.
"""

from __future__ import annotations

import math

from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.laws.autopilot import Snapshot
from autopilot.laws.autothrottle import Autothrottle, AutothrottleGains
from autopilot.laws.direct import STATE_NAMES as DIRECT_STATES
from autopilot.laws.direct import DirectAutopilot, DirectGains, ScheduledDirectAutopilot
from autopilot.laws.sideslip_rudder import choose_rudder
from autopilot.laws.speed_protection import SpeedProtection
from autopilot.models.derivatives import Derivatives

OUTPUT_NAMES: tuple[str, ...] = (
    "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm", "n_rad_s", "saturated",
    "gamma_law_ref_rad", "psi_law_ref_rad", "gamma_cmd_limited_rad", "speed_limit_active",
)
STATE_NAMES: tuple[str, ...] = DIRECT_STATES + ("throttle_int_norm", "vt_filt_fps", "gamma_hi_rad", "gamma_lo_rad",
                                                  "alpha_filt_rad")
ALPHA_DOT_SOURCES: tuple[str, ...] = ("measured", "blend")


@dataclass(frozen=True)
class DirectHostConfig:
    """Choices of the host wrapper (the host reads ``singular_tol_g`` and ``reference_coefficients()``)."""

    gains: DirectGains | None = None
    rudder: str = "auto"
    autothrottle: bool = True
    autothrottle_gains: AutothrottleGains = AutothrottleGains()
    limits: bool = True
    singular_tol_g: float = 0.1
    speed_protection: SpeedProtection | None = SpeedProtection()
    schedule: tuple | None = None
    """Gain scheduling: ``((altitude_ft, Derivatives), ...)`` from an identified grid (None: fixed derivatives)."""
    alpha_dot: str = "measured"
    """``q_w = q - alpha_dot`` with JSBSim's ``aero/alphadot-rad_sec`` (``measured``), or with A1b's alpha_dot
    (including the aileron's direct lift Z_da) corrected by the measured alpha through a complementary filter of
    ``alpha_blend_tau_s`` (``blend``: where the measured alpha_dot carries fast surface lift, e.g. f16 flaperons)."""
    alpha_blend_tau_s: float = 0.1

    def __post_init__(self):
        from autopilot.errors import UserInputError

        if self.alpha_dot not in ALPHA_DOT_SOURCES:
            raise UserInputError(f"alpha_dot = {self.alpha_dot!r} unknown; allowed: {', '.join(ALPHA_DOT_SOURCES)}")
        if not self.alpha_blend_tau_s > 0:
            raise UserInputError(f"alpha_blend_tau_s = {self.alpha_blend_tau_s!r} must be > 0")

    def reference_coefficients(self):
        return (self.gains or DirectGains()).reference_coefficients


class HostDirectAutopilot:
    """:class:`DirectAutopilot` with trim, throws, anti-windup and autothrottle, in the host's tuple interface.

    Parameters
    ----------
    nominal : Derivatives
    trim : autopilot.laws.host_autopilot.TrimCommands
    limits : tuple of autopilot.laws.host_autopilot.SurfaceLimits
        Elevator, aileron, rudder throws (rad).
    config : DirectHostConfig
    """

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES

    def __init__(self, nominal: Derivatives, trim, limits, config: DirectHostConfig | None = None,
                 Z_da: float = 0.0):
        self.nominal = nominal
        self.trim = trim
        self.limits = limits
        cfg = config or DirectHostConfig()
        # the host stops the flight itself on |n| < singular_tol_g g/V0 (output n_rad_s); the law only guards 0
        # roll acceleration the ailerons have left from trim (it sets the default psi reference's radius)
        la = limits[1]
        travel = min(la.max_rad - trim.aileron_rad, trim.aileron_rad - la.min_rad)
        form = choose_rudder(nominal, cfg.rudder).form
        roll_accel = abs(nominal.ideal(rudder="yaw-moment" if form in ("yaw-moment", "none") else "A4").Lbar_da) \
            * travel if travel > 0 else None
        kw = dict(gains=cfg.gains, rudder=cfg.rudder, singular_tol_g=1e-3, roll_accel_max_rad_s2=roll_accel)
        if cfg.schedule:
            self.law = ScheduledDirectAutopilot(nominal, cfg.schedule, **kw)
        else:
            self.law = DirectAutopilot(nominal, **kw)
        self.config = DirectHostConfig(gains=self.law.gains, rudder=cfg.rudder, autothrottle=cfg.autothrottle,
                                       autothrottle_gains=cfg.autothrottle_gains, limits=cfg.limits,
                                       singular_tol_g=cfg.singular_tol_g, speed_protection=cfg.speed_protection,
                                       schedule=cfg.schedule, alpha_dot=cfg.alpha_dot,
                                       alpha_blend_tau_s=cfg.alpha_blend_tau_s)
        self.Z_da = float(Z_da)
        self.autothrottle = Autothrottle(cfg.autothrottle_gains, trim.vt_fps) if cfg.autothrottle else None

    def describe(self) -> str:
        return self.law.describe()

    def initial_state(self) -> tuple[float, ...]:
        t = self.trim
        sp = self.config.speed_protection or SpeedProtection()
        return self.law.initial_state(t.gamma_rad, t.psi_rad) + (t.throttle_norm,) + sp.initial_state(
            t.vt_fps, t.gamma_rad) + (t.alpha_rad,)

    def step(self, s: Sequence[float], x: Sequence[float], gamma_cmd_rad: float,
             psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """Evaluate (pure): host snapshot tuple, controller state, commands -> (outputs, state_dot)."""
        phi, p, q, r, alpha, alpha_dot, beta, _beta_dot, gamma, psi, vt, h_ft = s
        n_law = len(DIRECT_STATES)
        t = self.trim
        cfg = self.config
        alpha_f = x[-1]
        if cfg.alpha_dot == "blend":
            c = self.law.constants
            # the surfaces the aircraft flies with now are the previous frame's: use the filter's model at the
            # current state with the elevator/aileron perturbations left out (their lift is what the filter
            # corrects over alpha_blend_tau_s)
            ad_m = q - c.Z_alpha * (alpha - t.alpha_rad) - c.g_over_V * (1.0 - math.cos(phi))
            alpha_dot = ad_m + (alpha - alpha_f) / cfg.alpha_blend_tau_s
        snap = Snapshot(q_w_rad_s=q - alpha_dot, q_rad_s=q, p_rad_s=p, r_rad_s=r, phi_rad=phi, beta_rad=beta,
                        gamma_rad=gamma, psi_rad=psi)
        thr_int, sp_state = x[n_law], tuple(x[n_law + 1:n_law + 4])
        if self.autothrottle is not None:
            thr, thr_dot = self.autothrottle.step(vt, thr_int)
        else:
            thr, thr_dot = thr_int, 0.0
        sp = cfg.speed_protection
        gc, limited = gamma_cmd_rad, False
        sp_dot = (0.0, 0.0, 0.0)
        if sp is not None and self.autothrottle is not None:
            gc, limited, sp_dot = sp.limit(gamma_cmd_rad, gamma, vt, t.vt_fps, thr, sp_state)
        if self.config.schedule:
            out = self.law.step_at(snap, x[:n_law], gc, psi_cmd_rad, h_ft)
        else:
            out = self.law.step(snap, x[:n_law], gc, psi_cmd_rad)
        de, da, dr = t.elevator_rad + out.elevator_rad, t.aileron_rad + out.aileron_rad, t.rudder_rad + out.rudder_rad
        sat = False
        if self.config.limits:
            clipped = []
            for v, lim in zip((de, da, dr), self.limits):
                if v > lim.max_rad:
                    v, sat = lim.max_rad, True
                elif v < lim.min_rad:
                    v, sat = lim.min_rad, True
                clipped.append(v)
            de, da, dr = clipped
        xd = out.state_dot
        if sat:  # anti-windup: hold the integrators (reference models keep running)
            xd = tuple(0.0 if n.endswith("_int_rad_s") else v for n, v in zip(DIRECT_STATES, xd))
        outputs = (de, da, dr, thr, out.n_rad_s, sat, out.gamma_ref_rad, out.psi_ref_rad, gc, limited)
        return outputs, tuple(xd) + (thr_dot,) + tuple(sp_dot) + (alpha_dot,)


def factory(config: DirectHostConfig | None = None):
    """A ``law_factory`` for :func:`autopilot.host.flight.prepare` (its ``config`` argument is ignored)."""

    def make(nominal, trim, limits, _host_config=None, *extra):
        return HostDirectAutopilot(nominal, trim, limits, config, *extra[:1])

    return make


def prepare(plan, config: DirectHostConfig | None = None, fdm=None, inner_loop: str = "direct", report=None):
    """:func:`autopilot.host.flight.prepare` with this law (``inner_loop="direct"``) or with the zero-dynamics
    selection (``"auto"``, ``"paper"``: :func:`selecting_factory`); also for aircraft whose derivatives are per unit
    of normalized surface position (T38, ``control_unit = "cmd-norm"``), where the law's outputs are normalized
    positions and the host's surface gains (position norm per command norm) convert them the same way."""
    from autopilot.errors import UserInputError
    from autopilot.host import flight

    make = factory(config) if inner_loop == "direct" else selecting_factory(inner_loop, config, report)
    try:
        return flight.prepare(plan, fdm=fdm, law_factory=make)
    except UserInputError as exc:  # only the unit refusal is handled here
        if "control_unit" not in str(exc):
            raise
        why = str(exc)
    return _prepare_norm(plan, make, fdm, why)


def _prepare_norm(plan, make, fdm, why):
    """The host's prepare for derivatives in normalized surface units (same steps, no rad conversion)."""
    import math

    from autopilot.errors import UserInputError
    from autopilot.host import flight
    from autopilot.host.jsbsim_adapter import FDM
    from autopilot.laws.host_autopilot import SurfaceLimits, TrimCommands

    fdm = fdm or FDM(plan.aircraft, dt_s=plan.dt_s)
    for path in flight.SIGNAL_PATHS.values():
        fdm.node(path)
    d, source = flight._derivatives(plan, fdm)
    trim = fdm.trim(plan.altitude_ft, plan.speed_kcas, plan.gamma_deg, plan.heading_deg)
    gains = fdm.surface_gains()
    for axis, g in gains.items():
        if not (math.isfinite(g) and abs(g) > 1e-9):
            raise UserInputError(f"aircraft {plan.aircraft!r}: {axis} gain d(position)/d(command) = {g!r} at trim")
    surf = fdm.config.surfaces
    total = {}
    for axis in ("elevator", "aileron", "rudder"):
        s = surf[axis]
        total[axis] = fdm.get(s.command) + (fdm.get(s.trim) if s.trim else 0.0)
    for axis in ("elevator", "aileron", "rudder"):
        s = surf[axis]
        if s.trim:
            fdm.set(s.trim, 0.0)
        fdm.set(s.command, total[axis])
    tc = TrimCommands(elevator_rad=total["elevator"] * gains["elevator"],
                      aileron_rad=total["aileron"] * gains["aileron"],
                      rudder_rad=total["rudder"] * gains["rudder"], throttle_norm=trim.throttle_norm,
                      vt_fps=trim.vt_fps, gamma_rad=float(fdm.get("flight-path/gamma-rad")),
                      psi_rad=math.radians(plan.heading_deg), alpha_rad=trim.alpha_rad)
    limits = tuple(SurfaceLimits(-abs(gains[a]), abs(gains[a])) for a in ("elevator", "aileron", "rudder"))
    law = make(d, tc, limits, None)
    terrain = fdm.get("position/terrain-elevation-asl-ft") if fdm.has_property(
        "position/terrain-elevation-asl-ft") else 0.0
    return flight.Host(plan, fdm, law, trim, d, f"{source} (normalized surface units: {why.split(':')[0]})",
                       gains, limits, terrain)


def selecting_factory(inner_loop: str = "auto", config: DirectHostConfig | None = None, report=None):
    """A ``law_factory`` that runs the zero-dynamics selection (:func:`autopilot.laws.selection.select_inner_loop`)
    on the flight's derivatives: the direct law where Eq. 21's zero dynamics are unstable (or when asked for), the
    host's two-loop law (:class:`~autopilot.laws.host_autopilot.HostAutopilot`) where they are stable (or when
    asked for: with an :class:`~autopilot.laws.selection.UnstableInnerLoopWarning` before the flight on an unstable
    airframe). ``report(text)`` (default: nothing) receives the one-line selection report; the law carries it as
    ``law.selection``.
    """
    from autopilot.laws.selection import select_inner_loop

    def make(nominal, trim, limits, host_config=None, *extra):
        sel = select_inner_loop(nominal, inner_loop)
        if sel.representation == "direct":
            law = HostDirectAutopilot(nominal, trim, limits, config, *extra[:1])
        else:
            from dataclasses import replace as _replace

            from autopilot.errors import UserInputError
            from autopilot.laws.host_autopilot import HostAutopilot, HostConfig

            hc = host_config or HostConfig()
            try:
                law = HostAutopilot(nominal, trim, limits, hc, *extra)
            except UserInputError:
                if not (sel.warning and hc.q_feedback):
                    raise
                # the paper's q feedback has no design where the internal mode is unstable: fly without it
                law = HostAutopilot(nominal, trim, limits, _replace(hc, q_feedback=False), *extra)
        law.selection = sel
        if report is not None:
            report(sel.report + (f"\nWARNING: {sel.warning}" if sel.warning else ""))
        return law

    return make
