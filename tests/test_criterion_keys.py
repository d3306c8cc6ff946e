"""The ``[criterion]`` keys: a value outside a key's documented range is refused in one line.

The ranges are those of :class:`avsc.scenario.schema.Criterion` (``Field`` bounds, and the
validators of ``h_scale`` and ``h_normalize``, which also take ``"auto"``).  The error names
the key and the bound the value crossed (both bounds for the two validated keys).
"""
from __future__ import annotations

import re

import pytest

from avsc import ScenarioError, load_scenario
from avsc.scenario import Criterion

_H_SCALE = 'must be a number > 0 and <= 1e6, or "auto"'
_H_NORMALIZE = 'must be a number >= 0 and <= 1e6, or "auto"'
VALIDATED = ("h_scale", "h_normalize")
"""The keys whose range is checked by a validator rather than by ``Field`` bounds."""

# (key, value, what the error says of the range)
BELOW = [
    ("k_q", -1.0, "greater than or equal to 0"),
    ("k_obstacle", -1.0, "greater than or equal to 0"),
    ("d0", 0.0, "greater than 0"),
    ("h_scale", 0.0, _H_SCALE),
    ("barrier_power", 2.5, "greater than or equal to 3"),
    ("h_normalize", -0.1, _H_NORMALIZE),
    ("h_feed_limit", -1.0, "greater than or equal to 0"),
    ("safety_range", -0.1, "greater than or equal to 0"),
    ("safety_task", 0.0, "greater than 0"),
    ("safety_h", 0.5, "greater than or equal to 1"),
    ("damper_force", -1.0, "greater than or equal to 0"),
    ("damper_damping", -0.5, "greater than or equal to 0"),
    ("damper_range", 0.0, "greater than 0"),
]
ABOVE = [
    ("k_q", 2e6, "less than or equal to 1000000"),
    ("k_obstacle", 2e6, "less than or equal to 1000000"),
    ("d0", 101.0, "less than or equal to 100"),
    ("h_scale", 2e6, _H_SCALE),
    ("barrier_power", 13.0, "less than or equal to 12"),
    ("h_normalize", 2e6, _H_NORMALIZE),
    ("h_feed_limit", 2e6, "less than or equal to 1000000"),
    ("safety_range", 101.0, "less than or equal to 100"),
    ("safety_task", 1.5, "less than or equal to 1"),
    ("safety_h", 2e3, "less than or equal to 1000"),
    ("damper_force", 2e6, "less than or equal to 1000000"),
    ("damper_damping", 2e6, "less than or equal to 1000000"),
    ("damper_range", 101.0, "less than or equal to 100"),
]


def _bounded(side: str) -> set:
    """The keys with a ``Field`` bound on ``side`` ("lower" or "upper"), and the validated keys."""
    names = ("ge", "gt") if side == "lower" else ("le", "lt")
    fields = Criterion.model_fields
    return {k for k, f in fields.items() if any(hasattr(m, a) for m in f.metadata for a in names)} | set(VALIDATED)


def test_every_key_with_a_range_has_a_case_past_each_bound():
    assert {k for k, _, _ in BELOW} == _bounded("lower")
    assert {k for k, _, _ in ABOVE} == _bounded("upper")


@pytest.mark.parametrize("key, value, bound", BELOW + ABOVE)
def test_out_of_range_keys_are_refused_in_one_line_naming_the_key_and_the_range(key, value, bound):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-intrude", [f"criterion.{key}={value}"])
    msg = str(info.value)
    assert "\n" not in msg.strip(), msg
    assert f"criterion.{key}: " in msg, msg
    assert re.search(re.escape(bound) + r"(?![\d.])", msg), msg  # "<= 1" is not "<= 1000"


@pytest.mark.parametrize("key", ["criterion.h_scale", "criterion.h_normalize", "controller.kappa_max"])
def test_a_huge_value_of_an_auto_key_is_echoed_short(key):
    # the keys that take a number or "auto" echo the value they refuse: cut, so the line stays short
    huge = "[[], [0, 1000001.0], [0, 1" + "0" * 400 + "], 1.35e16]"
    with pytest.raises(ScenarioError) as e:
        load_scenario("paper", [f"{key}={huge}"])
    msg = str(e.value)
    assert "\n" not in msg and key.split(".")[1] in msg and len(msg) < 200, msg
