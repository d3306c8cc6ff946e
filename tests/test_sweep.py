"""``simulate_many`` and ``avsc sweep``."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from avsc import compute_metrics, load_scenario, simulate
from avsc.studies.batch import simulate_many
from avsc.cli import main
from avsc.studies.sweep import SweepError, build_points, split_top_level
from helpers import assert_refused

SHORT = ["simulation.duration=0.2"]


def test_grid_is_the_cartesian_product_and_splits_only_top_level_commas():
    assert split_top_level("[0.1, 0.2],'a,b',3") == ["[0.1, 0.2]", "'a,b'", "3"]
    keys, points = build_points(["controller.name='avs','avs-53'", "robot.q0=[0,0,0],[0.1,0,0],[0.2,0,0]"], [], None, 0)
    assert keys == ["controller.name", "robot.q0"]
    assert len(points) == 6
    assert points[0] == {"controller.name": "'avs'", "robot.q0": "[0,0,0]"}
    assert points[5] == {"controller.name": "'avs-53'", "robot.q0": "[0.2,0,0]"}


def test_sample_is_seeded_in_range_and_typed_by_the_base_value():
    base = load_scenario("paper").model_dump()
    ranges = ["controller.alpha=5:40", "controller.w=0.1:100:log", "simulation.plant_substeps=1:4"]
    keys, a = build_points([], ranges, 200, 3, base)
    _, b = build_points([], ranges, 200, 3, base)
    _, c = build_points([], ranges, 200, 4, base)
    assert a == b and a != c
    alpha = np.array([float(p["controller.alpha"]) for p in a])
    w = np.array([float(p["controller.w"]) for p in a])
    sub = [p["simulation.plant_substeps"] for p in a]
    assert alpha.min() >= 5 and alpha.max() <= 40 and len(set(alpha)) == 200
    assert w.min() >= 0.1 and w.max() <= 100
    # log-uniform: about as many draws in each decade
    counts = np.histogram(np.log10(w), bins=[-1, 0, 1, 2])[0]
    assert counts.min() > 40
    assert set(sub) == {"1", "2", "3", "4"}


def test_grid_and_sample_cross():
    base = load_scenario("paper").model_dump()
    keys, points = build_points(["controller.name='avs','avs-53'"], ["controller.alpha=5:40"], 3, 0, base)
    assert len(points) == 6
    assert [p["controller.alpha"] for p in points[:3]] == [p["controller.alpha"] for p in points[3:]]


@pytest.mark.parametrize(
    "grid, ranges, sample, needle",
    [
        ([], [], None, "nothing to sweep"),
        (["controller.alpha"], [], None, "--grid 'controller.alpha'"),
        ([], ["controller.alpha=1:2"], None, "needs --sample"),
        ([], ["controller.alpha=2:1"], 3, "LO <= HI"),
        ([], ["controller.alpha=a:b"], 3, "must be numbers"),
        (["controller.alpha=1,2"], ["controller.alpha=1:2"], 2, "swept twice"),
        ([], ["controller.alpha=1:2"], 0, "must be >= 1"),
    ],
)
def test_malformed_specs_name_the_key(grid, ranges, sample, needle):
    with pytest.raises(SweepError, match=needle.replace("[", r"\[")):
        build_points(grid, ranges, sample, 0)


@pytest.mark.slow
def test_outcomes_do_not_depend_on_the_number_of_workers():
    scs = [
        load_scenario("paper", SHORT + [f"controller.alpha={a}", "faults.q_noise_std=1e-4", "faults.drop_probability=0.05"])
        for a in (5.0, 10.0, 20.0, 40.0, 80.0)
    ]
    seen = []
    one = simulate_many(scs, workers=1)
    two = simulate_many(scs, workers=2, keep=True, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (5, 5) and len(seen) == 5
    for sc, a, b in zip(scs, one, two):
        assert a.scenario == sc and b.scenario == sc  # input order
        assert a.metrics == b.metrics
    # and they are the runs themselves
    direct = simulate(scs[2])
    assert np.array_equal(two[2].result.data, direct.data)
    assert two[2].metrics == compute_metrics(direct)
    assert len({o.metrics["rms_error_m"] for o in one}) == 5


@pytest.mark.slow
def test_sweep_cli_writes_one_row_per_run(tmp_path, capsys):
    out = tmp_path / "sw"
    rc = main(["sweep", "paper", "--set", "simulation.duration=0.2", "--grid", "controller.Lambda1=5,20",
               "--sample", "2", "--range", "controller.alpha=5:40", "--seed", "1", "--workers", "2", "--out", str(out), "-q", "--no-figures"])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml", "sweep.csv", "sweep.json", "sweep.md"]
    rows = list(csv.DictReader(open(out / "sweep.csv", encoding="utf-8")))
    assert len(rows) == 4
    assert [r["controller.Lambda1"] for r in rows] == ["5", "5", "20", "20"]
    assert rows[0]["controller.alpha"] == rows[2]["controller.alpha"]
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["runs"] == 4 and spec["seed"] == 1
    # a row carries the metrics of that very run
    r = rows[3]
    res = simulate(load_scenario("paper", ["simulation.duration=0.2", "controller.Lambda1=20", f"controller.alpha={r['controller.alpha']}"]))
    met = compute_metrics(res)
    assert float(r["rms_error_second_half_m"]) == met["rms_error_second_half_m"]
    assert float(r["min_clearance_m"]) == met["min_clearance_m"]
    assert r["status"] == "ok"
    md = (out / "sweep.md").read_text().splitlines()
    assert len(md) == 2 + 4 and md[0].startswith("| run | controller.Lambda1 | controller.alpha | status |")


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--grid", "controller.nope=1,2"], "controller.nope"),
        (["--grid", "controller.Lambda1=5,-1"], "controller.Lambda1"),
        (["--sample", "2", "--range", "controller.alpha=5"], "controller.alpha"),
        (["--grid", "obstacles.3.radius=0.1,0.2"], "obstacles.3.radius"),
    ],
)
def test_sweep_cli_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, argv, needle):
    assert_refused(["sweep", "paper", "--out", str(tmp_path / "sw"), *argv], needle, capsys, tmp_path)


def test_diverged_runs_are_rows_not_failures(tmp_path):
    out = tmp_path / "sw"
    rc = main(["sweep", "paper", "--set", "simulation.duration=2", "--grid", "simulation.control_period=1e-4,1e-3",
               "--out", str(out), "-q"])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "sweep.csv", encoding="utf-8")))
    assert [r["status"] for r in rows] == ["ok", "diverged"]
    assert "diverged at t =" in rows[1]["message"]
    assert math.isfinite(float(rows[1]["t_end"])) and float(rows[1]["t_end"]) < 2.0
