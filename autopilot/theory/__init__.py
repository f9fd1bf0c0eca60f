"""Nonlinear decoupling theory (Asseo 1973, Eqs. 1-15, Theorems 1-2) for control-affine systems.

    >>> from autopilot.theory import NonlinearSystem
    >>> an = NonlinearSystem(states, inputs, f, B, C).decoupling()      # doctest: +SKIP
    >>> an.relative_degrees, an.D, an.f_star, an.det_D, an.singular_set  # doctest: +SKIP
    >>> law = an.control_law(poles=[[-2, -2, -2], [-1, -1, -1]])         # doctest: +SKIP
    >>> fast = law.bind(params); u = fast(x, v)                          # doctest: +SKIP
"""

from autopilot.errors import NotDecouplableError
from autopilot.theory.control_law import ChannelGains, ControlLaw, gains_from_poles
from autopilot.theory.decoupling import DecouplingAnalysis, SingularSet, relative_degrees
from autopilot.theory.system import NonlinearSystem
from autopilot.theory.zero_dynamics import ZeroDynamics, zero_dynamics

__all__ = ["ChannelGains", "ControlLaw", "DecouplingAnalysis", "NonlinearSystem", "NotDecouplableError",
           "SingularSet", "ZeroDynamics", "gains_from_poles", "relative_degrees", "zero_dynamics"]
