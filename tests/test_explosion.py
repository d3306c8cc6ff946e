"""A run whose sampled loop is unstable stops as soon as its torques explode, with a hint.

A user's own 4-link arm (0.4 m links, started at q0 = 0.3 rad per joint) under the paper's law
as printed (h_scale 1, cubic barrier) used to see its torque go 3.7 -> 3.4e3 -> 5.7e10 N m
within four control periods and |dq1| reach 1e34 before the run stopped.  The loop now checks
every torque before it applies it (``simulation.max_torque``).
"""
from __future__ import annotations

import numpy as np

from avsc import load_scenario, simulate

ARM = """
[robot]
link_lengths = [0.4, 0.4, 0.4, 0.4]
q0 = [0.3, 0.3, 0.3, 0.3]
[simulation]
duration = 2.0
[reference]
path = "circle"
center = [0.9, 0.3]
[criterion]  # the paper's law as printed
h_scale = 1.0
barrier_power = 3
h_normalize = 0.0
[[obstacles]]
motion = "static"
position = [0.3, 0.5]
links = [1, 2]
[[obstacles]]
motion = "circular"
position = [0.5, -0.2]
amplitude = 0.15
frequency = 0.25
links = [1, 2]
"""


def _arm(tmp_path, *overrides):
    path = tmp_path / "four.toml"
    path.write_text(ARM)
    return load_scenario(str(path), list(overrides))


def test_an_unstable_loop_stops_before_its_torque_explodes(tmp_path):
    res = simulate(_arm(tmp_path))
    assert res.status == "diverged"
    assert "simulation.max_torque = 10000 N m" in res.message and "it was not applied" in res.message
    assert "simulation.control_period" in res.message and "boundary_layer" in res.message  # the hint
    assert np.all(np.isfinite(res.data))
    # the state never saw the exploding torque
    assert np.max(np.abs(res.dq)) < 100.0
    assert np.max(np.abs(res.final_state["dq"])) < 100.0


def test_the_bound_is_a_scenario_key(tmp_path):
    sc = _arm(tmp_path, "simulation.max_torque=1e12")
    res = simulate(sc)
    assert res.status == "diverged" and "max_joint_speed" in res.message  # caught later, by the rates
    ok = simulate(load_scenario("paper", ["simulation.duration=1"]))
    assert ok.status == "ok" and np.max(np.abs(ok.tau)) < 1e4
