"""Flight-path decoupling autopilot after S. J. Asseo (J. Aircraft, 1973), hosted on JSBSim."""

__version__ = "0.1.0"


def attach(fdm, aircraft=None, **config):
    """Attach the decoupling autopilot to a user's loaded ``jsbsim.FGFDMExec``: see
    :func:`autopilot.host.plugin.attach` (imported on first use, so ``import autopilot`` stays light)."""
    from autopilot.host.plugin import attach as _attach

    return _attach(fdm, aircraft, **config)
