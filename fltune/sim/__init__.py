"""Closed-loop simulator of the flexible link (paper eq. 3): CasADi dynamics, scenarios, and three
loops over the same prepared data (reference, fast path, compiled C loop). See docs/simulator.md.

Importing this package is cheap (casadi is imported inside the functions that need it).
"""

from .results import SimResult
from .scenario import Obstacle, Push, Scenario, SensorOptions
from .simulate import simulate, simulate_reference

__all__ = ["Scenario", "Obstacle", "Push", "SensorOptions", "SimResult", "simulate",
           "simulate_reference"]
