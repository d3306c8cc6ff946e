"""What a new user meets in the first hour: folders that keep earlier results, an own arm
written with few keys, errors that name every problem and suggest the fix, and the small
commands (``--version``, a bare ``avsc``, ``avsc show``)."""
from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from avsc import load_scenario
from avsc.cli import main
from avsc.scenario import ScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHORT = ["--set", "simulation.duration=0.05", "-q", "--no-figures", "--no-report"]


# --- results are never lost silently -----------------------------------------------------


def test_a_second_run_of_the_same_scene_keeps_the_first(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper", *SHORT]) == 0
    first = (tmp_path / "runs/paper/trajectory.csv").read_bytes()
    # the README's fourth command: another control period, same scene name
    capsys.readouterr()
    assert main(["run", "paper", "--set", "simulation.duration=0.05", "--no-figures", "--no-report",
                 "--set", "simulation.control_period=5e-4"]) == 0
    out = capsys.readouterr()
    assert "runs/paper holds an earlier result, kept; writing runs/paper-2" in out.err
    assert "wrote runs/paper-2/" in out.out
    assert (tmp_path / "runs/paper/trajectory.csv").read_bytes() == first
    sc2 = tomllib.loads((tmp_path / "runs/paper-2/scenario.toml").read_text())
    assert sc2["simulation"]["control_period"] == 5e-4
    assert main(["run", "paper", *SHORT]) == 0
    assert (tmp_path / "runs/paper-3/metrics.json").is_file()


def test_a_file_names_its_folder_and_a_run_folder_reruns_beside_itself(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_arm.toml").write_text('[simulation]\nduration = 0.05\n')  # no name: not "paper"
    assert main(["run", "my_arm.toml", "-q", "--no-figures", "--no-report"]) == 0
    run = tmp_path / "runs/my_arm"
    assert json.loads((run / "metrics.json").read_text())["status"] == "ok"
    assert tomllib.loads((run / "scenario.toml").read_text())["name"] == "my_arm"
    assert not (tmp_path / "runs/paper").exists()
    assert main(["run", "runs/my_arm/scenario.toml", "-q", "--no-figures", "--no-report"]) == 0
    again = tmp_path / "runs/my_arm-2"
    assert (again / "trajectory.csv").read_bytes() == (run / "trajectory.csv").read_bytes()


def test_explicit_out_still_replaces_an_earlier_output(tmp_path):
    out = tmp_path / "mine"
    assert main(["run", "paper", *SHORT, "--out", str(out)]) == 0
    assert main(["run", "paper", *SHORT, "--out", str(out), "--set", "controller.Lambda1=5"]) == 0
    assert tomllib.loads((out / "scenario.toml").read_text())["controller"]["Lambda1"] == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_study_folders_share_one_pattern(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sweep = ["sweep", "paper", "--grid", "controller.Lambda1=5,10", "--set", "simulation.duration=0.05",
             "--workers", "1", "-q"]
    assert main(sweep) == 0 and main(sweep) == 0
    assert (tmp_path / "runs/paper-sweep/sweep.csv").is_file()
    assert (tmp_path / "runs/paper-sweep-2/sweep.csv").is_file()


def test_run_figures_and_report_are_separate_switches(tmp_path):
    out = tmp_path / "r"
    assert main(["run", "paper", "--set", "simulation.duration=0.05", "-q", "--no-report", "--out", str(out)]) == 0
    assert (out / "fig07_path.png").is_file() and not (out / "report.html").exists()
    assert main(["run", "paper", "--set", "simulation.duration=0.05", "-q", "--no-figures", "--out", str(out)]) == 0
    assert (out / "report.html").is_file() and not (out / "fig07_path.png").exists()


# --- an own arm with the defaults ---------------------------------------------------------


def test_single_numbers_broadcast_and_the_dynamics_default_to_uniform_rods():
    sc = load_scenario("paper", ["robot.link_lengths=[0.4, 0.4, 0.4, 0.4]", "robot.link_masses=2"])
    r = sc.robot
    assert r.link_masses == [2.0] * 4
    assert r.link_com == [0.2] * 4
    assert np.allclose(r.link_inertias, 2.0 * 0.4**2 / 12.0, rtol=0, atol=1e-15)
    sc = load_scenario("paper", ["robot.link_lengths=[0.6, 0.6]", "robot.link_com=0.1", "robot.link_inertias=0.01"])
    assert sc.robot.link_com == [0.1, 0.1] and sc.robot.link_inertias == [0.01, 0.01]
    assert sc.robot.link_masses == [1.0, 1.0]


def test_the_paper_arm_is_unchanged_by_the_rod_defaults():
    r = load_scenario("paper").robot
    assert r.link_com == [0.25] * 3 and r.link_inertias == [1.0 / 48.0] * 3 and r.link_masses == [1.0] * 3


def test_every_problem_is_named_in_one_line():
    with pytest.raises(ScenarioError) as e:
        load_scenario("paper", ["robot.link_lengths=[0.4, 0.4, 0.4, 0.4]", "robot.link_masses=[1, 2]",
                                "robot.link_com=[1, 0.1, 0.1, 0.1]", "simulation.duration=-1"])
    msg = str(e.value)
    assert "\n" not in msg and "more]" not in msg
    for part in ("robot.link_masses: needs 4 entries", "link_com[0]: must be in [0, link_lengths[0]]",
                 "simulation.duration"):
        assert part in msg, msg


def test_unknown_keys_suggest_the_nearest_valid_one():
    with pytest.raises(ScenarioError, match=r"robot.link_lenghts: unknown key; did you mean robot.link_lengths\?"):
        load_scenario("paper", ["robot.link_lenghts=[1, 1]"])
    with pytest.raises(ScenarioError, match=r"did you mean obstacles.0.radius\?"):
        load_scenario("paper", ["obstacles.0.radus=0.1"])
    with pytest.raises(ScenarioError) as e:
        load_scenario("paper", ["robot.zzz=1"])
    assert "did you mean" not in str(e.value)


def test_set_indexes_a_list_the_scenario_leaves_at_its_default():
    assert load_scenario("paper", ["robot.q0.1=0.2"]).robot.q0 == [0.0, 0.2, 0.0]
    with pytest.raises(ScenarioError, match=r"robot.q0.5: index 5 out of range \(0..2\)"):
        load_scenario("paper", ["robot.q0.5=0.2"])


def test_a_failing_extends_names_the_key_and_the_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('extends = "papr"\n')
    with pytest.raises(ScenarioError) as e:
        load_scenario(str(f))
    msg = str(e.value)
    assert msg.startswith(f"{f}: extends = 'papr': ") and "not a built-in name" in msg


# --- small commands -----------------------------------------------------------------------


def test_version_bare_and_show(capsys):
    import avsc

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"avsc {avsc.__version__}"
    assert main([]) == 0
    assert "usage: avsc" in capsys.readouterr().out
    assert main(["show", "paper", "--set", "controller.Lambda1=7"]) == 0
    text = capsys.readouterr().out
    shown = tomllib.loads(text)
    assert shown["controller"]["Lambda1"] == 7 and shown["robot"]["link_inertias"] == [1.0 / 48.0] * 3
    assert text == load_scenario("paper", ["controller.Lambda1=7"]).to_toml()


def test_the_built_in_own_arm_runs_clean_on_the_defaults():
    from avsc import compute_metrics, simulate

    sc = load_scenario("four-link")
    assert sc.robot.n == 4 and sc.robot.link_inertias == pytest.approx([0.4**2 / 12.0] * 4)
    assert sc.criterion.h_normalize > 0 and sc.criterion.barrier_power == 4  # the default criterion
    met = compute_metrics(simulate(sc))
    assert met["status"] == "ok" and not met["collision"]
    assert 0.01 < met["min_clearance_m"] < sc.criterion.d0  # the barrier is in range, and holds
    assert met["rms_error_second_half_m"] < 10e-3
