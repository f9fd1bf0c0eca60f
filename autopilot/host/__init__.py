"""The JSBSim host: :mod:`autopilot.host.jsbsim_adapter` (the only module importing jsbsim) and the per-aircraft
configurations and bare-airframe variants of :mod:`autopilot.host.variants`."""
