"""The law shape of an aircraft without a project configuration (the gamma error poles' scale and pattern, the
alpha_dot source, the psi error poles, the autothrottle's PI, the paper's or the direct law), chosen at
identification time by the stability margins at trim.

Why. The direct law's gamma error poles sit at ``fraction x z`` (``z`` the right-half-plane zero of the exact
elevator -> q_w map, :meth:`autopilot.laws.direct.law.DirectGains.for_aircraft`); aircraft without a configuration
flew a fixed 0.4 (issue 10's gamma/bank target on the DHC6 and pa28). With the loop broken at the elevator and the
others closed, the return ratio is about ``(c s^3 + b s^2 + a s + k) / s^4`` of the error polynomial, so it crosses
over near ``c``, the sum of the four poles: 3.4 x 0.4 z = 1.36 z, beyond the zero. Measured (``autopilot margins``
at the fleet cruise, one term changed at a time; elevator PM deg at w_c rad/s):

==========================  ==============  ==============  ==============  ==============  ===============
term                        A320 30k/300    global5000      fokker100       c172r 5k/85     pa28 5k/105
==========================  ==============  ==============  ==============  ==============  ===============
fraction 0.4 (as flown)     30.8 @ 10.0     23.6 @ 10.5     22.7 @ 7.2      39.7 @ 13.9     27.8 @ 2.4
elevator lift out of plant  61.6 @ 11.7     56.9 @ 11.9     58.8 @ 7.3      57.1 @ 16.3     20.2 @ 3.4
alpha_dot measured          59.7 @ 8.9      44.0 @ 8.6      38.1 @ 6.4      55.5 @ 12.1     26.8 @ 2.3
controller frame halved     35.2 @ 9.9      27.9 @ 10.3     25.3 @ 7.1      45.8 @ 13.7     28.5 @ 2.4
autothrottle off            unstable        23.5 @ 10.5     unstable        39.7 @ 13.9     27.9 @ 2.4
fraction 1/3                46.0 @ 8.6      36.5 @ 8.8      35.1 @ 5.7      54.2 @ 11.0     21.0 @ 2.0
fraction 0.5                7.3             2.8             1.5             33.8            39.9 @ 3.2
==========================  ==============  ==============  ==============  ==============  ===============

So on the jets and the c172r the elevator's direct lift (the RHP zero the law leaves out, Z_de) costs 17-36 deg at a
crossover of 1.0-1.2 z, the lift-model alpha_dot's 0.1-s blend 15-29 deg, the frame 3-6 deg, the engine nothing
(without the autothrottle the A320 and fokker100 drift away slowly: unstable at trim); slower poles restore it.
The pa28 is the other way round: its short period (-2.6 +- 7.5j 1/s, damping 0.33) sits at its zero (z = 7.8 1/s),
the return ratio loops around -1 between 5 and 8 rad/s (three gain crossovers) and slower poles lose margin (0.25:
-8.6 deg); faster ones gain it. No fixed fraction serves both, hence the rule.

**The rule** (:func:`choose_gamma_radius`; issue 13: from "choose a radius" to "choose the law's shape by the
margins at trim"). The aircraft's own loop at trim (the airframe linearized through JSBSim as ``autopilot margins``
does, :mod:`autopilot.margins.loop`, and the law as it would fly) is evaluated for a few structured candidates, in
a fixed order, each scored by its margins; the first that meets the requirement is taken, so an aircraft the former
rule already served keeps its law unchanged:

1. *The gamma channel's shape, by the elevator loop.* For each (gamma error-pole pattern, alpha_dot source) of
   :data:`LONGITUDINAL_SHAPES` (the law's pattern, a four-fold real pole, two pairs at damping 0.55; the lift
   model's blended alpha_dot, then JSBSim's measured one, then the lift model over 2 s; last the airframe pattern,
   :data:`AIRFRAME`), the scales ``omega_g`` from the default
   ``clip(0.4 z, 1.5, 6)`` rad/s (:data:`autopilot.host.wiring.DISCOVERED_GAMMA_ZERO_FRACTION`) down in steps of
   :data:`RADIUS_RATIO` (to :data:`N_DOWN` steps), then above it up to ``min(6, z / 2)`` (the bandwidth limit of a
   RHP zero): the first whose elevator loop (the others closed) meets :data:`REQUIREMENTS` (gain margin both ways,
   phase margin, delay margin). If none does, the first in that order that keeps 6 dB and 45 deg, else the one
   with the largest phase margin among those keeping +-6 dB (ties: the first shape, the scale nearest the default;
   where none keeps +-6 dB, among the first shape's radii only: no law change where nothing is gained, the Camel).
2. *The psi channel's error poles, by every loop.* Where the shape of 1 leaves any loop or the all-loop delay
   margin short, the default psi error poles scaled by :data:`PSI_SCALES` (1 down to 0.5, then 1.25 and 1.5 within the rudder's
   coordination limit): the first meeting
   every requirement, else the best by :func:`_score` (ties: the larger scale).
3. *The autothrottle's PI, by the throttle loop*, where it misses 45 deg or 6 dB: :data:`AUTOTHROTTLE_GAINS`.
4. *The law.* Where the zero-dynamics selection would fly the paper's two loops (stable Eq. 21 zero dynamics: the
   c310), their margins at trim against the shaped direct law's: the direct law flies where it meets more of the
   nine requirements (``meta["inner_loop"] = "direct"``, read by :func:`autopilot.host.wiring.selecting_factory`).

Measured (``autopilot margins --fleet``, 36 analysable flying aircraft at their cruise; before: the radius alone):
every loop >= 6 dB 34 -> 36, >= 45 deg 22 -> 35, all-loop delay margin >= 0.1 s 25 -> 35, all three 16 -> 34
(README, ``autopilot margins``, with the flights). Why each shape: the pa28's short period sits at its zero, and a
four-fold real pole reaches 45 deg where no radius of the default pattern does (elevator 39.1 -> 47.6 deg; also
Boeing314, F4N, f15, L410, T37, whose elevator's lift costs 12-23 deg at the crossover); the fast-rolling aircraft
(A4, dr1, OV10, pc7, pogo, t6texan2, f22) cross over in the aileron loop at 15-20 rad/s, near the sum of the psi
error poles, where 0.1 s is 86-115 deg (psi x 0.5-0.8: 0.052-0.074 s -> 0.101-0.123 s); the
DHC6's aileron loop crosses over at 1.9 rad/s (psi x 1.25: 39.7 -> 46.2 deg); the c172r's and dr1's throttle loops
cross at 0.4 rad/s next to their engines' lag (lower PI gains: 43.6 -> 48.3, 29.4 -> 49.8 deg); the f22's elevator
loop needs the measured alpha_dot; the Concorde's the lift model over 2 s (20.7 -> 49.1 deg); the c310 flies the
direct law (the paper's elevator loop 33.7 deg, all loops 0.057 s); the XB-70 (statically unstable in pitch at
its cruise, pitch poles +0.78 and -8.80 1/s, its zero at 7.0 1/s: 34.1 deg at best with every fixed pattern) the
airframe pattern (:data:`AIRFRAME`: 54.3 deg, all loops 0.149 s). Not the rule's: c172x (configured).

Tolerances: the scale is resolved to :data:`RADIUS_RATIO` (10 %), the psi scale to 0.1; the margins are those of the
margins tool's discrete model, computed here without python-control (numpy: the frequency response at
:data:`N_OMEGA` frequencies, the gain margins by the closed loop's eigenvalues at the gains of :data:`GAIN_CHECKS`,
the all-loop delay margin by :func:`autopilot.margins.analysis.common_delay_margin`), so that a flight does not
depend on that extra; ``autopilot margins`` (python-control, 400 frequencies) reports the same loop (phase margins
within 1 deg). Deterministic (a fixed order, no random search) and cached on disk with the derivatives' values as
the key (:func:`with_pole_choice`). Not scored here: a calm turn90's gamma/bank (issue 10's 0.002): the fleet run
checks it (README). Where the loop at trim cannot be modelled (a governed turboprop's engine,
:func:`autopilot.margins.loop.linearize_plant`) or is unstable at every scale, the default stays and the reason is
recorded.

The choice is stored with the identified derivatives (``meta["gamma_error_radius_rad_s"]``, the shape's keys of
:func:`_shape_meta`, ``meta["pole_rule"]``), which :func:`autopilot.host.wiring.discovered_direct_base` reads. Layering: the host's ``flight.prepare`` reaches
this module, when it identifies an aircraft nobody configured, only through the derivatives provider handed in from
above (:mod:`autopilot.host.derivatives_provider`; the default, :mod:`autopilot.identification.provider`'s with
:func:`with_pole_choice` injected, is registered by ``autopilot/__init__.py``): the host imports neither
identification nor the margins and reads only the stored choice, and identification does not import this module
(the arrows: margins -> identification -> host).
"""

from __future__ import annotations

import functools

import dataclasses
import math
from typing import Any

import numpy as np

from autopilot.conventions import NORM_POSITION
from autopilot.errors import UserInputError

RADIUS_RATIO = 0.9
"""Ratio of neighbouring candidate scales (the rule's resolution: 10 % of the radius)."""

N_DOWN = 12
"""Candidate scales below the default: down to ``RADIUS_RATIO ** N_DOWN`` = 0.28 of it."""

REQUIREMENTS: dict[str, float] = {"gain_margin_db": 6.0, "phase_margin_deg": 45.0, "delay_margin_s": 0.1}
"""What the elevator loop must keep (MIL-F-9490D's 6 dB / 45 deg and the issue's 0.1 s)."""

GAIN_CHECKS: tuple[float, ...] = tuple(float(10 ** (k / 40.0)) for k in (-12, -9, -6, -3, 3, 6, 9, 12))
"""Elevator-loop gains at which the closed loop must stay stable: +-6 dB in 1.5-dB steps (the gain margin)."""

N_OMEGA = 300
"""Frequencies of the rule's frequency response (log-spaced up to the frame's Nyquist frequency)."""

PM_TIE_DEG = 0.05
"""Phase margins within this of the largest count as equal (the scale nearest the default is taken)."""


def _loop_margins(loop, i: int) -> dict[str, float]:
    """Phase margin (deg, the smallest over the gain crossovers), delay margin (s) and whether the closed loop
    is stable at trim and at every gain of :data:`GAIN_CHECKS` in loop ``i`` (0 elevator, 1 aileron, 2 rudder,
    3 throttle; the others closed)."""
    from autopilot.margins.analysis import _freqresp, default_omega, is_stable

    if not is_stable(loop, loop.A_closed):
        return {"stable": False, "phase_margin_deg": -math.inf, "delay_margin_s": 0.0, "gain_ok": False}
    gain_ok = True
    for k in GAIN_CHECKS:
        g = np.ones(4)
        g[i] = k
        if not is_stable(loop, loop.closed_with(g)):
            gain_ok = False
            break
    omega = default_omega(loop.dt_s, n=N_OMEGA)
    J = [j for j in range(4) if j != i]
    A = loop.Ag + loop.Bg[:, J] @ loop.Cg[J]
    L = -_freqresp(loop, loop.Bg[:, [i]], loop.Cg[[i]], A, omega)[:, 0, 0]
    mag = np.log(np.abs(L))
    pms, dms = [], []
    for j in np.nonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]:
        f = mag[j] / (mag[j] - mag[j + 1])
        w = math.exp(math.log(omega[j]) + f * (math.log(omega[j + 1]) - math.log(omega[j])))
        dph = (np.angle(L[j + 1]) - np.angle(L[j]) + math.pi) % (2 * math.pi) - math.pi
        ph = np.angle(L[j]) + f * dph
        pm = 180.0 - abs(math.degrees((ph + math.pi) % (2 * math.pi) - math.pi))
        pms.append(pm)
        dms.append(math.radians(pm) / w)
    return {"stable": True, "phase_margin_deg": min(pms) if pms else math.inf,
            "delay_margin_s": min(dms) if dms else math.inf, "gain_ok": gain_ok}


def _elevator_margins(loop) -> dict[str, float]:
    """:func:`_loop_margins` of the elevator loop."""
    return _loop_margins(loop, 0)


def _all_loops_delay_s(loop) -> float:
    """The delay margin with the same delay in every loop, s, as ``autopilot margins`` computes it
    (:func:`autopilot.margins.analysis.common_delay_margin`, at the rule's :data:`N_OMEGA` frequencies)."""
    from autopilot.margins.analysis import _freqresp, common_delay_margin, default_omega

    omega = default_omega(loop.dt_s, n=N_OMEGA)
    L_w = -_freqresp(loop, loop.Bg, loop.Cg, loop.Ag, omega)
    return common_delay_margin(loop, L_w, omega)[0]


def _meets(m: dict[str, float]) -> bool:
    return (m["stable"] and m["gain_ok"] and m["phase_margin_deg"] >= REQUIREMENTS["phase_margin_deg"]
            and m["delay_margin_s"] >= REQUIREMENTS["delay_margin_s"])


def candidate_radii(rhp_zero_1_s: float | None) -> tuple[tuple[float, ...], float]:
    """The scales the rule tries, in its order, and the default one (module docstring), rad/s."""
    from autopilot.host.wiring import DISCOVERED_GAMMA_ZERO_FRACTION

    if rhp_zero_1_s is None:
        default, top = 4.0, 6.0
    else:
        default = min(6.0, max(1.5, DISCOVERED_GAMMA_ZERO_FRACTION * rhp_zero_1_s))
        top = min(6.0, 0.5 * rhp_zero_1_s)
    down = [default * RADIUS_RATIO ** k for k in range(N_DOWN + 1)]
    up, w = [], default / RADIUS_RATIO
    while w <= top + 1e-9:
        up.append(w)
        w /= RADIUS_RATIO
    return tuple(down + up), default


GAMMA_PATTERNS: dict[str, tuple[complex, ...]] = {
    "pattern": (complex(-0.95, 0.35), complex(-0.95, -0.35), complex(-0.75, 0.95), complex(-0.75, -0.95)),
    "real4": (complex(-1.0), complex(-1.0), complex(-1.0), complex(-1.0)),
    "pairs-0.55": (complex(-0.55, 0.835), complex(-0.55, -0.835), complex(-0.55, 0.835), complex(-0.55, -0.835)),
}
"""Gamma error-pole patterns the rule tries, scaled by ``omega_g``: the law's default (``pattern``, damping about
0.62 and 0.94, :data:`autopilot.laws.direct.law._PATTERN4`), a four-fold real pole (the psi channel's: the largest
integral gain for a given sum of the poles, so the crossover for a given low-frequency gain), and two pairs at damping
0.55 (the f16's configured shape: the smallest sum of the poles, so the lowest crossover, for a given radius)."""

ALPHA_DOT_SOURCES: dict[str, tuple[str, float | None]] = {
    "blend": ("blend", None), "measured": ("measured", None), "blend-2s": ("blend", 2.0)}
"""The alpha_dot sources the rule tries: (``DirectHostConfig.alpha_dot``, ``alpha_blend_tau_s``; None: the default
0.1 s). ``blend-2s``: the lift model corrected by the measured alpha over 2 s (the robust configuration's filter)."""

AIRFRAME = "airframe"
"""The gamma error-pole pattern that keeps the airframe's pitch poles, the unstable one mirrored, and a double real
pole at ``omega_g`` (:func:`autopilot.laws.direct.law.airframe_error_poles`; not a fixed unit pattern, so not in
:data:`GAMMA_PATTERNS`)."""

LONGITUDINAL_SHAPES: tuple[tuple[str, str], ...] = (
    ("pattern", "blend"), ("real4", "blend"), ("pairs-0.55", "blend"),
    ("pattern", "measured"), ("real4", "measured"), ("pairs-0.55", "measured"),
    ("pattern", "blend-2s"), ("real4", "blend-2s"), ("pairs-0.55", "blend-2s"),
    (AIRFRAME, "blend-2s"), (AIRFRAME, "blend"), (AIRFRAME, "measured"))
"""(gamma pattern, alpha_dot source of :data:`ALPHA_DOT_SOURCES`) in the order tried, each over the radii of
:func:`candidate_radii`; the first whose elevator loop meets :data:`REQUIREMENTS` is taken. The discovered
aircraft's alpha_dot is the lift model's (``blend``) first, JSBSim's measured ``aero/alphadot-rad_sec`` second: it
carries every surface's lift within the frame (the OV10's elevator chattered at 27 Hz with it), which the gain checks
at +-6 dB see; the lift model over 2 s last. Then the airframe pattern (:data:`AIRFRAME`, issue 13: the XB-70, whose
unstable pitch the fixed patterns re-place), appended so that no aircraft an earlier shape serves changes; its
alpha_dot over 2 s first (above 0.5 rad/s the law's q_w is then the lift model's, without the elevator's direct
lift, the right-half-plane zero: XB-70 55.6 deg against 40 with the 0.1-s blend at a 1.5 rad/s double pole)."""

PSI_SCALES: tuple[float, ...] = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 1.25, 1.5)
"""Psi error poles (the default choice's, :meth:`autopilot.laws.direct.law.DirectGains.for_aircraft`) scaled by these,
in this order: the aileron loop's crossover is about the sum of those poles less the roll damping the inversion
cancels, and the all-loop delay margin of the fast-rolling aircraft is set there (slower poles); an aircraft whose
aileron loop crosses over low (DHC6, 1.9 rad/s) needs faster ones. Faster only within the coordination limit
(:data:`autopilot.laws.direct.law.COORDINATED_ROLL_ERROR` x the roll rate the rudder coordinates)."""

AUTOTHROTTLE_GAINS: tuple[tuple[float, float], ...] = ((0.03, 0.003), (0.02, 0.002), (0.015, 0.0015), (0.01, 0.001))
"""The autothrottle's PI (throttle per ft/s, per ft) in the order tried where the throttle loop misses 45 deg: the
direct law's default first, then lower gains with the same integrator zero (0.1 rad/s): the crossover falls away from
an engine's lag."""


def _shape_meta(pattern: str, alpha_dot: str, w: float, psi_poles=None, autothrottle=None,
                constants=None) -> dict[str, Any]:
    """The ``meta`` keys of one candidate shape (what :func:`autopilot.host.wiring.discovered_direct_base` reads);
    ``constants`` (the law's :class:`~autopilot.models.derivatives.IdealConstants`): needed by :data:`AIRFRAME`."""
    meta: dict[str, Any] = {"gamma_error_radius_rad_s": float(w), "gamma_error_pattern": pattern}
    source, tau = ALPHA_DOT_SOURCES[alpha_dot]
    if source != "blend":
        meta["alpha_dot"] = source
    if tau is not None:
        meta["alpha_blend_tau_s"] = float(tau)
    if pattern == AIRFRAME:
        from autopilot.laws.direct.law import airframe_error_poles

        if constants is None:
            raise ValueError("the airframe pattern needs the law's ideal constants")
        meta["gamma_error_poles"] = [[float(z.real), float(z.imag)] for z in airframe_error_poles(constants, w)]
    elif pattern != "pattern":
        meta["gamma_error_poles"] = [[float(z.real * w), float(z.imag * w)] for z in GAMMA_PATTERNS[pattern]]
    if psi_poles is not None:
        meta["psi_error_poles"] = [[float(complex(z).real), float(complex(z).imag)] for z in psi_poles]
    if autothrottle is not None:
        meta["autothrottle_k_p_per_fps"], meta["autothrottle_k_i_per_ft"] = (float(g) for g in autothrottle)
    return meta


def _all_margins(loop) -> dict[str, Any]:
    """Every loop's :func:`_loop_margins` and the all-loop delay margin."""
    loops = [_loop_margins(loop, i) for i in range(4)]
    stable = all(m["stable"] for m in loops)
    return {"loops": loops, "delay_s": _all_loops_delay_s(loop) if stable else 0.0, "stable": stable}


def _score(full: dict[str, Any]) -> tuple[int, int, int]:
    """(every requirement met, how many of the 9 (loop gain, loop phase, all-loop delay) are met, phase met in the
    lateral loops): larger is better."""
    loops = full["loops"]
    gm = sum(bool(m["stable"] and m["gain_ok"]) for m in loops)
    pm = sum(m["phase_margin_deg"] >= REQUIREMENTS["phase_margin_deg"] for m in loops)
    dm = int(full["delay_s"] >= REQUIREMENTS["delay_margin_s"])
    return int(gm + pm + dm == 9), gm + pm + dm, pm


def _describe(full: dict[str, Any]) -> str:
    names = ("elevator", "aileron", "rudder", "throttle")
    parts = [f"{n[:3]} {m['phase_margin_deg']:.0f} deg{'' if m['gain_ok'] else ' (+-6 dB not stable)'}"
             for n, m in zip(names, full["loops"])]
    return f"{', '.join(parts)}; all loops delay {full['delay_s']:.3f} s"


RULE_VERSION = 4
"""Bumped when the rule's choices change (part of the cache key, :func:`with_pole_choice`)."""


def choose_gamma_radius(plan, fdm, derivatives, source: str = "identified",
                        choice: str | None = None) -> tuple[dict[str, Any] | None, str]:
    """The law shape for ``plan`` on ``fdm`` with ``derivatives`` (module docstring): the ``meta`` keys of the
    chosen shape (gamma error poles' scale ``gamma_error_radius_rad_s`` and pattern, alpha_dot source, psi error
    poles, autothrottle gains) and a one-line record of the choice. None where the rule does not apply (the
    two-loop law flies, or a configured aircraft) or cannot be evaluated (the record says why). The FDM is left
    trimmed at the plan's condition."""
    from autopilot.host import flight, wiring
    from autopilot.host.selection import select_inner_loop
    from autopilot.laws.direct.law import rhp_zero
    from autopilot.laws.direct.six_dof import HostDirectAutopilot
    from autopilot.margins.loop import build_loop, linearize_law, linearize_plant, trim_snapshot_commands

    table = {k: v for k, v in dict(plan.autopilot).items() if k != "inner_loop"}
    choice = choice or wiring.inner_loop_of(plan)  # the resolved choice (--inner-loop, aircraft table) if given
    if choice == "paper":
        return None, "pole rule: not the direct law"
    base = wiring.discovered_direct_base(derivatives)
    if base is None:
        return None, "pole rule: a configured aircraft"
    paper = None
    if choice == "auto" and select_inner_loop(derivatives, "auto", warn=False).representation != "direct":
        # the zero-dynamics selection flies the paper's two loops: their margins at trim, against the direct law's
        # shaped below (the direct law flies instead only where it meets more of the requirements)
        from autopilot.margins.loop import loop_at_trim

        ph = flight.prepare(plan, fdm=fdm, law_factory=wiring.selecting_factory("auto", table=dict(plan.autopilot)),
                            derivatives=(derivatives, source))
        try:
            paper = _all_margins(loop_at_trim(ph))
        except UserInputError as exc:
            return None, f"pole rule: the paper's two loops fly (no loop model at trim: {exc})"
    cfg = wiring.direct_config(table, base)
    host = flight.prepare(plan, fdm=fdm, law_factory=wiring.factory(cfg), derivatives=(derivatives, source),
                          control_units=("rad", NORM_POSITION))
    try:
        plant = linearize_plant(host)
    except UserInputError as exc:
        return None, f"pole rule: no loop model at trim ({exc})"
    g0, p0 = trim_snapshot_commands(host)
    law0 = getattr(host.law, "inner", host.law)
    c0 = law0.law.constants
    order, default = candidate_radii(rhp_zero(c0))
    psi0 = tuple(law0.law.gains.psi_error_poles)

    def loop_of(meta: dict[str, Any]):
        d = dataclasses.replace(derivatives, meta={**derivatives.meta, **meta})
        c = wiring.direct_config(table, wiring.discovered_direct_base(d))
        law = flight.with_guidance(HostDirectAutopilot(d, law0.trim, law0.limits, c), plan, fdm, law0.trim.psi_rad)
        return build_loop(plant, linearize_law(law, plant.s0, g0, p0), plan.controller_every)

    # 1. the gamma channel's shape by the elevator loop: each (pattern, alpha_dot) over the radii, in order
    tried: dict[tuple[str, str, float], dict[str, Any]] = {}
    pick, how = None, "meets 6 dB / 45 deg / 0.1 s"
    for pattern, alpha_dot in LONGITUDINAL_SHAPES:
        for w in order:
            key = (pattern, alpha_dot, w)
            tried[key] = _elevator_margins(loop_of(_shape_meta(pattern, alpha_dot, w, constants=c0)))
            if _meets(tried[key]):
                pick = key
                break
        if pick is not None:
            break
    if pick is None:
        stable = {k: m for k, m in tried.items() if m["stable"]}
        if not stable:
            return None, "pole rule: the closed loop at trim is unstable at every scale"
        both = [k for k in tried if k in stable and stable[k]["gain_ok"]
                and stable[k]["phase_margin_deg"] >= REQUIREMENTS["phase_margin_deg"]]
        if both:
            # the delay margin is out of reach (set by what the poles do not move): keep 6 dB / 45 deg
            pick, how = both[0], "meets 6 dB / 45 deg, no scale 0.1 s"
        else:
            # none keeps 45 deg: the largest phase margin among those keeping +-6 dB (the gain margin is not traded
            # for phase), else among all; equal ones go to the first tried (the default shape, nearest the default)
            # (where none keeps +-6 dB either, among the first shape's only: no law change for nothing gained)
            pool = ({k: m for k, m in stable.items() if m["gain_ok"]}
                    or {k: m for k, m in stable.items() if k[:2] == LONGITUDINAL_SHAPES[0]} or stable)
            best = max(m["phase_margin_deg"] for m in pool.values())
            pick = min((k for k, m in pool.items() if m["phase_margin_deg"] >= best - PM_TIE_DEG),
                       key=lambda k: (LONGITUDINAL_SHAPES.index(k[:2]), abs(math.log(k[2] / default))))
            how = "largest phase margin, none meets 45 deg"
    m = tried[pick]
    pattern, alpha_dot, w = pick
    # 2. the psi channel's error poles by every loop and the all-loop delay margin, 3. the autothrottle's PI
    psi_pick, at_pick = None, None
    full = _all_margins(loop_of(_shape_meta(pattern, alpha_dot, w, constants=c0)))
    n_full = 1
    if _score(full)[0] == 0:
        best = (_score(full), 1.0, full)
        # faster psi poles only within the rudder's coordination limit (what DirectGains.for_aircraft caps them at)
        from autopilot.laws.direct.law import COORDINATED_ROLL_ERROR, coordinated_roll_rate

        lr = law0.limits[2]
        p_c = coordinated_roll_rate(derivatives, min(lr.max_rad - law0.trim.rudder_rad,
                                                     law0.trim.rudder_rad - lr.min_rad))
        cap = math.inf if p_c is None else COORDINATED_ROLL_ERROR * p_c / max(abs(complex(z)) for z in psi0)
        for s in PSI_SCALES[1:]:
            if s > cap:
                continue
            f = _all_margins(loop_of(_shape_meta(pattern, alpha_dot, w, tuple(z * s for z in psi0), constants=c0)))
            n_full += 1
            if _score(f) > best[0]:
                best = (_score(f), s, f)
            if _score(f)[0]:
                break
        if best[1] != 1.0:
            psi_pick, full = best[1], best[2]
        psi_poles = None if psi_pick is None else tuple(z * psi_pick for z in psi0)
        if full["loops"][3]["phase_margin_deg"] < REQUIREMENTS["phase_margin_deg"] or not full["loops"][3]["gain_ok"]:
            for gains in AUTOTHROTTLE_GAINS[1:]:
                f = _all_margins(loop_of(_shape_meta(pattern, alpha_dot, w, psi_poles, gains, constants=c0)))
                n_full += 1
                if _score(f) > _score(full):
                    at_pick, full = gains, f
                if _score(f)[0]:
                    break
    psi_poles = None if psi_pick is None else tuple(z * psi_pick for z in psi0)
    meta = _shape_meta(pattern, alpha_dot, w, psi_poles, at_pick, constants=c0)
    if paper is not None:
        if _score(full) <= _score(paper):
            return None, (f"pole rule: the paper's two loops (the zero-dynamics selection) keep as many requirements "
                          f"as the shaped direct law: {_describe(paper)}; direct {_describe(full)}")
        meta["inner_loop"] = "direct"
    shape = (f"pattern {pattern}, alpha_dot {alpha_dot}" + ("" if psi_pick is None else f", psi x{psi_pick:g}")
             + ("" if at_pick is None else f", autothrottle {at_pick[0]:g} / {at_pick[1]:g}"))
    law = "" if paper is None else f"the direct law in place of the paper's two loops ({_describe(paper)}); "
    return meta, (f"pole rule: {law}gamma error poles at {w:.3g} rad/s (default {default:.3g}; {how} in the elevator "
                  f"loop: PM {m['phase_margin_deg']:.1f} deg, delay margin {m['delay_margin_s']:.3f} s, +-6 dB "
                  f"{'stable' if m['gain_ok'] else 'not stable'}; {len(tried)} tried); shape: {shape}; "
                  f"{'meets every target' if _score(full)[0] else 'short'}: {_describe(full)} ({n_full} checked)")


@functools.lru_cache(maxsize=1)
def _host_sources_digest() -> str:
    """Every source the rule's result can depend on above what the disk cache's own key covers (theory, models,
    laws: :func:`autopilot.theory.codecache.stored`): all of host/ (the law choice in selection.py and
    aircraft_law.py, the wiring, the FDM), margins/, identification/ and conventions.py. Read once per process.
    (Before, a hand list of nine files, without host/selection.py: review.)"""
    import hashlib
    from pathlib import Path

    pkg = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    files = [pkg / "conventions.py"] + [f for sub in ("host", "margins", "identification")
                                        for f in sorted((pkg / sub).rglob("*.py"))]
    for f in files:
        h.update(f.relative_to(pkg).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _rule_key(plan, fdm, derivatives, choice) -> str:
    """What the rule's choice depends on: its sources, the jsbsim version, the aircraft and condition, the law
    choice and table, and the identified derivatives' values."""
    import hashlib
    from importlib.metadata import version

    h = hashlib.sha256(f"{RULE_VERSION} {version('jsbsim')} {_host_sources_digest()}".encode())
    values = tuple(float(getattr(derivatives, n)) for n in derivatives.field_names())
    h.update(repr((plan.aircraft, getattr(fdm, "variant", None), plan.altitude_ft, plan.speed_kcas, plan.gamma_deg,
                   plan.heading_deg, plan.dt_s, plan.controller_every, sorted(dict(plan.autopilot).items()),
                   repr(plan.guidance), choice, values)).encode())
    return h.hexdigest()


def with_pole_choice(plan, fdm, derivatives, source: str = "identified", choice: str | None = None):
    """``derivatives`` with the rule's choice in ``meta`` (the shape's keys, :func:`_shape_meta`, where it applies;
    ``pole_rule``, the one-line record, always): what :func:`autopilot.host.wiring.discovered_direct_base` reads.
    Cached on disk (:func:`autopilot.theory.codecache.stored`) under :func:`_rule_key`: the rule is deterministic,
    and a campaign or a fleet run identifies the same aircraft at the same condition many times."""
    from autopilot.theory.codecache import stored

    def build():
        meta, record = choose_gamma_radius(plan, fdm, derivatives, source, choice)
        return {"meta": meta, "record": record}

    out = stored("pole_rule", _rule_key(plan, fdm, derivatives, choice), build)
    meta = dict(derivatives.meta)
    meta["pole_rule"] = out["record"]
    if out["meta"] is not None:
        meta.update(out["meta"])
    return dataclasses.replace(derivatives, meta=meta)
