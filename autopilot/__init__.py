"""Flight-path decoupling autopilot after S. J. Asseo (J. Aircraft, 1973), hosted on JSBSim."""

__version__ = "0.1.0"
