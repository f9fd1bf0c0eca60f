"""Track authority faded with the load factor near zero g (issue 12): both decoupling laws, one source.

Why. det D is proportional to the normal load on both inner-loop forms (Eq. 27: ``|D| = -(q_w + (g/V0)
cos(phi))`` of the two-loop law; ``Lbar_da Mbar_de Z_alpha n`` of the direct law): the ground track turns only by
tilting the lift, so near zero g the psi channel has nothing to act through and its inversion asks for unbounded
roll (Eq. 29's w2, the direct law's aileron, both ``~ 1/n``). With ``|det D|`` floored (``det_floor_g``) the
inversion stays finite but, in severe gusts that swing the load through zero, it drives the ailerons bang-bang and
the bank swings to 90 deg (measured: f16 severe campaign, 0 of 10 draws completed). The paper keeps the aircraft
away from the singularity (the zero-g guard on (w2, w3)); a gust cannot be kept away, so here the track channel
hands its authority over to a wings-level roll hold while the load is low:

* authority ``s = smoothstep((|n| / (g/V0) - lo_g) / (hi_g - lo_g))`` (C1, 0 below ``lo_g``, 1 above ``hi_g``),
  on the load factor ``|n| / (g/V0)`` the law measures (before any floor);
* roll command ``p_dot = s p_dot_track + (1 - s) p_dot_hold`` with the hold
  ``p_dot_hold = -2 zeta omega p - omega^2 phi`` (roll damping and a gentle return to wings level);
* the change of the roll input is taken out of the gamma channel through the gamma row of D (derived by the
  engine: ``gamma''' = f*_gamma + D_g,roll u_roll + D_g,gamma u_gamma``): ``du_gamma = -D_g,roll / D_g,gamma
  du_roll``, so gamma keeps the third derivative Eq. 14 asked for (two-loop law: u = (w2, w3), the roll input is
  w2 = p_dot; direct law: u = (delta_e, delta_a), the roll input delta_a through the roll row of the model);
* the track integrator runs at ``s`` times its rate (it cannot act while the track has no authority); the direct
  law holds it wherever the roll command that flies is not the track channel's (roll hold or barrier: no wind-up);
* the bank protection's barrier (``bank_margin_deg``) is a roll-acceleration command on the model's roll row
  (``p_dot = Lbar_p p + Lbar_phi sin(phi) + Lbar_da da``), which has no dihedral (``L_beta beta``), no ``L_r r``
  and no gust rolling moment. With ``roll_observer_rad_s`` > 0 a first-order disturbance observer estimates what
  the model misses, ``d = p_dot - p_dot_model`` (state ``w``, ``d_hat = L p - w``, ``w_dot = L (p_dot_model +
  d_hat)``, so ``d_hat_dot = L (d - d_hat)`` without differentiating p), and the barrier asks the model for
  ``barrier - d_hat``: the bank is then held at the margin, not where the unmodelled moment leaves it. The
  observer acts only through the barrier, which is inactive at a wings-level trim: ``autopilot margins`` linearizes
  there and so does not see the barrier-plus-observer loop (its state moves no surface at trim; a review check).
  Measured
  (c172p severe draw 4 on the code before the observer, ``benchmarks/study_psi_channel.py --t0 25.6 --t1 30.6``):
  over the 5 s before its lost-track stop (12.8 deg) the barrier set the roll command in 82 % of the frames (the
  fade's roll hold in 18 %), the track channel asking for 100-6000 rad/s^2 against the barrier's 0.1-2.5; the
  unmodelled roll acceleration averaged -0.60 rad/s^2 (a fit over the flight: -19.9 beta + 2.3 r - 0.28, against
  the identified L_beta -15.7, L_r 1.35 1/s), which holds a PD barrier of 3 rad/s |d| / om^2 = 3.8 deg short of its
  margin: the bank averaged 2.0 deg (at most 6.5) with 10 available, and the error did not close.

At ``|n| >= hi_g`` (every calm-air flight: a level turn has n = 1/cos(bank) >= 1) ``s = 1`` and nothing changes
(the laws branch on ``s < 1``, so the calm-air floats are bit-identical).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from autopilot.errors import UserInputError


@dataclass(frozen=True)
class TrackFade:
    """Load-factor fade of the track channel and the bank protection (module docstring).

    Parameters
    ----------
    lo_g, hi_g : float
        Load factor (g) below which the track has no authority, above which it has all of it.
    roll_omega_rad_s, roll_zeta : float
        The roll hold's natural frequency and damping (``p_dot = -2 zeta omega p_rel - omega^2 phi_rel``, about
        the reference bank).
    bank_margin_deg : float
        Bank protection: ``|phi - phi_ref|`` kept within this (0: off, the default; the laws' robust configurations,
        flown in turbulence, set :data:`TURBULENCE_BANK_MARGIN_DEG`). Off in calm air because a hard manoeuvre
        (Fig. 3c's turn reversal) leads the level-turn bank of the reference by more than 10 deg.
    bank_omega_rad_s : float
        Bandwidth of the bank protection's barrier (critically damped approach to the margin).
    roll_observer_rad_s : float
        Bandwidth ``L`` of the roll-disturbance observer whose estimate the barrier compensates (module docstring;
        0: off, the default; the direct law's robust configuration sets :data:`TURBULENCE_ROLL_OBSERVER_RAD_S`).
    """

    lo_g: float = 0.3
    hi_g: float = 0.6
    roll_omega_rad_s: float = 2.0
    roll_zeta: float = 1.0
    bank_margin_deg: float = 0.0
    bank_omega_rad_s: float = 3.0
    roll_observer_rad_s: float = 0.0

    def __post_init__(self):
        if not 0.0 < self.lo_g < self.hi_g < 1.0:
            raise UserInputError(f"track fade lo_g = {self.lo_g!r}, hi_g = {self.hi_g!r}; allowed: 0 < lo_g < hi_g "
                                 "< 1")
        if not (self.roll_omega_rad_s > 0.0 and self.roll_zeta > 0.0 and self.bank_omega_rad_s > 0.0):
            raise UserInputError(f"track fade roll_omega_rad_s = {self.roll_omega_rad_s!r}, roll_zeta = "
                                 f"{self.roll_zeta!r}, bank_omega_rad_s = {self.bank_omega_rad_s!r}; all must be > 0")
        if not 0.0 <= self.roll_observer_rad_s <= 100.0:
            raise UserInputError(f"roll_observer_rad_s = {self.roll_observer_rad_s!r}; allowed: 0 (off) to 100 rad/s")
        if not 0.0 <= self.bank_margin_deg <= 45.0:
            raise UserInputError(f"bank_margin_deg = {self.bank_margin_deg!r}; allowed: 0 (off) to 45")

    def authority(self, n_rad_s: float, g_over_V: float) -> float:
        """The track channel's authority ``s`` in [0, 1] from ``n = q_w + (g/V0) cos(phi)`` (rad/s): 0 below
        ``lo_g``, 1 above ``hi_g``, a smoothstep between (a host checks it first: at ``s = 1`` without the bank
        protection :meth:`roll_command` returns the track channel's command unchanged)."""
        x = (abs(n_rad_s) / g_over_V - self.lo_g) / (self.hi_g - self.lo_g)
        x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
        return x * x * (3.0 - 2.0 * x)

    def roll_command(self, p_dot_track: float, n_rad_s: float, g_over_V: float, p_rad_s: float, phi_rad: float,
                     psi_ref_rate_rad_s: float, psi_ref_acc_rad_s2: float,
                     g_over_vt_rad_s: float = 0.0, roll_dist_rad_s2: float = 0.0) -> tuple[float, float]:
        """``(p_dot, s)``: the roll acceleration command from the track channel's ``p_dot_track`` (rad/s^2) and the
        authority ``s`` in [0, 1] (from ``n = q_w + (g/V0) cos(phi)``, rad/s; ``n / (g/V0)`` is the load factor).

        The reference bank is the level turn's at the Eq. 31 reference's psi rate (Eq. 17 with ``n = (g/V0) /
        cos(phi)``: ``psi_dot = (g/V0) tan(phi)``), and its rate from the reference's psi acceleration; with
        ``g_over_vt_rad_s`` > 0 (g over the current true airspeed) the level turn's at that airspeed,
        ``psi_dot = (g/V) tan(phi)``: a c172x slowed to half its trim speed by a severe downdraft turns at the
        reference's rate with half the trim's tan(phi), where the trim's bank (kept within the margin) turned it
        at twice the rate (measured, severe draw 45: the track 12 deg past its reference, stopped as lost).

        ``roll_dist_rad_s2``: the roll acceleration the model misses (:meth:`roll_disturbance`), taken out of the
        barrier's bounds (the bounds are what the bank should do; the model is asked for that less what it misses)."""
        s = self.authority(n_rad_s, g_over_V)
        p_dot = p_dot_track
        protect = self.bank_margin_deg > 0.0
        if s < 1.0 or protect:  # (else: full authority and no bank protection, the track channel's command as is)
            g_v = g_over_vt_rad_s if g_over_vt_rad_s > 0.0 else g_over_V
            u = psi_ref_rate_rad_s / g_v
            phi_ref = math.atan(u)
            phi_ref_rate = psi_ref_acc_rad_s2 / g_v / (1.0 + u * u)
            e, e_dot = phi_rad - phi_ref, p_rad_s - phi_ref_rate
            if s < 1.0:
                w = self.roll_omega_rad_s
                p_dot = s * p_dot_track + (1.0 - s) * (-2.0 * self.roll_zeta * w * e_dot - w * w * e)
            m = self.bank_margin_deg * _RAD_PER_DEG
            if m > 0.0:
                # barrier phi_rel'' <= -om^2 (phi_rel - m) - 2 om phi_rel' and its mirror: |phi_rel| stays within m,
                # approached critically damped (both bounds at once: measured on the f16 in severe gusts, bounds that
                # act only on their own side let the roll back towards the reference overshoot to 81 deg of bank)
                om = self.bank_omega_rad_s
                hi = -om * om * (e - m) - 2.0 * om * e_dot - roll_dist_rad_s2
                lo = -om * om * (e + m) - 2.0 * om * e_dot - roll_dist_rad_s2
                p_dot = hi if p_dot > hi else (lo if p_dot < lo else p_dot)
        return p_dot, s

    def roll_disturbance(self, w_rad_s2: float, p_rad_s: float) -> float:
        """The observer's estimate of the roll acceleration the model misses, ``d_hat = L p - w`` (rad/s^2; 0 with
        the observer off)."""
        return self.roll_observer_rad_s * p_rad_s - w_rad_s2 if self.roll_observer_rad_s > 0.0 else 0.0

    def roll_observer_state(self, p_rad_s: float) -> float:
        """The observer state at which the estimate :meth:`roll_disturbance` is zero at the roll rate ``p_rad_s``,
        ``w = L p`` (rad/s^2; 0 with the observer off): its start at an engagement while rolling (from rest it would
        start at ``d_hat = L p``, a bank-barrier shift of ``L p / omega^2`` until it settles at ``L``)."""
        return self.roll_observer_rad_s * p_rad_s if self.roll_observer_rad_s > 0.0 else 0.0

    def roll_observer_rate(self, w_rad_s2: float, p_rad_s: float, p_dot_model_rad_s2: float) -> float:
        """``w_dot = L (p_dot_model + d_hat)`` (rad/s^3), ``p_dot_model`` the model's roll acceleration for the
        aileron that flies: then ``d_hat_dot = L (p_dot - p_dot_model - d_hat)``, a first-order lag of the
        disturbance at ``L`` (0 with the observer off)."""
        L = self.roll_observer_rad_s
        return L * (p_dot_model_rad_s2 + L * p_rad_s - w_rad_s2) if L > 0.0 else 0.0


_RAD_PER_DEG = math.pi / 180.0

TURBULENCE_BANK_MARGIN_DEG: float = 10.0
"""The bank protection's margin in the robust (turbulence) configurations: inside the host monitor's
bank-beyond-command stop (the need + 15 deg for 2 s)."""

TURBULENCE_ROLL_OBSERVER_RAD_S: float = 9.0
"""The roll-disturbance observer's bandwidth in the direct law's robust configuration: three times the barrier's
3 rad/s (the estimate settles before the barrier acts on it), well below the 60-120 Hz frames and the sensor delay's
phase (0.01 s: 5 deg at 9 rad/s)."""


@functools.lru_cache(maxsize=4)
def gamma_row(system_name: str):
    """The gamma row of D of a decoupling analysis, compiled: ``fn(*states, *params) -> (D[0, 0], D[0, 1])``.

    ``system_name``: ``"eq24"`` (the two-loop law's outer plant, inputs (w2, w3)) or ``"direct"`` (the direct law,
    inputs (delta_e, delta_a)). Both analyses are the engine's (``outer_loop._eq24_analysis``,
    ``direct.law._analysis``), the row is not retyped."""
    from autopilot.theory.codecache import compiled

    if system_name not in ("eq24", "direct"):
        raise ValueError(f"gamma_row: unknown system {system_name!r}")

    def build():
        import sympy as sp

        if system_name == "eq24":
            from autopilot.laws.paper.outer_loop import _eq24_analysis

            an = _eq24_analysis()
        else:
            from autopilot.laws.direct.law import _analysis

            an = _analysis()
        args = list(an.system.states) + list(an.system.params)
        return sp.lambdify(args, [an.D[0, 0], an.D[0, 1]], modules="math")

    return compiled(f"gamma_row_{system_name}", (), build)  # cached on disk: no sympy once it is there
