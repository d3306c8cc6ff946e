"""avsc: adaptive variable-structure control of redundant robots with obstacle avoidance.

A reproduction and extension of T. Madani, B. Daachi and A. Benallegue, "Adaptive
variable structure controller of redundant robots with mobile/fixed obstacles
avoidance", Robotics and Autonomous Systems 61 (2013) 555-564.

The data flow is one-way::

    scenario (TOML) -> Scenario -> Models -> simulate() -> Result -> metrics, plots, report
"""
from pathlib import Path as _Path

from .sim.jitcache import install as _install_jit_cache

# before any kernel is decorated: the compiled cache follows every numba module of the package
_install_jit_cache(_Path(__file__).parent)

from .scenario import Scenario, ScenarioError, load_scenario  # noqa: E402
from .sim.simulate import simulate  # noqa: E402
from .results.result import Result, load_run  # noqa: E402
from .results.metrics import compute_metrics  # noqa: E402
from .studies.batch import RunOutcome, simulate_many  # noqa: E402
from .studies.tune import tune  # noqa: E402  (optuna is imported only when a study runs)
from .deploy.controller import Controller  # noqa: E402
from . import scene  # noqa: E402  (a user's own loop: the scene's plant, obstacles and model file)
from .scene import ObstacleMotion, model_file, mujoco_plant, obstacle_states  # noqa: E402

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "simulate",
    "simulate_many",
    "RunOutcome",
    "Result",
    "load_run",
    "compute_metrics",
    "tune",
    "Controller",
    "mujoco_plant",
    "obstacle_states",
    "ObstacleMotion",
    "model_file",
]
__version__ = "0.1.0"
