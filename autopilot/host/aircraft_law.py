"""An aircraft's configured law: the ``[autopilot]`` table of ``jsbsim_models/<aircraft>/config.toml``.

A project aircraft may name the law ``autopilot fly`` flies on it and that law's settings, in the same keys as a
flight file's ``[autopilot]`` table (validated by the same checks,
:func:`autopilot.scenarios.flight_file.check_autopilot_table`; a bad value is a one-line error naming the file).
The table must name its law (``inner_loop = "paper"`` or ``"direct"``) and configures only that law:

* when neither ``--inner-loop`` nor the flight file's ``inner_loop`` chooses the law, the aircraft's ``inner_loop``
  does (instead of the zero-dynamics selection, ``auto``);
* whenever that law flies, the aircraft's keys go beneath the flight file's (a flight file's key wins);
* any other choice (``--inner-loop paper`` on an aircraft configured for the direct law, or ``auto``: the
  zero-dynamics selection) flies that law with its own defaults: the aircraft's keys are not applied;
* ``[autopilot.turbulence]``: keys of the same law that its *turbulence* configuration flies on top of the
  others (campaigns in turbulence, wind or sensor noise, ``autopilot margins --robust``: ``turbulence=True``),
  never in calm air. Chosen per aircraft by the margins of that configuration at trim (README "Flight in
  turbulence": each loop >= 6 dB, 45 deg, delay margin >= 0.1 s), e.g. the 737's gamma error poles at 0.45 of its
  RHP zero instead of 1/3. An aircraft without a named law may have this table alone: its keys then go on the
  law the zero-dynamics selection gives (``auto``; a key that law does not take is the builder's error).

Where it applies: :func:`autopilot.host.wiring.prepare`, i.e. ``autopilot fly``, ``autopilot margins``,
``autopilot fleet`` and the testing helpers, and campaigns (:func:`autopilot.campaign.flights.base_factory`, so
``autopilot compare --perturbations`` too: the f16 flies its direct law in turbulence; its paper's two loops there
keep a delay margin of 0.038 s), and the plugin at engagement (:func:`autopilot.host.wiring.law_factory`, as
:func:`~autopilot.host.wiring.prepare`; its turbulence configuration in JSBSim's turbulence or a steady wind).
``autopilot compare`` without perturbations builds its laws with :func:`autopilot.host.wiring.selecting_factory`
and keeps the zero-dynamics selection.

The f16's table (its stability margins, ``autopilot margins``): the direct law with its error poles and sideslip
rudder shaped for the bare airframe's delay margin (README, ``autopilot margins``); the paper's two loops stay one
``inner_loop = "paper"`` away. The c172p's and the T38's tables name the direct law (the zero-dynamics selection's
choice there too) with a bandwidth schedule over their envelopes (``[autopilot.pole_schedule]``,
:mod:`autopilot.laws.direct.pole_schedule`); the f16's adds one to its poles.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from autopilot.errors import UserInputError

CONFIGURED_LAWS: tuple[str, ...] = ("paper", "direct")


def aircraft_table(aircraft: str) -> dict[str, Any]:
    """The aircraft's ``[autopilot]`` table (validated; empty where the aircraft has none)."""
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.scenarios.flight_file import check_autopilot_table

    cfg = resolve_config(aircraft)
    table = dict(getattr(cfg, "autopilot", {}) or {})
    table.pop("turbulence", None)
    if not table:
        return {}
    where = f"{cfg.path} [autopilot]"
    check_autopilot_table(table, where)
    if table.get("inner_loop") not in CONFIGURED_LAWS:
        raise UserInputError(f"{where}: inner_loop = {table.get('inner_loop')!r}; an aircraft's table configures "
                             f"one law, allowed: {', '.join(CONFIGURED_LAWS)}")
    return table


def turbulence_table(aircraft: str) -> dict[str, Any]:
    """The aircraft's ``[autopilot.turbulence]`` keys (validated as an ``[autopilot]`` table; empty where none)."""
    from autopilot.host.jsbsim_adapter import resolve_config
    from autopilot.scenarios.flight_file import check_autopilot_table

    cfg = resolve_config(aircraft)
    table = dict((getattr(cfg, "autopilot", {}) or {}).get("turbulence", {}) or {})
    if table:
        check_autopilot_table(table, f"{cfg.path} [autopilot.turbulence]")
        if "inner_loop" in table:
            raise UserInputError(f"{cfg.path} [autopilot.turbulence]: inner_loop is not allowed there (the "
                                 "turbulence keys configure the law [autopilot] names)")
    return table


def resolve(aircraft: str, plan_table: Mapping[str, Any], inner_loop: str | None = None,
            turbulence: bool = False) -> tuple[str, dict]:
    """The law choice and the ``[autopilot]`` table it flies with, for a flight of ``aircraft`` whose flight file
    has ``plan_table`` and whose command line asked for ``inner_loop`` (None: not asked); ``turbulence``: the
    turbulence configuration, the aircraft's ``[autopilot.turbulence]`` keys on top of its others (module
    docstring)."""
    plan_table = dict(plan_table)
    ac = aircraft_table(aircraft)
    choice = inner_loop or plan_table.get("inner_loop") or ac.get("inner_loop") or "auto"
    if ac and choice == ac["inner_loop"]:
        table = {k: v for k, v in ac.items() if k != "inner_loop"}
        if turbulence:
            table.update(turbulence_table(aircraft))
        table.update(plan_table)
    elif turbulence and not ac and choice == "auto":
        # no configured law (the zero-dynamics selection chooses): its turbulence keys go on whichever law the
        # selection gives (a key that law does not take is the builder's one-line error)
        table = {**turbulence_table(aircraft), **plan_table}
    else:
        table = plan_table
    table["inner_loop"] = choice
    return choice, table
