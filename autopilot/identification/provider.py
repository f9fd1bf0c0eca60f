"""Identification as the host's :class:`~autopilot.host.derivatives_provider.DerivativesProvider`.

The package's top level (``autopilot/__init__.py``) registers :data:`PROVIDER` as the host's default, so
``flight.prepare`` and the plugin identify through it without importing identification (or the margins the pole
rule uses) themselves: the arrows stay ``identification -> host``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


class IdentificationProvider:
    """:func:`~autopilot.identification.identify.identify`, the central-difference linearization about the current
    state and the pole rule of :mod:`autopilot.margins.pole_rule`, behind the host's protocol."""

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
        from autopilot.margins.pole_rule import with_pole_choice

        return with_pole_choice(plan, fdm, derivatives, source, law_choice)


PROVIDER = IdentificationProvider()
"""The default provider (registered by ``autopilot/__init__.py``)."""
