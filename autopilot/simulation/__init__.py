"""Closed-loop simulation of the paper's study: plants (the real aircraft of A1-A3, the ideal aircraft of Eqs.
16-17) flown by :class:`autopilot.laws.paper.two_loop.PaperAutopilot` with a fixed-step RK4 integrator."""

from autopilot.simulation.closed_loop import SimulationResult, simulate, simulate_open_loop
from autopilot.simulation.plants import IdealPlant, RealPlant

__all__ = ["IdealPlant", "RealPlant", "SimulationResult", "simulate", "simulate_open_loop"]
