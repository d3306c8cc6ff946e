"""The resolved scenario: what a run folder's ``scenario.toml`` holds.

Every key is written out, defaults included, and ``criterion.h_scale = "auto"``
is replaced by its number when the scenario is validated, so loading the file
gives back an equal scenario and re-running it reproduces the run.
"""
from __future__ import annotations

import math

import tomli_w

H_SCALE_MAX = 1e6
"""The largest ``criterion.h_scale`` a scenario accepts, and so the largest ``"auto"`` may resolve to
(a resolved scenario must load again)."""


def resolved_h_scale(scenario) -> float:
    """The number ``criterion.h_scale = "auto"`` stands for (kinematics and criterion only).

    Parameters
    ----------
    scenario : Scenario
        A scenario whose ``criterion.h_scale`` may be ``"auto"``.
    """
    from ..control.hscale import auto_h_scale

    k_q = scenario.criterion.k_q
    try:
        c = auto_h_scale(scenario.robot.link_lengths, scenario.reference.center, k_q)
    except ValueError as exc:
        raise ValueError(f"criterion.h_scale: {exc}") from None
    if not (math.isfinite(c) and c <= H_SCALE_MAX):
        raise ValueError(f'criterion.h_scale: "auto" gives {c:.3g} for criterion.k_q = {k_q:.3g}, above the largest '
                         "h_scale 1e6 (c k_q is fixed: raise k_q, or give h_scale as a number)")
    return c


def to_toml(scenario) -> str:
    """The resolved scenario as TOML text; loading it gives back an equal object.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    return tomli_w.dumps(scenario.model_dump(mode="python"))
