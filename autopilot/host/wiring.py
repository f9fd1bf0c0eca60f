"""Which law flies, how it is configured and how it is built: the one place the CLI, ``fly_plan``, compare and
campaigns use.

A *law factory* is ``make(nominal, trim, limits, host_config=None) -> law``; :func:`autopilot.host.flight.prepare`
calls it once the aircraft is trimmed and its derivatives are known. :func:`selecting_factory` runs the inner-loop
selection (:mod:`autopilot.host.selection`: the zero dynamics of Eq. 21 at trim) and builds the paper's two-loop
law (:class:`~autopilot.laws.paper.six_dof.HostAutopilot`) where they are stable, the direct law
(:class:`~autopilot.laws.direct.six_dof.HostDirectAutopilot`) where they are not, or the one asked for.

**One configuration model.** A flight file's ``[autopilot]`` table configures whichever law flies: its keys go on
top of that law's base configuration (the default, or the robust one in campaigns); a key the chosen law does not
have is a one-line error naming the key and the law (:data:`LAW_KEYS` lists them). ``inner_loop`` (``auto``,
``paper``, ``direct``) chooses the law. :func:`effective_table` gives back the table of what actually flew (every
key of that law with its value), which the run folder's ``flight.toml`` records.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from autopilot.conventions import NORM_POSITION
from autopilot.errors import UserInputError
from autopilot.host import flight
from autopilot.host.selection import select_inner_loop
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig

INNER_LOOPS: tuple[str, ...] = ("auto", "paper", "direct")

LAW_NAMES = {"paper": "paper's two-loop law (Eq. 21 + Eq. 29)", "direct": "direct law (Z_de out of the inversion)"}

_PAPER_FIELDS = ("rudder", "integral", "rates", "alpha_dot", "q_feedback", "limits", "autothrottle",
                 "rate_blend_tau_s", "k_beta_1_s", "gamma_integral_pole_rad_s", "psi_integral_pole_rad_s")
_DIRECT_FIELDS = ("rudder", "alpha_dot", "limits", "autothrottle", "alpha_blend_tau_s")
_DIRECT_POLE_FIELDS = ("gamma_error_poles", "psi_error_poles", "rudder_poles")
"""The direct law's loop poles (:class:`DirectHostConfig` fields of the same names; None there: the default choice)."""

LAW_KEYS: dict[str, tuple[str, ...]] = {
    "paper": ("inner_loop",) + _PAPER_FIELDS + ("zero_g_guard", "gamma_poles", "psi_poles", "bank_margin_deg"),
    "direct": ("inner_loop",) + _DIRECT_FIELDS + ("speed_protection", "gamma_poles", "psi_poles")
    + _DIRECT_POLE_FIELDS + ("pole_schedule", "gamma_zero_fraction", "bank_margin_deg"),
}
"""The ``[autopilot]`` keys each law takes (``gamma_poles``/``psi_poles``: the Eq. 31 reference poles;
``gamma_zero_fraction``: the direct law's default gamma error-pole radius over the elevator's RHP zero;
``bank_margin_deg``: the bank protection's margin, :class:`~autopilot.laws.common.track_fade.TrackFade`, 0 off)."""


def _bank_margin(base, value):
    """``base.track_fade`` with the bank protection's margin ``value`` deg (None stays None at 0: no fade asked)."""
    from autopilot.laws.common.track_fade import TrackFade

    tf = base.track_fade if base is not None else TrackFade()
    if tf is None and not value:
        return None
    return replace(tf or TrackFade(), bank_margin_deg=float(value))


def _poles(value) -> tuple[complex, ...]:
    return tuple(complex(float(z[0]), float(z[1])) if isinstance(z, (list, tuple)) else complex(z) for z in value)


def _pole_table(poles) -> list:
    return [[float(complex(z).real), float(complex(z).imag)] for z in poles]


def _check_keys(kind: str, table: Mapping[str, Any]) -> None:
    for key in table:
        if key not in LAW_KEYS[kind]:
            other = "direct" if kind == "paper" else "paper"
            where = f"; it is a key of the {LAW_NAMES[other]}" if key in LAW_KEYS[other] else ""
            raise UserInputError(f"[autopilot] {key} does not apply to the {LAW_NAMES[kind]}, which flies here{where}; "
                                 f"its keys: {', '.join(LAW_KEYS[kind])} (inner_loop = \"{other}\" flies the other "
                                 "law; an aircraft's jsbsim_models/<aircraft>/config.toml [autopilot] may name its "
                                 "default law, as the f16's does)")


def paper_config(table: Mapping[str, Any], base: HostConfig | None = None) -> HostConfig:
    """The two-loop law's :class:`HostConfig`: ``table`` (the ``[autopilot]`` keys) on top of ``base``."""
    table = dict(table)
    _check_keys("paper", table)
    kw: dict[str, Any] = {k: table[k] for k in _PAPER_FIELDS if k in table}
    for k in ("gamma_poles", "psi_poles"):
        if k in table:
            kw[k] = _poles(table[k])
    if "bank_margin_deg" in table:
        kw["track_fade"] = _bank_margin(base if base is not None else HostConfig(), table["bank_margin_deg"])
    if "zero_g_guard" in table:
        kw["guard"] = (base.guard if base is not None and base.guard is not None else HostConfig().guard) \
            if table["zero_g_guard"] else None
    return replace(base, **kw) if base is not None else HostConfig(**kw)


def direct_config(table: Mapping[str, Any], base: DirectHostConfig | None = None) -> DirectHostConfig:
    """The direct law's :class:`DirectHostConfig`: ``table`` on top of ``base``."""
    table = dict(table)
    _check_keys("direct", table)
    kw: dict[str, Any] = {k: table[k] for k in _DIRECT_FIELDS if k in table}
    if "gamma_poles" in table:
        kw["gamma_reference_poles"] = _poles(table["gamma_poles"])
    if "psi_poles" in table:
        kw["psi_reference_poles"] = _poles(table["psi_poles"])
    for k in _DIRECT_POLE_FIELDS:
        if k in table:
            kw[k] = _poles(table[k])
    if "pole_schedule" in table:  # the loop bandwidths over the envelope (an empty table: none)
        from autopilot.laws.direct.pole_schedule import PoleSchedule

        kw["pole_schedule"] = PoleSchedule.from_table(table["pole_schedule"])
    if "gamma_zero_fraction" in table:
        kw["gamma_zero_fraction"] = float(table["gamma_zero_fraction"])
    if "bank_margin_deg" in table:
        kw["track_fade"] = _bank_margin(base if base is not None else DirectHostConfig(), table["bank_margin_deg"])
    if "speed_protection" in table:
        from autopilot.laws.common.speed_protection import SpeedProtection

        # on: the base's protection (a turbulence configuration's), else the default one
        kw["speed_protection"] = ((base.speed_protection if base is not None else None) or SpeedProtection()) \
            if table["speed_protection"] else None
    return replace(base, **kw) if base is not None else DirectHostConfig(**kw)


def host_config(plan, base: HostConfig | None = None, **overrides) -> HostConfig:
    """The two-loop law's configuration for ``plan`` (its ``[autopilot]`` table, without ``inner_loop``, over
    ``base``), with keyword overrides of :class:`HostConfig` fields on top (the ablation)."""
    table = {k: v for k, v in dict(plan.autopilot).items() if k != "inner_loop"}
    return replace(paper_config(table, base), **overrides)


def effective_table(law: Any) -> dict[str, Any]:
    """The ``[autopilot]`` table of what flies in ``law`` (the law behind any guidance), every key of its kind."""
    law = getattr(law, "inner", law)
    cfg = law.config
    if isinstance(law, HostAutopilot):
        out: dict[str, Any] = {"inner_loop": "paper"}
        out.update({k: getattr(cfg, k) for k in _PAPER_FIELDS})
        out["zero_g_guard"] = cfg.guard is not None
        out["gamma_poles"], out["psi_poles"] = _pole_table(cfg.gamma_poles), _pole_table(cfg.psi_poles)
        out["bank_margin_deg"] = cfg.track_fade.bank_margin_deg if cfg.track_fade is not None else 0.0
        return out
    if isinstance(law, HostDirectAutopilot):
        out = {"inner_loop": "direct"}
        out.update({k: getattr(cfg, k) for k in _DIRECT_FIELDS})
        out["rudder"] = law.law.rudder_choice.form
        out["speed_protection"] = law._speed_protection is not None  # noqa: SLF001 - what flies, not what was asked
        out["gamma_poles"] = _pole_table(law.law.gains.gamma_reference_poles)
        out["psi_poles"] = _pole_table(law.law.gains.psi_reference_poles)
        out["gamma_error_poles"] = _pole_table(law.law.gains.gamma_error_poles)
        out["psi_error_poles"] = _pole_table(law.law.gains.psi_error_poles)
        from autopilot.laws.direct.sideslip_rudder import DEFAULT_POLES as RUDDER_POLES

        out["rudder_poles"] = _pole_table(cfg.rudder_poles or RUDDER_POLES)  # the yaw-moment-pid form's
        # the poles above are the scheduled ones that flew (not scaled again); the autothrottle's scale, if any
        k = (getattr(law, "pole_scales", None) or {}).get("autothrottle", 1.0)
        out["pole_schedule"] = {} if k == 1.0 else {"qbar_psf": [1.0], "autothrottle": [k]}
        out["gamma_zero_fraction"] = cfg.gamma_zero_fraction
        out["bank_margin_deg"] = cfg.track_fade.bank_margin_deg if cfg.track_fade is not None else 0.0
        return out
    return {}


def discovered_direct_base(nominal) -> DirectHostConfig | None:
    """The direct law's base configuration for an aircraft without a project configuration: alpha_dot from the
    lift model (A1b) corrected by the measured alpha (``alpha_dot = "blend"``). JSBSim's measured
    ``aero/alphadot-rad_sec`` feels every surface's lift in the same frame; on a model nobody validated it can close
    a loop at the frame rate (the OV10's elevator chattered at 27 Hz between its throws); the gamma error poles at
    0.4 of the elevator's right-half-plane zero (:data:`DISCOVERED_GAMMA_ZERO_FRACTION`) instead of the configured
    aircraft's validated 1/3; the psi poles limited by the roll rate the rudder can coordinate
    (``coordinated_roll``: :func:`autopilot.laws.direct.law.coordinated_roll_rate`) and the psi reference at most
    :data:`DISCOVERED_PSI_REFERENCE_GAMMA_FRACTION` of the gamma error poles' radius. None for a configured aircraft (its own validated default)."""
    from autopilot.host.jsbsim_adapter import resolve_config

    name = nominal.meta.get("aircraft") if hasattr(nominal, "meta") else None
    try:
        discovered = bool(name) and resolve_config(str(name)).discovered
    except UserInputError:
        discovered = False
    # the gamma error poles' scale chosen at identification time by the elevator loop's margins at trim, where the
    # derivatives carry that choice (autopilot.margins.pole_rule), else the default fraction of the zero
    meta = nominal.meta if hasattr(nominal, "meta") else {}
    radius = meta.get("gamma_error_radius_rad_s")
    if not discovered:
        return None
    cfg = DirectHostConfig(alpha_dot="blend", gamma_zero_fraction=DISCOVERED_GAMMA_ZERO_FRACTION,
                           gamma_radius_rad_s=None if radius is None else float(radius),
                           coordinated_roll=True,
                           psi_reference_gamma_fraction=DISCOVERED_PSI_REFERENCE_GAMMA_FRACTION)
    return _shaped(cfg, meta)


def _on_discovered_base(config: DirectHostConfig | None, nominal) -> DirectHostConfig | None:
    """The direct law's base for a flight: ``config`` when given, else the discovered aircraft's shaped base
    (:func:`discovered_direct_base`); given both (a campaign's robust configuration on an aircraft without a
    project configuration), ``config``'s departures from the default :class:`DirectHostConfig` go on top of the
    shaped base, so a turbulence flight keeps the poles the identification-time rule chose by the margins (before,
    the t6texan2's turbulence law had a 0.057-s all-loop delay margin against its calm law's 0.119 s)."""
    shaped = discovered_direct_base(nominal)
    if config is None or shaped is None:
        return config if config is not None else shaped
    default = DirectHostConfig()
    changes = {f.name: getattr(config, f.name) for f in dataclasses.fields(DirectHostConfig)
               if getattr(config, f.name) != getattr(default, f.name)}
    return replace(shaped, **changes)


def _shaped(cfg: DirectHostConfig, meta: Mapping[str, Any]) -> DirectHostConfig:
    """``cfg`` with the law shape the identification-time rule stored in the derivatives' ``meta``
    (:mod:`autopilot.margins.pole_rule`): the alpha_dot source and its filter, explicit gamma / psi error poles, the
    autothrottle's PI; keys absent keep ``cfg``'s."""
    from autopilot.laws.common.autothrottle import AutothrottleGains

    kw: dict[str, Any] = {}
    if "alpha_dot" in meta:
        kw["alpha_dot"] = str(meta["alpha_dot"])
    if "alpha_blend_tau_s" in meta:
        kw["alpha_blend_tau_s"] = float(meta["alpha_blend_tau_s"])
    for key in ("gamma_error_poles", "psi_error_poles"):
        if key in meta:
            kw[key] = _poles(meta[key])
    if "autothrottle_k_p_per_fps" in meta:
        kw["autothrottle_gains"] = AutothrottleGains(k_p_per_fps=float(meta["autothrottle_k_p_per_fps"]),
                                                     k_i_per_ft=float(meta["autothrottle_k_i_per_ft"]))
    return replace(cfg, **kw) if kw else cfg


DISCOVERED_PSI_REFERENCE_GAMMA_FRACTION = 1.0 / 6.0
"""Psi reference radius / gamma error-pole radius at most, for aircraft without a configuration
(:func:`discovered_direct_base`, :meth:`autopilot.laws.direct.law.DirectGains.for_aircraft`): the turn's lift demand
a factor 6 slower than the gamma channel. Measured on the DHC6 at 2600 ft / 106 KCAS (85 % of its cruise KCAS; gamma
error poles 2.25 rad/s): its trim elevator is +1.3 deg and the turn needs -1.1 deg, across the 0-deg breakpoint of
its CmDe table where the effectiveness changes by 10-13 % (0.40 per 0.2269 rad below, 0.19 per 0.1222 rad above): the
gamma error changes sign against cruise (turn entry +0.037 deg, exit -0.085 deg; at 125 KCAS, elevator 2.2 to 4.2
deg on one segment, -0.034 and +0.042). Turn90 gamma/bank with the psi reference at 0.6 rad/s (ratio 0.27, the
aileron rule): 2.84e-3; 0.45: 2.07e-3; 0.405: 1.84e-3; 0.38: 1.71e-3; 0.3: 1.32e-3; with the gamma fraction at 1/2
instead (0.6): 1.33e-3. Not thrust: throttle 0.70-0.72, speed protection never active, airspeed within 0.4 kt."""

DISCOVERED_GAMMA_ZERO_FRACTION = 0.4
"""Gamma error-pole radius / elevator RHP zero for aircraft without a configuration (:func:`discovered_direct_base`).
Between the configured aircraft's 1/3 and the classical bandwidth limit omega_B < z/2. Measured at the fleet cruise
(turn90 gamma/bank; elevator loop broken with the others closed, ``autopilot margins --fleet``):

=====================  =========================  ==========================  ==========================
fraction               1/3                        0.4                         1/2
DHC6 12000 ft/125 KCAS 2.0e-3                     1.2e-3                      6.3e-4
pa28 5000 ft/95 KCAS   2.8e-3; GM 1.9 dB, PM 22   1.3e-3; GM 3.8 dB, PM 29    5.3e-4; GM 12.2 dB, PM 42
c182 5000 ft/95 KCAS   5.8e-4; PM 50, DM 0.20 s   4.0e-4; PM 48, DM 0.13 s    2.5e-4; PM 32, DM 0.056 s
=====================  =========================  ==========================  ==========================

At 1/2 the c182's elevator crossover reaches its zero (9.95 rad/s, z = 10): 0.4 keeps it within the 45 deg /
0.1 s requirements while the DHC6 and pa28 meet issue 10's 0.002."""


def factory(config: DirectHostConfig | None = None, table: Mapping[str, Any] | None = None,
            discovered_base: bool = False):
    """A ``law_factory`` for :func:`autopilot.host.flight.prepare` that builds the direct law (``config`` over
    ``table``; the host's two-loop configuration argument is not used). ``discovered_base`` (:func:`prepare`):
    without ``config``, an aircraft without a configuration flies :func:`discovered_direct_base` (the law shape
    its derivatives carry, as the zero-dynamics selection builds it) instead of the default."""
    tbl = {k: v for k, v in dict(table or {}).items() if k != "inner_loop"}
    cfg = direct_config(tbl, config)

    def make(nominal, trim, limits, _host_config=None):
        c = cfg if config is not None or not discovered_base else direct_config(tbl, discovered_direct_base(nominal))
        return HostDirectAutopilot(nominal, trim, limits, c)

    make.wants_stall_speed = _wants_stall_speed(cfg)
    return make


def _wants_stall_speed(cfg: DirectHostConfig | None) -> bool:
    """Whether the direct law of ``cfg`` needs the trim's measured stall speed (its speed protection on the stall
    margin, :attr:`~autopilot.laws.common.speed_protection.SpeedProtection.stall_factor`)."""
    sp = cfg.speed_protection if cfg is not None else None
    return sp is not None and sp.stall_factor > 0.0 and sp.stall_speed_fps == 0.0


def selecting_factory(inner_loop: str = "auto", config: DirectHostConfig | None = None, report=None,
                      table: Mapping[str, Any] | None = None, on_discovered_base: bool = False):
    """A ``law_factory`` that runs the zero-dynamics selection (:func:`autopilot.host.selection.select_inner_loop`)
    on the flight's derivatives: the direct law where Eq. 21's zero dynamics are unstable (or when asked for), the
    host's two-loop law (:class:`~autopilot.laws.paper.six_dof.HostAutopilot`) where they are stable (or when
    asked for: with an :class:`~autopilot.host.selection.UnstableInnerLoopWarning` before the flight on an unstable
    airframe). ``table`` (a flight file's ``[autopilot]``) goes on top of the chosen law's base configuration:
    ``config`` for the direct law, the factory's ``host_config`` argument for the two-loop law. ``report(text)``
    (default: nothing) receives the one-line selection report; the law carries it as ``law.selection``.
    ``on_discovered_base``: ``config`` goes on top of a discovered aircraft's shaped base (:func:`_on_discovered_base`;
    the campaigns' robust configurations) instead of replacing it.
    """
    table = {k: v for k, v in dict(table or {}).items() if k != "inner_loop"}

    def make(nominal, trim, limits, host_config=None):
        sel = select_inner_loop(nominal, inner_loop)
        if (inner_loop == "auto" and sel.representation == "paper" and config is None and hasattr(nominal, "meta")
                and nominal.meta.get("inner_loop") == "direct" and discovered_direct_base(nominal) is not None):
            # an aircraft without a configuration whose identification-time rule found the direct law's margins at
            # trim better than the paper's (autopilot.margins.pole_rule); not under a given base (the
            # campaigns' robust configurations keep the zero-dynamics selection, as they keep their own poles)
            sel = dataclasses.replace(sel, representation="direct", report=sel.report + "; the direct law flies "
                                      "instead: its stability margins at trim meet more requirements (pole rule)")
        if sel.representation == "direct":
            base = _on_discovered_base(config, nominal) if on_discovered_base or config is None else config
            law = HostDirectAutopilot(nominal, trim, limits, direct_config(table, base))
        else:
            hc = paper_config(table, host_config)
            try:
                law = HostAutopilot(nominal, trim, limits, hc)
            except UserInputError:
                if not (sel.warning and hc.q_feedback):
                    raise
                # the paper's q feedback has no design where the internal mode is unstable: fly without it
                law = HostAutopilot(nominal, trim, limits, replace(hc, q_feedback=False))
        law.selection = sel
        if report is not None:
            report(sel.report + (f"\nWARNING: {sel.warning}" if sel.warning else ""))
        return law

    make.wants_stall_speed = _wants_stall_speed(config)
    return make


def inner_loop_of(plan, inner_loop: str | None = None) -> str:
    """The law choice: ``inner_loop`` (the CLI's ``--inner-loop``) when given, else the flight file's
    ``[autopilot] inner_loop``, else ``auto``."""
    choice = inner_loop or dict(plan.autopilot).get("inner_loop", "auto")
    if choice not in INNER_LOOPS:
        raise UserInputError(f"inner_loop = {choice!r} unknown; allowed: {', '.join(INNER_LOOPS)}")
    return choice


def robust_bases() -> tuple[HostConfig, DirectHostConfig]:
    """The two laws' bases in the turbulence configuration (:meth:`HostConfig.robust`,
    :meth:`DirectHostConfig.robust`): what ``autopilot margins --robust`` and the plugin in JSBSim's turbulence fly,
    the aircraft's ``[autopilot.turbulence]`` keys going on top (:func:`law_factory` with ``turbulence=True``)."""
    return HostConfig.robust(), DirectHostConfig.robust()


def law_factory(aircraft: str, plan_table: Mapping[str, Any], inner_loop: str | None = None,
                direct_config: DirectHostConfig | None = None, report=None, turbulence: bool = False):
    """The law choice, the law factory and the control units it accepts for a flight of ``aircraft`` whose flight
    file's ``[autopilot]`` is ``plan_table``: what :func:`prepare` builds (``autopilot fly``), and the plugin at
    engagement (:mod:`autopilot.host.plugin`, ``plan_table`` empty). The aircraft's configured law
    (``jsbsim_models/<aircraft>/config.toml [autopilot]``) where nothing else chooses; ``turbulence``: its
    ``[autopilot.turbulence]`` keys too (the turbulence configuration, e.g. margins --robust)."""
    from autopilot.host import aircraft_law

    choice, table = aircraft_law.resolve(aircraft, plan_table, inner_loop, turbulence=turbulence)
    make = factory(direct_config, table, discovered_base=True) if choice == "direct" else \
        selecting_factory(choice, direct_config, report, table, on_discovered_base=turbulence)
    units = ("rad",) if choice == "paper" else ("rad", NORM_POSITION)
    return choice, make, units


def prepare(plan, config: HostConfig | None = None, fdm=None, inner_loop: str | None = None, report=None,
            direct_config: DirectHostConfig | None = None, turbulence: bool = False):
    """Load, trim and build the law that flies ``plan``: the zero-dynamics selection (``inner_loop="auto"``, what
    ``autopilot fly`` does), or the ``"paper"`` or ``"direct"`` law when asked for (default: the flight file's
    ``[autopilot] inner_loop``, else the aircraft's configured law, :mod:`autopilot.host.aircraft_law`: the f16's
    is the direct law shaped by its stability margins).

    The flight file's ``[autopilot]`` table goes on top of ``config`` (the two-loop law's base) or
    ``direct_config`` (the direct law's), whichever flies; the returned host's ``plan`` records the table of what
    flew (:func:`effective_table`). The direct law also takes derivatives per unit of normalized surface position
    (T38, ``control_unit = "norm-position"``): its outputs are then normalized positions and the host's surface gains
    convert them the same way (``control_units``)."""
    inner_loop_of(plan, inner_loop)  # validates the choice asked for
    choice, make, units = law_factory(plan.aircraft, plan.autopilot, inner_loop, direct_config, report, turbulence)
    host = flight.prepare(plan, config, fdm, law_factory=make, control_units=units, law_choice=choice)
    if choice == "direct" and report is not None and not (inner_loop or dict(plan.autopilot).get("inner_loop")):
        # after the trim, as the selection reports (an untrimmable condition stays a one-line error)
        report(f"the direct law, {plan.aircraft}'s configured law (jsbsim_models/{plan.aircraft}/config.toml "
               "[autopilot]; --inner-loop auto flies the zero-dynamics selection's law with its defaults, "
               "--inner-loop paper the paper's two loops)")
    host.plan = dataclasses.replace(plan, autopilot=effective_table(host.law))
    return host


def fly_plan(plan, config: HostConfig | None = None, fdm=None, progress=None, inner_loop: str | None = None):
    """:func:`prepare` then :func:`autopilot.host.flight.fly`; returns ``(FlightResult, Host)``."""
    host = prepare(plan, config, fdm, inner_loop=inner_loop)
    return flight.fly(host, progress), host


def classical_factory(config=None):
    """A ``law_factory`` for the classical baseline (:mod:`autopilot.laws.baseline.classical`)."""
    from autopilot.laws.baseline.classical import ClassicalAutopilot

    def make(nominal, trim, limits, *_host_args):
        return ClassicalAutopilot(nominal, trim, limits, config)

    return make
