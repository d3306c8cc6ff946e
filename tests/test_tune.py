"""``avsc tune`` and ``avsc.tune``: reproducible studies, exact tuned.toml, penalised failures, resume, refusals."""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import sys

import numpy as np
import pytest

from avsc import compute_metrics, load_run, load_scenario, simulate
from avsc.cli import main
from avsc.sim.models import build_models
from avsc.studies.tune import SUMMARY_KEYS, tune
from avsc.studies.tune_space import (
    DEFAULT_SPACE,
    PLANT_KEYS,
    Robust,
    TuneError,
    Weights,
    build_space,
    draw_plants,
    run_score,
)
from helpers import assert_refused

SHORT = ["simulation.duration=0.3"]
SMALL = ["controller.Lambda1=2:40:log", "controller.beta=0.01:10:log"]


def _cells(row):
    return row[:-1]  # everything but the trial's wall time


def _study(tmp_path, name="s", **kw):
    args = dict(trials=4, fixed=SHORT, space=SMALL, workers=1, seed=7, journal=tmp_path / "j.journal", study=name)
    args.update(kw)
    return tune("paper", **args)


def test_seeded_one_worker_study_is_reproducible(tmp_path):
    a = _study(tmp_path, "a")
    b = _study(tmp_path, "b")
    c = _study(tmp_path, "c", seed=8)
    assert [_cells(r) for r in a.rows] == [_cells(r) for r in b.rows]
    assert [_cells(r) for r in a.rows] != [_cells(r) for r in c.rows]
    assert len(a.rows) == 4 and a.best_value == min(r[2] for r in a.rows)
    # the first trial is the scenario's own gains (clipped into the space)
    first = dict(zip(a.header, a.rows[0]))
    assert (first["controller.Lambda1"], first["controller.beta"], first["controller.alpha"]) == (10.0, 5.0, 20.0)
    assert first["controller.boundary_layer"] == 1e-5  # the paper's 0 is below the space


@pytest.mark.slow
def test_a_batch_gives_the_same_study_on_one_or_two_workers(tmp_path):
    one = _study(tmp_path, "w1", batch=2, workers=1)
    two = _study(tmp_path, "w2", batch=2, workers=2)
    assert [_cells(r) for r in one.rows] == [_cells(r) for r in two.rows]


def test_tuned_toml_reproduces_the_best_trial_bit_for_bit(tmp_path, capsys):
    out = tmp_path / "tuned"
    argv = ["tune", "paper", "--trials", "3", "--workers", "1", "--out", str(out), "-q", "--no-figures"]
    argv += [x for s in SHORT for x in ("--set", s)] + [x for r in SMALL for x in ("--range", r)]
    assert main(argv) == 0
    text = (out / "tuned.toml").read_text()
    assert 'extends = "paper"' in text
    import tomllib

    data = tomllib.loads(text)
    assert set(data) == {"extends", "name", "description", "controller", "simulation"}
    assert {f"controller.{k}" for k in data["controller"]} == set(DEFAULT_SPACE)  # the gains only
    assert data["simulation"] == {"duration": 0.3}  # and the --set keys
    rows = list(csv.DictReader(open(out / "trials.csv")))
    best = min(rows, key=lambda r: float(r["score"]))
    run = tmp_path / "run"
    assert main(["run", str(out / "tuned.toml"), "--out", str(run), "-q", "--no-report"]) == 0
    # the trajectory written by `avsc run tuned.toml` is the best trial's run: its metrics, computed
    # in one pass as for the trial (metrics.json sums chunk by chunk), equal the trial's exactly
    res = load_run(run)
    met = compute_metrics(res)
    gains = [f"{k}={float(best[k])!r}" for k in best if k.startswith("controller.")]
    trial = simulate(load_scenario("paper", SHORT + gains))
    assert np.array_equal(res.data, trial.data)
    for k in SUMMARY_KEYS:
        if k == "status":
            assert met[k] == best[k]
        elif k == "collision":
            assert str(met[k]).lower() == best[k]
        else:
            assert met[k] == float(best[k]), k  # repr round trip: exact
    info = json.loads((out / "tune.json").read_text())
    assert info["tuned_toml_reproduces_best_trial"] is True
    assert (out / "study.journal").is_file() and (out / "scenario.toml").is_file()
    # the same command again resumes the study (journal beside the folder): no new trial
    assert main(argv) == 0
    assert json.loads((out / "tune.json").read_text())["new_trials"] == 0


def test_failed_runs_are_penalised_not_fatal(tmp_path, capsys):
    # every command reaches the 0.5 N m torque limit: all trials fail and the study still ends
    r = _study(tmp_path, fixed=SHORT + ["robot.torque_limits=[0.5, 0.5, 0.5]"], trials=3)
    assert all(row[1] == "complete" and row[3] == "torque limit" and row[2] >= 1.0 for row in r.rows)
    out = tmp_path / "o"
    argv = ["tune", "paper", "--trials", "2", "--workers", "1", "--no-figures", "--out", str(out),
            "--set", SHORT[0], "--set", "robot.torque_limits=[0.5, 0.5, 0.5]"]
    assert main(argv) == 0
    assert "no trial passed: the best one failed (torque limit)" in capsys.readouterr().out
    w = Weights()
    ok = {"status": "ok", "all_finite": True, "collision": False, "rms_error_second_half_m": 1e-3,
          "torque_variation_per_s": 1e6, "peak_torque": 100.0, "rms_error_m": 2e-3, "faults": {"saturated_fraction": 0.0}}
    assert run_score(ok, w) == (pytest.approx(1e-3 + 1e-3 + 1e-4), "")
    assert run_score({**ok, "collision": True}, w) == (1.0 + 2e-3, "collision")
    assert run_score({**ok, "status": "diverged", "rms_error_m": math.nan}, w) == (2.0, "diverged")
    assert run_score({**ok, "all_finite": False}, w)[1] == "non-finite"


def test_a_study_resumes_and_refuses_another_problem(tmp_path):
    first = _study(tmp_path, trials=3)
    more = _study(tmp_path, trials=5)
    assert more.new_trials == 2 and len(more.rows) == 5
    assert [_cells(r) for r in more.rows[:3]] == [_cells(r) for r in first.rows]
    with pytest.raises(TuneError, match="different space"):
        _study(tmp_path, space=["controller.alpha=1:2"])


def test_interrupt_keeps_finished_trials_and_resumes(tmp_path):
    calls = []

    def stop(done, total, best):
        calls.append(done)
        if done >= 2.5:  # in the middle of the third trial's batch
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt, match="finished trials kept"):
        _study(tmp_path, trials=6, batch=2, workers=1, progress=stop)
    r = _study(tmp_path, trials=6, batch=2, workers=1)
    states = [row[1] for row in r.rows]
    assert states.count("complete") == 6 and states.count("fail") == 2
    assert r.new_trials == 4


def test_a_ctrl_c_inside_a_run_stops_the_study_not_scores_it(tmp_path, monkeypatch):
    import avsc.studies.batch as batch

    real, calls = batch._run_one, []

    def run_one(sc, keep):
        out = real(sc, keep)
        calls.append(1)
        if len(calls) == 3:  # what simulate() returns after the first Ctrl-C in this process
            out = dataclasses.replace(out, status="interrupted")
        return out

    monkeypatch.setattr(batch, "_run_one", run_one)
    with pytest.raises(KeyboardInterrupt, match="2 finished trials kept"):
        _study(tmp_path, trials=6, workers=1)
    monkeypatch.setattr(batch, "_run_one", real)
    r = _study(tmp_path, trials=4, workers=1)
    assert [row[1] for row in r.rows].count("fail") == 1 and "interrupted" not in [row[3] for row in r.rows]


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--range", "controller.alpha=5:1"], "--range controller.alpha: needs finite LO <= HI"),
        (["--range", "controller.nope=1:2"], "--range controller.nope: not a numeric key"),
        (["--range", "robot.gravity=1:2"], "only the law's keys"),
        (["--range", "controller.w=0:2:log"], "log range needs LO > 0"),
        (["--range", "controller.Lambda1=-1:2"], "controller.Lambda1: must be > 0"),
        (["--set", "controller.nope=3"], "controller.nope: unknown key"),
        (["--perturb", "mass=1:2"], "--perturb 'mass': must be one of"),
        (["--robust", "2", "--set", "controller.name='computed-torque'"], "robust tuning needs a model-free law"),
        (["--trials", "0"], "--trials: must be >= 1"),
    ],
)
def test_bad_input_is_refused_in_one_line_before_anything_runs(tmp_path, capsys, extra, needle):
    # neither the folder nor its study journal (t.journal beside it)
    assert_refused(["tune", "paper", "--out", str(tmp_path / "t"), "-q", *extra], needle, capsys, tmp_path)


def test_without_optuna_the_command_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)
    assert main(["tune", "paper", "--out", str(tmp_path / "t"), "-q"]) == 2
    assert "pip install 'avsc[tune]'" in capsys.readouterr().err


def test_robust_plants_change_only_the_plant():
    base = load_scenario("paper")
    raw = base.model_dump()
    rob = Robust(k=4, seed=3)
    plants = draw_plants(raw, rob)
    assert plants == draw_plants(raw, rob) and plants != draw_plants(raw, Robust(k=4, seed=4))
    nominal = build_models(base)
    for items in plants:
        assert {it.partition("=")[0] for it in items} <= set(PLANT_KEYS)
        md = build_models(load_scenario("paper", items))
        assert not np.array_equal(md.plant_dyn, nominal.plant_dyn)
        for f in dataclasses.fields(md):
            if f.name.startswith(("plant_", "est_")):
                continue  # the plant, and the model only model-based laws (refused) would see
            a, b = getattr(md, f.name), getattr(nominal, f.name)
            assert (np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b), f.name
        sc = load_scenario("paper", items)
        r = sc.robot
        assert all(0.5 <= m <= 2.0 for m in r.link_masses) and 0.0 <= r.payload_mass <= 2.0


def test_robust_study_scores_the_worst_plant(tmp_path):
    r = _study(tmp_path, trials=2, robust=Robust(k=2, seed=1))
    assert len(r.plants) == 2 and len(r.best_plant_scores) == 2
    assert r.best_value == max(r.best_plant_scores)
    # the score of a plant is the score of that plant's own run
    sc = load_scenario("paper", SHORT + r.plants[1] + [f"{k}={v!r}" for k, v in r.best_params.items()])
    assert run_score(compute_metrics(simulate(sc)), Weights())[0] == r.best_plant_scores[1]


def test_default_space_and_fixed_keys():
    raw = load_scenario("paper").model_dump()
    keys = [p.key for p in build_space(raw, [], ["controller.beta=0.05"])]
    assert "controller.beta" not in keys and "controller.Lambda1" in keys and "controller.boundary_layer" in keys
    with pytest.raises(TuneError, match="nothing to tune"):
        build_space({"controller": {"name": "pd-sign"}}, [], [])


def test_timeout_stops_after_the_first_batch(tmp_path):
    r = _study(tmp_path, trials=50, timeout=1e-9, batch=2)
    assert r.new_trials == 2 and len(r.rows) == 2


def test_python_api_on_a_scenario_object(tmp_path):
    import avsc
    from avsc.studies.tune_output import write_tune_folder

    sc = load_scenario("paper", SHORT)
    r = avsc.tune(sc, trials=2, space=SMALL, workers=1)
    assert isinstance(r.best, avsc.Scenario) and [t["trial"] for t in r.trials] == [0, 1]
    assert r.best.controller.Lambda1 == r.best_params["controller.Lambda1"]
    info = write_tune_folder(tmp_path / "o", r, extends=None, figures=False, workers=1)
    assert 'extends = "base.toml"' in (tmp_path / "o" / "tuned.toml").read_text()
    assert info["tuned_toml_reproduces_best_trial"] is True


def test_robust_folder_shows_default_and_tuned_gains_on_every_plant(tmp_path):
    from avsc.studies.tune_output import write_tune_folder

    r = _study(tmp_path, trials=2, robust=Robust(k=2, seed=1))
    info = write_tune_folder(tmp_path / "o", r, extends="paper", fixed=SHORT, workers=1)
    assert info["tuned_toml_reproduces_best_trial"] is True
    assert info["plants_worst"]["tuned_score_m"] == r.best_value
    plants = list(csv.DictReader(open(tmp_path / "o" / "plants.csv")))
    assert [float(p["tuned_score"]) for p in plants] == r.best_plant_scores
    for name in ("history.png", "params.png", "default_vs_tuned.png", "plants.png", "report.html"):
        assert (tmp_path / "o" / name).stat().st_size > 0


def test_tpe_sampler_is_seeded_too(tmp_path):
    a = _study(tmp_path, "ta", sampler="tpe", trials=3)
    b = _study(tmp_path, "tb", sampler="tpe", trials=3)
    assert [_cells(r) for r in a.rows] == [_cells(r) for r in b.rows]
    with pytest.raises(TuneError, match="--sampler: must be one of"):
        _study(tmp_path, "tc", sampler="grid")
