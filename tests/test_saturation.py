"""Torque saturation counted per control period in the loops (avsc.sim.saturation), its metrics and status."""
from __future__ import annotations

import json

import numpy as np
import pytest

from avsc.cli import main
from avsc.results.metrics import saturation_summary
from avsc.sim.saturation import count_saturation, settle_time


def _rows(folder):
    with open(folder / "trajectory.csv", encoding="utf-8") as fh:
        head = fh.readline().strip().split(",")
    return head, np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)


def _count_from_log(folder, limit, t_s):
    """The fraction and the largest step, counted independently from the logged torques (log_every = 1)."""
    head, a = _rows(folder)
    tau = a[:, [i for i, c in enumerate(head) if c.startswith("tau")]]
    t = a[:, 0]
    after = np.flatnonzero(t >= t_s)
    at = np.any(np.abs(tau[after]) >= limit, axis=1)
    steps = np.abs(tau[after] - tau[after - 1]).max()
    return at.mean(), steps


def test_count_saturation_by_hand():
    acc = np.zeros(6)
    acc[2] = 1.0                                   # settle time 1 s, at offset 2
    lim = np.array([2.0, 3.0])
    prev = np.array([0.0, 0.0])
    for t, tau in ((0.5, [9.0, 9.0]), (1.0, [2.0, 0.0]), (1.5, [1.0, -3.0]), (2.0, [0.5, 0.5])):
        tau = np.array(tau)
        count_saturation(acc, 2, t, tau, prev, 0, lim, t == 0.5)
        prev[:] = tau
    # before t_s nothing counts; the step at t = 1.0 (joint 2: 9 -> 0) counts: 9
    np.testing.assert_array_equal(acc[2:], [1.0, 3.0, 2.0, 9.0])
    s = saturation_summary(acc[2:])
    assert s["saturated_fraction_after_settle"] == pytest.approx(2 / 3) and s["periods_after_settle"] == 3
    assert settle_time(600.0) == 20.0 and settle_time(20.0) == 10.0


@pytest.mark.parametrize("scene, sets, n", [
    ("paper", ["simulation.duration=0.4", "simulation.log_every=1", "robot.torque_limits=[4.0, 4.0, 4.0]"], 3),
    ("panda", ["simulation.duration=2", "robot.torque_limits=[0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]"], 7),
])
def test_per_period_count_matches_the_log_and_the_run_says_saturated(tmp_path, capsys, scene, sets, n):
    out = tmp_path / scene
    args = ["run", scene, "--out", str(out), "--no-figures", "--no-report"]
    for s in sets:
        args += ["--set", s]
    rc = main(args)
    std = capsys.readouterr()
    met = json.loads((out / "metrics.json").read_text())
    limit = float(sets[-1].split("[")[1].split(",")[0])
    frac, step = _count_from_log(out, limit, met["settle_time_s"])
    assert met["settle_time_s"] == pytest.approx(float(sets[0].split("=")[1]) / 2)
    assert met["saturated_fraction_after_settle"] == pytest.approx(frac, abs=1e-12)
    assert met["max_torque_step_after_settle_Nm"] == pytest.approx(step, rel=1e-12)
    assert frac > 0.01                             # these limits do saturate: the run must say so
    assert met["status"] == "saturated" and rc == 4
    assert "saturated" in std.out and "avsc: saturated:" in std.err and "torque limits:" in std.out


def test_an_unsaturated_run_stays_ok(tmp_path, capsys):
    out = tmp_path / "p"
    rc = main(["run", "panda", "--out", str(out), "--no-figures", "--no-report", "--set", "simulation.duration=2"])
    met = json.loads((out / "metrics.json").read_text())
    assert rc == 0 and met["status"] == "ok"
    assert met["saturated_fraction_after_settle"] == 0.0 and met["periods_after_settle"] == 1000
