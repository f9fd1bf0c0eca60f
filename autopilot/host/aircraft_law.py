"""An aircraft's configured law: the ``[autopilot]`` table of ``jsbsim_models/<aircraft>/config.toml``.

A project aircraft may name the law ``autopilot fly`` flies on it and that law's settings, in the same keys as a
flight file's ``[autopilot]`` table (validated by the same checks,
:func:`autopilot.scenarios.flight_file.check_autopilot_table`; a bad value is a one-line error naming the file).
The table must name its law (``inner_loop = "paper"`` or ``"direct"``) and configures only that law:

* when neither ``--inner-loop`` nor the flight file's ``inner_loop`` chooses the law, the aircraft's ``inner_loop``
  does (instead of the zero-dynamics selection, ``auto``);
* whenever that law flies, the aircraft's keys go beneath the flight file's (a flight file's key wins);
* any other choice (``--inner-loop paper`` on an aircraft configured for the direct law, or ``auto``: the
  zero-dynamics selection) flies that law with its own defaults: the aircraft's keys are not applied.

Where it applies: :func:`autopilot.host.wiring.prepare`, i.e. ``autopilot fly``, ``autopilot margins`` (not with
``--robust``), ``autopilot fleet`` and the testing helpers. Campaigns, ``autopilot compare`` and the plugin build
their laws with :func:`autopilot.host.wiring.selecting_factory` and keep the zero-dynamics selection (the f16: the
paper's two loops; their turbulence figures were measured with them).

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
    if not table:
        return {}
    where = f"{cfg.path} [autopilot]"
    check_autopilot_table(table, where)
    if table.get("inner_loop") not in CONFIGURED_LAWS:
        raise UserInputError(f"{where}: inner_loop = {table.get('inner_loop')!r}; an aircraft's table configures "
                             f"one law, allowed: {', '.join(CONFIGURED_LAWS)}")
    return table


def resolve(aircraft: str, plan_table: Mapping[str, Any], inner_loop: str | None = None) -> tuple[str, dict]:
    """The law choice and the ``[autopilot]`` table it flies with, for a flight of ``aircraft`` whose flight file
    has ``plan_table`` and whose command line asked for ``inner_loop`` (None: not asked); module docstring."""
    plan_table = dict(plan_table)
    ac = aircraft_table(aircraft)
    choice = inner_loop or plan_table.get("inner_loop") or ac.get("inner_loop") or "auto"
    if ac and choice == ac["inner_loop"]:
        table = {k: v for k, v in ac.items() if k != "inner_loop"}
        table.update(plan_table)
    else:
        table = plan_table
    table["inner_loop"] = choice
    return choice, table
