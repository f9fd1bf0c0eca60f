"""Flight-path decoupling autopilot after S. J. Asseo (J. Aircraft, 1973), hosted on JSBSim."""

from autopilot.host import derivatives_provider as _derivatives_provider

__version__ = "0.1.0"


def attach(fdm, aircraft=None, **config):
    """Attach the decoupling autopilot to a user's loaded ``jsbsim.FGFDMExec``: see
    :func:`autopilot.host.plugin.attach` (imported on first use, so ``import autopilot`` stays light)."""
    from autopilot.host.plugin import attach as _attach

    return _attach(fdm, aircraft, **config)


def _identification_provider():
    """The host's default derivatives provider (:mod:`autopilot.host.derivatives_provider`): identification's,
    imported on first use. Registered here, at the package's top level (the composition root, above every layer),
    because every entry point (the CLI, the apps, the plugin, a user's own ``import autopilot.host...``) imports
    this module first, and the host must not import identification itself (arrows one way). The margins' law-shape
    rule is injected here too, so identification does not import the margins (the margins import identification)."""
    from autopilot.identification.provider import IdentificationProvider
    from autopilot.margins.pole_rule import with_pole_choice

    return IdentificationProvider(choose_gamma_poles=with_pole_choice)


_derivatives_provider.register_default(_identification_provider)
