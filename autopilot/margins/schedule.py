"""The direct law's bandwidth schedule over an envelope grid, chosen from the stability margins at its points.

Rule (:func:`derive`). Each scheduled channel (:data:`autopilot.laws.direct.pole_schedule.CHANNELS`: the gamma or
psi error poles, the sideslip rudder's poles, the autothrottle's PI) answers for the loops whose margins its
bandwidth sets (``loops``: actuator names and ``"all"``, the all-loop delay margin). Per speed of the grid (a column
of altitudes, one knot at the column's mean dynamic pressure) the channel's scale is the largest on the ladder
1, 1 - step, ... down to ``floor`` at which every point of the column meets :data:`autopilot.margins.run.REQUIREMENTS`
in those loops; channels are derived one after the other, each with the schedule found so far. Then the whole
schedule is checked at every grid point with its interpolated scales (a point between knots or off its column's
mean qbar can differ): a column whose point still misses steps down once more, until every point meets or the
floor is reached. A point that misses at the floor is reported with its shortfalls (the channel cannot fix it).

Scales above 1 are not sought: the poles at scale 1 are the aircraft's validated ones (its calm-air and Fig. 3
figures at the reference condition), the schedule only takes bandwidth out where the margins ask for it.

    autopilot margins --aircraft c172p --grid 5 --derive-schedule psi:aileron,rudder,all \
        --derive-schedule autothrottle:throttle

prints the ``[autopilot.pole_schedule]`` table for ``jsbsim_models/<aircraft>/config.toml`` and the margins of
every point with it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from autopilot.errors import TrimError, UserInputError
from autopilot.laws.direct.pole_schedule import CHANNELS, PoleSchedule
from autopilot.margins.run import REQUIREMENTS, MarginPoint, condition_plan

LOOP_NAMES: tuple[str, ...] = ("elevator", "aileron", "rudder", "throttle", "all")


def misses(point: MarginPoint, loops: tuple[str, ...]) -> list[str]:
    """The shortfalls of ``point`` (:meth:`MarginPoint.shortfalls`) in ``loops`` (``"all"``: the all-loop one)."""
    keys = tuple("all loops" if lp == "all" else lp for lp in loops)
    return [s for s in point.shortfalls() if s.split(":")[0] in keys]


@dataclass
class Derivation:
    """What :func:`derive` found."""

    aircraft: str
    schedule: PoleSchedule
    points: list[MarginPoint]
    qbar_psf: dict[tuple[float, float], float]
    failed: list[tuple[float, float, str]] = field(default_factory=list)
    evaluations: int = 0
    elapsed_s: float = 0.0


class _Evaluator:
    """Margins at grid points for a schedule table (the law exactly as ``autopilot fly`` builds it there, the
    flight file's ``pole_schedule`` over the aircraft's)."""

    def __init__(self, aircraft: str, derivatives: str = "central"):
        from autopilot.host.jsbsim_adapter import FDM

        self.aircraft = aircraft
        self.base = replace(condition_plan(aircraft), derivatives=derivatives)
        self.fdm = FDM(aircraft, dt_s=self.base.dt_s)
        self.count = 0
        self.qbar: dict[tuple[float, float], float] = {}

    def __call__(self, h: float, v: float, table: dict) -> MarginPoint:
        from autopilot.host import wiring
        from autopilot.margins.analysis import margins
        from autopilot.margins.loop import loop_at_trim

        t0 = time.perf_counter()
        ap = dict(self.base.autopilot)
        ap.update({"inner_loop": "direct", "pole_schedule": table})
        plan = replace(self.base, altitude_ft=float(h), speed_kcas=float(v), autopilot=ap,
                       name=f"schedule-{self.aircraft}")
        host = wiring.prepare(plan, fdm=self.fdm)
        self.qbar[(float(h), float(v))] = float(self.fdm.get("aero/qbar-psf"))
        loop = loop_at_trim(host)
        m = margins(loop)
        self.count += 1
        return MarginPoint(aircraft=self.aircraft, altitude_ft=float(h), speed_kcas=float(v), law=loop.law_name,
                           margins=m, loop=loop, elapsed_s=time.perf_counter() - t0)


def _table(knots: list[float], scales: dict[str, list[float]]) -> dict:
    return PoleSchedule(qbar_psf=tuple(knots), **{ch: tuple(v) for ch, v in scales.items()}).as_table() \
        if scales else {}


def derive(aircraft: str, altitudes_ft, speeds_kcas, assignments: dict[str, tuple[str, ...]],
           step: float = 0.025, floor: float = 0.6, progress=None, derivatives: str = "central") -> Derivation:
    """The schedule of ``assignments`` (channel -> the loops it answers for, in the order derived) over the grid
    ``altitudes_ft x speeds_kcas`` (module docstring). Points that do not trim are left out (``failed``)."""
    for ch, loops in assignments.items():
        if ch not in CHANNELS:
            raise UserInputError(f"channel {ch!r} unknown; allowed: {', '.join(CHANNELS)}")
        bad = [lp for lp in loops if lp not in LOOP_NAMES]
        if bad or not loops:
            raise UserInputError(f"channel {ch}: loops {bad or list(loops)!r}; allowed: {', '.join(LOOP_NAMES)}")
    if not 0.0 < step < 0.5 or not 0.25 <= floor <= 1.0:
        raise UserInputError(f"step {step!r} must be in (0, 0.5), floor {floor!r} in [0.25, 1]")
    t0 = time.perf_counter()
    ev = _Evaluator(aircraft, derivatives)
    speeds = [float(v) for v in speeds_kcas]
    alts = [float(h) for h in altitudes_ft]
    failed: list[tuple[float, float, str]] = []
    # the knots: each speed column's mean dynamic pressure at trim (unscaled law: qbar does not depend on it)
    cols: dict[float, list[float]] = {}
    first: dict[tuple[float, float], MarginPoint] = {}
    for v in speeds:
        for h in alts:
            try:
                first[(h, v)] = ev(h, v, {})
                cols.setdefault(v, []).append(h)
            except (TrimError, UserInputError) as exc:
                failed.append((h, v, str(exc)))
    speeds = [v for v in speeds if v in cols]
    if not speeds:
        raise UserInputError(f"{aircraft}: no point of the grid trims")
    knots = [float(np.mean([ev.qbar[(h, v)] for h in cols[v]])) for v in speeds]
    order = np.argsort(knots)
    speeds = [speeds[i] for i in order]
    knots = [knots[i] for i in order]
    scales: dict[str, list[float]] = {}
    ladder = [1.0 - k * step for k in range(int(round((1.0 - floor) / step)) + 1)]

    def column_meets(v: float, table: dict, loops) -> bool:
        return all(not misses(ev(h, v, table), loops) for h in cols[v])

    for ch, loops in assignments.items():
        scales[ch] = [1.0] * len(speeds)
        for j, v in enumerate(speeds):
            for s in ladder:
                scales[ch][j] = s
                # the column at its knot's scale: a schedule constant at s (the knot's value)
                const = {c: [vals[j]] for c, vals in scales.items()}
                if column_meets(v, {"qbar_psf": [1.0], **const}, loops):
                    break
            if progress is not None:
                progress(f"{ch} at {v:g} KCAS (qbar {knots[j]:.0f} psf): {scales[ch][j]:.3f}")
    # the interpolated schedule at every point; a column that still misses steps down (never below the floor)
    all_loops = tuple(sorted({lp for v in assignments.values() for lp in v}))
    for _round in range(8):
        table = _table(knots, scales)
        points = [ev(h, v, table) for v in speeds for h in cols[v]]
        changed = False
        for j, v in enumerate(speeds):
            bad = [p for p in points if p.speed_kcas == v and misses(p, all_loops)]
            for ch, loops in assignments.items():
                if any(misses(p, loops) for p in bad) and scales[ch][j] - step >= floor - 1e-9:
                    scales[ch][j] = round(scales[ch][j] - step, 6)
                    changed = True
        if not changed:
            break
    return Derivation(aircraft=aircraft, schedule=PoleSchedule.from_table(table) or PoleSchedule((1.0,)),
                      points=points, qbar_psf=dict(ev.qbar), failed=failed, evaluations=ev.count,
                      elapsed_s=time.perf_counter() - t0)


def parse_assignment(text: str) -> tuple[str, tuple[str, ...]]:
    """``"psi:aileron,rudder,all"`` -> ``("psi", ("aileron", "rudder", "all"))`` (checked by :func:`derive`)."""
    ch, sep, loops = text.partition(":")
    if not sep:
        raise UserInputError(f"--derive-schedule {text!r}: allowed CHANNEL:LOOP[,LOOP...], e.g. "
                             "psi:aileron,rudder,all")
    return ch.strip(), tuple(x.strip() for x in loops.split(",") if x.strip())


def report(d: Derivation) -> list[str]:
    """The ``[autopilot.pole_schedule]`` table for the aircraft's ``config.toml`` and, as comments, the margins of
    every grid point with it."""
    lines = ["[autopilot.pole_schedule]"]
    lines += [f"{k} = [{', '.join(f'{x:.4g}' for x in v)}]" for k, v in d.schedule.as_table().items()]
    for pt in d.points:
        sm = pt.margins.simultaneous
        worst = pt.margins.worst()
        lines.append(f"# {pt.altitude_ft:g} ft {pt.speed_kcas:g} KCAS qbar "
                     f"{d.qbar_psf[(pt.altitude_ft, pt.speed_kcas)]:.0f} psf: worst GM {worst['gain_margin_db']:.1f} "
                     f"dB, PM {worst['phase_margin_deg']:.1f} deg, all-loop delay {sm.delay_margin_s:.3f} s; "
                     f"{'; '.join(pt.shortfalls()) or 'meets'}")
    lines += [f"# {h:g} ft {v:g} KCAS: not analysed ({why})" for h, v, why in d.failed]
    lines.append(f"# {d.evaluations} margin evaluations, {d.elapsed_s:.0f} s")
    return lines
