"""Where the host gets derivatives it has to identify: a provider handed in from above (dependency injection).

The host identifies on demand in two places: :func:`autopilot.host.flight.prepare` for an initial condition that
no stored derivative file covers (and, on an aircraft without a project configuration, chooses the direct law's
gamma error poles from the elevator loop's margins at trim), and the plugin
(:class:`autopilot.host.plugin.Autopilot`) at engagement and re-identification. Identification and the margins sit
*above* the host (``identification -> host``: they trim and linearize through the adapter and fly the host's law),
so the host must not import them. It calls a :class:`DerivativesProvider` instead:

* passed explicitly (``flight.prepare(..., provider=...)``, ``autopilot.attach(fdm, derivatives_provider=...)``),
  or else
* the default registered with :func:`register_default` by the package's top level (``autopilot/__init__.py``
  registers :mod:`autopilot.identification.provider`'s, resolved on first use so ``import autopilot`` stays
  light). Every import of a host module imports the package's top level first, so the default is always there for
  the CLI, the apps and a user's own code alike.

Nothing here imports above the host (``tests/test_layering.py`` scans every module under ``autopilot/host``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class DerivativesProvider(Protocol):
    """What the host asks of an identification (units in the names; angles in deg as the flight file gives them)."""

    def identify(self, fdm: Any, altitude_ft: float, speed_kcas: float, gamma_deg: float, *, method: str) -> Any:
        """Trim ``fdm`` (an :class:`~autopilot.host.jsbsim_adapter.FDM`) at the condition, linearize it there with
        ``method`` (``"central"`` or ``"fglinearization"``) and return the point: an object with ``derivatives``
        (:class:`~autopilot.models.derivatives.Derivatives`), ``method`` (str), ``surface_gains`` (axis -> rad per
        normalized position) and ``trim`` (:class:`~autopilot.host.jsbsim_adapter.TrimPoint`). Raises
        :class:`~autopilot.errors.TrimError` where it does not trim."""

    def linearize_here(self, fdm: Any, surface_gains: Mapping[str, float], meta: Mapping[str, Any]) -> Any:
        """Derivatives of ``fdm`` linearized about its current state, no trim (the plugin's ``"state-copy"``),
        with ``surface_gains`` as measured there and ``meta`` for the record."""

    def choose_gamma_poles(self, plan: Any, fdm: Any, derivatives: Any, source: str, law_choice: str | None) -> Any:
        """``derivatives`` of an aircraft without a configuration, with the direct law's gamma error-pole scale
        chosen at trim stored in ``meta`` (``gamma_error_radius_rad_s``, ``pole_rule``: what
        :func:`autopilot.host.wiring.discovered_direct_base` reads)."""


_default: DerivativesProvider | None = None
_default_factory: Callable[[], DerivativesProvider] | None = None


def register_default(factory: Callable[[], DerivativesProvider]) -> None:
    """Register the default provider: ``factory()`` is called once, on the first :func:`resolve` without an
    explicit provider (a later registration replaces the earlier one)."""
    global _default, _default_factory
    _default, _default_factory = None, factory


def resolve(provider: DerivativesProvider | None = None) -> DerivativesProvider:
    """``provider`` if given, else the registered default (:func:`register_default`)."""
    global _default
    if provider is not None:
        return provider
    if _default is None:
        if _default_factory is None:
            raise RuntimeError("no derivatives provider: pass one (provider=...) or register a default "
                               "(autopilot.host.derivatives_provider.register_default)")
        _default = _default_factory()
    return _default
