"""One perturbed campaign flight through the host's flight runner (:mod:`autopilot.host.flight`).

This is what a worker process runs (:func:`fly_job`). Each flight loads a fresh
:class:`~autopilot.host.jsbsim_adapter.FDM` (3-5 ms; ``FGFDMExec`` is not picklable), so a flight's figures do not
depend on what its worker flew before (:data:`REUSE_FDM`); every perturbation property is written for each flight.
The fleet (:mod:`autopilot.campaign.fleet`) loads a fresh FDM per flight too (it reused the worker's FDM per aircraft,
reset and refilled, until a flight's figures were shown to depend on the flights before it; a reused FDM gets its
fuel tanks refilled first: measured, 0.14 lb of fuel per 12-s c172p flight otherwise changed the next flight's
altitude deviation by 1e-4 relative). The order per flight:

1. the flight file, shortened to the campaign's ``duration_s``, with the drawn initial-condition offsets;
2. :func:`autopilot.host.flight.prepare` (trim in still air, turbulence off) with a law factory that gives the law
   the nominal derivatives scaled by the drawn factors and puts the sensor chain
   (:class:`~autopilot.campaign.sensors.SensedLaw`) in front of it;
3. steady wind (``atmosphere/wind-north-fps``, ``-east-fps``): :func:`_into_wind` puts the trimmed aircraft into
   the moving air mass with its air-relative state kept, so it starts in trim (JSBSim's ``run_ic`` zeroes a wind
   set before the trim); the law restarts on the drifted ground track;
4. turbulence on (``atmosphere/turb-type``, MIL-F-8785C severity and 20-ft wind, ``atmosphere/randomseed``);
5. :func:`autopilot.host.flight.fly`; the summary metrics and the stop reason become the result row.

A flight that diverges (the host's stop reasons: stall, ground contact, non-finite state, zero-g) is recorded as
``failed`` with that reason; a Python exception (e.g. a trim failure) likewise, with its one-line message.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import replace
from typing import Any

from autopilot.laws.interface import LawWrapper
from autopilot.campaign.perturbations import Draw, draw
from autopilot.campaign.sensors import SensedLaw
from autopilot.campaign.spec import TURBULENCE, TURBULENCE_MODELS, TURBULENCE_WIND_20FT_KT, CampaignSpec
from autopilot.conventions import KT_TO_FPS, NORM_POSITION, RAD_PER_DEG

_FDMS: dict[str, Any] = {}
_TANKS: dict[str, list[tuple[str, float]]] = {}
_NOMINAL: dict[str, tuple[Any, str]] = {}

METRIC_KEYS: tuple[str, ...] = (
    "gamma_per_bank", "gamma_dev_deg", "psi_dev_deg", "psi_lag_s", "altitude_dev_ft", "max_abs_bank_deg",
    "max_abs_beta_deg", "max_abs_alpha_deg", "airspeed_dev_kt", "saturated_s", "duration_s",
)
"""Summary metrics copied into each result row (those the host's summary has)."""


def robust_environment(spec: CampaignSpec) -> bool:
    """True when the campaign flies in turbulence, wind or through noisy/delayed sensors: then the decoupling laws
    fly their robust configurations (:meth:`~autopilot.laws.paper.six_dof.HostConfig.robust`,
    :meth:`~autopilot.laws.direct.six_dof.DirectHostConfig.robust`), as a pilot engages an autopilot's turbulence
    mode; calm air with perfect sensors keeps the default (precision) configuration."""
    p = spec.perturbations
    return (p.turbulence != "none" or p.wind_kt > 0 or p.sensor_delay_s > 0
            or any(v > 0 for v in p.sensor_noise.values()))


def base_factory(autopilot: str, robust: bool = False, reference=None, table=None, aircraft: str | None = None):
    """The law factory of a campaign ``autopilot``: ``decoupling`` = the aircraft's configured law
    (:mod:`autopilot.host.aircraft_law`, as ``autopilot fly`` flies it: the f16's direct law) where it has one and
    the flight file does not choose, else the host's selection between the paper's two-loop law and the direct law
    (:func:`autopilot.host.wiring.selecting_factory`), in their robust configurations when ``robust`` (see
    :func:`robust_environment`; the aircraft's and the flight file's ``[autopilot]`` keys go on top),
    ``classical`` = :mod:`autopilot.laws.baseline.classical`. ``aircraft`` None: the selection alone."""
    from autopilot.host import aircraft_law, wiring

    if autopilot == "classical":
        if reference:
            from autopilot.laws.baseline.classical import ClassicalConfig

            return wiring.classical_factory(ClassicalConfig(reference=reference))
        return wiring.classical_factory()
    choice, table = aircraft_law.resolve(aircraft, table or {}, turbulence=robust) if aircraft \
        else ("auto", dict(table or {}))
    if autopilot == "incremental":
        # q_w from the measured lift, through the snapshot's alpha_dot (autopilot.host.incremental): that source
        # wins over an aircraft's alpha_dot key (the f16's "blend")
        table = {k: v for k, v in table.items() if k != "alpha_dot"}
        cfg = wiring.DirectHostConfig.robust(alpha_dot="measured") if robust else \
            wiring.DirectHostConfig(alpha_dot="measured")
    else:
        cfg = wiring.DirectHostConfig.robust() if robust else None
    if choice == "direct":
        return wiring.factory(cfg, table)
    # the flight file's [autopilot] table (``table``) goes on top of the chosen law's base: the direct law's
    # robust configuration here, the two-loop law's through prepare(config=...) (see fly_draw)
    # on an aircraft without a project configuration the robust keys go on top of the law shape its identification
    # chose by the stability margins (wiring._on_discovered_base)
    return wiring.selecting_factory(choice, config=cfg, table=table, on_discovered_base=True)


REUSE_FDM: bool = False
"""Whether a campaign flight (:func:`fly_draw`) reuses its worker's FDM of the aircraft (reset and refilled,
:func:`_fdm`) instead of loading a fresh one. Off: a reused FDM does not start its trim from a fresh one's state
(propeller rpm, the heading's 2 pi wrap, ...), so its flight differs from the same flight on a fresh FDM in the
14th digit (measured: c172p and f16 turn90 in moderate turbulence, gamma_dev_deg 0.3566741323279838 vs
0.35667413232797174), and a campaign's figures depended on which flights a worker had flown before (the number of
workers, the backend, a resume). Loading costs 3 ms CPU (c172p) to 5 ms (f16), about 2 % of a 60-s flight; every
flight is then the same whatever flew before it (``tests/test_campspeed.py``)."""


def _fdm(aircraft: str, dt_s: float, fresh: bool = False):
    """The worker's FDM of ``aircraft``: reused (reset, turbulence off, tanks refilled), or with ``fresh`` a newly
    loaded one (kept as the worker's FDM of the aircraft)."""
    from autopilot.host.jsbsim_adapter import FDM

    f = None if fresh else _FDMS.get(aircraft)
    if f is None:
        f = _FDMS[aircraft] = FDM(aircraft, dt_s=dt_s)
        tanks, i = [], 0
        while f.has_property(f"propulsion/tank[{i}]/contents-lbs"):
            path = f"propulsion/tank[{i}]/contents-lbs"
            tanks.append((path, f.get(path)))
            i += 1
        _TANKS[aircraft] = tanks
    else:
        # a reused FDM carries its earlier flights: JSBSim's Dryden turbulence filters keep the last gust (measured:
        # the next flight then starts with a gust step of about sigma, 8 ft/s on the c172p in moderate turbulence,
        # and 170 of 200 flights stopped within 0.1 s), and the fuel is burnt. Reset (clears the turbulence
        # state, as in a fresh process) and refill, so a flight does not depend on its history. Turbulence off
        # first: the reset runs the models once with dt = 0, and JSBSim's tustin filter divides by tan(dt/2 tau)
        # (measured: a twin flown right after a tustin flight then failed every trim)
        _set_atmosphere(f, None, False)
        f.raw.reset_to_initial_conditions(0)
        for path, lbs in _TANKS[aircraft]:
            f.set(path, lbs)
    return f


def _set_atmosphere(fdm, d: Draw | None, turbulence: bool) -> None:
    if d is None:
        fdm.set("atmosphere/wind-north-fps", 0.0)
        fdm.set("atmosphere/wind-east-fps", 0.0)
        fdm.set("atmosphere/turb-type", 0.0)
        for c in ("north", "east", "down"):
            fdm.set(f"atmosphere/gust-{c}-fps", 0.0)
        return
    # meteorological direction: the wind blows FROM wind_from_deg
    w = d.wind_speed_kt * KT_TO_FPS
    a = d.wind_from_deg * RAD_PER_DEG
    fdm.set("atmosphere/wind-north-fps", -w * math.cos(a))
    fdm.set("atmosphere/wind-east-fps", -w * math.sin(a))
    if turbulence and d.turbulence != "none":
        fdm.set("atmosphere/randomseed", float(d.turbulence_seed % 2147483647))
        fdm.set("atmosphere/turb-type", float(TURBULENCE_MODELS[d.turbulence_model]))
        fdm.set("atmosphere/turbulence/milspec/severity", float(TURBULENCE[d.turbulence]))
        fdm.set("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
                TURBULENCE_WIND_20FT_KT[d.turbulence] * KT_TO_FPS)
    else:
        fdm.set("atmosphere/turb-type", 0.0)


def _clean_ic(fdm, plan) -> None:
    """Still air in JSBSim's initial condition, its velocity along the flight's heading: the IC keeps the velocity
    direction of the last :func:`_into_wind` otherwise, and the next trim comes out on that heading."""
    # Not through ic/vn, ve, vd: JSBSim's IC keeps its wind (airspeed vector minus ground velocity) through every
    # setter, and a ground velocity written against the last flight's stale attitude and airspeed left a wind in
    # it that no property clears (A320 after a turn and a climb: 760 ft/s east, 3 ft/s down, alpha 179 deg; no
    # speed at 30000 ft trimmed). The trim (FDM._set_ic) puts the velocity along the body axis on the heading.
    for path, value in (("ic/vw-mag-fps", 0.0), ("ic/beta-deg", 0.0), ("ic/psi-true-deg", plan.heading_deg)):
        fdm.set(path, value)


def _into_wind(fdm, d: Draw) -> None:
    """Put the trimmed aircraft into the steady wind of ``d`` with its air-relative state unchanged (in trim).

    JSBSim's ``run_ic`` sets the atmosphere's wind from the initial condition's (0), so a wind set before the trim
    is not there during it: the trim is in still air and the wind then arrives as a step at t = 0 (measured, c172p:
    a 9.4-kt tailwind component took 12 ft/s of airspeed in one frame and 0.3 deg of gamma; in the calm campaign
    the c172p's gamma_per_bank grew with the wind speed). Here the trimmed attitude, rates and air velocity are kept
    and the ground velocity becomes air velocity + wind: a steady uniform wind changes nothing in the dynamics, so
    the aircraft stays in trim (airspeed within 0.001 kt over 2 s) on a drifted ground track.
    """
    w = d.wind_speed_kt * KT_TO_FPS
    a = d.wind_from_deg * RAD_PER_DEG
    wn, we = -w * math.cos(a), -w * math.sin(a)
    vn, ve, vd = (fdm.get(f"velocities/v-{c}-fps") for c in ("north", "east", "down"))
    att = [fdm.get(f"attitude/{c}-rad") for c in ("phi", "theta", "psi")]
    rates = [fdm.get(f"velocities/{c}-rad_sec") for c in ("p", "q", "r")]
    h = fdm.get("position/h-sl-ft")
    fdm.set("ic/vw-mag-fps", w)
    fdm.set("ic/vw-dir-deg", (d.wind_from_deg + 180.0) % 360.0)  # the IC's wind direction is where it blows to
    for path, value in (("ic/phi-rad", att[0]), ("ic/theta-rad", att[1]), ("ic/psi-true-rad", att[2]),
                        ("ic/h-sl-ft", h), ("ic/vn-fps", vn + wn), ("ic/ve-fps", ve + we), ("ic/vd-fps", vd),
                        ("ic/p-rad_sec", rates[0]), ("ic/q-rad_sec", rates[1]), ("ic/r-rad_sec", rates[2])):
        fdm.set(path, value)
    fdm.raw.run_ic()
    _set_atmosphere(fdm, d, turbulence=False)


def perturbed_factory(base, d: Draw, dt_s: float, incremental_fdm=None):
    """Law factory: ``base`` on the nominal derivatives scaled by ``d.derivative_factors``, behind the sensors;
    with ``incremental_fdm``, in the measured-acceleration form reading that FDM's accelerations (same delay, its
    own noise ``ang_accel_deg_s2``, ``load_fps2``, seeded from the draw)."""

    def make(nominal, trim, limits, *rest):
        derivs = nominal.scaled(d.derivative_factors) if d.derivative_factors else nominal
        law = base(derivs, trim, limits, *rest)
        if incremental_fdm is not None:
            from autopilot.host.incremental import IncrementalLaw

            law = IncrementalLaw(law, incremental_fdm, accel_noise_rad_s2=d.noise.get("ang_accel_deg_s2", 0.0)
                                 * RAD_PER_DEG, load_noise_fps2=d.noise.get("load_fps2", 0.0),
                                 delay_s=d.sensor_delay_s, dt_s=dt_s, seed=d.noise_seed + 1)
        if d.sensor_delay_s > 0 or any(v > 0 for v in d.noise.values()):
            law = SensedLaw(law, d.noise, d.noise_seed, d.sensor_delay_s, dt_s)
        return law

    make.wants_stall_speed = getattr(base, "wants_stall_speed", False)  # the host measures it for the base law
    return make


def offset_initial_condition(plan, d: Draw):
    """``plan`` with the draw's initial-condition spread; psi commands move with the start heading.

    The heading is not wrapped: psi commands are absolute and unwrapped from the start heading, so a start of
    359.5 deg with a 90-deg command would otherwise fly a 270-deg left turn.
    """
    return replace(plan, altitude_ft=plan.altitude_ft + d.d_altitude_ft, speed_kcas=plan.speed_kcas + d.d_speed_kcas,
                   heading_deg=plan.heading_deg + d.d_heading_deg,
                   commands=tuple(replace(c, psi_deg=c.psi_deg + d.d_heading_deg) if c.psi_deg is not None
                                  else c for c in plan.commands))


def plan_for(spec: CampaignSpec, d: Draw):
    """The flight plan of draw ``d`` (duration and initial-condition offsets applied)."""
    from autopilot.scenarios.flight_file import load_flight

    plan = load_flight(spec.flights[d.flight_index])
    if spec.duration_s is not None:
        plan = replace(plan, duration_s=min(plan.duration_s, spec.duration_s))
    return plan


def _nominal_derivatives(plan, fdm) -> str:
    """Where the host takes the nominal derivatives from (a file path when it has one, else 'identify')."""
    from autopilot.host import flight

    key = f"{plan.source}:{plan.aircraft}"
    if key not in _NOMINAL:
        d, source = flight._derivatives(plan, fdm)  # noqa: SLF001 - the host's own resolution of [derivatives]
        _NOMINAL[key] = (d, source)
    source = _NOMINAL[key][1]
    return source if os.path.isfile(source) else "identify"


def _host_config(plan, robust: bool, incremental: bool = False):
    """The two-loop law's base configuration, robust or default (the flight file's [autopilot] table goes on top,
    in the factory); ``incremental``: alpha_dot measured, i.e. from the measured lift
    (:mod:`autopilot.host.incremental`)."""
    from autopilot.laws.paper.six_dof import HostConfig

    base = HostConfig.robust() if robust else HostConfig()
    return replace(base, alpha_dot="measured") if incremental else base


def _stock_holds_off(fdm, aircraft: str) -> None:
    """A reused FDM of an aircraft with a stock autopilot: its holds off (a stock flight engaged them), so the next
    law flies alone; the stock driver engages them again after its trim."""
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.host.stock_autopilot import stock_autopilot_for

    iface = stock_autopilot_for(resolve_config(aircraft).base)
    if iface is not None:
        for path in (iface["heading_hold"], iface["altitude_hold"]):
            fdm.set(path, 0.0)


def gust_series(spec: CampaignSpec, d: Draw, plan, host):
    """The seeded Dryden gusts of draw ``d`` (``turbulence_source = "host"``): frozen at the flight file's trim
    airspeed and altitude above ground, u along its initial heading, on the controller grid. A function of the
    draw and the flight file's [initial] only, so a flight and its twin (and every autopilot) get the same."""
    from autopilot.models.turbulence import dryden_gusts

    law_dt_s = plan.dt_s * plan.controller_every
    steps = int(round(plan.duration_s / law_dt_s)) + 1
    # the trim's airspeed to 0.001 ft/s: a trim on a reused FDM differs from a fresh one in the 9th digit, which
    # made a twin's gusts differ from its flight's by 2e-9 ft/s
    return dryden_gusts(d.turbulence_seed, steps, law_dt_s, V_fps=round(host.trim.vt_fps, 3),
                        h_agl_ft=plan.altitude_ft - host.terrain_ft, poe_index=TURBULENCE[d.turbulence],
                        wind_20ft_fps=TURBULENCE_WIND_20FT_KT[d.turbulence] * KT_TO_FPS,
                        track_rad=plan.heading_deg * RAD_PER_DEG)


def fly_draw(spec: CampaignSpec, d: Draw, plan, autopilot: str, reference=None):
    """Prepare and fly ``plan`` (the draw's flight file, duration applied) with ``autopilot`` in the draw's air;
    returns ``(FlightResult, Host)``. Raises what preparing raises (e.g. a trim failure).

    ``reference``: the Eq. 31 reference coefficients the classical and stock rows are measured against (``autopilot
    compare`` passes the decoupling law's; None: their own defaults)."""
    from autopilot.host import flight
    from autopilot.host.gusts import GustedLaw

    fdm = _fdm(plan.aircraft, plan.dt_s, fresh=not REUSE_FDM)
    _set_atmosphere(fdm, None, False)
    _stock_holds_off(fdm, plan.aircraft)
    # the nominal derivatives are those of the flight file's own initial condition
    deriv_source = _nominal_derivatives(plan, fdm)
    plan = offset_initial_condition(replace(plan, derivatives=deriv_source), d)
    _set_atmosphere(fdm, d, turbulence=False)
    # the law (and so its sensor delay line) steps every controller_every JSBSim frames
    law_dt_s = plan.dt_s * plan.controller_every
    robust = robust_environment(spec)
    _clean_ic(fdm, plan)
    if autopilot == "stock":
        # JSBSim's own autopilot reads JSBSim's properties itself: no sensor chain, no derivatives
        from autopilot.host import stock_autopilot

        make = None
        host = stock_autopilot.prepare(plan, fdm=fdm, config=stock_autopilot.StockConfig(reference=reference)
                                       if reference else None)
    else:
        make = perturbed_factory(base_factory(autopilot, robust, reference, plan.autopilot, plan.aircraft), d, law_dt_s,
                                 incremental_fdm=fdm if autopilot == "incremental" else None)
        # in wind the law prepare() builds is replaced below before it flies: not built at all (DEFER_LAW)
        deferred = DEFER_LAW and d.wind_speed_kt > 0 and not plan.guidance
        # the direct law also flies derivatives per normalized surface position (T38), as in wiring.prepare
        host = flight.prepare(plan, fdm=fdm, law_factory=_Deferred.factory(make) if deferred else make,
                              config=_host_config(plan, robust, incremental=autopilot == "incremental"),
                              control_units=("rad",) if autopilot == "classical" else ("rad", NORM_POSITION))
    if d.wind_speed_kt > 0:
        # trimmed in still air (run_ic zeroes the wind): into the wind in trim, the law restarted on the
        # drifted ground track
        _into_wind(fdm, d)
        psi0 = math.radians(plan.heading_deg)
        psi0 += (fdm.get("flight-path/psi-gt-rad") - psi0 + math.pi) % (2.0 * math.pi) - math.pi
        # NOTE: the track commands stay those of the still-air plan, so psi_dev_deg of a flight in wind
        # includes its initial drift angle (2-4 deg at 10 kt on the c172p)
        if make is not None:
            inner = host.law.inner if hasattr(host.law, "inner") and plan.guidance else host.law
            t = replace(inner.trim, psi_rad=psi0, gamma_rad=fdm.get("flight-path/gamma-rad"))
            host.law = flight.with_guidance(make(host.derivatives, t, host.limits, _host_config(
                plan, robust, incremental=autopilot == "incremental")), plan, fdm, psi0)
    host_gusts = d.turbulence != "none" and spec.perturbations.turbulence_source == "host"
    _set_atmosphere(fdm, d, turbulence=not host_gusts)
    if host_gusts:
        host.law = GustedLaw(host.law, series=gust_series(spec, d, plan, host), fdm=fdm,
                             axes=spec.perturbations.gust_axes)
    elif d.turbulence != "none":
        host.law = GustedLaw(host.law, fdm=fdm)   # JSBSim's own turbulence, logged
    host.law = BankGuard(host.law)
    return flight.fly(host), host


DEFER_LAW: bool = True
"""In wind, the law :func:`autopilot.host.flight.prepare` would build at the still-air trim is not built
(:class:`_Deferred`): :func:`fly_draw` builds the one that flies after :func:`_into_wind`. Building a law costs
10-30 ms (its fused step, :mod:`autopilot.theory.fuse`); building it twice was a quarter of a campaign flight's
set-up. False builds both, as before (``tests/test_campspeed.py`` checks the campaign's table is the same to the
bit either way)."""


class _Deferred:
    """A law not built: holds the factory's arguments; only ``trim`` (the trim commands the factory was given) is
    read from it before :func:`fly_draw` replaces it. Any other attribute is an error (it never flies)."""

    def __init__(self, make, args):
        self._make, self._args = make, args
        self.trim = args[1]

    @classmethod
    def factory(cls, make):
        def deferred(*args):
            return cls(make, args)

        # the host reads the factory's attributes before it builds (the stall speed the law needs at the trim)
        deferred.wants_stall_speed = getattr(make, "wants_stall_speed", False)
        return deferred

    def __getattr__(self, name: str):
        raise AttributeError(f"{name!r} of a law that is not built (campaign.flights._Deferred)")


BANK_LOSS_OF_CONTROL_DEG: float = 90.0
"""A campaign flight whose bank passes this has lost control (no command asks for more than 60 deg; measured in
moderate turbulence before this stop: two c172p flights rolled through 180 deg and lost 2400 ft without any of the
host's stops, so they were counted as completed)."""


class BankGuard(LawWrapper):
    """Stops a flight (:class:`~autopilot.errors.FlightStopped`, the host keeps the log) once
    ``|phi| > BANK_LOSS_OF_CONTROL_DEG``; every other attribute is the wrapped law's."""

    def __init__(self, inner: Any):
        super().__init__(inner)
        self._limit = BANK_LOSS_OF_CONTROL_DEG * RAD_PER_DEG

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        if abs(s[0]) > self._limit:
            from autopilot.errors import FlightStopped

            raise FlightStopped(f"loss of control: |bank| {math.degrees(abs(s[0])):.0f} deg > "
                                f"{BANK_LOSS_OF_CONTROL_DEG:g} deg")
        return self.inner.step(s, x, gamma_cmd_rad, psi_cmd_rad)


def law_kind(law, default: str) -> str:
    """``"direct"`` / ``"paper"`` for the decoupling law inside the host's wrappers (the selection's choice where
    the law carries one, else by its class: an aircraft's configured law carries no selection report), else
    ``default`` (the classical baseline, the stock autopilot)."""
    from autopilot.host import wiring

    for _ in range(8):
        sel = getattr(law, "selection", None) if not isinstance(law, type) else None
        if sel is not None and hasattr(sel, "representation"):
            return sel.representation
        if isinstance(law, (wiring.HostAutopilot, wiring.HostDirectAutopilot)):
            return "direct" if isinstance(law, wiring.HostDirectAutopilot) else "paper"
        law = getattr(law, "inner", None)
        if law is None:
            break
    return default


def twin_plan(plan):
    """The flight's straight twin: the same flight file without its commands (no turn, no climb)."""
    return replace(plan, commands=())


def fly_one_draw(spec: CampaignSpec, draw_index: int, *, twin: bool = False, autopilot: str = "decoupling",
                 autopilot_table=None):
    """Fly draw ``draw_index`` of ``spec`` again as the campaign flew it (its straight twin with ``twin``), with the
    flight file's ``[autopilot]`` replaced by ``autopilot_table`` when given (a study of one flight: which part of
    the law made it). Returns ``(FlightResult, host)``."""
    from autopilot.campaign.perturbations import draw

    d = draw(spec, draw_index)
    plan = plan_for(spec, d)
    if twin:
        plan = twin_plan(plan)
    if autopilot_table is not None:
        plan = replace(plan, autopilot=autopilot_table)
    return fly_draw(spec, d, plan, autopilot)


def fly_job(spec: CampaignSpec, index: int) -> dict[str, Any]:
    """Fly campaign job ``index`` (draw ``index % n_draws`` with autopilot ``index // n_draws``) and, with
    ``twins``, its straight twin in the same air; never raises for a flight's own failure (the row says why)."""
    from autopilot.campaign.twins import coupling

    t0 = time.perf_counter()
    di, autopilot = spec.job(index)
    d = draw(spec, di)
    row: dict[str, Any] = {"status": "failed", "reason": "", "pid": os.getpid()}
    row.update(d.columns())
    row["index"] = index
    row["draw"] = di
    row["autopilot"] = autopilot
    plan = None
    try:
        plan = plan_for(spec, d)
        row["flight"] = plan.name
        row["aircraft"] = plan.aircraft
        if autopilot == "stock":
            from autopilot.host.jsbsim_adapter import resolve_config
            from autopilot.host.stock_autopilot import stock_autopilot_for

            if stock_autopilot_for(resolve_config(plan.aircraft).base) is None:
                row["status"] = "skipped"
                row["reason"] = f"skipped: {plan.aircraft} ships no stock autopilot driven here"
                row["wall_s"] = time.perf_counter() - t0
                return row
        res, host = fly_draw(spec, d, plan, autopilot)
        s = res.summary
        for k in METRIC_KEYS:
            if k in s:
                row[k] = float(s[k])
        row["status"] = "completed" if res.completed else "failed"
        row["reason"] = "completed" if res.completed else f"diverged: {res.stop_reason}"
        row["held"] = bool(s.get("held", False))  # completed with the commands held (autopilot.host.monitor)
        row["law_backend"] = s.get("law_backend", "python")  # the step that flew: "c" / "python"
        row["law"] = law_kind(host.law, autopilot)
        if spec.twins:
            res_t, _ = fly_draw(spec, d, twin_plan(plan), autopilot)
            st = res_t.summary
            for k in ("gamma_dev_deg", "altitude_dev_ft", "psi_dev_deg", "max_abs_beta_deg", "max_abs_bank_deg"):
                if k in st:
                    row[f"twin_{k}"] = float(st[k])
            row.update(coupling(res.log, res_t.log))
            if not res_t.completed:
                row["status"] = "failed"
                row["reason"] = f"twin diverged: {res_t.stop_reason}"
    except Exception as exc:  # noqa: BLE001 - a campaign records every flight's failure and goes on
        msg = str(exc).splitlines()[0] if str(exc) else ""
        row["reason"] = f"error: {type(exc).__name__}: {msg}"
        if autopilot == "classical" and "per normalized" in msg:
            # not a flight: the baseline is designed per rad of surface (the T38's aero model has none)
            row["status"] = "skipped"
            row["reason"] = f"skipped: {msg}"
    finally:
        try:
            if plan is not None and plan.aircraft in _FDMS:
                _set_atmosphere(_FDMS[plan.aircraft], None, False)
        except Exception:  # noqa: BLE001
            pass
    row["wall_s"] = time.perf_counter() - t0
    return row
