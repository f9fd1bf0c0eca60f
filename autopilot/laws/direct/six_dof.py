"""The direct law (:mod:`autopilot.laws.direct.law`) in the JSBSim host's law interface (:mod:`autopilot.host.flight`).

Glue only: the snapshot tuple of :data:`autopilot.laws.paper.six_dof.SNAPSHOT_NAMES` is mapped onto a
:class:`~autopilot.laws.paper.two_loop.Snapshot` (``q_w = q - alpha_dot`` with JSBSim's measured
``aero/alphadot-rad_sec``), :class:`~autopilot.laws.direct.law.DirectAutopilot` computes the surface perturbations, and
this wrapper adds the trim surfaces, the throws (with the integrators frozen while a surface is saturated: anti-windup),
the teammates' autothrottle (PI on true airspeed, :mod:`autopilot.laws.common.autothrottle`) and the speed protection
(:mod:`autopilot.laws.common.speed_protection`: at full throttle the gamma command is limited to what the excess thrust
sustains; the limited command and the flag are logged as ``gamma_cmd_limited_rad``, ``speed_limit_active``).
Pure like the law.

The host builds it through :mod:`autopilot.host.wiring` (the one place that chooses which law flies).
"""

from __future__ import annotations

import math

import numpy as np

from collections.abc import Sequence
from dataclasses import dataclass, replace


from autopilot.theory.fuse import fused_method
from autopilot.laws.interface import clip
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains
from autopilot.laws.direct.law import STATE_NAMES as DIRECT_STATES
from autopilot.laws.direct.law import DirectAutopilot, DirectGains, ScheduledDirectAutopilot, coordinated_roll_rate
from autopilot.laws.direct.pole_schedule import PoleSchedule, scaled
from autopilot.laws.direct.sideslip_rudder import DEFAULT_POLES as RUDDER_POLES
from autopilot.laws.direct.sideslip_rudder import choose_rudder
from autopilot.laws.common.speed_protection import (TURBULENCE_MARGIN_FRACTION, TURBULENCE_RATE_G,
                                                     TURBULENCE_STALL_FACTOR, TURBULENCE_STALL_GUST_FACTOR,
                                                     TURBULENCE_STALL_K_V_1_S,
                                                     TURBULENCE_STALL_RATE_G, SpeedProtection)
from autopilot.laws.common.track_fade import (TURBULENCE_BANK_MARGIN_DEG, TURBULENCE_ROLL_OBSERVER_RAD_S, TrackFade,
                                              gamma_row)
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import alpha_dot_a1b

OUTPUT_NAMES: tuple[str, ...] = (
    "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm", "n_rad_s", "saturated",
    "gamma_law_ref_rad", "psi_law_ref_rad", "gamma_cmd_limited_rad", "speed_limit_active",
)
STATE_NAMES: tuple[str, ...] = DIRECT_STATES + ("throttle_int_norm", "vt_filt_fps", "gamma_hi_rad", "gamma_lo_rad",
                                                  "roll_observer_rad_s2", "alpha_filt_rad")
ALPHA_DOT_SOURCES: tuple[str, ...] = ("measured", "blend")



@dataclass(frozen=True)
class DirectHostConfig:
    """Choices of the host wrapper (the host reads ``singular_tol_g`` and ``reference_coefficients()``)."""

    gains: DirectGains | None = None
    rudder: str = "auto"
    autothrottle: bool = True
    autothrottle_gains: AutothrottleGains = AutothrottleGains(k_p_per_fps=0.03, k_i_per_ft=0.003)
    """The autothrottle's PI (the two-loop law keeps 0.02 / 0.004). Measured (``autopilot margins``, loop broken at
    the throttle): with 0.02 / 0.004 the integrator's zero (k_i / k_p = 0.2 rad/s) sits at the crossover, c172p
    38.2 deg at 0.38 rad/s against its engine's 1.74-s lag, 737 49.6 deg; 0.03 / 0.003 gives c172p 46.0 deg,
    737 70.6. A lower integral gain alone (0.02 / 0.002: c172p 52.7 deg) recovers the speed too slowly for the
    speed protection: the 737's 7-deg climb at 20000 ft loses 9.4 kt and the gamma command (3.5 deg behind)."""
    limits: bool = True
    singular_tol_g: float = 0.1
    speed_protection: SpeedProtection | None = SpeedProtection()
    gamma_reference_poles: tuple[complex, ...] | None = None
    psi_reference_poles: tuple[complex, ...] | None = None
    """Eq. 31 reference poles per channel, rad/s (None: the law's default choice, :meth:`DirectGains.for_aircraft`)."""
    rudder_poles: tuple[complex, ...] | None = None
    """Poles of the sideslip rudder's beta loop with its integrator, rad/s (None: the law's default choice)."""
    gamma_error_poles: tuple[complex, ...] | None = None
    psi_error_poles: tuple[complex, ...] | None = None
    """The error dynamics' poles per channel (4: d = 2 plus the integrator), rad/s, in place of the default choice's
    (:meth:`DirectGains.for_aircraft`; None: keep it). The f16's configuration sets them from its stability margins
    (``jsbsim_models/f16/config.toml``, :mod:`autopilot.host.aircraft_law`)."""
    pole_schedule: PoleSchedule | None = None
    """The loop bandwidths scheduled on the dynamic pressure at trim: the gamma and psi error poles' and the
    sideslip rudder's radii scaled (:mod:`autopilot.laws.direct.pole_schedule`; None: unscaled)."""
    schedule: tuple | None = None
    """Gain scheduling: ``((altitude_ft, Derivatives), ...)`` from an identified grid (None: fixed derivatives)."""
    alpha_dot: str = "measured"
    """``q_w = q - alpha_dot`` with JSBSim's ``aero/alphadot-rad_sec`` (``measured``), or with A1b's alpha_dot
    (surface perturbations left out: their lift is what the filter corrects) corrected by the measured alpha through a complementary filter of
    ``alpha_blend_tau_s`` (``blend``: where the measured alpha_dot carries fast surface lift, e.g. f16 flaperons)."""
    alpha_blend_tau_s: float = 0.1
    gamma_zero_fraction: float = 1.0 / 3.0
    """Default gains only: the gamma error-pole radius as a fraction of the elevator's right-half-plane zero
    (:meth:`DirectGains.for_aircraft`; at most 1/2)."""
    gamma_radius_rad_s: float | None = None
    """Default gains only: the gamma error poles' scale, rad/s, in place of ``gamma_zero_fraction`` x the RHP zero
    clipped to 1.5-6 (aircraft without a configuration: chosen by the elevator loop's margins at trim,
    :mod:`autopilot.margins.pole_rule`; None: the fraction)."""
    coordinated_roll: bool = False
    """Default gains only: limit the psi poles by the roll rate the rudder can coordinate from trim
    (:func:`~autopilot.laws.direct.law.coordinated_roll_rate`, :meth:`DirectGains.for_aircraft`; aircraft without a
    configuration, :func:`autopilot.host.wiring.discovered_direct_base`)."""
    psi_reference_gamma_fraction: float | None = None
    """Default gains only: the psi reference radius at most this fraction of the gamma error poles' radius
    (:meth:`DirectGains.for_aircraft`; aircraft without a configuration; None: no limit)."""
    det_floor_g: float = 0.0
    """det D = Lbar_da Mbar_de Z_alpha n is inverted with |n| saturated from below at ``det_floor_g * g/V0`` (the
    sign kept; the host still sees the measured n): a transient near zero g stays survivable (0: off)."""
    zero_g_persist_s: float = 0.0
    track_fade: TrackFade | None = TrackFade()
    """The track channel's authority faded with the load factor near zero g and the bank protection
    (:mod:`autopilot.laws.common.track_fade`: the aileron's roll acceleration blends into a roll hold below 0.6 g,
    the elevator keeps gamma''' through the gamma row of D; with ``bank_margin_deg`` > 0, as in the turbulence
    configurations' ``TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG)``, the bank also stays within that margin of the reference's; None: off).
    Inactive in calm air (n >= 0.6 g; the default has no bank protection)."""
    psi_rate_limit_bandwidth: float = 0.0
    """With default gains and a rate-limited aileron: the psi error poles' radius capped at this fraction of
    rate limit / throw (the highest frequency a full-throw aileron swing follows; 0: off). Measured on the c172x
    (1.57 rad/s over 0.305 rad) in moderate turbulence: at the default radius 5 1/s the aileron rate-saturates into
    a limit cycle (72 ft, 23 of 30 s saturated); capped at 0.6 x 5.1 = 3.1 1/s, 1.2 ft."""
    """The host's zero-g stop needs ``|n| < singular_tol_g g/V0`` for longer than this (0: at once)."""

    @classmethod
    def robust(cls, **changes) -> DirectHostConfig:
        """The configuration for turbulence, wind and sensor noise (the campaigns fly it; the README's calm figures
        are for the default). q_w is the flight path's inertial rotation, which the lift drives: A1b's model on the
        measured (air-mass) alpha, corrected over 2 s (JSBSim's ``aero/alphadot`` in turbulence is the gust's
        derivative, sigma 0.1 rad/s on the c172p, not a rotation of the flight path); |det D| saturated at 0.2 g/V0;
        the zero-g stop only after 0.5 s below 0.1 g; the track fade with the bank protection on (bank within 10 deg
        of the reference's, held there against the roll the model misses by the roll-disturbance observer,
        :mod:`autopilot.laws.common.track_fade`); the speed protection for severe gusts, on the
        stall margin (at the throttle stop, 20 % below the reference airspeed, the airspeed may decay at most at
        k_v (V - 1.3 V_s(n)), k_v = 0.25 1/s, V_s the aircraft's measured 1-g stall speed; tightening and releasing at 0.5 g: a c172 in a 40-65 ft/s downdraft
        descends with the air instead of holding altitude into a stall, and holds altitude in a moderate one,
        README "Flight in turbulence"; without a measured stall speed: 20 % below the reference)."""
        kw = dict(alpha_dot="blend", alpha_blend_tau_s=2.0, det_floor_g=0.2, zero_g_persist_s=0.5,
                  track_fade=TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG,
                                       roll_observer_rad_s=TURBULENCE_ROLL_OBSERVER_RAD_S),
                  psi_rate_limit_bandwidth=0.6, speed_protection=SpeedProtection(
                      rate_g=TURBULENCE_RATE_G, smooth_release=True, margin_fraction=TURBULENCE_MARGIN_FRACTION,
                      trigger_fraction=1.0, stall_factor=TURBULENCE_STALL_FACTOR,
                      stall_rate_g=TURBULENCE_STALL_RATE_G, stall_gust_factor=TURBULENCE_STALL_GUST_FACTOR,
                      k_v_1_s=TURBULENCE_STALL_K_V_1_S))
        kw.update(changes)
        return cls(**kw)

    def __post_init__(self):
        from autopilot.errors import UserInputError

        if self.alpha_dot not in ALPHA_DOT_SOURCES:
            raise UserInputError(f"alpha_dot = {self.alpha_dot!r} unknown; allowed: {', '.join(ALPHA_DOT_SOURCES)}")
        if not self.alpha_blend_tau_s > 0:
            raise UserInputError(f"alpha_blend_tau_s = {self.alpha_blend_tau_s!r} must be > 0")
        if not 0.0 <= self.det_floor_g < 1.0:
            raise UserInputError(f"det_floor_g = {self.det_floor_g!r} must be in [0, 1)")
        if not 0.0 <= self.zero_g_persist_s <= 10.0:
            raise UserInputError(f"zero_g_persist_s = {self.zero_g_persist_s!r} must be in [0, 10]")

    def reference_coefficients(self):
        return (self.gains or DirectGains()).reference_coefficients


class HostDirectAutopilot:
    """:class:`DirectAutopilot` with trim, throws, anti-windup and autothrottle, in the host's tuple interface.

    Parameters
    ----------
    nominal : Derivatives
    trim : autopilot.laws.paper.six_dof.TrimCommands
    limits : tuple of autopilot.laws.paper.six_dof.SurfaceLimits
        Elevator, aileron, rudder throws (rad).
    config : DirectHostConfig
    """

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES

    def __init__(self, nominal: Derivatives, trim, limits, config: DirectHostConfig | None = None):
        self.nominal = nominal
        self.trim = trim
        self.limits = limits
        cfg = config or DirectHostConfig()
        # the host stops the flight itself on |n| < singular_tol_g g/V0 (output n_rad_s); the law only guards 0
        # roll acceleration the ailerons have left from trim (it sets the default psi reference's radius)
        la = limits[1]
        travel = min(la.max_rad - trim.aileron_rad, trim.aileron_rad - la.min_rad)
        form = choose_rudder(nominal, cfg.rudder).form
        roll_accel = abs(nominal.ideal(rudder="yaw-moment" if form in ("yaw-moment-pid", "none") else "A4").Lbar_da) \
            * travel if travel > 0 else None
        kw = dict(gains=cfg.gains, rudder=cfg.rudder, singular_tol_g=1e-3, roll_accel_max_rad_s2=roll_accel,
                  reference_poles=(cfg.gamma_reference_poles, cfg.psi_reference_poles),
                  gamma_zero_fraction=cfg.gamma_zero_fraction,
                  psi_reference_gamma_fraction=cfg.psi_reference_gamma_fraction,
                  gamma_radius_rad_s=cfg.gamma_radius_rad_s)
        if cfg.coordinated_roll and form != "none":
            # the roll rate whose yaw the rudder's travel left from trim cancels (it limits the default psi poles)
            lr = limits[2]
            kw["coordinated_roll_rate_rad_s"] = coordinated_roll_rate(
                nominal, min(lr.max_rad - trim.rudder_rad, trim.rudder_rad - lr.min_rad))
        if cfg.rudder_poles is not None:
            kw["rudder_poles"] = tuple(cfg.rudder_poles)
        if cfg.schedule:
            self.law = ScheduledDirectAutopilot(nominal, cfg.schedule, **kw)
        else:
            self.law = DirectAutopilot(nominal, **kw)
        if cfg.gains is None and (cfg.gamma_error_poles is not None or cfg.psi_error_poles is not None):
            g = self.law.gains
            kw["gains"] = replace(g, gamma_error_poles=tuple(cfg.gamma_error_poles or g.gamma_error_poles),
                                  psi_error_poles=tuple(cfg.psi_error_poles or g.psi_error_poles))
            self.law = type(self.law)(nominal, cfg.schedule, **kw) if cfg.schedule else DirectAutopilot(nominal, **kw)
        self.pole_scales = None
        if cfg.pole_schedule is not None and getattr(trim, "qbar_psf", None) is not None:
            # the loop bandwidths scheduled on the dynamic pressure at trim (autopilot.laws.direct.pole_schedule)
            sc = self.pole_scales = cfg.pole_schedule.scales_at(trim.qbar_psf)
            g = self.law.gains
            kw["gains"] = replace(g, gamma_error_poles=scaled(g.gamma_error_poles, sc["gamma"]),
                                  psi_error_poles=scaled(g.psi_error_poles, sc["psi"]))
            kw["rudder_poles"] = scaled(kw.get("rudder_poles", RUDDER_POLES), sc["rudder"])
            cfg = replace(cfg, rudder_poles=kw["rudder_poles"])
            self.law = type(self.law)(nominal, cfg.schedule, **kw) if cfg.schedule else DirectAutopilot(nominal, **kw)
        cap = cfg.psi_rate_limit_bandwidth * la.rate_rad_s / max(la.max_rad, -la.min_rad)
        radius = max(abs(complex(z)) for z in self.law.gains.psi_error_poles)
        if cfg.gains is None and radius > cap > 0:
            kw["gains"] = replace(self.law.gains, psi_error_poles=tuple(complex(z) * cap / radius
                                                                        for z in self.law.gains.psi_error_poles))
            self.law = type(self.law)(nominal, cfg.schedule, **kw) if cfg.schedule else DirectAutopilot(nominal, **kw)
        self.config = replace(cfg, gains=self.law.gains)
        if self.pole_scales is not None and self.pole_scales["autothrottle"] != 1.0:
            k = self.pole_scales["autothrottle"]
            cfg = replace(cfg, autothrottle_gains=replace(cfg.autothrottle_gains,
                                                          k_p_per_fps=k * cfg.autothrottle_gains.k_p_per_fps,
                                                          k_i_per_ft=k * cfg.autothrottle_gains.k_i_per_ft))
            self.config = replace(self.config, autothrottle_gains=cfg.autothrottle_gains)
        self.autothrottle = Autothrottle(cfg.autothrottle_gains, trim.vt_fps) if cfg.autothrottle else None
        self._n_law = len(DIRECT_STATES)
        self._blend = cfg.alpha_dot == "blend"
        self._n_floor = cfg.det_floor_g * self.law.gV
        self._fade = cfg.track_fade
        if cfg.track_fade is not None:
            from autopilot.laws.common.incremental import _rows
            from autopilot.laws.direct.law import _generic

            _fq, self._fp, rows_params, (_b_e, self._b_a) = _rows()
            names = _generic()[1]
            if tuple(rows_params) != names:  # one parameter order for the roll row and the law
                raise RuntimeError(f"direct system parameter orders differ: {rows_params} / {names}")
            cd = self.law.constants.as_dict()
            self._law_params = tuple(float(cd[k]) for k in names)
            self._grow = gamma_row("direct")
        # the speed protection needs the autothrottle's throttle (it acts at the throttle stops)
        sp = cfg.speed_protection
        vs = float(getattr(trim, "stall_speed_fps", 0.0) or 0.0)
        if sp is not None and sp.stall_factor > 0.0 and vs > 0.0 and sp.stall_speed_fps == 0.0:
            sp = replace(sp, stall_speed_fps=vs)  # the stall-based floor: the trim's measured stall speed
        self._speed_protection = sp if self.autothrottle is not None else None
        self.step = _fused_step(self)  # the fused form of HostDirectAutopilot.step (same floats)

    def describe(self) -> str:
        return self.law.describe()

    def initial_state(self) -> tuple[float, ...]:
        """Controller state at engagement. From a trim (``trim.phi_rad`` given) the integrators start where the law
        outputs the trim surfaces at the trim state (a bumpless start): what the model does not carry at trim is
        then held from the first frame instead of being found by the integrators in a transient. Measured: the
        propeller's side force, balanced at zero sideslip by a bank the model reads as a turn (c182 0.19 deg,
        dr1 0.45 deg of trim bank), rolled the wings towards level in the first second and moved the track by
        0.019 (c182) and 0.026 deg (dr1)."""
        t = self.trim
        sp = self.config.speed_protection or SpeedProtection()
        x = self.law.initial_state(t.gamma_rad, t.psi_rad) + (t.throttle_norm,) + sp.initial_state(
            t.vt_fps, t.gamma_rad) + (0.0, t.alpha_rad)
        if t.phi_rad is None:
            return x
        # the surfaces are affine in the three integrators (Eq. 14's v, the rudder's v): solve for the ones that
        # give the trim surfaces, with the law's own step at the trim snapshot (least squares: a rudder form
        # without an integrator leaves its column zero)
        s0 = (t.phi_rad, 0.0, 0.0, 0.0, t.alpha_rad, 0.0, t.beta_rad, 0.0, t.gamma_rad, t.psi_rad, t.vt_fps,
              t.altitude_ft)
        idx = (3, 7, 8)  # gamma_int_rad_s, psi_int_rad_s, beta_int_rad_s (STATE_NAMES of the law)

        def surfaces(z):
            xs = list(x)
            for i, v in zip(idx, z):
                xs[i] = v
            out = self.step(s0, tuple(xs), t.gamma_rad, t.psi_rad)[0]
            return np.array([out[0] - t.elevator_rad, out[1] - t.aileron_rad, out[2] - t.rudder_rad])

        base = surfaces((0.0, 0.0, 0.0))
        h = 1e-4  # small enough that no surface reaches its throw (the clip would break the affine map)
        jac = np.column_stack([(surfaces(tuple(h if j == k else 0.0 for j in range(3))) - base) / h
                               for k in range(3)])
        z = np.linalg.lstsq(jac, -base, rcond=None)[0]
        if not np.all(np.isfinite(z)):
            return x
        xs = list(x)
        for i, v in zip(idx, z):
            xs[i] = float(v)
        return tuple(xs)

    def step(self, s: Sequence[float], x: Sequence[float], gamma_cmd_rad: float,
             psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """Evaluate (pure): host snapshot tuple, controller state, commands -> (outputs, state_dot).

        The autothrottle (:meth:`Autothrottle.step`), the speed protection (:meth:`SpeedProtection.limit`) and the
        law (:meth:`DirectAutopilot.core`) are called, not restated; this wrapper adds the alpha_dot source, the
        |det D| floor, trim, throws and anti-windup."""
        phi, p, q, r, alpha, alpha_dot, beta, _beta_dot, gamma, psi, vt, h_ft = s
        law, t, cfg = self.law, self.trim, self.config
        n_law = self._n_law
        cos_phi = math.cos(phi)
        if self._blend:
            c = law.constants
            # the surfaces the aircraft flies with now are the previous frame's: the filter's model at the current
            # state with the elevator/aileron perturbations left out (their lift is what the filter corrects over
            # alpha_blend_tau_s)
            alpha_dot = (alpha_dot_a1b(q, alpha - t.alpha_rad, phi, 0.0, c.Z_alpha, 0.0, c.g_over_V)
                         + (alpha - x[-1]) / cfg.alpha_blend_tau_s)
        q_w = q - alpha_dot
        gV = law.gV
        n_meas = q_w + gV * cos_phi
        n_floor = self._n_floor
        if abs(n_meas) < n_floor:  # |det D| saturated from below for the inversion (sign kept)
            q_w = (n_floor if n_meas >= 0.0 else -n_floor) - gV * cos_phi
        at = self.autothrottle
        thr_int = x[n_law]
        if at is not None:
            thr, thr_dot = at.step(vt, thr_int)
        else:
            thr, thr_dot = thr_int, 0.0
        gc, limited, sp_dot = gamma_cmd_rad, False, (0.0, 0.0, 0.0)
        sp = self._speed_protection
        if sp is not None:
            gc, limited, sp_dot = sp.limit(gamma_cmd_rad, gamma, vt, t.vt_fps, thr, x[n_law + 1:n_law + 4], phi,
                                           n_meas / gV)
        params = law.schedule.at(h_ft) if cfg.schedule else None
        de, da, dr, n, gm, pm, xd = law.core(q_w, q, p, r, phi, beta, gamma, psi, x[:n_law], gc, psi_cmd_rad, params)
        fade = self._fade
        w_dot = 0.0
        if fade is not None:
            s_auth = fade.authority(n_meas, gV)
            roll_dist = fade.roll_disturbance(x[n_law + 4], p)
        if fade is not None and (s_auth < 1.0 or fade.bank_margin_deg > 0.0):
            # near zero g the aileron's roll acceleration (the model's roll row) blends into the roll hold and the
            # bank stays within its margin of the reference's; the elevator keeps gamma''' through the gamma row of
            # D (gamma''' = ... + D00 de + D01 da); the track integrator slows with the authority (at full
            # authority without the bank protection nothing changes: not evaluated)
            P = self._law_params if params is None else params[0]
            lda = self._b_a(*P)  # B[2, 1] of the direct system: the aileron's roll acceleration, Lbar_da
            p_dot_law = self._fp(q_w, q, p, phi, *P) + lda * da
            p_dot, s_auth = fade.roll_command(p_dot_law, n_meas, gV, p, phi, x[5], x[6], gV * t.vt_fps / vt,
                                              roll_dist)
            if p_dot != p_dot_law:
                # the roll hold or the barrier flies instead of the track channel: its integrator is held (no
                # wind-up; measured, c172p severe draw 4: -5.8 -> +40 deg s in the 5 s before its stop, the
                # integral term three times the error's; a 15-deg track error step: 9 deg s, a 7-deg overshoot)
                xd = xd[:7] + (0.0,) + xd[8:]
                dda = (p_dot - p_dot_law) / lda
                if cfg.limits:
                    # the aileron that flies (at most its throw): the elevator moves along the gamma row for that
                    # one (measured, global5000 in severe gusts: the bank protection's roll-out asked for the
                    # aileron beyond its throw, the elevator compensated the whole of it, saturated nose-up and
                    # took alpha from 8 to 25 deg in 1 s)
                    _le, la_fly, _lr = self.limits
                    la_min, la_max = la_fly.min_rad, la_fly.max_rad
                    da_fly = t.aileron_rad + da + dda
                    da_fly = la_min if da_fly < la_min else (la_max if da_fly > la_max else da_fly)
                    dda = da_fly - t.aileron_rad - da
                da += dda
                if abs(cos_phi) > 0.1:
                    d00, d01 = self._grow(q_w, q, p, phi, gamma, psi, *P)
                    de -= d01 * dda / d00
                # the rudder compensates the aileron's yawing moment: again, for the aileron that flies (measured:
                # with the law's aileron compensated instead, the t6texan2 departed in sideslip within 4 s)
                dr, _bz_dot = law.rudder_at(beta, p, r, phi, da, x[8], params)
            if s_auth < 1.0:
                xd = xd[:7] + (s_auth * xd[7],) + xd[8:]
        if fade is not None and fade.roll_observer_rad_s > 0.0:
            # the roll-disturbance observer, on the model's roll acceleration of the aileron that flies (clipped)
            P_obs = self._law_params if params is None else params[0]
            da_obs = t.aileron_rad + da
            if cfg.limits:
                _le, la_obs, _lr = self.limits
                da_obs = la_obs.min_rad if da_obs < la_obs.min_rad else (la_obs.max_rad if da_obs > la_obs.max_rad
                                                                          else da_obs)
            lda_obs = self._b_a(*P_obs)
            fp_obs = self._fp(q_w, q, p, phi, *P_obs)
            w_dot = fade.roll_observer_rate(x[n_law + 4], p, fp_obs + lda_obs * (da_obs - t.aileron_rad))
        de, da, dr = t.elevator_rad + de, t.aileron_rad + da, t.rudder_rad + dr
        sat = False
        if cfg.limits:
            le, la, lr = self.limits
            de, sat_e = clip(de, le.min_rad, le.max_rad)
            da, sat_a = clip(da, la.min_rad, la.max_rad)
            dr, sat_r = clip(dr, lr.min_rad, lr.max_rad)
            sat = sat_e or sat_a or sat_r
        if sat:  # anti-windup: hold the integrators (reference models keep running)
            xd = xd[:3] + (0.0,) + xd[4:7] + (0.0, 0.0)
        outputs = (de, da, dr, thr, n_meas if n_floor > 0.0 else n, sat, gm, pm, gc, limited)
        return outputs, xd + (thr_dot,) + tuple(sp_dot) + (w_dot, alpha_dot)


def _fused_step(law: HostDirectAutopilot):
    """:meth:`HostDirectAutopilot.step` with its pieces inlined and specialized for ``law``
    (:func:`autopilot.theory.fuse.fuse`)."""
    from autopilot.conventions import wrap_pi
    from autopilot.laws.direct.law import Schedule
    from autopilot.laws.direct.sideslip_rudder import SideslipRudder
    from autopilot.laws.paper.rudder import rudder_a4, rudder_beta_hold

    return fused_method(law, HostDirectAutopilot.step, {
        "at.step": Autothrottle.step, "sp.limit": SpeedProtection.limit, "law.core": DirectAutopilot.core,
        "clip": clip, "alpha_dot_a1b": alpha_dot_a1b, "wrap_pi": wrap_pi, "self._rudder.rudder": SideslipRudder.rudder,
        "rudder_beta_hold": rudder_beta_hold, "rudder_a4": rudder_a4,
        "fade.roll_command": TrackFade.roll_command, "fade.authority": TrackFade.authority,
        "fade.roll_disturbance": TrackFade.roll_disturbance, "fade.roll_observer_rate": TrackFade.roll_observer_rate,
        "self.authority": TrackFade.authority, "self.rudder_at": DirectAutopilot.rudder_at,
        "law.rudder_at": DirectAutopilot.rudder_at, "law.schedule.at": Schedule.at})
