"""Stability-derivative identification from JSBSim trim linearizations (issue 3, ``autopilot identify``).

Public API: :func:`identify`, :func:`identify_grid`, :class:`IdentifiedPoint`, :func:`write_points`,
:func:`derivatives_from_linearization`, :func:`name_modes`, :func:`paper_linear_model`.
"""

from autopilot.identification.identify import GridResult, IdentifiedPoint, identify, identify_grid
from autopilot.identification.io import write_points
from autopilot.identification.mapping import derivatives_from_linearization, name_modes, paper_linear_model

__all__ = ["GridResult", "IdentifiedPoint", "identify", "identify_grid", "write_points",
           "derivatives_from_linearization", "name_modes", "paper_linear_model"]
