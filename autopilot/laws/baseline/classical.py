"""A classical baseline autopilot in the host's law interface: bank-to-heading, gamma PI with roll-to-pitch
compensation, yaw damper, and the same autothrottle as the decoupling law.

This is the structure of the ArduPlane and PX4 fixed-wing controllers, tuned once from the identified derivatives
(no flight-path decoupling, no inversion). Per step, all surfaces in rad of *total* deflection:

* **Heading -> bank**: ``psi_dot_c = wrap(psi_c - psi) / tau_psi + psi_c_dot`` (the command's own rate as
  feed-forward, from a first-order filter of the command), ``phi_c = atan(V psi_dot_c / g)`` limited to
  ``bank_max``.
* **Roll attitude** (PD with integral): ``da = da_trim + [w_phi^2 (phi_c - phi) + k_i int(phi_c - phi)
  - (2 zeta_phi w_phi + L_p) p] / L_da``: second-order roll at ``w_phi``, ``zeta_phi`` on the one-axis model
  ``p_dot = L_p p + L_da da``.
* **Gamma PI -> pitch rate**: ``q_c = k_gamma (gamma_c - gamma) + k_gamma_i int(gamma_c - gamma)
  + k_rp (g/V) tan(phi) sin(phi)``. The last term is the roll-to-pitch compensation of ArduPlane's pitch controller
  (``PTCH2SRV_RLL``, pitch-rate offset ``(g/V) tan(roll) sin(roll)`` times a tuning gain, 1 by default) and PX4's
  turn compensation: the pitch rate a level coordinated turn needs at bank phi.
* **Pitch rate PI -> elevator**: ``de = de_int + k_q (q_c - q) / M_de``, ``de_int_dot = k_q_i (q_c - q) / M_de``
  (the elevator trim starts in the integrator; ``M_de`` in the A1d form ``q_dot = ... + M_de de``, negative).
* **Yaw damper**: ``dr = dr_trim - k_r r_hp / N_dr`` with ``r_hp`` the yaw rate through a washout of ``tau_wo``
  (so a steady turn's yaw rate is not opposed).
* **Autothrottle**: :mod:`autopilot.laws.common.autothrottle` (PI on true airspeed), as the decoupling law.
* **Limits**: surfaces clipped to their throws; the integrators stop while a surface is saturated.

The snapshot is :data:`autopilot.laws.paper.six_dof.SNAPSHOT_NAMES`; the law is pure (state in, state rate out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.conventions import RAD_PER_DEG, wrap_pi
from autopilot.errors import UserInputError
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains
from autopilot.models.derivatives import Derivatives

STATE_NAMES: tuple[str, ...] = (
    "de_int_rad", "gamma_err_int_rad_s", "phi_err_int_rad_s", "psi_cmd_filt_rad", "r_washout_rad_s",
    "throttle_int_norm",
)
OUTPUT_NAMES: tuple[str, ...] = (
    "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm", "phi_cmd_rad", "q_cmd_rad_s",
    "roll_to_pitch_rad_s", "saturated",
)


@dataclass(frozen=True)
class ClassicalGains:
    """Tuning of :class:`ClassicalAutopilot` (units in the names).

    The defaults were set on the c172x/c172p and f16 turn90 flights (wings-level trim) and are the same for every
    aircraft: the identified ``L_p``, ``L_da``, ``M_de``, ``N_dr`` scale them. Measured on turn90 (altitude
    deviation, peak bank): k_gamma 1.5/k_gamma_i 0.5 gave 9.1 ft on c172x; 3.0/1.0 gives 4.7 ft (c172x), 6.7 ft
    (c172p), 12.2 ft (f16); 4.0/2.0 gave 10.6 ft on the f16; stiffer heading gains (tau_psi 1 s) raised the bank
    overshoot from 38.8 to 43.9 deg for no gain in altitude.
    """

    tau_psi_s: float = 2.0
    psi_cmd_filter_s: float = 0.5
    bank_max_rad: float = 45.0 * RAD_PER_DEG
    omega_phi_rad_s: float = 3.0
    zeta_phi: float = 0.8
    k_phi_i_1_s3: float = 1.0
    k_gamma_1_s: float = 3.0
    k_gamma_i_1_s2: float = 1.0
    k_roll_to_pitch: float = 1.0
    k_q_1_s: float = 6.0
    k_q_i_1_s2: float = 8.0
    k_yaw_damper_1_s: float = 2.0
    washout_s: float = 1.0

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if name == "k_roll_to_pitch":
                if not value >= 0:
                    raise UserInputError(f"classical gain {name} = {value!r}; allowed: >= 0")
            elif not value > 0:
                raise UserInputError(f"classical gain {name} = {value!r}; allowed: > 0")


@dataclass(frozen=True)
class ClassicalConfig:
    """What the host reads from a law's ``config`` (reference coefficients for the metrics) plus the gains.

    ``reference`` is ``((c, b, a) gamma, (c, b, a) psi)`` of the Eq. 31 reference the summary metrics measure
    deviations from; pass the decoupling law's so that both laws are measured against the same reference flight.
    """

    gains: ClassicalGains = field(default_factory=ClassicalGains)
    reference: tuple[tuple[float, float, float], tuple[float, float, float]] = ((6.0, 12.0, 8.0), (3.0, 3.0, 1.0))
    autothrottle: bool = True
    autothrottle_gains: AutothrottleGains = field(default_factory=AutothrottleGains)
    limits: bool = True

    def reference_coefficients(self):
        return self.reference


class ClassicalAutopilot:
    """The baseline of the module docstring.

    Parameters
    ----------
    nominal : Derivatives
        Identified derivatives at the initial condition (uses L_p, L_da, M_de, N_dr, V0).
    trim : autopilot.laws.paper.six_dof.TrimCommands
    limits : tuple of autopilot.laws.paper.six_dof.SurfaceLimits
    config : ClassicalConfig
    """

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES

    def __init__(self, nominal: Derivatives, trim, limits, config: ClassicalConfig | None = None):
        self.nominal = nominal
        self.trim = trim
        self.limits = limits
        self.config = cfg = config or ClassicalConfig()
        for name in ("L_da", "M_de", "N_dr"):
            if getattr(nominal, name) == 0.0:
                raise UserInputError(f"the classical baseline divides by {name}, which is 0 for this derivative set")
        self.autothrottle = Autothrottle(cfg.autothrottle_gains, trim.vt_fps) if cfg.autothrottle else None
        g = cfg.gains
        self._roll = (g.omega_phi_rad_s ** 2, 2.0 * g.zeta_phi * g.omega_phi_rad_s + nominal.L_p, nominal.L_da)

    def initial_state(self) -> tuple[float, ...]:
        t = self.trim
        return (t.elevator_rad, 0.0, 0.0, t.psi_rad, 0.0, t.throttle_norm)

    def step(self, s: tuple[float, ...], x: tuple[float, ...], gamma_cmd_rad: float,
             psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """Evaluate (pure). Returns ``(outputs, state_dot)`` in the orders of :data:`OUTPUT_NAMES`,
        :data:`STATE_NAMES`."""
        phi, p, q, r, _alpha, _ald, _beta, _bd, gamma, psi, vt, _h = s
        de_int, ig, iphi, zpsi, rwo, thr_int = x
        g = self.config.gains
        d = self.nominal
        t = self.trim
        grav = d.g_ftps2
        v = vt if vt > 1.0 else 1.0
        # heading -> bank (with the command's rate as feed-forward)
        psi_c_dot = (psi_cmd_rad - zpsi) / g.psi_cmd_filter_s
        e_psi = wrap_pi(psi_cmd_rad - psi)
        turn = e_psi / g.tau_psi_s + psi_c_dot
        phi_c = math.atan(v * turn / grav)
        if phi_c > g.bank_max_rad:
            phi_c = g.bank_max_rad
        elif phi_c < -g.bank_max_rad:
            phi_c = -g.bank_max_rad
        # roll attitude
        kp2, kd, lda = self._roll
        e_phi = phi_c - phi
        da = t.aileron_rad + (kp2 * e_phi + g.k_phi_i_1_s3 * iphi - kd * p) / lda
        # gamma PI with roll-to-pitch compensation -> pitch rate -> elevator
        e_g = gamma_cmd_rad - gamma
        rtp = g.k_roll_to_pitch * (grav / v) * math.tan(phi) * math.sin(phi)
        q_c = g.k_gamma_1_s * e_g + g.k_gamma_i_1_s2 * ig + rtp
        e_q = q_c - q
        de = de_int + g.k_q_1_s * e_q / d.M_de
        de_dot = g.k_q_i_1_s2 * e_q / d.M_de
        # yaw damper on washed-out yaw rate
        r_hp = r - rwo
        dr = t.rudder_rad - g.k_yaw_damper_1_s * r_hp / d.N_dr
        sat = False
        if self.config.limits:
            le, la, lr = self.limits
            if de > le.max_rad:
                de, sat = le.max_rad, True
            elif de < le.min_rad:
                de, sat = le.min_rad, True
            if da > la.max_rad:
                da, sat = la.max_rad, True
            elif da < la.min_rad:
                da, sat = la.min_rad, True
            if dr > lr.max_rad:
                dr, sat = lr.max_rad, True
            elif dr < lr.min_rad:
                dr, sat = lr.min_rad, True
        at = self.autothrottle
        if at is not None:
            thr, thr_dot = at.step(vt, thr_int)
        else:
            thr, thr_dot = thr_int, 0.0
        if sat:
            de_dot = ig_dot = iphi_dot = 0.0
        else:
            ig_dot, iphi_dot = e_g, e_phi
        out = (de, da, dr, thr, phi_c, q_c, rtp, sat)
        xd = (de_dot, ig_dot, iphi_dot, psi_c_dot, r_hp / g.washout_s, thr_dot)
        return out, xd
