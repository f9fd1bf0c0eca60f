"""Direct flight-path law for tail-aft aircraft: gamma and psi decoupled in one step from delta_e and delta_a.

Why. The paper's inner loop (Eq. 21) inverts elevator -> q_w exactly; on tail-aft aircraft (Z_de < 0) that map has
a right-half-plane zero (zero dynamics of Eq. 18 at trim: c172p +15.1, 737 +6.8, T38 +9.8 1/s from the identified
derivatives), so the inversion is internally unstable. Leaving the elevator's direct lift Z_de out of the model
(:func:`autopilot.models.ideal_aircraft.direct_system`) makes q_w reach the elevator through the pitching moment:
Theorem 1 then gives d = (2, 2) for y = [gamma, psi] with u = [delta_e, delta_a], ``sum(1 + d_i) = 6 = n`` (no zero
dynamics: the paper's Conclusions criterion for a stable result) and

    D(x) = [[Mbar_de Z_alpha cos(phi), -Lbar_da n sin(phi)],
            [Mbar_de Z_alpha sin(phi),  Lbar_da n cos(phi)]],   det D = Lbar_da Mbar_de Z_alpha n,
    n = q_w + (g/V0) cos(phi)                                      (zero only at zero g, as in Eq. 27).

The law is Eq. 14 derived by the engine, ``u = D^-1(x) [K Q(x) - f*(x) + Lambda v]`` with the channel rows
``K_i = -[a_i, b_i, c_i]`` and ``Lambda = diag(a_i)`` (Eq. 28 form), extended outside the engine by

* a **reference model** (the smooth command prefilter) per channel, the Eq. 31 response
  ``y_m''' + c_m y_m'' + b_m y_m' + a_m (y_m - y_c) = 0`` with its own poles (:attr:`DirectGains.reference_poles`);
* **integral action** on ``z_i = integral of (y_m - y)``, fed through v:
  ``v_i = y_m + (b_i y_m' + c_i y_m'' + y_m''') / a_i + (k_i / a_i) z_i``. On the model the tracking error
  ``e = y - y_m`` then obeys ``e'''' + c_i e''' + b_i e'' + a_i e' + k_i e = 0`` (poles
  :attr:`DirectGains.error_poles`), and a command is followed exactly along the reference response; the integrator
  takes up what the model gets wrong (Z_de, the real rudder, inertia coupling, speed).

Rates are measured (q_w = q - alpha_dot, p, q from the aircraft), not modelled. The rudder is
:mod:`autopilot.laws.direct.sideslip_rudder` (beta loop through N_dr with integral action) unless Eq. A4 is defined and
well conditioned.

Pole choice (:meth:`DirectGains.for_aircraft`). The error poles set how hard the law fights the model error; their
radius is limited by what the model leaves out, chiefly the right-half-plane zero z of the exact elevator -> q_w
map (a loop much faster than z/3 feels it). Default: ``omega = clip(z / 3, 1.5, 6)`` rad/s (4 where there is no RHP
zero, e.g. f16); the gamma error poles on that radius in a fixed 4-pole pattern (damping about 0.62 and 0.94).
Measured on JSBSim (Fig. 3c superposition, c172p): omega 4 gives 0.04/0.04 deg, 5-6 gives 0.02/0.03, 8 (beyond z/2)
breaks the pull-up (1.6 deg). The psi error poles are a four-fold real pole at ``0.825 omega``
(:data:`PSI_PATTERN4`, :data:`PSI_RADIUS_FRACTION`), chosen by the stability margins with the loop broken at the
aileron (``autopilot margins``): the psi channel's return ratio there is about ``(c s^3 + b s^2 + a s + k) / s^4``
less the roll damping the inversion cancels, and the gamma pattern's 0.62-damped pair costs it 25-30 deg of phase
(c172p, on the pattern at omega 5: aileron 36.6 deg at 6.8 rad/s, rudder 21.4 deg, all-loop delay margin 0.047 s).
A repeated real pole has the largest integral gain ``k`` for a given crossover (``c`` = sum of the poles); the
radius trades the crossover (delay margin) against the rejection of the pitch channel's coupling, which sets the
Fig. 3c psi superposition: c172p 0.8 omega 0.050 deg, 0.85 omega 0.040 deg (aileron 66.3 deg at 8.6 rad/s, delay
margin all loops 0.095 s), omega 0.028 deg (all-loop delay margin 0.076 s); 0.825 omega with the sideslip rudder's
poles at 0.9 x (the default since issue 13) 0.043 deg and 0.102 s. The sideslip rudder's poles at 0.7 x lift the
c172p's all-loop delay margin to 0.105 s but double the turns' peak sideslip (0.028 deg) and the 737's and T38's
Fig. 3c superposition (0.05-0.06 deg). Reference poles: gamma -3, -3 +- 3j
(the teammates' Eq. 31 default); psi -0.6, -0.6 +- 0.6j: the Fig. 3a turn reversal at 40 deg of bank swings the bank by 80-95 deg, with a
peak roll acceleration that grows with the square of this radius; at 1 rad/s the 737's ailerons saturate for 3.5 s
(superposition 0.57 deg), at 0.6 they do not (0.03 deg). Aircraft without a configuration take the gamma error poles'
shape from the margins at trim (:mod:`autopilot.margins.pole_rule`), among them :func:`airframe_error_poles` (the
model's pitch poles kept, an unstable one mirrored: the statically unstable XB-70).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from autopilot.conventions import wrap_pi
from autopilot.errors import UserInputError
from autopilot.laws.interface import SingularityReached, Snapshot
from autopilot.laws.paper.rudder import RudderCoefficients, rudder_beta_hold
from autopilot.laws.direct.sideslip_rudder import DEFAULT_POLES as RUDDER_POLES
from autopilot.laws.direct.sideslip_rudder import RudderChoice, SideslipRudder, choose_rudder
from autopilot.models.derivatives import Derivatives, IdealConstants
from autopilot.theory.numeric import gains_from_poles

STATE_NAMES: tuple[str, ...] = (
    "gamma_ref_rad", "gamma_ref_rate_rad_s", "gamma_ref_acc_rad_s2", "gamma_int_rad_s",
    "psi_ref_rad", "psi_ref_rate_rad_s", "psi_ref_acc_rad_s2", "psi_int_rad_s",
    "beta_int_rad_s",
)
"""Controller state of :class:`DirectAutopilot` (reference models, integrators)."""

_PATTERN4 = (complex(-0.95, 0.35), complex(-0.95, -0.35), complex(-0.75, 0.95), complex(-0.75, -0.95))
"""Unit-radius-ish 4-pole pattern (damping about 0.62 and 0.94) scaled by omega."""

PSI_PATTERN4 = (complex(-1.0), complex(-1.0), complex(-1.0), complex(-1.0))
"""The psi channel's error-pole pattern: a four-fold real pole (critically damped), scaled by
:data:`PSI_RADIUS_FRACTION` x omega."""

PSI_RADIUS_FRACTION = 0.825
"""The psi error poles' radius as a fraction of the gamma channel's omega (:meth:`DirectGains.for_aircraft`). 0.825
with the sideslip rudder's poles at 0.9 x their former radius (was 0.85 with -2.5, -2.5 +- 2.5j): the c172p's all-loop
delay margin 0.102 s (was 0.095), the measurements at
:data:`autopilot.laws.direct.sideslip_rudder.DEFAULT_POLES`."""

COORDINATED_ROLL_REFERENCE = 1.0
"""With a coordination limit (:func:`coordinated_roll_rate`, aircraft without a configuration): the psi reference
radius at most this times the coordinated roll rate p_c, rad/s per rad/s. The reference's peak roll rate in a
30-deg-bank turn entry is tan(30 deg) x 0.416 x radius = 0.24 radius (the impulse response of the poles
-w, -w(1 +- j) peaks at 0.416 w), so at most a quarter of what the rudder coordinates: the rest is the error loop's and
the sideslip loop's. Measured on the fokker50 at 12000 ft / 123 KCAS (p_c = 0.064 rad/s), psi error poles at 0.6
rad/s: radius 0.141 (the aileron rule) gamma/bank 3.5e-3, 0.1 1.9e-3, 0.07 9.0e-4."""

COORDINATED_ROLL_ERROR = 8.0
"""With a coordination limit: the psi error poles' radius at most this times p_c. Measured on the fokker50 at
12000 ft / 123 KCAS (p_c = 0.064 rad/s, reference 0.07 rad/s): error poles at 1.275 rad/s (0.85 x 1.5) diverge
laterally (stopped, aileron at its stop), 0.9 saturate the rudder (gamma/bank 8.8e-3, beta 3.1 deg), 0.75 fly
2.2e-3, 0.6 9.0e-4 (beta 0.011 deg); 8 p_c = 0.52."""


def coordinated_roll_rate(d: Derivatives, rudder_travel_rad: float) -> float | None:
    """The roll rate whose adverse yaw the rudder's travel from trim just cancels, rad/s:
    ``p_c = |N_dr| * travel / (-N_p)`` where ``N_p < 0`` (a right roll swings the nose left, out of the turn).
    None where the roll-rate yaw is proverse or the rudder has no travel or no yawing moment. Measured: several
    rad/s on typical airframes (c172r 5000 ft / 85 KCAS 5.2, DHC6 2600 ft / 106 KCAS 3.2); the pc7 at 12000 ft / 89 KCAS 0.36 (N_p -3.7 1/s); the fokker50 below
    its model's Reynolds-number stall initiator (12000 ft / 123 KCAS: N_p -2.41 1/s against -0.20 at 145 KCAS,
    |N_dr| 0.45 1/s^2, 0.34 rad of rudder): 0.064 rad/s. The aileron's own yaw (``N_da da``, which the rudder's
    yaw-moment form cancels from the aileron command it is given) is not counted: counted (``N_p - N_da L_p / L_da``,
    the yaw of a steady roll) it made the Camel (aileron yaw 17 times its proverse N_p) a 0.27 rad/s airframe, and
    its climb's psi_dev went 0.027 -> 0.085 deg."""
    if rudder_travel_rad <= 0.0 or d.N_dr == 0.0 or d.N_p >= 0.0:
        return None
    return abs(d.N_dr) * rudder_travel_rad / -d.N_p


def _scaled(pattern: Sequence[complex], omega: float) -> tuple[complex, ...]:
    return tuple(complex(z) * omega for z in pattern)


@dataclass(frozen=True)
class DirectGains:
    """Poles of the direct law, 1/s: per channel four error poles (Eq. 15 with the integrator) and three reference
    poles (Eq. 31)."""

    gamma_error_poles: tuple[complex, ...] = field(default_factory=lambda: _scaled(_PATTERN4, 4.0))
    psi_error_poles: tuple[complex, ...] = field(default_factory=lambda: _scaled(_PATTERN4, 4.0))
    gamma_reference_poles: tuple[complex, ...] = (-3.0, complex(-3.0, 3.0), complex(-3.0, -3.0))
    psi_reference_poles: tuple[complex, ...] = (-0.6, complex(-0.6, 0.6), complex(-0.6, -0.6))

    def __post_init__(self):
        for name in ("gamma_error_poles", "psi_error_poles"):
            if len(getattr(self, name)) != 4:
                raise UserInputError(f"{name}: 4 poles needed (d = 2 plus the integrator), got "
                                     f"{len(getattr(self, name))}")
        for name in ("gamma_reference_poles", "psi_reference_poles"):
            if len(getattr(self, name)) != 3:
                raise UserInputError(f"{name}: 3 poles needed (Eq. 31), got {len(getattr(self, name))}")
        for name in ("gamma_error_poles", "psi_error_poles", "gamma_reference_poles", "psi_reference_poles"):
            if any(complex(z).real >= 0.0 for z in getattr(self, name)):
                raise UserInputError(f"{name} must all have negative real parts, got {getattr(self, name)}")

    @classmethod
    def for_aircraft(cls, rhp_zero_1_s: float | None, roll_accel_max_rad_s2: float | None = None,
                     gamma_zero_fraction: float = 1.0 / 3.0,
                     coordinated_roll_rate_rad_s: float | None = None,
                     psi_reference_gamma_fraction: float | None = None,
                     gamma_radius_rad_s: float | None = None) -> DirectGains:
        """The default pole choice (module docstring) from the RHP zero of the exact elevator -> q_w map (None if
        that map is minimum phase) and, when known, the largest roll acceleration the ailerons give from trim,
        ``|Lbar_da| * (aileron travel left)`` in rad/s^2: the psi reference radius is then
        ``min(0.6, 0.4 * roll_accel_max)`` rad/s (737 at 20000 ft: 1.47 rad/s^2 -> 0.59; at 30000 ft / 280 KCAS:
        1.18 -> 0.47, which takes its Fig. 3c superposition from 0.085 to 0.035 deg).

        ``gamma_zero_fraction``: the gamma channel's error-pole radius is ``clip(fraction * z, 1.5, 6)`` (the psi
        channel's stays at :data:`PSI_RADIUS_FRACTION` of the z/3 radius). At most 1/2, the classical bandwidth limit of a real
        right-half-plane zero (Skogestad and Postlethwaite, Multivariable Feedback Control, 2nd ed., Sec. 5.6:
        omega_B < z/2); aircraft without a configuration fly 0.4
        (:data:`autopilot.host.wiring.DISCOVERED_GAMMA_ZERO_FRACTION`, with the margins that set it). Measured with
        1/2 on the gamma channel only: DHC6 turn90 gamma/bank 2.4e-3 -> 7.6e-4 (z = 5.24 1/s, radius 1.75 -> 2.62),
        c182 5.0e-4 -> 2.3e-4, T37 4.7e-4 -> 2.8e-4; with 1/2 on the psi channel too the c182 and T37 departed
        laterally.

        ``coordinated_roll_rate_rad_s`` (:func:`coordinated_roll_rate`; aircraft without a configuration): the psi
        reference radius is at most :data:`COORDINATED_ROLL_REFERENCE` and the psi error poles' radius at most
        :data:`COORDINATED_ROLL_ERROR` times it, so that the roll rates the psi channel asks for stay within what the
        rudder can coordinate (on typical airframes neither binds).

        ``psi_reference_gamma_fraction`` (aircraft without a configuration:
        :data:`autopilot.host.wiring.DISCOVERED_PSI_REFERENCE_GAMMA_FRACTION`): the psi reference radius at most this
        fraction of the gamma error poles' scale ``omega_g`` (above). The bank a turn needs is a lift (load-factor) demand on the gamma
        channel at the psi reference's pace; a model error in that lift (an elevator whose effectiveness changes
        within the deflections of the turn) is rejected the better the further apart the two are.

        ``gamma_radius_rad_s`` (aircraft without a configuration: chosen by the elevator loop's margins at trim,
        :mod:`autopilot.margins.pole_rule`): the gamma error poles' scale ``omega_g`` itself, in place of
        ``clip(fraction * z, 1.5, 6)`` (None: that rule)."""
        if not 0.0 < gamma_zero_fraction <= 0.5:
            raise UserInputError(f"gamma_zero_fraction = {gamma_zero_fraction!r} must be in (0, 0.5] (omega_B < z/2)")
        omega = 4.0 if rhp_zero_1_s is None else min(6.0, max(1.5, rhp_zero_1_s / 3.0))
        omega_g = 4.0 if rhp_zero_1_s is None else min(6.0, max(1.5, rhp_zero_1_s * gamma_zero_fraction))
        if gamma_radius_rad_s is not None:
            if not 0.0 < gamma_radius_rad_s <= 20.0:
                raise UserInputError(f"gamma_radius_rad_s = {gamma_radius_rad_s!r} must be in (0, 20] rad/s")
            omega_g = float(gamma_radius_rad_s)
        ref = 0.6 if roll_accel_max_rad_s2 is None else min(0.6, 0.4 * abs(roll_accel_max_rad_s2))
        if ref <= 0.0:
            raise UserInputError(f"roll acceleration {roll_accel_max_rad_s2!r} rad/s^2 leaves no psi reference")
        omega_p = PSI_RADIUS_FRACTION * omega
        if coordinated_roll_rate_rad_s is not None:
            if not coordinated_roll_rate_rad_s > 0.0:
                raise UserInputError(f"coordinated roll rate {coordinated_roll_rate_rad_s!r} rad/s must be > 0")
            ref = min(ref, COORDINATED_ROLL_REFERENCE * coordinated_roll_rate_rad_s)
            omega_p = min(omega_p, COORDINATED_ROLL_ERROR * coordinated_roll_rate_rad_s)
        if psi_reference_gamma_fraction is not None:
            if not 0.0 < psi_reference_gamma_fraction <= 1.0:
                raise UserInputError(f"psi_reference_gamma_fraction = {psi_reference_gamma_fraction!r} must be in "
                                     "(0, 1]")
            ref = min(ref, psi_reference_gamma_fraction * omega_g)
        return cls(gamma_error_poles=_scaled(_PATTERN4, omega_g),
                   psi_error_poles=_scaled(PSI_PATTERN4, omega_p),
                   psi_reference_poles=(-ref, complex(-ref, ref), complex(-ref, -ref)))

    @property
    def reference_coefficients(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(c, b, a) of each reference model, for :func:`autopilot.metrics.reference_response`."""
        out = []
        for poles in (self.gamma_reference_poles, self.psi_reference_poles):
            a, b, c = gains_from_poles(poles).coefficients
            out.append((c, b, a))
        return tuple(out)  # type: ignore[return-value]


@functools.lru_cache(maxsize=1)
def _analysis():
    from autopilot.models import ideal_aircraft

    return ideal_aircraft.direct_system().decoupling()


GAIN_ARGS: tuple[str, ...] = ("a1", "b1", "c1", "a2", "b2", "c2")
"""The channel gains of Eq. 28 as run-time arguments of :func:`_generic_law` (gamma a, b, c; psi a, b, c)."""


def _generic_law():
    """Eq. 14 of :func:`~autopilot.models.ideal_aircraft.direct_system` with the ideal constants *and* the channel
    gains as run-time arguments, compiled once (disk-cached): ``fn(*params, *gains, *x, *v) -> [de, da]`` (params
    in the order of the system's parameters, gains :data:`GAIN_ARGS`). A law on perturbed derivatives (a campaign
    flight), whose RHP zero and so its default poles move with them, reuses it instead of compiling its own."""
    from autopilot.theory.codecache import compiled

    def build():
        import sympy as sp

        an = _analysis()
        a1, b1, c1, a2, b2, c2 = sp.symbols(GAIN_ARGS, real=True)
        law = an.control_law(K=[[-a1, -b1, -c1], [-a2, -b2, -c2]], Lambda=[a1, a2])
        args = list(an.system.params) + [a1, b1, c1, a2, b2, c2] + list(an.system.states) + list(law.commands)
        return sp.lambdify(args, list(law.expr), modules="math", cse=True)

    return compiled("direct_law_generic", (), build)


@functools.lru_cache(maxsize=1)
def _generic():
    from autopilot.theory.codecache import stored

    def names():
        from autopilot.models import ideal_aircraft

        return [s.name for s in ideal_aircraft.direct_system().params]

    # cached beside the law: a flight whose law is on disk needs no sympy
    return _generic_law(), tuple(stored("direct_law_generic_params", (), names))


def _compiled(constants: IdealConstants, gamma_abc: tuple[float, float, float], psi_abc: tuple[float, float, float]):
    """Eq. 14 for one derivative set and gain set: ``fast(x, v)`` with ``fast.raw(*x, *v)`` (the generic law with
    its constants and gains folded into its source, :func:`~autopilot.theory.specialize.bind_leading`)."""
    from autopilot.theory.numeric import as_fast
    from autopilot.theory.specialize import bind_leading

    fn, names = _generic()
    c = constants.as_dict()
    return as_fast(bind_leading(fn, (*(float(c[n]) for n in names), *gamma_abc, *psi_abc)))


@dataclass(frozen=True)
class DirectOutput:
    """One evaluation of :class:`DirectAutopilot` (surfaces as perturbations from trim)."""

    elevator_rad: float
    aileron_rad: float
    rudder_rad: float
    n_rad_s: float
    """``q_w + (g/V0) cos(phi)``: det D / (Lbar_da Mbar_de Z_alpha)."""
    gamma_ref_rad: float
    psi_ref_rad: float
    state_dot: tuple[float, ...]


@dataclass(frozen=True)
class _Channel:
    a: float
    b: float
    c: float
    k_int: float
    ref_a: float
    ref_b: float
    ref_c: float

    @classmethod
    def make(cls, error_poles, reference_poles) -> _Channel:
        k_int, a, b, c = gains_from_poles(error_poles).coefficients
        ra, rb, rc = gains_from_poles(reference_poles).coefficients
        return cls(a, b, c, k_int, ra, rb, rc)


class DirectAutopilot:
    """The direct law with its rudder, designed on nominal (identified) derivatives.

    Parameters
    ----------
    nominal : Derivatives
        Derivatives the law believes (one trim point).
    gains : DirectGains, optional
        Default :meth:`DirectGains.for_aircraft` from the nominal derivatives' RHP zero.
    rudder : {"auto", "yaw-moment-pid", "beta-hold", "none"}
        See :func:`autopilot.laws.direct.sideslip_rudder.choose_rudder`.
    singular_tol_g : float
        The law stops (:class:`~autopilot.laws.paper.two_loop.SingularityReached`) when ``|n| < singular_tol_g g/V0``.
    roll_accel_max_rad_s2 : float, optional
        Roll acceleration the ailerons can give from trim (for the default psi reference, :meth:`DirectGains.for_aircraft`).
    reference_poles : (gamma, psi), optional
        Eq. 31 reference poles (3 per channel, rad/s) in place of the default choice's (None: keep it).
    gamma_zero_fraction : float
        The default choice's gamma error-pole radius as a fraction of the RHP zero (:meth:`DirectGains.for_aircraft`).
    coordinated_roll_rate_rad_s : float, optional
        The roll rate the rudder can coordinate (:func:`coordinated_roll_rate`; the default choice's psi poles are
        limited by it, :meth:`DirectGains.for_aircraft`; None: no limit).
    psi_reference_gamma_fraction : float, optional
        The default choice's psi reference radius at most this fraction of the gamma error poles' radius
        (:meth:`DirectGains.for_aircraft`; None: no limit).
    gamma_radius_rad_s : float, optional
        The default choice's gamma error-pole scale in place of the fraction of the RHP zero (None: the fraction).

    :meth:`step` is pure: snapshot, controller state (:data:`STATE_NAMES`) and commands in; surfaces and the state
    derivative out. Surfaces are perturbations from trim in the derivatives' control unit.
    """

    state_names = STATE_NAMES
    k_beta_1_s: float = 5.0
    """Sideslip decay rate of the beta-hold rudder form (Eq. 14 on beta through Y_dr), 1/s."""

    def __init__(self, nominal: Derivatives, gains: DirectGains | None = None, rudder: str = "auto",
                 rudder_poles: Sequence[complex] = RUDDER_POLES, singular_tol_g: float = 0.1,
                 roll_accel_max_rad_s2: float | None = None,
                 reference_poles: tuple[Sequence[complex] | None, Sequence[complex] | None] = (None, None),
                 gamma_zero_fraction: float = 1.0 / 3.0, coordinated_roll_rate_rad_s: float | None = None,
                 psi_reference_gamma_fraction: float | None = None, gamma_radius_rad_s: float | None = None):
        self.nominal = nominal
        self.rudder_choice: RudderChoice = choose_rudder(nominal, rudder, rudder_poles)
        form = "yaw-moment" if self.rudder_choice.form in ("yaw-moment-pid", "none") else "A4"
        self.constants: IdealConstants = nominal.ideal(rudder=form)
        gains = gains or DirectGains.for_aircraft(rhp_zero(self.constants), roll_accel_max_rad_s2,
                                                  gamma_zero_fraction, coordinated_roll_rate_rad_s,
                                                  psi_reference_gamma_fraction, gamma_radius_rad_s)
        g_ref, p_ref = reference_poles
        if g_ref is not None:
            gains = replace(gains, gamma_reference_poles=tuple(g_ref))
        if p_ref is not None:
            gains = replace(gains, psi_reference_poles=tuple(p_ref))
        self.gains = gains
        self.gV = self.constants.g_over_V
        self.singular_tol_g = singular_tol_g
        self._g = _Channel.make(self.gains.gamma_error_poles, self.gains.gamma_reference_poles)
        self._p = _Channel.make(self.gains.psi_error_poles, self.gains.psi_reference_poles)
        self._rudder_poles = rudder_poles  # the compiled law and the rudder: built on first use (_law, _rudder)
        if self.rudder_choice.form == "beta-hold":
            self._beta_hold = RudderCoefficients.from_derivatives(nominal)

    # Built on first use, not in __init__: the host law designs its gains through up to three instances of which
    # only the last flies (HostDirectAutopilot: error poles, pole schedule, psi rate cap); compiling each one's
    # rows and designing its rudder cost 10-20 ms per flight (campaign f16). The same functions of the same
    # arguments either way.
    @functools.cached_property
    def _law(self):
        return _compiled(self.constants, (self._g.a, self._g.b, self._g.c), (self._p.a, self._p.b, self._p.c))

    @functools.cached_property
    def _rudder(self):
        return SideslipRudder.design(self.nominal, self._rudder_poles) if self.rudder_choice.form == "yaw-moment-pid" \
            else None

    def initial_state(self, gamma_rad: float = 0.0, psi_rad: float = 0.0) -> tuple[float, ...]:
        """Controller state at rest on the current flight path (reference models at the measured angles)."""
        return (gamma_rad, 0.0, 0.0, 0.0, psi_rad, 0.0, 0.0, 0.0, 0.0)

    def describe(self) -> str:
        """What flies, in one line per part (for the user)."""
        g = self.gains
        fmt = lambda ps: ", ".join(f"{complex(z).real:.3g}{complex(z).imag:+.3g}j" for z in ps)  # noqa: E731
        return (f"direct law (Z_de out of the inversion, d = (2, 2), no zero dynamics); gamma error poles "
                f"[{fmt(g.gamma_error_poles)}], psi error poles [{fmt(g.psi_error_poles)}]; rudder: "
                f"{self.rudder_choice.form} ({self.rudder_choice.reason})")

    def core(self, q_w: float, q: float, p: float, r: float, phi: float, beta: float, gamma: float, psi_meas: float,
             state: Sequence[float], gamma_cmd_rad: float, psi_cmd_rad: float, params: tuple | None = None) -> tuple:
        """The law on plain floats (the one implementation; :meth:`step` and the host form call it).

        Returns ``(de, da, dr, n, gamma_ref, psi_ref, state_dot)``: surface perturbations from trim, the load term
        ``n = q_w + (g/V0) cos(phi)`` and the reference models' outputs. ``params`` (scheduled law only): the law's
        and the rudder's parameter tuples at the current condition (:meth:`Schedule.at`).
        Raises :class:`SingularityReached` near zero g.
        """
        gV = self.gV if params is None else params[0][self._gV_index]
        n = q_w + gV * math.cos(phi)
        if abs(n) < self.singular_tol_g * gV:
            raise SingularityReached(f"zero-g singularity: |q_w + (g/V0) cos(phi)| = {abs(n):.3g} rad/s "
                                     f"< {self.singular_tol_g:g} g/V0 (det D -> 0)")
        gm, gm1, gm2, gz, pm, pm1, pm2, pz, bz = state
        G, P = self._g, self._p
        # psi is an angle: work relative to the reference model (JSBSim's ground track is 0..2 pi).
        psi = pm + wrap_pi(psi_meas - pm)
        psi_c = pm + wrap_pi(psi_cmd_rad - pm)
        # Eq. 31 reference models; the Eq. 14 command v that makes the error obey Eq. 15 with integral action
        gm3 = -G.ref_c * gm2 - G.ref_b * gm1 - G.ref_a * (gm - gamma_cmd_rad)
        pm3 = -P.ref_c * pm2 - P.ref_b * pm1 - P.ref_a * (pm - psi_c)
        v1 = gm + (G.b * gm1 + G.c * gm2 + gm3) / G.a + G.k_int / G.a * gz
        v2 = pm + (P.b * pm1 + P.c * pm2 + pm3) / P.a + P.k_int / P.a * pz
        if params is None:
            de, da = self._law.raw(q_w, q, p, phi, gamma, psi, v1, v2)
        else:
            de, da = self._pfn(q_w, q, p, phi, gamma, psi, v1, v2, *params[0])
        dr, bz_dot = self.rudder_at(beta, p, r, phi, da, bz, params)
        return (float(de), float(da), dr, n, gm, pm,
                (gm1, gm2, gm3, gm - gamma, pm1, pm2, pm3, pm - psi, bz_dot))

    def rudder_at(self, beta: float, p: float, r: float, phi: float, da: float, bz: float,
                  params: tuple | None = None) -> tuple[float, float]:
        """The rudder (perturbation from trim) and the sideslip integrator's rate for the aileron ``da`` (the
        yaw-moment form compensates the aileron's yawing moment, so a host that changes the aileron calls it again)."""
        form = self.rudder_choice.form
        if form == "yaw-moment-pid":
            if params is None:
                dr, bz_dot = self._rudder.rudder(beta, p, r, phi, da, bz)
            else:
                dr = float(self._rfn(beta, p, r, phi, da, self._rk_int / self._rk0 * bz, *params[1]))
                bz_dot = -beta
        elif form == "beta-hold":
            dr, bz_dot = rudder_beta_hold(self._beta_hold, self.k_beta_1_s, beta, p, r, phi), 0.0
        else:
            dr, bz_dot = 0.0, 0.0
        return dr, bz_dot

    def step(self, s: Snapshot, state: Sequence[float], gamma_cmd_rad: float, psi_cmd_rad: float) -> DirectOutput:
        """Evaluate the law (pure) on a :class:`Snapshot`. Raises :class:`SingularityReached` near zero g."""
        de, da, dr, n, gm, pm, state_dot = self.core(s.q_w_rad_s, s.q_rad_s, s.p_rad_s, s.r_rad_s, s.phi_rad,
                                                     s.beta_rad, s.gamma_rad, s.psi_rad, state, gamma_cmd_rad,
                                                     psi_cmd_rad)
        return DirectOutput(elevator_rad=de, aileron_rad=da, rudder_rad=dr, n_rad_s=n, gamma_ref_rad=gm,
                            psi_ref_rad=pm, state_dot=state_dot)


def rhp_zero(c: IdealConstants) -> float | None:
    """Largest positive real zero of the exact elevator -> q_w map at trim, 1/s (None if there is none).

    The zero dynamics of Eq. 18 at trim: ``s^2 - Mbar_q s - Mbar_de Z_alpha / Z_de`` (no q feedback).
    """
    if c.Z_de == 0.0:
        return None
    roots = np.roots([1.0, -c.Mbar_q, -c.Mbar_de * c.Z_alpha / c.Z_de])
    pos = [float(z.real) for z in roots if z.real > 1e-9 and abs(z.imag) < 1e-9]
    return max(pos) if pos else None


def _pitch_jacobian():
    """The q_w and q rows of :func:`~autopilot.models.ideal_aircraft.direct_system` linearized in (q_w, q) at wings
    level (p = phi = 0), derived from the system (not retyped) and compiled once (disk-cached):
    ``fn(*params) -> [J00, J01, J10, J11]`` (params in the system's order)."""
    from autopilot.theory.codecache import compiled

    def build():
        import sympy as sp

        from autopilot.models import ideal_aircraft

        system = ideal_aircraft.direct_system()
        q_w, q, p, phi = system.states[:4]
        J = system.f[:2, :].jacobian([q_w, q]).subs({p: 0, phi: 0})
        return sp.lambdify(list(system.params), [J[0, 0], J[0, 1], J[1, 0], J[1, 1]], modules="math")

    return compiled("direct_pitch_jacobian", (), build)


def model_pitch_poles(c: IdealConstants) -> tuple[complex, complex]:
    """The model's own pitch (short-period) poles at trim, 1/s: the eigenvalues of the (q_w, q) rows of the direct
    system at wings level, ``[[-Z_alpha, Z_alpha], [Mbar_qw, Mbar_q]]`` (Eq. 16 without Z_de). A statically
    unstable airframe has a real pair, one of them positive (XB-70 at 35000 ft / 230 KCAS: +0.78 and -8.80 1/s,
    the linearized JSBSim airframe's +0.786 and -8.796)."""
    fn, names = _pitch_jacobian(), _generic()[1]
    cd = c.as_dict()
    J = np.array(fn(*(float(cd[n]) for n in names)), dtype=float).reshape(2, 2)
    return tuple(complex(z) for z in np.linalg.eigvals(J))  # type: ignore[return-value]


AIRFRAME_MIN_REAL_FRACTION = 0.1
""":func:`airframe_error_poles`: a reflected pitch pole's real part is at most ``-fraction x omega`` (an airframe
near neutral static stability has a pitch pole near 0, which the error dynamics cannot keep)."""


def airframe_error_poles(c: IdealConstants, omega_rad_s: float) -> tuple[complex, ...]:
    """Gamma error poles (Eq. 15's four with the integrator, :attr:`DirectGains.gamma_error_poles`) that leave the
    airframe's pitch dynamics as they are, reflected into the left half plane:
    the model's pitch poles (:func:`model_pitch_poles`) with their real parts made negative (an unstable pole at its
    mirror image), and a double real pole at ``-omega`` for the flight path and its integrator.

    Why (issue 13, the XB-70). With the loop broken at the elevator input the law is a state feedback on the
    airframe, and its return difference is ``1 + L = det(closed loop) / det(open loop)``; with these poles, on the
    model, the stable pitch pole cancels and the mirrored one is an all-pass factor, so
    ``|1 + L| = |(s + omega)^2 / s^2| >= 1``: at least 60 deg (the linear-quadratic regulator's guarantee, whose
    expensive-control limit the mirror image is). What the model leaves out is the elevator's direct lift (Z_de, the
    right-half-plane zero of the flight path, XB-70 7.0 1/s), which acts through the law's flight-path and integral
    feedback. The pitch-rate gain (the loop's high-frequency gain, the crossover) is set by the sum of the poles, the
    flight-path and integral gains by their products: a fixed pattern of the same sum (a four-fold pole) re-places
    the airframe's fast pitch-damping pole (-8.8 1/s) among slow ones and feeds the flight path back 2.4 times and
    its integral 4.8 times as hard (XB-70, omega 2), so the zero costs more phase at the crossover. Measured
    (``autopilot margins``, XB-70 at 35000 ft / 230 KCAS, the 2-s alpha_dot blend): the best fixed pattern 34.1 deg
    at 5.2 rad/s; this one 54.3 deg at 5.6 rad/s (omega 2.82), 55-56 deg for omega 1.0-2.5."""
    poles = []
    for z in model_pitch_poles(c):
        re = -max(abs(z.real), AIRFRAME_MIN_REAL_FRACTION * omega_rad_s)
        poles.append(complex(re, z.imag))
    return tuple(poles) + (complex(-omega_rad_s), complex(-omega_rad_s))


# ---------------------------------------------------------------------------------------------- gain scheduling
@functools.lru_cache(maxsize=16)
def _parametric(gamma_abc: tuple[float, float, float], psi_abc: tuple[float, float, float]):
    """Eq. 14 of :func:`~autopilot.models.ideal_aircraft.direct_system` with the ideal constants as run-time
    arguments: ``fn(*x, *v, *params)`` (params in the order of the system's parameters). Cached on disk
    (:mod:`autopilot.theory.codecache`: a compiled row, which the C step translates)."""
    from autopilot.theory.codecache import compiled, stored

    def build():
        import sympy as sp

        an = _analysis()
        (a1, b1, c1), (a2, b2, c2) = gamma_abc, psi_abc
        law = an.control_law(K=[[-a1, -b1, -c1], [-a2, -b2, -c2]], Lambda=[a1, a2])
        args = list(an.system.states) + list(law.commands) + list(an.system.params)
        return sp.lambdify(args, list(law.expr), modules="math", cse=True)

    def names():
        return [s.name for s in _analysis().system.params]

    return (compiled("direct_law_parametric", (tuple(gamma_abc), tuple(psi_abc)), build),
            tuple(stored("direct_law_parametric_params", (), names)))


class Schedule:
    """Identified derivatives at several altitudes (one speed), linearly interpolated in altitude.

    Parameters
    ----------
    points : sequence of (altitude_ft, Derivatives)
        At least two, distinct altitudes; all with the same rudder form (:func:`choose_rudder`).

    :meth:`at` returns the law's and the rudder's parameter tuples at an altitude (clamped to the grid's range),
    so a scheduled law evaluates with the derivatives of where the aircraft is. The tables are tuples of floats and
    :meth:`at` is plain arithmetic over them (its loops run over the grid, whose size the instance fixes), so the
    fused law step inlines it and the C step translates it (:func:`autopilot.theory.fuse.fuse` unrolls the loops).
    """

    def __init__(self, points: Sequence[tuple[float, Derivatives]], rudder_form: str, law_param_names: Sequence[str]):
        from autopilot.laws.direct import sideslip_rudder

        pts = sorted((float(h), d) for h, d in points)
        if len(pts) < 2 or any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise UserInputError("a schedule needs at least two points at distinct altitudes")
        self.altitudes_ft = tuple(h for h, _ in pts)
        form = "yaw-moment" if rudder_form in ("yaw-moment-pid", "none") else "A4"
        law_rows, rud_rows = [], []
        for _h, d in pts:
            c = d.ideal(rudder=form).as_dict()
            law_rows.append(tuple(float(c[n]) for n in law_param_names))
            rv = sideslip_rudder.param_values(d)
            rud_rows.append(tuple(rv[n] for n in sideslip_rudder._PARAM_NAMES) + (rv["g_over_V"],))
        self.law_rows = tuple(tuple(float(v) for v in row) for row in law_rows)
        self.rudder_rows = tuple(tuple(float(v) for v in row) for row in rud_rows)

    @classmethod
    def from_file(cls, path, rudder_form: str, law_param_names: Sequence[str]) -> Schedule:
        """From an identification file with several ``points`` (``autopilot identify`` on a grid)."""
        from autopilot.files import read_data_file

        data = read_data_file(path, "derivative file")
        pts = [(float(p["altitude_ft"]), Derivatives.load(path, point=i)) for i, p in enumerate(data["points"])]
        return cls(pts, rudder_form, law_param_names)

    def at(self, altitude_ft: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(law parameters, rudder parameters)`` linearly interpolated at ``altitude_ft`` (clamped to the grid):
        on the segment ``[h_i, h_i+1]`` with ``h_i <= h`` (the last segment from its lower end up),
        ``(1 - w) row_i + w row_i+1``, ``w = (h - h_i) / (h_i+1 - h_i)``."""
        hs, law_rows, rud_rows = self.altitudes_ft, self.law_rows, self.rudder_rows
        n_law, n_rud = len(law_rows[0]), len(rud_rows[0])
        h = min(max(altitude_ft, hs[0]), hs[-1])
        h0, h1, law0, law1, rud0, rud1 = hs[0], hs[1], law_rows[0], law_rows[1], rud_rows[0], rud_rows[1]
        for i in range(1, len(hs) - 1):
            if h >= hs[i]:
                h0, h1, law0, law1, rud0, rud1 = hs[i], hs[i + 1], law_rows[i], law_rows[i + 1], rud_rows[i], \
                    rud_rows[i + 1]
        w = (h - h0) / (h1 - h0)
        law = tuple((1.0 - w) * law0[k] + w * law1[k] for k in range(n_law))
        rud = tuple((1.0 - w) * rud0[k] + w * rud1[k] for k in range(n_rud))
        return law, rud


class ScheduledDirectAutopilot(DirectAutopilot):
    """:class:`DirectAutopilot` whose ideal constants and rudder derivatives follow the altitude (gain scheduling).

    The poles stay those designed at ``nominal`` (the first flight condition); the model the law inverts is
    interpolated from ``points`` (see :class:`Schedule`). :meth:`step_at` is pure like :meth:`step`.
    """

    def __init__(self, nominal: Derivatives, points: Sequence[tuple[float, Derivatives]], **kwargs):
        super().__init__(nominal, **kwargs)
        g, p = self._g, self._p
        self._pfn, names = _parametric((g.a, g.b, g.c), (p.a, p.b, p.c))
        self.schedule = Schedule(points, self.rudder_choice.form, names)
        self._gV_index = names.index("g_over_V")
        if self.rudder_choice.form == "yaw-moment-pid":
            from autopilot.laws.direct import sideslip_rudder

            self._rfn, self._rk_int, self._rk0 = sideslip_rudder.parametric_fn(tuple(kwargs.get(
                "rudder_poles", RUDDER_POLES)))

    def step_at(self, s: Snapshot, state: Sequence[float], gamma_cmd_rad: float, psi_cmd_rad: float,
                altitude_ft: float) -> DirectOutput:
        """:meth:`DirectAutopilot.step` with the derivatives interpolated at ``altitude_ft``."""
        de, da, dr, n, gm, pm, state_dot = self.core(s.q_w_rad_s, s.q_rad_s, s.p_rad_s, s.r_rad_s, s.phi_rad,
                                                     s.beta_rad, s.gamma_rad, s.psi_rad, state, gamma_cmd_rad,
                                                     psi_cmd_rad, self.schedule.at(altitude_ft))
        return DirectOutput(elevator_rad=de, aileron_rad=da, rudder_rad=dr, n_rad_s=n, gamma_ref_rad=gm,
                            psi_ref_rad=pm, state_dot=state_dot)
