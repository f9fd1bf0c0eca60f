"""Which law flies, and how it is built: the one place the CLI, ``fly_plan``, compare and campaigns use.

A *law factory* is ``make(nominal, trim, limits, host_config=None, *extra) -> law``; :func:`autopilot.host.flight.prepare`
calls it once the aircraft is trimmed and its derivatives are known. :func:`selecting_factory` runs the inner-loop
selection (:mod:`autopilot.host.selection`: the zero dynamics of Eq. 21 at trim) and builds the paper's two-loop
law (:class:`~autopilot.laws.paper.six_dof.HostAutopilot`) where they are stable, the direct law
(:class:`~autopilot.laws.direct.six_dof.HostDirectAutopilot`) where they are not, or the one asked for.
"""

from __future__ import annotations

from dataclasses import replace

from autopilot.errors import UserInputError
from autopilot.host import flight
from autopilot.host.selection import select_inner_loop
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig


def factory(config: DirectHostConfig | None = None):
    """A ``law_factory`` for :func:`autopilot.host.flight.prepare` (its ``config`` argument is ignored)."""

    def make(nominal, trim, limits, _host_config=None, *extra):
        return HostDirectAutopilot(nominal, trim, limits, config, *extra[:1])

    return make


def prepare(plan, config: HostConfig | None = None, fdm=None, inner_loop: str = "auto", report=None,
            direct_config: DirectHostConfig | None = None):
    """Load, trim and build the law that flies ``plan``: the zero-dynamics selection (``inner_loop="auto"``, what
    ``autopilot fly`` does), or the ``"paper"`` or ``"direct"`` law when asked for.

    ``config`` configures the paper's two-loop law (default: the flight file's ``[autopilot]`` table,
    :func:`autopilot.host.flight.host_config`), ``direct_config`` the direct law. The direct law also takes
    derivatives per unit of normalized surface position (T38, ``control_unit = "cmd-norm"``): its outputs are then
    normalized positions and the host's surface gains convert them the same way (``control_units``)."""
    make = factory(direct_config) if inner_loop == "direct" else selecting_factory(inner_loop, direct_config, report)
    units = ("rad",) if inner_loop == "paper" else ("rad", "cmd-norm")
    return flight.prepare(plan, config, fdm, law_factory=make, control_units=units)


def fly_plan(plan, config: HostConfig | None = None, fdm=None, progress=None, inner_loop: str = "auto"):
    """:func:`prepare` then :func:`autopilot.host.flight.fly`; returns ``(FlightResult, Host)``."""
    host = prepare(plan, config, fdm, inner_loop=inner_loop)
    return flight.fly(host, progress), host


def classical_factory(config=None):
    """A ``law_factory`` for the classical baseline (:mod:`autopilot.laws.baseline.classical`)."""
    from autopilot.laws.baseline.classical import ClassicalAutopilot

    def make(nominal, trim, limits, *_host_args):
        return ClassicalAutopilot(nominal, trim, limits, config)

    return make


def selecting_factory(inner_loop: str = "auto", config: DirectHostConfig | None = None, report=None):
    """A ``law_factory`` that runs the zero-dynamics selection (:func:`autopilot.host.selection.select_inner_loop`)
    on the flight's derivatives: the direct law where Eq. 21's zero dynamics are unstable (or when asked for), the
    host's two-loop law (:class:`~autopilot.laws.paper.six_dof.HostAutopilot`) where they are stable (or when
    asked for: with an :class:`~autopilot.host.selection.UnstableInnerLoopWarning` before the flight on an unstable
    airframe). ``report(text)`` (default: nothing) receives the one-line selection report; the law carries it as
    ``law.selection``.
    """
    def make(nominal, trim, limits, host_config=None, *extra):
        sel = select_inner_loop(nominal, inner_loop)
        if sel.representation == "direct":
            law = HostDirectAutopilot(nominal, trim, limits, config, *extra[:1])
        else:
            hc = host_config or HostConfig()
            try:
                law = HostAutopilot(nominal, trim, limits, hc, *extra)
            except UserInputError:
                if not (sel.warning and hc.q_feedback):
                    raise
                # the paper's q feedback has no design where the internal mode is unstable: fly without it
                law = HostAutopilot(nominal, trim, limits, replace(hc, q_feedback=False), *extra)
        law.selection = sel
        if report is not None:
            report(sel.report + (f"\nWARNING: {sel.warning}" if sel.warning else ""))
        return law

    return make
