"""Speed protection: a flight-path command the engine cannot sustain is limited to what the excess thrust allows.

Along the path, ``m vt_dot = T - D - m g sin(gamma)``. With the throttle at its stop the excess thrust is what it
is, and ``sin(gamma) + vt_dot / g`` is the flight-path angle the aircraft could hold at constant speed right now.
While the autothrottle sits at full throttle (:attr:`SpeedProtection.throttle_max_norm`), the gamma command is
limited to::

    sin(gamma_max) = sin(gamma) + [vt_dot + k_v (vt - (vt_ref - margin))] / g

so that, once the limit acts, the airspeed settles ``margin`` below the reference (time constant 1/k_v) instead of
decaying for as long as the command lasts (the *stall-based* form, :attr:`SpeedProtection.stall_factor`, below); at idle (:attr:`throttle_min_norm`) a descent is limited the same way
above ``vt_ref + margin``. ``vt_dot`` comes from a first-order filter of the measured airspeed.

The climb bound only acts once the aircraft is also more than half the margin slow (the descent bound: fast), so a
throttle that touches its stop for a moment in a manoeuvre (Fig. 3b's 5-deg pull-up) changes nothing. The bounds are
not applied as steps: each is a state that moves towards its target at no more than
:attr:`rate_deg_s` (a stepped gamma command through the law's reference model would push over hard enough to reach
zero g on a jet, where g/V0 is 0.05 rad/s); away from the limit they sit :attr:`clearance_deg` beyond the measured
and commanded gamma (and apply only while the limit condition holds), and they relax without a rate limit. The limited command goes into the law's reference
model, and the host logs it with the flag. Pure: state ``(vt_filt_fps, gamma_hi_rad, gamma_lo_rad)`` in, its
derivative out.

**The stall-based form** (:attr:`SpeedProtection.stall_factor` > 0 with the aircraft's measured 1-g stall speed
:attr:`SpeedProtection.stall_speed_fps`; the turbulence configurations, :data:`TURBULENCE_STALL_FACTOR`). A speed
protection is there to keep a stall margin, not the reference speed. The climb bound's floor is then

    vt_floor = stall_factor V_s sqrt(n),    n = 1 / cos(phi)  (a level turn's load factor; cos clipped at 0.5)

i.e. the 1-g lift coefficient at most ``C_Lmax / stall_factor^2`` at the current bank (V >= k V_s(n) is a mean-alpha
margin below the stall alpha, measured from the model's own lift curve, :meth:`autopilot.host.jsbsim_adapter.FDM.stall_point`),
and, at the throttle stop once the airspeed is the trigger below the reference (:attr:`SpeedProtection.trigger_fraction`
of the margin, as in the reference form: the airspeed's rate carries the horizontal gusts, and near a thin stall margin,
the global5000's 1.05 of its floor in the turn90's bank, an always-on bound measured p99 472 ft of altitude in severe
gusts against 8 ft), the bound is:

    sin(gamma_max) = sin(gamma) + [vt_dot + k_v (vt - vt_floor)] / g

which allows the airspeed to decay at most at ``k_v (vt - vt_floor)``. A mild downdraft (the excess thrust short
by a little) meets no limit until the speed is near the floor, and the aircraft holds its altitude like an autopilot
that lets the speed go; a downdraft far beyond the excess thrust meets it as soon as the trigger is passed, because
the decay it asks for is larger than the allowance (an energy limit: how fast the speed may still fall, scaled by
what is left of the margin). The bound sits at the lower of that and its clearance above gamma and the command, and
tightens at :attr:`SpeedProtection.stall_rate_g` of normal load at the current airspeed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from autopilot.conventions import G_FTPS2, KT_TO_FPS
from autopilot.errors import UserInputError
from autopilot.theory.fuse import inlinable


@inlinable
def energy_bound_rad(gamma_rad: float, vt_dot_fps2: float, k_v_1_s: float, vt_fps: float,
                     vt_target_fps: float) -> float:
    """The flight-path angle at which the airspeed moves towards ``vt_target_fps`` at ``k_v_1_s`` (module
    docstring): ``asin(clip(sin(gamma) + (vt_dot + k_v (vt - vt_target)) / g, -1, 1))``, rad.

    The one source of the speed protection's three bounds (the reference margin's and the stall floor's climb
    bounds, the descent bound); the fused law step inlines it (:func:`autopilot.theory.fuse.inlinable`)."""
    s = math.sin(gamma_rad) + (vt_dot_fps2 + k_v_1_s * (vt_fps - vt_target_fps)) / G_FTPS2
    return math.asin(max(-1.0, min(1.0, s)))


@dataclass(frozen=True)
class SpeedProtection:
    """Parameters of the gamma limit (module docstring).

    Parameters
    ----------
    margin_kt : float
        Airspeed (true) below/above the reference at which the limited climb/descent settles, kt.
    k_v_1_s : float
        Rate at which the speed error is brought back to the margin, 1/s.
    tau_s : float
        Time constant of the airspeed-rate filter, s.
    throttle_max_norm, throttle_min_norm : float
        Throttle at or beyond which the climb / descent limit acts.
    rate_deg_s : float
        Fastest tightening of a bound, deg/s of gamma command.
    clearance_deg : float
        How far beyond the measured and commanded gamma a bound sits while it does not limit.
    rate_g : float
        When > 0, the tightening rate in load factor instead: ``rate_g g / vt_ref`` rad/s (a gamma rate of
        ``rate_g g / V`` asks for ``rate_g`` g of normal load), so one value fits a light aircraft and a jet
        (``rate_deg_s`` is then not used). The turbulence configurations set :data:`TURBULENCE_RATE_G`.
    margin_fraction : float
        When > 0, the margin is this fraction of the reference airspeed instead of ``margin_kt`` (the
        turbulence configurations: :data:`TURBULENCE_MARGIN_FRACTION`).
    trigger_fraction : float
        The climb (descent) bound acts once the aircraft is this fraction of the margin slow (fast) at the throttle
        stop (default one half; the turbulence configurations: 1, the whole margin, so that the airspeed swings of
        moderate gusts, about 5 % on a c172, do not set it off: measured with one half, c172p in moderate
        turbulence, altitude_dev p99 23 ft against 1.6 ft).
    smooth_release : bool
        The bounds always apply and relax at the same rate as they tighten, so the limited command never steps
        (default off: a bound applies only while its limit condition holds, and the command returns to the
        flight file's at once when it ends). The turbulence configurations set it: there a horizontal gust ends
        the condition for a moment (the airspeed back above the margin), and the command's step back (measured,
        global5000 in severe gusts: 4 deg in 0.2 s) pulled the elevator to its stop and alpha from 8 to 25 deg in
        1 s. A commanded step of gamma beyond ``clearance_deg`` is then also flown at that rate.
    stall_factor : float
        When > 0 and :attr:`stall_speed_fps` is known, the climb bound is the stall-based form (module docstring):
        its floor is ``stall_factor`` times the stall speed at the load factor; ``margin_kt``/``margin_fraction`` then
        set the descent bound's margin and, with ``trigger_fraction``, where the climb bound starts acting (at the
        throttle stop, that far below the reference), as in the reference-margin form. So with a reference below
        about 1.75 V_s (a 30-deg bank's floor 1.4 V_s above the turbulence configurations' trigger at 0.8 of the
        reference) the climb bound stays off between the floor and the trigger; no configured flight or campaign
        flies that slow (review finding, left: acting at ``max(trigger, floor)`` changes the severe campaign's
        gust-load floors).
    stall_speed_fps : float
        The aircraft's 1-g stall speed (true airspeed at the trim altitude), ft/s; 0: unknown, the reference-margin
        form flies. The host sets it per flight from the trim (:class:`~autopilot.laws.interface.TrimCommands`).
    stall_rate_g : float
        With the stall-based form, the climb bound moves at ``stall_rate_g g / V`` (V the current airspeed while
        below the reference; 0: as ``rate_g``). The turbulence configurations: :data:`TURBULENCE_STALL_RATE_G`.
    stall_gust_factor : float
        With the stall-based form, the floor is also at least this factor times the stall speed at the *measured*
        load factor (gusts included; capped at 4 g): the gusts' lift peaks then stay below C_Lmax / factor^2 (0: off;
        the turbulence configurations: :data:`TURBULENCE_STALL_GUST_FACTOR`).
    """

    margin_kt: float = 3.0
    k_v_1_s: float = 0.2
    tau_s: float = 1.0
    throttle_max_norm: float = 0.999
    throttle_min_norm: float = 0.001
    rate_deg_s: float = 0.5
    clearance_deg: float = 5.0
    rate_g: float = 0.0
    smooth_release: bool = False
    margin_fraction: float = 0.0
    trigger_fraction: float = 0.5
    stall_factor: float = 0.0
    stall_speed_fps: float = 0.0
    stall_rate_g: float = 0.0
    stall_gust_factor: float = 0.0

    def __post_init__(self):
        if self.margin_kt < 0:
            raise UserInputError(f"speed protection margin_kt = {self.margin_kt!r}: must be >= 0")
        for name in ("k_v_1_s", "tau_s", "rate_deg_s"):
            if getattr(self, name) <= 0:
                raise UserInputError(f"speed protection {name} = {getattr(self, name)!r}: must be > 0")
        if not 0.0 < self.trigger_fraction <= 1.0:
            raise UserInputError(f"speed protection trigger_fraction = {self.trigger_fraction!r}: allowed (0, 1]")
        if not 0.0 <= self.margin_fraction < 0.5:
            raise UserInputError(f"speed protection margin_fraction = {self.margin_fraction!r}: allowed 0 (off: "
                                 "margin_kt) to 0.5")
        if not (self.stall_factor == 0.0 or 1.0 < self.stall_factor <= 3.0):
            raise UserInputError(f"speed protection stall_factor = {self.stall_factor!r}: allowed 0 (off) or "
                                 "(1, 3] times the stall speed")
        if not self.stall_speed_fps >= 0.0:
            raise UserInputError(f"speed protection stall_speed_fps = {self.stall_speed_fps!r}: must be >= 0")
        if not (self.stall_gust_factor == 0.0 or 1.0 <= self.stall_gust_factor <= 3.0):
            raise UserInputError(f"speed protection stall_gust_factor = {self.stall_gust_factor!r}: allowed 0 (off) "
                                 "or [1, 3]")
        if not 0.0 <= self.stall_rate_g <= 1.0:
            raise UserInputError(f"speed protection stall_rate_g = {self.stall_rate_g!r}: allowed 0 (rate_g) to 1")
        if not 0.0 <= self.rate_g <= 1.0:
            raise UserInputError(f"speed protection rate_g = {self.rate_g!r}: allowed 0 (off: rate_deg_s) to 1")

    @functools.cached_property
    def _constants(self) -> tuple[float, float, float]:
        """(margin ft/s, clearance rad, rate rad/s), computed once."""
        return self.margin_kt * KT_TO_FPS, math.radians(self.clearance_deg), math.radians(self.rate_deg_s)

    def initial_state(self, vt_fps: float, gamma_rad: float) -> tuple[float, float, float]:
        c = math.radians(self.clearance_deg)
        return (vt_fps, gamma_rad + c, gamma_rad - c)

    def limit(self, gamma_cmd_rad: float, gamma_rad: float, vt_fps: float, vt_ref_fps: float, throttle_norm: float,
              state: tuple[float, float, float], phi_rad: float = 0.0,
              load_g: float = 1.0) -> tuple[float, bool, tuple[float, float, float]]:
        """``(gamma_cmd_limited_rad, active, state_dot)`` with ``state = (vt_filt_fps, gamma_hi_rad, gamma_lo_rad)``
        (the bank ``phi_rad`` and the measured load factor ``load_g`` set the stall-based floor)."""
        vt_filt, g_hi, g_lo = state
        vt_dot = (vt_fps - vt_filt) / self.tau_s
        margin, clear, rate = self._constants
        stall_based = self.stall_factor > 0.0 and self.stall_speed_fps > 0.0
        if self.rate_g > 0.0:
            rate = self.rate_g * G_FTPS2 / vt_ref_fps
        if self.margin_fraction > 0.0:
            margin = self.margin_fraction * vt_ref_fps
        trig = self.trigger_fraction * margin
        climb_lim = throttle_norm >= self.throttle_max_norm and vt_fps < vt_ref_fps - trig
        rate_hi = rate
        if stall_based and climb_lim and self.stall_rate_g > 0.0:
            # the climb bound while it limits: stall_rate_g of normal load at the current airspeed (below the
            # reference); elsewhere it moves as the reference form's
            rate_hi = self.stall_rate_g * G_FTPS2 / (vt_fps if vt_fps < vt_ref_fps else vt_ref_fps)
        descent_lim = throttle_norm <= self.throttle_min_norm and vt_fps > vt_ref_fps + trig
        target_hi = max(gamma_rad, gamma_cmd_rad) + clear
        target_lo = min(gamma_rad, gamma_cmd_rad) - clear
        if stall_based:
            # the stall-based floor: k V_s sqrt(n) at the level turn's load factor; the decay allowed above it
            cos_phi = abs(math.cos(phi_rad))
            floor = self.stall_factor * self.stall_speed_fps / math.sqrt(cos_phi if cos_phi > 0.5 else 0.5)
            if self.stall_gust_factor > 0.0 and load_g > 1.0:
                # the gusts' load: the stall speed at the measured load factor, with its own (smaller) margin
                f_gust = self.stall_gust_factor * self.stall_speed_fps * math.sqrt(load_g if load_g < 4.0 else 4.0)
                floor = f_gust if f_gust > floor else floor
            if climb_lim:
                t_stall = energy_bound_rad(gamma_rad, vt_dot, self.k_v_1_s, vt_fps, floor)
                target_hi = t_stall if t_stall < target_hi else target_hi
        elif climb_lim:
            target_hi = energy_bound_rad(gamma_rad, vt_dot, self.k_v_1_s, vt_fps, vt_ref_fps - margin)
        if descent_lim:
            target_lo = energy_bound_rad(gamma_rad, vt_dot, self.k_v_1_s, vt_fps, vt_ref_fps + margin)
        # tightening is rate limited, relaxing is not (smooth_release: both)
        hi_dot = (target_hi - g_hi) / self.tau_s
        if hi_dot < -rate_hi:
            hi_dot = -rate_hi
        lo_dot = (target_lo - g_lo) / self.tau_s
        if lo_dot > rate:
            lo_dot = rate
        out = gamma_cmd_rad
        if self.smooth_release:
            # the bounds always apply (parked clearance_deg beyond gamma and the command they do not limit) and
            # move at most `rate` either way, so the limited command never steps; if they cross, the bound of the
            # limit that holds wins
            if hi_dot > rate_hi:
                hi_dot = rate_hi
            if lo_dot < -rate:
                lo_dot = -rate
            if descent_lim:
                out = g_hi if out > g_hi else out
                out = g_lo if out < g_lo else out
            else:
                out = g_lo if out < g_lo else out
                out = g_hi if out > g_hi else out
        else:
            if climb_lim and out > g_hi:
                out = g_hi
            if descent_lim and out < g_lo:
                out = g_lo
        return out, out != gamma_cmd_rad, (vt_dot, hi_dot, lo_dot)


TURBULENCE_RATE_G: float = 0.3
"""The speed protection's tightening rate in the turbulence configurations, in load factor (:attr:`SpeedProtection.rate_g`)."""

TURBULENCE_STALL_FACTOR: float = 1.3
"""The turbulence configurations' climb-bound floor in stall speeds at the load factor
(:attr:`SpeedProtection.stall_factor`; 1.3 V_s, the usual approach-speed margin: C_L at most 59 % of C_Lmax)."""

TURBULENCE_STALL_RATE_G: float = 0.5
"""The stall-based climb bound's rate in the turbulence configurations (:attr:`SpeedProtection.stall_rate_g`), in
load factor at the current airspeed. Measured, c172x severe draw 45: with 0.3 g at the reference airspeed the bound
moved 2.6 deg/s against a downdraft that built up 5 deg/s of air-mass flight-path angle (20 to 60 ft/s in 3 s at
150 ft/s) and the flight stalled at 74 ft/s; with 0.5 g at the current airspeed it completes."""

TURBULENCE_STALL_GUST_FACTOR: float = 1.0
"""The turbulence configurations' floor at the measured load factor, in stall speeds
(:attr:`SpeedProtection.stall_gust_factor`)."""

TURBULENCE_STALL_K_V_1_S: float = 0.25
"""The turbulence configurations' decay allowance rate (:attr:`SpeedProtection.k_v_1_s`, the one rate of all three
energy bounds: the stall-based and reference-margin climb bounds and the descent bound at idle; of the stall-based form: the
speed may decay at ``k_v (V - floor)``, i.e. the bound acts once the present decay would reach the floor within
``1/k_v``), 1/s: 0.25 (4 s; the calm protection's 0.2, 5 s). The airspeed's rate carries the horizontal gusts' rate.
Measured (issue 12, helper c172x): moderate draw 123 of the c172x, 115 ft/s (1.6 V_s, 23 ft/s above the 1.3 V_s
floor) at full throttle in a 25-ft/s downdraft, a u gust of +11 ft/s in 1.5 s read as -9.5 ft/s^2 (the energy
deficit itself -1.5 to -2) against an allowance of 4.6 ft/s^2 and set the bound to -3.5 deg for 1.2 s: 8.2 ft of
altitude deviation (1.95 ft with the protection off); with 0.25, 4.0 ft. 0.3, or the rate through a 2-s filter,
took it to 2 ft but made severe draw 45 or 49 of the c172x an attitude upset (README, "The c172x's moderate tail")."""

TURBULENCE_MARGIN_FRACTION: float = 0.2
"""The speed protection's margin in the turbulence configurations, as a fraction of the reference airspeed
(:attr:`SpeedProtection.margin_fraction`)."""
