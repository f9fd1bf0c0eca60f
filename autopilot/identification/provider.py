"""Identification as the host's :class:`~autopilot.host.derivatives_provider.DerivativesProvider`.

The package's top level (``autopilot/__init__.py``, the composition root) registers an :class:`IdentificationProvider`
as the host's default, with the margins' law-shape rule (:func:`autopilot.margins.pole_rule.with_pole_choice`)
injected into it, so ``flight.prepare`` and the plugin identify through it without importing identification or the
margins themselves, and identification does not import the margins either: the arrows stay
``identification -> host`` and ``margins -> identification`` (the rule evaluates the margins' loop model, which
linearizes with identification's central differences).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any


class IdentificationProvider:
    """:func:`~autopilot.identification.identify.identify`, the central-difference linearization about the current
    state and an injected pole rule (``choose_gamma_poles(plan, fdm, derivatives, source, law_choice)``, by default
    none: the root injects :func:`autopilot.margins.pole_rule.with_pole_choice`), behind the host's protocol."""

    def __init__(self, choose_gamma_poles: Callable[..., Any] | None = None):
        self._choose_gamma_poles = choose_gamma_poles

    def identify(self, fdm: Any, altitude_ft: float, speed_kcas: float, gamma_deg: float, *, method: str) -> Any:
        from autopilot.identification.identify import identify

        return identify(fdm, altitude_ft, speed_kcas, gamma_deg, method=method)

    def linearize_here(self, fdm: Any, surface_gains: Mapping[str, float], meta: Mapping[str, Any]) -> Any:
        from autopilot.identification.fast import linearize_central
        from autopilot.identification.mapping import derivatives_from_linearization

        lin = linearize_central(fdm)
        s = fdm.state()
        return derivatives_from_linearization(lin.A, lin.B, lin.x_names, lin.u_names, dict(surface_gains),
                                              s.alpha_rad, s.vt_fps, meta=dict(meta)).derivatives

    def choose_gamma_poles(self, plan: Any, fdm: Any, derivatives: Any, source: str, law_choice: str | None) -> Any:
        if self._choose_gamma_poles is None:
            raise RuntimeError("this IdentificationProvider has no pole rule: construct it with "
                               "choose_gamma_poles=autopilot.margins.pole_rule.with_pole_choice (the registered "
                               "default has it)")
        return self._choose_gamma_poles(plan, fdm, derivatives, source, law_choice)
