"""The flight-path decoupling law for a 6-DOF host (JSBSim): the paper's two loops plus what a real model needs.

The law is a pure function (:meth:`HostAutopilot.step`): a measured snapshot (a float tuple in the order of
:data:`SNAPSHOT_NAMES`), the controller state (a float tuple in the order of :attr:`HostAutopilot.state_names`) and
the commands ``(gamma_cmd_rad, psi_cmd_rad)`` go in; the surface and throttle commands, the internal signals
(:data:`OUTPUT_NAMES`) and the controller-state derivative come out. The host integrates the state per frame.
Tuples, not dataclasses, because it runs every 1/120 s inside the host loop (a frozen dataclass costs ~1 us).

What it computes, per step (all surfaces in rad of deflection, *total* positions, trim included):

* **Rudder**: ``yaw-moment-pd`` (default): Eq. 14 on y = beta with the rudder acting through its *yawing moment*
  (relative degree 1: ``beta_ddot`` from A1a and A1e with ``p_dot = w2``), placing ``beta_ddot + k1 beta_dot +
  k0 beta = 0`` at ``omega_beta``, ``zeta_beta``; or, from :mod:`autopilot.laws.paper.rudder`, ``beta-hold`` (Eq. 14 on
  beta through the side force Y_dr, relative degree 0) and ``A4`` as printed. On the f16 Y_dr is small (0.027 1/s),
  so the side-force forms need 37 rad of rudder per rad/s of yaw rate and run into the rudder's rate limit.
* **Inner loop** Eq. 21: ``de_dot = [Z_alpha (q - q_w) + (g/V0) p sin(phi) - w1i] / Z_de`` into the elevator
  integrator, ``da = -(Lbar_p p + Lbar_phi sin(phi) - w2i) / Lbar_da``; elevator = integrator + ``k_q q`` (the
  paper's q feedback, :class:`~autopilot.laws.paper.inner_loop.QFeedback`). Model following (``inner_tracking_1_s``):
  the controller integrates the Eq. 22 targets ``q_w_ref`` (from w1) and ``p_ref`` (from w2) and feeds
  ``w1i = w1 + k (q_w_ref - q_w)``, ``w2i = w2 + k (p_ref - p)``; zero on the ideal model.
* **alpha_dot** (hence ``q_w = q - alpha_dot``): from A1b (``q - Z_alpha (alpha - alpha_trim) + Z_de (de - de_trim)
  - (g/V0)(1 - cos(phi))``) corrected by the measured alpha through a complementary filter (``alpha_dot = "blend"``),
  not JSBSim's accelerometer-based ``aero/alphadot``, which feels every surface at once.
* **Outer loop** Eq. 29 with the w1 integrator (Eq. 24), written as model following: the Eq. 31 reference
  (``y_ref''' + c y_ref'' + b y_ref' + a (y_ref - y_c) = 0``) is integrated inside the controller and the error
  terms act on ``y - y_ref``. With ``integral = False`` and error gains equal to (a, b, c) this is Eq. 29
  *algebraically* (``c y'' + b y' + a (y - y_c) = c e'' + b e' + a e - y_ref'''``); the extension adds
  ``k_i * integral(e)`` (error polynomial with one more pole), which removes the steady deviation that the 6-DOF
  model's mismatch (thrust, alpha-row q coefficient 0.93, V changes) leaves, without changing the reference.
* **Flight-path rates** (``rates``): ``kinematic`` (default) is Eq. A2 with the measured wind-axis yaw rate
  ``r_w = r cos(alpha) - p sin(alpha) + beta_dot`` instead of the ideal manifold's ``(g/V0) sin(phi)``; ``model``
  is Eq. 17; the ``blend`` variants add a first-order complementary filter against the measured angles
  (``rate = model + (y - z)/tau``, ``z_dot = rate``; no differencing of sampled angles). ``gamma_ddot``,
  ``psi_ddot`` from Eq. 30.
* **Zero-g guard** (:class:`~autopilot.laws.paper.outer_loop.ZeroGGuard`) on (w2, w3); ``n = q_w + (g/V0) cos(phi)``.
  Before it, the **track fade and bank protection** (:class:`~autopilot.laws.common.track_fade.TrackFade`,
  ``track_fade``): below 0.6 g w2 blends into a roll hold about the reference bank (all of it below 0.3 g), the
  bank is kept within 10 deg of the reference's, w3 takes the change out of gamma through Eq. 24's gamma row of D,
  and the psi integrator slows with the authority (a gust through zero g).
* **Limits and anti-windup**: surfaces clipped to their throws; the elevator integrator stops when the elevator is
  at a throw (in that direction) and its rate is clipped to the actuator rate; the w1 integrator stops and the
  q_w target is pulled back to the measured q_w while the elevator is at a throw, the p target to the measured p
  while the aileron is; the deviation integrators stop while any surface is saturated; the autothrottle integrator
  stops at 0 and 1.
* **Autothrottle** (:mod:`autopilot.laws.common.autothrottle`): PI holding the trim true airspeed (the paper's constant V).
* **Trim folding**: :meth:`initial_state` puts the trim elevator into the elevator integrator and the trim
  throttle into the autothrottle integrator; aileron and rudder trim are constant offsets. At trim the law
  returns the trim commands exactly, so the host starts with no transient.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from collections.abc import Sequence


from autopilot.errors import UserInputError
from autopilot.laws.interface import SNAPSHOT_NAMES, SurfaceLimits, TrimCommands
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains
from autopilot.laws.paper.inner_loop import QFeedback
from autopilot.laws.common.reference import reference_jerk
from autopilot.laws.common.track_fade import TURBULENCE_BANK_MARGIN_DEG, TrackFade, gamma_row
from autopilot.theory.fuse import fused_method
from autopilot.laws.interface import clip, polynomial_from_poles
from autopilot.laws.paper.inner_loop import inner_law
from autopilot.laws.paper.outer_loop import DEFAULT_POLES, OuterGains, ZeroGGuard, error_form_law, flight_path_rates
from autopilot.laws.paper.rudder import rudder_a4, rudder_beta_hold
from autopilot.laws.paper.rudder import RudderCoefficients
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import alpha_dot_a1b

_sin, _cos, _PI, _TWO_PI = math.sin, math.cos, math.pi, 2.0 * math.pi

STATE_NAMES: tuple[str, ...] = (
    "elevator_int_rad", "w1_rad_s2", "gamma_filt_rad", "psi_filt_rad",
    "gamma_ref_rad", "gamma_ref_rate_rad_s", "gamma_ref_acc_rad_s2",
    "psi_ref_rad", "psi_ref_rate_rad_s", "psi_ref_acc_rad_s2",
    "gamma_dev_int_rad_s", "psi_dev_int_rad_s", "throttle_int_norm", "alpha_filt_rad",
    "q_w_ref_rad_s", "p_ref_rad_s", "alpha_outer_filt_rad",
)
"""Controller state of :class:`HostAutopilot`."""

OUTPUT_NAMES: tuple[str, ...] = (
    "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm",
    "w1_rad_s2", "w2_rad_s2", "w3_rad_s3", "n_rad_s", "gamma_rate_est_rad_s", "psi_rate_est_rad_s",
    "guard_active", "saturated",
)
"""Order of the output tuple of :meth:`HostAutopilot.step`."""

HOST_PSI_POLES: tuple[complex, ...] = (-0.5, complex(-0.5, 0.5), complex(-0.5, -0.5))
"""Default psi-channel poles on the 6-DOF host (rad/s): half the paper study's, for a gentler roll (smaller p,
smaller aileron, less roll-induced coupling into gamma)."""

RUDDER_FORMS: tuple[str, ...] = ("yaw-moment-pd", "beta-hold", "A4")
RATE_SOURCES: tuple[str, ...] = ("blend", "model", "kinematic", "kinematic-blend")
ALPHA_DOT_SOURCES: tuple[str, ...] = ("blend", "measured")


def _poly_gains(poles: Sequence[complex]) -> tuple[float, ...]:
    """Coefficients ``(k_{n-1}, ..., k_0)`` of the monic polynomial with the given (stable, conjugate) roots."""
    return tuple(reversed(polynomial_from_poles(poles)))


@dataclass(frozen=True)
class HostConfig:
    """Design choices of :class:`HostAutopilot` (each one can be switched off for the ablation).

    Parameters
    ----------
    gamma_poles, psi_poles : tuple of complex
        Eq. 31 reference poles, rad/s (default :data:`~autopilot.laws.paper.outer_loop.DEFAULT_POLES`).
    integral : bool
        Integral action on the deviation from the Eq. 31 reference (outer loop).
    gamma_integral_pole_rad_s, psi_integral_pole_rad_s : float
        The extra (real, negative) pole of the error dynamics with integral action, rad/s.
    rates : {"kinematic", "model", "blend", "kinematic-blend"}
        Flight-path rates: ``kinematic`` (default) Eq. A2 with the measured wind-axis yaw rate, ``model`` Eq. 17,
        and each corrected by the measured angles through a complementary filter (``blend`` = Eq. 17 + filter).
    rate_blend_tau_s : float
        Time constant of the complementary filter, s.
    inner_tracking_1_s : float
        Model following of the inner loop (0: off): the controller integrates the Eq. 22 targets
        ``q_w_ref_dot = w1``, ``p_ref_dot = w2`` and feeds ``w1 + k (q_w_ref - q_w)``, ``w2 + k (p_ref - p)`` to
        Eq. 21, so that an inner-loop mismatch (on the f16, ``q_w_dot`` is only about 0.8 of w1 and lags it in a
        roll-in) decays at ``k`` instead of disturbing the outer loop. On the ideal model the correction is zero.
        Default 5 1/s: at 20 1/s (the earlier default) Eq. 21's 1/Z_de turns it into ~355 rad/s of elevator rate
        per rad/s of q_w error and the elevator loop crosses over at 16 rad/s with 17.6 deg of phase margin and
        -4.1 dB of gain-reduction margin, next to the q/delta_e mode (``autopilot margins``); at 5 1/s every loop
        has >= 6 dB and >= 45 deg, with the calm-air flight figures unchanged at their printed precision.
    alpha_q_correction : bool
        Use the identified q coefficient ``k_aq`` of the alpha row (``alpha_dot = k_aq q - Z_alpha alpha + ...``,
        0.93 on the f16, the paper assumes 1: lift due to pitch rate) in the inner loop: then
        ``q_w_dot = (1 - k_aq) q_dot + Z_alpha alpha_dot - Z_de de_dot + (g/V0) p sin(phi)`` and Eq. 21 gains the
        term ``(1 - k_aq) q_dot / Z_de`` with ``q_dot`` from A1d (``-M_q q - M_alpha (alpha - alpha_trim) +
        M_de (de - de_trim)``). Without it the f16's q_w lags w1 (q_w_dot / w1 about 0.83 in a roll-in).
    alpha_dot : {"blend", "measured"}
        ``alpha_dot`` (hence ``q_w = q - alpha_dot``) from JSBSim's ``aero/alphadot-rad_sec`` (``measured``), or
        from A1b (``q - Z_alpha (alpha - alpha_trim) + Z_de (de - de_trim) - (g/V0)(1 - cos(phi))``) corrected by
        the measured alpha through a complementary filter of ``alpha_blend_tau_s`` (``blend``, default). JSBSim's
        alphadot comes from the accelerations, so it feels the f16 flaperons' lift at once: fed back, that
        closes a 20 Hz loop aileron -> alpha_dot -> q_w -> det D -> w2 -> aileron against the aileron rate limit.
    q_feedback : bool
        The paper's ``k_q q`` to the elevator (damping ratio ``q_feedback_zeta`` of the internal q/delta_e mode).
    rudder : {"yaw-moment-pd", "beta-hold", "A4"}
    k_beta_1_s : float
        Sideslip decay rate of the beta-hold rudder, 1/s.
    beta_omega_rad_s, beta_zeta : float
        Sideslip dynamics of the yaw-moment-pd rudder.
    limits : bool
        Surface throws/rates with anti-windup (off: the law's commands go out unclipped; JSBSim clips anyway).
    autothrottle : bool
        PI on true airspeed (off: throttle held at trim).
    guard : ZeroGGuard or None
    track_fade : TrackFade or None
        The track channel's authority faded with the load factor near zero g (:mod:`autopilot.laws.common.track_fade`;
        None: off). Inactive above 0.6 g, so calm-air flights are unchanged.
    singular_tol_g : float
        ``|n| < singular_tol_g * g/V0`` is reported by the host as the zero-g stop.
    """

    gamma_poles: tuple[complex, ...] = DEFAULT_POLES[0]
    psi_poles: tuple[complex, ...] = HOST_PSI_POLES
    integral: bool = True
    gamma_integral_pole_rad_s: float = -1.5
    psi_integral_pole_rad_s: float = -0.25
    rates: str = "kinematic"
    rate_blend_tau_s: float = 0.5
    alpha_q_correction: bool = False
    inner_tracking_1_s: float = 5.0
    alpha_dot: str = "blend"
    alpha_blend_tau_s: float = 0.1
    outer_alpha_blend_tau_s: float | None = None
    det_floor_g: float = 0.0
    q_feedback: bool = True
    q_feedback_zeta: float = 0.7
    rudder: str = "yaw-moment-pd"
    k_beta_1_s: float = 5.0
    beta_omega_rad_s: float = 5.0
    beta_zeta: float = 0.8
    limits: bool = True
    autothrottle: bool = True
    autothrottle_gains: AutothrottleGains = field(default_factory=AutothrottleGains)
    guard: ZeroGGuard | None = field(default_factory=ZeroGGuard)
    track_fade: TrackFade | None = field(default_factory=TrackFade)
    singular_tol_g: float = 0.02
    zero_g_persist_s: float = 0.0

    @classmethod
    def robust(cls, **changes) -> HostConfig:
        """The configuration for turbulence, wind and sensor noise (the campaigns fly it; the README's calm figures
        are for the default, tuned for perfect sensors in calm air).

        * q_w, hence det D = -(q_w + (g/V0) cos(phi)), is the inertial rotation of the flight path, which the lift
          drives: A1b's alpha_dot on the measured (air-mass) alpha, corrected over 2 s in both loops. With the
          default 0.1 s the filter passes the measured alpha's rate below 10 rad/s: in turbulence that is the
          gust's derivative, and with 0.05 deg of alpha-vane noise it puts 0.009 rad/s of noise on n (g/V0 = 0.047).
        * inner model following at 5 1/s (the default since the margins study; was 20): it multiplies the q_w error by (Z_alpha + k) / Z_de in the
          elevator rate (Z_de = 0.06 on the f16), and in turbulence it ran the elevator into its rate limit (1.45
          rad/s) within a second (measured: with 20, 40 of 40 flights in moderate turbulence stalled).
        * flight-path rates from Eq. 17 (``rates = "model"``): the kinematic form's wind-axis yaw rate takes JSBSim's
          ``aero/betadot``, the lateral gust's derivative in turbulence (with it, 6 of 40 f16 flights in moderate
          turbulence had roll upsets of 85 deg of bank or more and 2 stalled; with Eq. 17, none).
        * |det D| saturated from below at 0.2 g/V0 for the inversion; the zero-g stop only after 0.5 s below tol.
        * the track fade with the bank protection on (bank within 10 deg of the reference's,
          :mod:`autopilot.laws.common.track_fade`; measured in the severe campaign, f16: before, 0 of 10 draws
          completed, the straight twins rolling off in the gusts).
        """
        kw = dict(alpha_blend_tau_s=2.0, outer_alpha_blend_tau_s=2.0, rates="model", inner_tracking_1_s=5.0,
                  det_floor_g=0.2, zero_g_persist_s=0.5,
                  track_fade=TrackFade(bank_margin_deg=TURBULENCE_BANK_MARGIN_DEG))
        kw.update(changes)
        return cls(**kw)

    def __post_init__(self):
        if self.rudder not in RUDDER_FORMS:
            raise UserInputError(f"rudder = {self.rudder!r} unknown; allowed: {', '.join(RUDDER_FORMS)}")
        if self.alpha_dot not in ALPHA_DOT_SOURCES:
            raise UserInputError(f"alpha_dot = {self.alpha_dot!r} unknown; allowed: {', '.join(ALPHA_DOT_SOURCES)}")
        if self.rates not in RATE_SOURCES:
            raise UserInputError(f"rates = {self.rates!r} unknown; allowed: {', '.join(RATE_SOURCES)}")
        if self.outer_alpha_blend_tau_s is not None and not self.outer_alpha_blend_tau_s > 0:
            raise UserInputError(f"outer_alpha_blend_tau_s = {self.outer_alpha_blend_tau_s!r} must be > 0 (or None)")
        if not 0.0 <= self.det_floor_g < 1.0:
            raise UserInputError(f"det_floor_g = {self.det_floor_g!r} must be in [0, 1)")
        if not 0.0 <= self.zero_g_persist_s <= 10.0:
            raise UserInputError(f"zero_g_persist_s = {self.zero_g_persist_s!r} must be in [0, 10]")
        for name in ("rate_blend_tau_s", "alpha_blend_tau_s", "k_beta_1_s", "q_feedback_zeta"):
            if not getattr(self, name) > 0:
                raise UserInputError(f"{name} = {getattr(self, name)!r} must be > 0")
        for name in ("gamma_integral_pole_rad_s", "psi_integral_pole_rad_s"):
            if not getattr(self, name) < 0:
                raise UserInputError(f"{name} = {getattr(self, name)!r} must be < 0")
        OuterGains.from_poles(self.gamma_poles, self.psi_poles)  # validates

    def outer_gains(self) -> OuterGains:
        return OuterGains.from_poles(self.gamma_poles, self.psi_poles)

    def reference_coefficients(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``(c, b, a)`` of Eq. 31 per channel (for :func:`autopilot.metrics.reference_response`)."""
        g = self.outer_gains()
        return (g.gamma.c, g.gamma.b, g.gamma.a), (g.psi.c, g.psi.b, g.psi.a)

    def error_gains(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(k3, k2, k1, k0)`` of the error dynamics per channel: ``e''' + k3 e'' + k2 e' + k1 e + k0 int(e)``."""
        out = []
        for poles, extra in ((self.gamma_poles, self.gamma_integral_pole_rad_s),
                             (self.psi_poles, self.psi_integral_pole_rad_s)):
            if self.integral:
                out.append(_poly_gains(tuple(poles) + (extra,)))
            else:
                out.append(_poly_gains(poles) + (0.0,))
        return out[0], out[1]


class HostAutopilot:
    """The two-loop law of the paper with the 6-DOF extensions of the module docstring.

    Parameters
    ----------
    nominal : Derivatives
        Bare-airframe derivatives at the initial condition (identified, or ``jsbsim_models/<aircraft>/``).
    trim : TrimCommands
        Surface positions (rad), throttle, airspeed and flight-path angles at trim.
    limits : tuple of SurfaceLimits
        Elevator, aileron, rudder.
    config : HostConfig
    """

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES
    snapshot_names = SNAPSHOT_NAMES

    def __init__(self, nominal: Derivatives, trim: TrimCommands,
                 limits: tuple[SurfaceLimits, SurfaceLimits, SurfaceLimits], config: HostConfig | None = None,
                 *_host_args):
        self.config = cfg = config or HostConfig()
        self.nominal = nominal
        self.trim = trim
        self.limits = limits
        self.constants = c = nominal.ideal(rudder="yaw-moment" if cfg.rudder == "yaw-moment-pd" else "A4")
        if c.Z_de == 0.0 or c.Lbar_da == 0.0:
            raise UserInputError("Eq. 21 divides by Z_de and Lbar_da; this derivative set has one of them = 0")
        self.k_q_s = QFeedback.for_damping(c, cfg.q_feedback_zeta).k_q_s if cfg.q_feedback else 0.0
        if cfg.rudder != "yaw-moment-pd":
            self.rudder_coefficients = RudderCoefficients.from_derivatives(nominal)
        elif nominal.N_dr == 0.0:
            raise UserInputError("the yaw-moment-pd rudder divides by N_dr, which is 0 for this derivative set")
        d = nominal
        wb, zb = cfg.beta_omega_rad_s, cfg.beta_zeta
        self._yaw = (d.alpha0_rad - d.Y_p, d.Y_beta, 2.0 * zb * wb, wb * wb, (1.0 + d.Y_r) * d.N_dr,
                     d.N_r, d.N_p, d.N_beta, d.N_da, d.N_dr)
        self.autothrottle = Autothrottle(cfg.autothrottle_gains, trim.vt_fps) if cfg.autothrottle else None
        self.outer_gains = cfg.outer_gains()
        kaq = float(nominal.meta.get("alpha_q_coefficient", 1.0)) if cfg.alpha_q_correction else 1.0
        self._kaq = kaq
        self._qdot = (1.0 - kaq, nominal.M_q, nominal.M_alpha, nominal.M_de)
        self._eg, self._ep = cfg.error_gains()
        self._pack()
        self.step = _fused_step(self)  # the fused form of HostAutopilot.step (same floats)

    def initial_state(self) -> tuple[float, ...]:
        """Controller state at trim: the trim elevator in its integrator, the trim throttle in the autothrottle's,
        the filters and references at the trim gamma/psi, everything else 0."""
        t = self.trim
        return (t.elevator_rad, 0.0, t.gamma_rad, t.psi_rad, t.gamma_rad, 0.0, 0.0, t.psi_rad, 0.0, 0.0, 0.0, 0.0,
                t.throttle_norm, t.alpha_rad, 0.0, 0.0, t.alpha_rad)

    def with_config(self, **changes) -> HostAutopilot:
        """A copy with some :class:`HostConfig` fields changed (the ablation)."""
        return HostAutopilot(self.nominal, self.trim, self.limits, replace(self.config, **changes))

    # ------------------------------------------------------------------ the law
    def _pack(self) -> None:
        """Constants, switches and compiled pieces of :meth:`step` in one tuple (one unpack per step)."""
        c, cfg, t = self.constants, self.config, self.trim
        le, la, lr = self.limits
        rud = {"yaw-moment-pd": 0, "A4": 1, "beta-hold": 2}[cfg.rudder]
        G, P = self.outer_gains.gamma, self.outer_gains.psi
        rc = getattr(self, "rudder_coefficients", None)
        self._packed = (
            c.Z_alpha, c.Z_de, c.g_over_V, self.k_q_s, self._kaq,
            cfg.alpha_dot == "blend", 1.0 / cfg.alpha_blend_tau_s, cfg.rates.startswith("k"),
            cfg.rates.endswith("d"), 1.0 / cfg.rate_blend_tau_s, flight_path_rates(),
            error_form_law(self._eg, self._ep), (G.a, G.b, G.c, P.a, P.b, P.c),
            cfg.guard, cfg.inner_tracking_1_s, inner_law(c).raw,
            self._qdot, t.alpha_rad, t.elevator_rad, t.aileron_rad, t.rudder_rad, rud, self._yaw, rc,
            cfg.k_beta_1_s, cfg.limits, (le.min_rad, le.max_rad, le.rate_rad_s, la.min_rad, la.max_rad, lr.min_rad,
                                         lr.max_rad),
            self.autothrottle,
            0.0 if cfg.outer_alpha_blend_tau_s is None else 1.0 / cfg.outer_alpha_blend_tau_s,
            cfg.det_floor_g * c.g_over_V, cfg.track_fade, gamma_row("eq24"))

    def step(self, s: tuple[float, ...], x: tuple[float, ...], gamma_cmd_rad: float,
             psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """Evaluate the law (pure). Returns ``(outputs, state_dot)`` in the orders of :data:`OUTPUT_NAMES` and
        :data:`STATE_NAMES`.

        The equations are not typed here: Eq. 29 in error form is generated by the theory engine
        (:func:`~autopilot.laws.paper.outer_loop.error_form_law`), Eq. 21 is the engine's
        (:func:`~autopilot.laws.paper.inner_loop.inner_law`), Eq. 17 the ideal model's, Eq. 31 the reference
        model's (:func:`~autopilot.laws.paper.outer_loop.reference_jerk`), the guard, the rudder laws A4 / beta
        hold and the autothrottle are called; this method composes them with the 6-DOF extensions."""
        phi, p, q, r, alpha, alpha_dot, beta, beta_dot, gamma, psi, vt, _h = s
        (de_int, w1, zg, zp, gr, grd, grdd, pr, prd, prdd, ig, ip, thr_int, za, qwr, pref, za_o) = x
        (Za, Zde, gV, kq, kaq, blend_a, itau_a, kin, blend_r, itau_r, eq17, outer, ref, guard, kt, inner, qdot_k,
         alpha_t, de_t, da_t, dr_t, rud, yaw, rc, k_beta, lim, lims, at, itau_o, n_floor, fade, grow) = self._packed
        sp, cp = _sin(phi), _cos(phi)
        de = de_int + kq * q
        alpha_dot_o = 0.0
        if blend_a:
            # A1b's alpha_dot: the lift the model knows (q_w = Z_alpha (alpha - alpha_t) - Z_de (de - de_t) + ...,
            # the rotation of the velocity that the lift drives), corrected by the measured alpha over tau
            ad_model = alpha_dot_a1b(q, alpha - alpha_t, phi, de - de_t, Za, Zde, gV, kaq)
            alpha_dot = ad_model + (alpha - za) * itau_a
            alpha_dot_o = ad_model + (alpha - za_o) * itau_o
        q_w_inner = q - alpha_dot
        # the outer loop (flight-path rates, D, f*, n) takes q_w from its own, slower, filter when asked for
        q_w = q - alpha_dot_o if (itau_o != 0.0 and blend_a) else q_w_inner
        # flight-path rates: Eq. A2 with the measured wind-axis yaw rate (kinematic) or Eq. 17 (model), optionally
        # corrected by the measured angles through the complementary filter
        if kin:
            r_w = r * _cos(alpha) - p * _sin(alpha) + beta_dot
            gd = q_w * cp - r_w * sp
            pd = (q_w * sp + r_w * cp) / _cos(gamma)
        else:
            gd, pd = eq17(phi, q_w, gV)
        if blend_r:
            gd += (gamma - zg) * itau_r
            pd += (psi - zp) * itau_r
        # Eq. 31 references inside the controller (psi errors wrapped to +-pi)
        Ga, Gb, Gc, Pa, Pb, Pc = ref
        grddd = reference_jerk(Ga, Gb, Gc, grd, grdd, gr - gamma_cmd_rad)
        prddd = reference_jerk(Pa, Pb, Pc, prd, prdd, (pr - psi_cmd_rad + _PI) % _TWO_PI - _PI)
        eg = gamma - gr
        ep = (psi - pr + _PI) % _TWO_PI - _PI
        n = q_w + gV * cp
        # det D = -n, saturated from below at n_floor (sign kept): a transient near zero g stays survivable
        n_inv = n if abs(n) >= n_floor else (n_floor if n >= 0.0 else -n_floor)
        det = -n_inv if abs(n_inv) >= 1e-9 else (-1e-9 if n_inv >= 0.0 else 1e-9)
        w2, w3 = outer(phi, p, q_w, w1, gd, pd, eg, ep, ig, ip, grd, grdd, grddd, prd, prdd, prddd, det, gV)
        s_auth = 1.0
        if fade is not None:
            # near zero g the track has no lift to tilt: w2 (= p_dot) blends into the roll hold, and the bank stays
            # within its margin of the reference's; w3 keeps gamma''' through the gamma row of Eq. 24's D
            # (gamma''' = ... + D00 w2 + D01 w3)
            w2_p, s_auth = fade.roll_command(w2, n, gV, p, phi, prd, prdd)
            if w2_p != w2:
                dw2 = w2_p - w2
                d00, d01 = grow(phi, p, q_w, w1, gamma, psi, gV)
                w2 = w2_p
                if abs(d01) > 0.1:
                    w3 -= d00 * dw2 / d01
        active = False
        if guard is not None:
            w2, w3, active = guard.limit(gV, phi, p, q_w, w1, w2, w3)
        # Eq. 21 inner loop, with model following of q_w and p; the alpha-row q coefficient adds
        # (1 - k_aq) q_dot (A1d) to f*_1
        w1i = w1 + kt * (qwr - q_w_inner)
        w2i = w2 + kt * (pref - p)
        one_kaq, Mq, Ma, Mde = qdot_k
        qdot_term = one_kaq * (-Mq * q - Ma * (alpha - alpha_t) + Mde * (de - de_t)) if one_kaq != 0.0 else 0.0
        de_dot, dda = inner(q_w_inner, q, p, phi, de, w1i - qdot_term, w2i)
        da = da_t + dda
        # rudder
        if rud == 0:
            # yaw-moment-pd sideslip hold: beta_ddot = (a0 - Y_p) p_dot + (g/V) cos(phi) p - Y_beta beta_dot
            # - (1 + Y_r) r_dot with r_dot from A1e, set to -k1 beta_dot - k0 beta
            a0y, yb, k1b, k0b, den, Nr, Np, Nb, Nda, Ndr = yaw
            dr = (dr_t + (a0y * w2i + gV * cp * p + (k1b - yb) * beta_dot + k0b * beta) / den
                  - (Nr * r + Np * p + Nb * beta + Nda * dda) / Ndr)
        elif rud == 1:
            dr = dr_t + rudder_a4(rc, beta, p, r)
        else:
            dr = dr_t + rudder_beta_hold(rc, k_beta, beta, p, r, phi)
        # limits and anti-windup
        sat = sat_e = sat_a = False
        if lim:
            de_min, de_max, de_rate, da_min, da_max, dr_min, dr_max = lims
            if de_dot > de_rate:
                de_dot = de_rate
            elif de_dot < -de_rate:
                de_dot = -de_rate
            if de >= de_max:
                de = de_max
                sat = sat_e = True
                if de_dot > 0.0:
                    de_dot = 0.0
            elif de <= de_min:
                de = de_min
                sat = sat_e = True
                if de_dot < 0.0:
                    de_dot = 0.0
            da, sat_a = clip(da, da_min, da_max)
            dr, sat_r = clip(dr, dr_min, dr_max)
            sat = sat or sat_a or sat_r
        if at is not None:
            thr, thr_dot = at.step(vt, thr_int)
        else:
            thr, thr_dot = thr_int, 0.0
        out = (de, da, dr, thr, w1, w2, w3, n, gd, pd, active, sat)
        x_dot = (de_dot, 0.0 if sat_e else w3, gd, pd, grd, grdd, grddd, prd, prdd, prddd, 0.0 if sat else eg,
                 0.0 if sat else s_auth * ep, thr_dot, alpha_dot, w1 + 10.0 * (q_w_inner - qwr) if sat_e else w1,
                 w2 + 10.0 * (p - pref) if sat_a else w2, alpha_dot_o if itau_o != 0.0 else alpha_dot)
        return out, x_dot


def _fused_step(law: HostAutopilot):
    """:meth:`HostAutopilot.step` with its pieces inlined and specialized for ``law``
    (:func:`autopilot.theory.fuse.fuse`)."""
    return fused_method(law, HostAutopilot.step, {
        "alpha_dot_a1b": alpha_dot_a1b, "reference_jerk": reference_jerk, "guard.limit": ZeroGGuard.limit, "fade.roll_command": TrackFade.roll_command,
        "self.authority": TrackFade.authority,
        "rudder_a4": rudder_a4, "rudder_beta_hold": rudder_beta_hold, "clip": clip, "at.step": Autothrottle.step})
