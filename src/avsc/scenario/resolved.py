"""The resolved scenario: what a run folder's ``scenario.toml`` holds.

Every key is written out, defaults included, and ``criterion.h_scale = "auto"``
is replaced by its number when the scenario is validated, so loading the file
gives back an equal scenario and re-running it reproduces the run.
"""
from __future__ import annotations

import tomli_w


def resolved_h_scale(scenario) -> float:
    """The number ``criterion.h_scale = "auto"`` stands for (kinematics and criterion only).

    Parameters
    ----------
    scenario : Scenario
        A scenario whose ``criterion.h_scale`` may be ``"auto"``.
    """
    from ..control.hscale import auto_h_scale

    try:
        return auto_h_scale(scenario.robot.link_lengths, scenario.reference.center, scenario.criterion.k_q)
    except ValueError as exc:
        raise ValueError(f"criterion.h_scale: {exc}") from None


def to_toml(scenario) -> str:
    """The resolved scenario as TOML text; loading it gives back an equal object.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    return tomli_w.dumps(scenario.model_dump(mode="python"))
