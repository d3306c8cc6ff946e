"""Scenarios: TOML files validated into frozen objects, the one input of a run.

* :mod:`.schema` - the tables and keys, their ranges and defaults (:class:`Scenario`);
* :mod:`.load` - built-in names, files, ``extends``, ``--set`` overrides, one-line errors;
* :mod:`.geometry` - what is refused at load time (an unreachable path, an obstacle on a link);
* :mod:`.resolved` - the fully resolved scenario written to every run folder;
* ``scenes/`` - the built-in scenarios (``avsc scenarios`` lists them).
"""
from .geometry import desired_path_points, initial_clearances, obstacle_start
from .load import (
    MAX_FILE_BYTES,
    MAX_NESTING,
    apply_overrides,
    as_scenario,
    builtin_names,
    load_scenario,
    parse_value,
    validate,
)
from .schema import (
    Controller,
    Criterion,
    Estimate,
    Faults,
    Obstacle,
    Plant,
    Reference,
    Robot,
    Scenario,
    ScenarioError,
    Simulation,
)

__all__ = [
    "Controller", "Criterion", "Estimate", "Faults", "Obstacle", "Plant", "Reference", "Robot",
    "Scenario", "ScenarioError", "Simulation", "MAX_FILE_BYTES", "MAX_NESTING", "apply_overrides", "as_scenario",
    "builtin_names", "load_scenario", "parse_value", "validate", "desired_path_points",
    "initial_clearances", "obstacle_start",
]
