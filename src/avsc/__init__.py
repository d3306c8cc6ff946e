"""avsc: adaptive variable-structure control of redundant robots with obstacle avoidance.

A reproduction and extension of T. Madani, B. Daachi and A. Benallegue, "Adaptive
variable structure controller of redundant robots with mobile/fixed obstacles
avoidance", Robotics and Autonomous Systems 61 (2013) 555-564.

The data flow is one-way::

    scenario (TOML) -> Scenario -> Models -> simulate() -> Result -> metrics, plots, report
"""
from pathlib import Path as _Path

from .sim.jitcache import install as _install_jit_cache
from .sim.inline_copy import install as _install_inline_copy

# before any kernel is decorated: the compiled cache follows every numba module of the package
_install_jit_cache(_Path(__file__).parent)
# before any kernel is compiled: numba's inliner copies a kernel's IR in linear time
_install_inline_copy()

from .scenario import Scenario, ScenarioError, load_scenario  # noqa: E402
from .sim.simulate import simulate  # noqa: E402
from .results.result import Result, load_run  # noqa: E402
from .results.metrics import compute_metrics  # noqa: E402
from . import scene  # noqa: E402  (a user's own loop: the scene's plant, obstacles and model file)
from .scene import ObstacleMotion, model_file, mujoco_plant, obstacle_states  # noqa: E402

# imported at first use: a single run (`avsc run`) needs none of them
_LAZY = {
    "RunOutcome": ".studies.batch",
    "simulate_many": ".studies.batch",
    "tune": ".studies.tune",  # optuna is imported only when a study runs
    "Controller": ".deploy.controller",
}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'avsc' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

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
