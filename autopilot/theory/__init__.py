"""Nonlinear decoupling theory (Asseo 1973, Eqs. 1-15, Theorems 1-2) for control-affine systems.

    >>> from autopilot.theory import NonlinearSystem
    >>> an = NonlinearSystem(states, inputs, f, B, C).decoupling()      # doctest: +SKIP
    >>> an.relative_degrees, an.D, an.f_star, an.det_D, an.singular_set  # doctest: +SKIP
    >>> law = an.control_law(poles=[[-2, -2, -2], [-1, -1, -1]])         # doctest: +SKIP
    >>> fast = law.bind(params); u = fast(x, v)                          # doctest: +SKIP
"""

from importlib import import_module

from autopilot.errors import NotDecouplableError

_WHERE = {"ChannelGains": "numeric", "ControlLaw": "control_law", "gains_from_poles": "numeric",
          "DecouplingAnalysis": "decoupling", "SingularSet": "decoupling", "relative_degrees": "decoupling",
          "NonlinearSystem": "system", "ZeroDynamics": "numeric", "zero_dynamics": "zero_dynamics"}


def __getattr__(name: str):
    """The engine's names on first use (PEP 562): importing ``autopilot.theory`` (e.g. for :mod:`.codecache`)
    does not import sympy."""
    if name in _WHERE:
        value = getattr(import_module(f"autopilot.theory.{_WHERE[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ChannelGains", "ControlLaw", "DecouplingAnalysis", "NonlinearSystem", "NotDecouplableError",
           "SingularSet", "ZeroDynamics", "gains_from_poles", "relative_degrees", "zero_dynamics"]
