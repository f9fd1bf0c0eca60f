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

from collections.abc import Sequence
from dataclasses import dataclass, replace

from autopilot.conventions import G_FTPS2, KT_TO_FPS
from autopilot.laws.interface import Snapshot
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains
from autopilot.laws.direct.law import STATE_NAMES as DIRECT_STATES
from autopilot.laws.direct.law import DirectAutopilot, DirectGains, ScheduledDirectAutopilot
from autopilot.laws.direct.sideslip_rudder import choose_rudder
from autopilot.laws.common.speed_protection import SpeedProtection
from autopilot.models.derivatives import Derivatives

OUTPUT_NAMES: tuple[str, ...] = (
    "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm", "n_rad_s", "saturated",
    "gamma_law_ref_rad", "psi_law_ref_rad", "gamma_cmd_limited_rad", "speed_limit_active",
)
STATE_NAMES: tuple[str, ...] = DIRECT_STATES + ("throttle_int_norm", "vt_filt_fps", "gamma_hi_rad", "gamma_lo_rad",
                                                  "alpha_filt_rad")
ALPHA_DOT_SOURCES: tuple[str, ...] = ("measured", "blend")

_sin, _cos, _PI, _TWO_PI = math.sin, math.cos, math.pi, 2.0 * math.pi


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
    det_floor_g: float = 0.0
    """det D = Lbar_da Mbar_de Z_alpha n is inverted with |n| saturated from below at ``det_floor_g * g/V0`` (the
    sign kept; the host still sees the measured n): a transient near zero g stays survivable (0: off)."""
    zero_g_persist_s: float = 0.0
    """The host's zero-g stop needs ``|n| < singular_tol_g g/V0`` for longer than this (0: at once)."""

    @classmethod
    def robust(cls, **changes) -> DirectHostConfig:
        """The configuration for turbulence, wind and sensor noise (the campaigns fly it; the README's calm figures
        are for the default). q_w is the flight path's inertial rotation, which the lift drives: A1b's model on the
        measured (air-mass) alpha, corrected over 2 s (JSBSim's ``aero/alphadot`` in turbulence is the gust's
        derivative, sigma 0.1 rad/s on the c172p, not a rotation of the flight path); |det D| saturated at 0.2 g/V0;
        the zero-g stop only after 0.5 s below 0.1 g."""
        kw = dict(alpha_dot="blend", alpha_blend_tau_s=2.0, det_floor_g=0.2, zero_g_persist_s=0.5)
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
        self.config = replace(cfg, gains=self.law.gains)
        self.Z_da = float(Z_da)
        self.autothrottle = Autothrottle(cfg.autothrottle_gains, trim.vt_fps) if cfg.autothrottle else None
        self._packed = self._pack()

    def _pack(self) -> tuple | None:
        """Constants of the fused :meth:`step` in one tuple (None: no fused form, e.g. gain scheduling).

        The fused step is :meth:`_step_layered` (this wrapper, :meth:`DirectAutopilot.step`,
        :meth:`SideslipRudder.rudder`, :meth:`Autothrottle.step`, :meth:`SpeedProtection.limit`) written out on
        plain floats, operation for operation (same results to the bit; ``tests/test_direct_law.py`` checks):
        the layered form builds two dataclasses and makes ~10 calls per step (~7 us against ~2.5 us).
        """
        cfg, law, t = self.config, self.law, self.trim
        if cfg.schedule or type(law) is not DirectAutopilot:
            return None
        form = law.rudder_choice.form
        if form == "yaw-moment":
            rud = (1, law._rudder.fn.raw, law._rudder.k_int / law._rudder.k0)
        elif form == "beta-hold":
            rud = (2, law._beta_hold, 0.0)
        else:
            rud = (0, None, 0.0)
        G, P = law._g, law._p
        at, sp = self.autothrottle, cfg.speed_protection
        if at is not None:
            atv = (at.vt_ref_fps, at.gains.k_p_per_fps, at.gains.k_i_per_ft, at.min_norm, at.max_norm)
        else:
            atv = None
        if sp is not None and at is not None:
            margin = sp.margin_kt * KT_TO_FPS
            spv = (sp.tau_s, t.vt_fps - 0.5 * margin, t.vt_fps + 0.5 * margin, t.vt_fps - margin, t.vt_fps + margin,
                   math.radians(sp.clearance_deg), sp.throttle_max_norm, sp.throttle_min_norm, sp.k_v_1_s,
                   math.radians(sp.rate_deg_s))
        else:
            spv = None
        c = law.constants
        le, la, lr = self.limits
        return (cfg.alpha_dot == "blend", c.Z_alpha, t.alpha_rad, c.g_over_V, cfg.alpha_blend_tau_s, law.gV,
                law.singular_tol_g * law.gV, -G.ref_c, G.ref_b, G.ref_a, G.a, G.b, G.c, G.k_int / G.a,
                -P.ref_c, P.ref_b, P.ref_a, P.a, P.b, P.c, P.k_int / P.a, law._law.raw, rud,
                t.elevator_rad, t.aileron_rad, t.rudder_rad, cfg.limits,
                (le.min_rad, le.max_rad, la.min_rad, la.max_rad, lr.min_rad, lr.max_rad), atv, spv,
                cfg.det_floor_g * law.gV)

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
        k = self._packed
        if k is None:
            return self._step_layered(s, x, gamma_cmd_rad, psi_cmd_rad)
        # the fused form of _step_layered (see _pack): keep the two in step, operation for operation
        phi, p, q, r, alpha, alpha_dot, beta, _beta_dot, gamma, psi_m, vt, _h = s
        gm, gm1, gm2, gz, pm, pm1, pm2, pz, bz, thr_int, vt_filt, g_hi, g_lo, alpha_f = x
        (blend, Za, alpha_t, gVc, tau_a, gV, n_tol, Grc, Grb, Gra, Ga, Gb, Gc, Gki, Prc, Prb, Pra, Pa, Pb, Pc, Pki,
         law_fn, rud, de_t, da_t, dr_t, lim, lims, atv, spv, n_floor) = k
        cos_phi = _cos(phi)
        if blend:
            alpha_dot = q - Za * (alpha - alpha_t) - gVc * (1.0 - cos_phi) + (alpha - alpha_f) / tau_a
        q_w = q - alpha_dot
        # autothrottle (Autothrottle.step)
        if atv is not None:
            vt_ref, kp_at, ki_at, u_min, u_max = atv
            e_v = vt_ref - vt
            thr = thr_int + kp_at * e_v
            thr_dot = ki_at * e_v
            if thr >= u_max:
                thr = u_max
                if thr_dot > 0.0:
                    thr_dot = 0.0
            elif thr <= u_min:
                thr = u_min
                if thr_dot < 0.0:
                    thr_dot = 0.0
        else:
            thr, thr_dot = thr_int, 0.0
        # speed protection (SpeedProtection.limit)
        gc = gamma_cmd_rad
        if spv is not None:
            tau_v, v_climb, v_descent, v_lo, v_hi, clear, thr_max, thr_min, k_v, rate = spv
            vt_dot = (vt - vt_filt) / tau_v
            climb_lim = thr >= thr_max and vt < v_climb
            descent_lim = thr <= thr_min and vt > v_descent
            target_hi = (gc if gc > gamma else gamma) + clear  # max(gamma, gc), min(gamma, gc)
            target_lo = (gc if gc < gamma else gamma) - clear
            if climb_lim:
                target_hi = math.asin(max(-1.0, min(1.0, _sin(gamma) + (vt_dot + k_v * (vt - v_lo)) / G_FTPS2)))
            if descent_lim:
                target_lo = math.asin(max(-1.0, min(1.0, _sin(gamma) + (vt_dot + k_v * (vt - v_hi)) / G_FTPS2)))
            hi_dot = (target_hi - g_hi) / tau_v
            if hi_dot < -rate:
                hi_dot = -rate
            lo_dot = (target_lo - g_lo) / tau_v
            if lo_dot > rate:
                lo_dot = rate
            if climb_lim and gc > g_hi:
                gc = g_hi
            if descent_lim and gc < g_lo:
                gc = g_lo
            limited = gc != gamma_cmd_rad
        else:
            limited, vt_dot, hi_dot, lo_dot = False, 0.0, 0.0, 0.0
        # DirectAutopilot.step, with |n| saturated from below at n_floor (sign kept) for the inversion
        n = n_meas = q_w + gV * cos_phi
        if abs(n) < n_floor:
            q_w = (n_floor if n >= 0.0 else -n_floor) - gV * cos_phi
            n = q_w + gV * cos_phi
        if abs(n) < n_tol:
            return self._step_layered(s, x, gamma_cmd_rad, psi_cmd_rad)  # raises SingularityReached
        psi = pm + ((psi_m - pm + _PI) % _TWO_PI - _PI)  # wrap_pi
        psi_c = pm + ((psi_cmd_rad - pm + _PI) % _TWO_PI - _PI)
        gm3 = Grc * gm2 - Grb * gm1 - Gra * (gm - gc)
        pm3 = Prc * pm2 - Prb * pm1 - Pra * (pm - psi_c)
        de, da = law_fn(q_w, q, p, phi, gamma, psi, gm + (Gb * gm1 + Gc * gm2 + gm3) / Ga + Gki * gz,
                        pm + (Pb * pm1 + Pc * pm2 + pm3) / Pa + Pki * pz)
        form, rud_fn, rud_k = rud
        if form == 1:  # SideslipRudder.rudder
            (dr,) = rud_fn(beta, p, r, phi, da, rud_k * bz)
            bz_dot = -beta
        elif form == 2:
            from autopilot.laws.paper import rudder as paper_rudder

            dr, bz_dot = paper_rudder.rudder_beta_hold(rud_fn, 5.0, beta, p, r, phi), 0.0
        else:
            dr, bz_dot = 0.0, 0.0
        # trim, throws and anti-windup
        de, da, dr = de_t + de, da_t + da, dr_t + dr
        sat = False
        if lim:
            de_min, de_max, da_min, da_max, dr_min, dr_max = lims
            if de > de_max:
                de, sat = de_max, True
            elif de < de_min:
                de, sat = de_min, True
            if da > da_max:
                da, sat = da_max, True
            elif da < da_min:
                da, sat = da_min, True
            if dr > dr_max:
                dr, sat = dr_max, True
            elif dr < dr_min:
                dr, sat = dr_min, True
        if sat:  # hold the integrators (gamma_int, psi_int, beta_int)
            x_dot = (gm1, gm2, gm3, 0.0, pm1, pm2, pm3, 0.0, 0.0, thr_dot, vt_dot, hi_dot, lo_dot, alpha_dot)
        else:
            x_dot = (gm1, gm2, gm3, gm - gamma, pm1, pm2, pm3, pm - psi, bz_dot, thr_dot, vt_dot, hi_dot, lo_dot,
                     alpha_dot)
        return (de, da, dr, thr, n_meas, sat, gm, pm, gc, limited), x_dot

    def _step_layered(self, s: Sequence[float], x: Sequence[float], gamma_cmd_rad: float,
                      psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """:meth:`step` through the layers (law objects, dataclasses): the reference form of the fused step."""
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
        q_w = q - alpha_dot
        n_meas = q_w + self.law.gV * math.cos(phi)
        n_floor = cfg.det_floor_g * self.law.gV
        if abs(n_meas) < n_floor:  # |det D| saturated from below for the inversion (sign kept)
            q_w = (n_floor if n_meas >= 0.0 else -n_floor) - self.law.gV * math.cos(phi)
        snap = Snapshot(q_w_rad_s=q_w, q_rad_s=q, p_rad_s=p, r_rad_s=r, phi_rad=phi, beta_rad=beta,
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
        outputs = (de, da, dr, thr, n_meas if n_floor > 0.0 else out.n_rad_s, sat, out.gamma_ref_rad, out.psi_ref_rad,
                   gc, limited)
        return outputs, tuple(xd) + (thr_dot,) + tuple(sp_dot) + (alpha_dot,)
