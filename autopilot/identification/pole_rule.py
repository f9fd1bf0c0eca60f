"""The gamma error poles of an aircraft without a project configuration, chosen at identification time by the
elevator loop's stability margins at trim.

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

**The rule** (:func:`choose_gamma_radius`). The aircraft's own loop at trim (the airframe linearized through
JSBSim as ``autopilot margins`` does, :mod:`autopilot.margins.loop`, and the law as it would fly) is evaluated for
gamma error-pole scales ``omega_g`` from the default ``clip(0.4 z, 1.5, 6)`` rad/s
(:data:`autopilot.host.wiring.DISCOVERED_GAMMA_ZERO_FRACTION`) down in steps of :data:`RADIUS_RATIO` (to
:data:`N_DOWN` steps): the first that meets :data:`REQUIREMENTS` in the elevator loop (gain margin both ways, phase
margin and delay margin; the others closed) is taken; if none does, the scales above the default up to
``min(6, z / 2)`` (the bandwidth limit of a RHP zero) in the same steps; if still none does, the first in that order
that keeps 6 dB and 45 deg (the delay margin then set by what the poles do not move), else the one with the largest
phase margin among those keeping +-6 dB (among all if none does; ties: the nearest to the default). Measured on the
f22 (z = 29.9 1/s, elevator crossover 4.5 omega_g; PM deg, gain-reduction margin dB): 6 rad/s 20.6 deg, 17 dB;
3.19 40.0, 9.5; 2.32 45.0, 6.5; 2.09 45.8, 5.5; 1.88 46.1, 5.0. A scale, not a fraction of z: the MD11 (z = 3.3 1/s) sat on the
1.5 rad/s floor of the fraction rule (14.6 deg at every fraction up to 0.45; 47.8 deg at 1.0 rad/s), the f22 (z =
29.9) on its 6 rad/s cap (crossover 27 rad/s, 20.6 deg; 2 rad/s: 46.0 deg). Tolerance: the scale is resolved to
:data:`RADIUS_RATIO` (10 %); the margins are those of the margins tool's discrete model, computed here without
python-control (numpy: the frequency response at :data:`N_OMEGA` frequencies, the gain margins by the closed loop's
eigenvalues at the gains of :data:`GAIN_CHECKS`), so that a flight does not depend on that extra; ``autopilot
margins`` (python-control) reports the same loop. Where the loop at trim cannot be modelled (a governed turboprop's
engine, :func:`autopilot.margins.loop.linearize_plant`) or is unstable at every scale, the default stays and the
reason is recorded.

The choice is stored with the identified derivatives (``meta["gamma_error_radius_rad_s"]``, ``meta["pole_rule"]``),
which :func:`autopilot.host.wiring.discovered_direct_base` reads. Layering: the host's ``flight.prepare`` calls
this module (lazily) when it identifies an aircraft nobody configured, as it already called ``identify``: an
upward call (host -> identification -> margins) kept because the plugin and ``prepare`` identify on demand; the
host reads only the stored choice.
"""

from __future__ import annotations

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


def _elevator_margins(loop) -> dict[str, float]:
    """Phase margin (deg, the smallest over the gain crossovers), delay margin (s) and whether the closed loop
    is stable at trim and at every gain of :data:`GAIN_CHECKS` in the elevator channel (the others closed)."""
    from autopilot.margins.analysis import _freqresp, default_omega, is_stable

    if not is_stable(loop, loop.A_closed):
        return {"stable": False, "phase_margin_deg": -math.inf, "delay_margin_s": 0.0, "gain_ok": False}
    gain_ok = True
    for k in GAIN_CHECKS:
        g = np.ones(4)
        g[0] = k
        if not is_stable(loop, loop.closed_with(g)):
            gain_ok = False
            break
    omega = default_omega(loop.dt_s, n=N_OMEGA)
    A = loop.Ag + loop.Bg[:, 1:] @ loop.Cg[1:]
    L = -_freqresp(loop, loop.Bg[:, [0]], loop.Cg[[0]], A, omega)[:, 0, 0]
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


def choose_gamma_radius(plan, fdm, derivatives, source: str = "identified",
                        choice: str | None = None) -> tuple[float | None, str]:
    """The gamma error poles' scale for ``plan`` on ``fdm`` with ``derivatives`` (module docstring), rad/s, and a
    one-line record of the choice. None where the rule does not apply (the two-loop law flies, or a configured
    aircraft) or cannot be evaluated (the record says why). The FDM is left trimmed at the plan's condition."""
    from autopilot.host import flight, wiring
    from autopilot.host.selection import select_inner_loop
    from autopilot.laws.direct.law import rhp_zero
    from autopilot.laws.direct.six_dof import HostDirectAutopilot
    from autopilot.margins.loop import build_loop, linearize_law, linearize_plant, trim_snapshot_commands

    table = {k: v for k, v in dict(plan.autopilot).items() if k != "inner_loop"}
    choice = choice or wiring.inner_loop_of(plan)  # the resolved choice (--inner-loop, aircraft table) if given
    if choice == "paper" or (choice == "auto" and select_inner_loop(derivatives, "auto", warn=False)
                             .representation != "direct"):
        return None, "pole rule: not the direct law"
    base = wiring.discovered_direct_base(derivatives)
    if base is None:
        return None, "pole rule: a configured aircraft"
    cfg = wiring.direct_config(table, base)
    host = flight.prepare(plan, fdm=fdm, law_factory=wiring.factory(cfg), derivatives=(derivatives, source),
                          control_units=("rad", NORM_POSITION))
    try:
        plant = linearize_plant(host)
    except UserInputError as exc:
        return None, f"pole rule: no loop model at trim ({exc})"
    g0, p0 = trim_snapshot_commands(host)
    law0 = getattr(host.law, "inner", host.law)
    order, default = candidate_radii(rhp_zero(law0.law.constants))

    def evaluate(w: float) -> dict[str, Any]:
        law = HostDirectAutopilot(derivatives, law0.trim, law0.limits, dataclasses.replace(cfg, gamma_radius_rad_s=w))
        law = flight.with_guidance(law, plan, fdm, law0.trim.psi_rad)
        lm = linearize_law(law, plant.s0, g0, p0)
        return _elevator_margins(build_loop(plant, lm, plan.controller_every))

    tried: dict[float, dict[str, Any]] = {}
    pick, how = None, "meets 6 dB / 45 deg / 0.1 s"
    for w in order:
        tried[w] = evaluate(w)
        if _meets(tried[w]):
            pick = w
            break
    if pick is None:
        stable = {w: m for w, m in tried.items() if m["stable"]}
        if not stable:
            return None, "pole rule: the closed loop at trim is unstable at every scale"
        both = [w for w in order if w in stable and stable[w]["gain_ok"]
                and stable[w]["phase_margin_deg"] >= REQUIREMENTS["phase_margin_deg"]]
        if both:
            # the delay margin is out of reach (set by what the poles do not move): keep 6 dB / 45 deg
            pick, how = both[0], "meets 6 dB / 45 deg, no scale 0.1 s"
        else:
            # none keeps 45 deg: the largest phase margin among those keeping +-6 dB (the gain margin is not traded
            # for phase), else among all; equal ones (a radius the loop does not feel) go to the nearest the default
            pool = {w: m for w, m in stable.items() if m["gain_ok"]} or stable
            best = max(m["phase_margin_deg"] for m in pool.values())
            pick = min((w for w, m in pool.items() if m["phase_margin_deg"] >= best - PM_TIE_DEG),
                       key=lambda w: abs(math.log(w / default)))
            how = "largest phase margin, none meets 45 deg"
    m = tried[pick]
    return pick, (f"pole rule: gamma error poles at {pick:.3g} rad/s (default {default:.3g}; {how} in the elevator "
                  f"loop: PM {m['phase_margin_deg']:.1f} deg, delay margin {m['delay_margin_s']:.3f} s, +-6 dB "
                  f"{'stable' if m['gain_ok'] else 'not stable'}; {len(tried)} tried)")


def with_pole_choice(plan, fdm, derivatives, source: str = "identified", choice: str | None = None):
    """``derivatives`` with the rule's choice in ``meta`` (``gamma_error_radius_rad_s`` where it applies,
    ``pole_rule`` always): what :func:`autopilot.host.wiring.discovered_direct_base` reads."""
    w, record = choose_gamma_radius(plan, fdm, derivatives, source, choice)
    meta = dict(derivatives.meta)
    meta["pole_rule"] = record
    if w is not None:
        meta["gamma_error_radius_rad_s"] = float(w)
    return dataclasses.replace(derivatives, meta=meta)
