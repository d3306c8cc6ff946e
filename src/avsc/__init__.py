"""avsc: adaptive variable-structure control of redundant robots with obstacle avoidance.

A reproduction and extension of T. Madani, B. Daachi and A. Benallegue, "Adaptive
variable structure controller of redundant robots with mobile/fixed obstacles
avoidance", Robotics and Autonomous Systems 61 (2013) 555-564.

The data flow is one-way::

    scenario (TOML) -> Scenario -> Models -> simulate() -> Result -> metrics, plots, report
"""
from .scenario import Scenario, ScenarioError, load_scenario
from .simulate import simulate
from .result import Result, load_run
from .metrics import compute_metrics

__all__ = ["Scenario", "ScenarioError", "load_scenario", "simulate", "Result", "load_run", "compute_metrics"]
__version__ = "0.1.0"
