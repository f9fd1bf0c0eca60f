"""Aircraft models: the paper's derivative set, the ideal aircraft (Eqs. 16-24) and the real aircraft (Eqs. A1-A3)."""

from autopilot.models.derivatives import Derivatives, IdealConstants

__all__ = ["Derivatives", "IdealConstants"]
