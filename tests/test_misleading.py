"""Results that say what happened: a collided run, kept tuning figures, a drive that waits in
words, a cluster checked before a folder is announced, a second Ctrl-C that keeps the data, and
an obstacle touching a link at t = 0 refused."""
from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from avsc import load_scenario
from avsc.cli import main
from avsc.results import result as result_mod
from avsc.scenario import ScenarioError

FAST = ["--set", "simulation.duration=1.5"]  # fast-obstacle: the disc reaches the arm within 1.5 s


def _clearances(folder: Path) -> np.ndarray:
    """The ``clearance*`` columns of a run folder's trajectory.csv, read directly."""
    with open(folder / "trajectory.csv", encoding="utf-8") as fh:
        head = fh.readline().strip().split(",")
    data = np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    return data[:, [i for i, c in enumerate(head) if c.startswith("clearance")]]


# --- 1. a colliding run is "collided", everywhere ------------------------------------------------


def test_run_status_words():
    from avsc.results.outcomes import FINISHED, run_status

    assert run_status("ok", True) == "collided" and run_status("ok", False) == "ok"
    assert run_status("diverged", True) == "diverged" and run_status("interrupted", True) == "interrupted"
    assert set(FINISHED) == {"ok", "collided", "saturated"}


def test_a_colliding_run_says_collided_and_exits_3(tmp_path, capsys):
    out = tmp_path / "fo"
    rc = main(["run", "fast-obstacle", "--out", str(out), "--no-figures", "--no-report", *FAST])
    std = capsys.readouterr()
    clear = _clearances(out)
    assert clear.min() < 0.0  # the CSV itself shows a link inside the obstacle
    met = json.loads((out / "metrics.json").read_text())
    assert met["status"] == "collided" and met["collision"] is True
    assert met["message"].startswith("a link entered an obstacle: first at t = ")
    assert std.out.startswith("fast-obstacle: collided ")
    assert rc == 3
    assert std.err.count("\n") == 1 and std.err.startswith("avsc: collided: a link entered an obstacle")
    # the folder reloads with the same word
    assert result_mod.load_run(out).status == "collided"


def test_a_clear_run_stays_ok_and_exits_0(tmp_path):
    out = tmp_path / "fo"
    assert main(["run", "fast-obstacle", "--out", str(out), "-q", "--no-figures", "--no-report",
                 "--set", "simulation.duration=0.2", "--set", "robot.torque_limits=[]"]) == 0  # no torque limit:
    # with the scene's 50 N m the 0.2 s transient keeps a motor at its limit (the run is "saturated")
    assert _clearances(out).min() > 0.0
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"


def test_compare_tables_say_collided(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "fast-obstacle", "--controllers", "avs,computed-torque", "--out", str(out),
                 "--no-figures", "--no-report", *FAST]) == 0
    printed = capsys.readouterr().out
    rows = {r["controller"]: r for r in csv.DictReader(open(out / "comparison.csv", encoding="utf-8"))}
    md = (out / "comparison.md").read_text()
    for law, row in rows.items():
        hit = _clearances(out / law).min() < 0.0
        word = "collided" if hit else "ok"
        assert row["status"] == word and row["collision"].lower() == str(hit).lower()
        assert json.loads((out / law / "metrics.json").read_text())["status"] == word
        assert f"| `{law}` | {word} |" in md
        assert any(line.split()[1] == law and line.split()[2] == word for line in printed.splitlines()
                   if line.startswith("[")), printed
    assert "collided" in {r["status"] for r in rows.values()}


def test_study_consumers_read_collided_as_finished():
    from avsc.studies.batch import simulate_many
    from avsc.studies.stability import grid_arrays
    from avsc.studies.tune_space import Weights, run_score

    sc = load_scenario("fast-obstacle", ["simulation.duration=1.5"])
    (o,) = simulate_many([sc], workers=1)
    assert o.status == o.metrics["status"] == "collided"  # a sweep's row and a stability cell see this word
    assert run_score(o.metrics, Weights())[1] == "collision"  # tune: a collision, not another failure
    row = {"control_period_s": 1e-4, "value": 1.0, "requested": "1", "status": "collided",
           "rms_error_second_half_m": 1e-3, "collision": True, "t_end_s": 1.5}
    assert grid_arrays([row])["stable"][0, 0]  # stable: the simulation finished


# --- 2. a re-run of `avsc tune` keeps the earlier folder -------------------------------------------


@pytest.mark.slow
def test_tune_rerun_resumes_into_a_new_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["tune", "paper", "--trials", "2", "--workers", "1", "-q", "--no-report",
            "--set", "simulation.duration=0.3", "--range", "controller.Lambda1=2:40:log"]
    assert main(argv) == 0
    first = tmp_path / "runs/paper-tune"
    before = {p.name: p.read_bytes() for p in first.iterdir()}
    assert {"history.png", "params.png", "default_vs_tuned.png"} <= set(before)
    assert main(argv) == 0
    assert {p.name: p.read_bytes() for p in first.iterdir()} == before  # nothing replaced
    again = tmp_path / "runs/paper-tune-2"
    info = json.loads((again / "tune.json").read_text())
    assert info["new_trials"] == 0  # the study resumed from the one journal
    assert len(list(csv.DictReader(open(again / "trials.csv")))) == 2
    assert (again / "history.png").is_file()
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["paper-tune", "paper-tune-2", "paper-tune.journal"]


# --- 3. `avsc drive` says what it waits for, and gives up in one line ------------------------------


def _token(tmp_path: Path) -> Path:
    tok = tmp_path / "t.token"
    tok.write_text("00" * 16)
    return tok


def test_drive_waits_in_words_and_fails_in_one_line(tmp_path, monkeypatch):
    import io

    class Clocked(io.StringIO):  # stderr, with the time each line was written
        times: list = []

        def write(self, text):
            self.times.append(time.monotonic())
            return super().write(text)

    err_stream = Clocked()
    monkeypatch.setattr(sys, "stderr", err_stream)
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # a port where nothing answers
    silent.bind(("127.0.0.1", 0))
    port = silent.getsockname()[1]
    try:
        rc = main(["drive", "paper", "--robot", f"udp://127.0.0.1:{port}", "--token-file", str(_token(tmp_path)),
                   "--connect-timeout", "0.5", "--out", str(tmp_path / "d")])
        done = time.monotonic()
    finally:
        silent.close()
    err = err_stream.getvalue().splitlines()
    assert rc == 2 and len(err) == 2, err
    assert err[0].startswith("avsc drive: waiting up to 0.5 s for the robot at udp://127.0.0.1:")
    assert err[1].startswith("avsc: error: --robot udp://127.0.0.1:") and "within 0.5 s" in err[1]
    assert 0.5 <= done - err_stream.times[0] < 5.0  # the wait itself: the timeout, not the old 120 s
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_drive_connect_timeout_is_checked(tmp_path, capsys, value):
    rc = main(["drive", "paper", "--robot", "udp://127.0.0.1:9", "--token-file", str(_token(tmp_path)),
               "--connect-timeout", value, "--out", str(tmp_path / "d")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--connect-timeout: must be > 0 s" in err, err


# --- 4. an unreachable --cluster fails before any folder is announced --------------------------------


def _free_tcp_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    return port


@pytest.mark.parametrize("cmd", [
    ["sweep", "paper", "--grid", "controller.Lambda1=5,10"],
    ["compare", "paper", "--controllers", "avs"],
    ["stability", "paper", "--periods-ms", "0.1", "--values", "1"],
    ["envelope", "paper-intrude", "--speeds", "0.1", "--offsets", "0.3"],
    ["tune", "paper", "--trials", "1"],
], ids=lambda c: c[0])
def test_unreachable_cluster_announces_nothing(tmp_path, monkeypatch, capsys, cmd):
    from avsc.studies import executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 0.5)
    monkeypatch.chdir(tmp_path)
    suffix = {"sweep": "-sweep", "compare": "-compare", "stability": "-stability", "envelope": "-envelope",
              "tune": "-tune"}[cmd[0]]
    earlier = tmp_path / "runs" / f"{cmd[1]}{suffix}"
    earlier.mkdir(parents=True)
    (earlier / "metrics.json").write_text("{}")  # an earlier result: a numbered folder would be chosen
    address = f"tcp://127.0.0.1:{_free_tcp_port()}"
    rc = main([*cmd, "--set", "simulation.duration=0.05", "--cluster", address])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and address in err and "writing" not in err, err
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [earlier.name]


# --- 5. the second Ctrl-C skips the figures and keeps the data ---------------------------------------


def test_second_ctrl_c_while_drawing_keeps_the_data(tmp_path, monkeypatch, capsys):
    import avsc.views.plots
    from avsc.cli import run_scenario_to_folder

    real = result_mod.RunWriter.write_rows
    calls = [0]

    def write_rows(self, rows):  # the first Ctrl-C, during the simulation
        real(self, rows)
        calls[0] += 1
        if calls[0] == 3:
            os.kill(os.getpid(), signal.SIGINT)

    def figures(res, folder, **kw):  # the second, while a figure is half written
        (Path(folder) / "fig04_desired_path.png").write_bytes(b"\x89PNG half")
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)
        raise AssertionError("the second Ctrl-C did not stop the figures")

    monkeypatch.setattr(result_mod.RunWriter, "write_rows", write_rows)
    monkeypatch.setattr(avsc.views.plots, "save_run_figures", figures)
    run = tmp_path / "run"
    try:
        res, met = run_scenario_to_folder(load_scenario("paper", ["simulation.duration=20"]), run, quiet=True)
    except KeyboardInterrupt:
        pytest.fail("the second Ctrl-C discarded the partial run")
    err = capsys.readouterr().err.splitlines()
    assert res.status == "interrupted"
    assert sorted(p.name for p in run.iterdir()) == ["metrics.json", "scenario.toml", "trajectory.csv"]
    disk = json.loads((run / "metrics.json").read_text())
    assert disk["status"] == "interrupted" and disk["t_end"] == 3.0
    rows = np.loadtxt(run / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[0] == disk["samples"] == 3000
    assert load_scenario(str(run / "scenario.toml")).simulation.duration == 20
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary folder
    assert len(err) == 2
    assert err[0].startswith("avsc: interrupted at t = 3.0000 s (Ctrl-C); keeping the partial run, drawing its figures")
    assert "Ctrl-C again skips them" in err[0]
    assert err[1].startswith("avsc: Ctrl-C again: figures and report skipped")


@pytest.mark.slow
def test_second_ctrl_c_on_the_command_line(tmp_path):
    cmd = [sys.executable, "-m", "avsc.cli", "run", "paper", "--set", "simulation.duration=600",
           "--out", str(tmp_path / "run")]
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until rows stream into the temporary folder
        csvs = [d / "trajectory.csv" for d in tmp_path.iterdir() if d.name.startswith(".run.")]
        if csvs and csvs[0].is_file() and csvs[0].stat().st_size > 2_000_000:
            break
        time.sleep(0.05)
    else:
        p.kill()
        pytest.fail("the run did not start streaming")
    p.send_signal(signal.SIGINT)
    first = p.stderr.readline()
    while first.startswith("avsc: compiling"):
        first = p.stderr.readline()
    assert "keeping the partial run, drawing its figures (Ctrl-C again skips them" in first, first
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, rest = p.communicate(timeout=120)
    assert p.returncode == 130, rest
    assert "Traceback" not in rest and "figures and report skipped" in rest and "partial run kept in" in rest
    run = tmp_path / "run"
    met = json.loads((run / "metrics.json").read_text())
    assert met["status"] == "interrupted"
    assert not list(run.glob("*.png")) and not list(run.glob("*.svg")) and not (run / "report.html").exists()
    rows = np.loadtxt(run / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[0] == met["samples"] and rows[-1, 0] == pytest.approx(met["t_end"] - 1e-3)
    assert [d.name for d in tmp_path.iterdir()] == ["run"]


# --- 6. an obstacle touching a link at t = 0 is refused -----------------------------------------------


def _error(name: str, overrides: list[str]) -> str:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(name, overrides)
    return str(exc.value)


def test_obstacle_touching_a_link_at_start_is_refused():
    # the stretched paper arm lies on the x axis: a static disc of radius 0.05 centred 0.05 above
    # x = 0.75 touches link 2 (clearance exactly 0)
    msg = _error("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.05]"])
    assert "obstacles.0: starts touching link 2 (clearance 0 m at t = 0; must be > 0)" in msg
    assert "\n" not in msg
    # a hair above, it loads
    load_scenario("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.0500001]"])


def _panda_capsule(link: int):
    """The world end points and radius of the first capsule of ``link`` (1-based) at the panda's q0."""
    from avsc.robot.load import load_arm
    from avsc.robot.spatial import capsule_points

    sc = load_scenario("panda")
    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    A, B = capsule_points(arm.kin, np.array(rb.q0))  # the loop's own compiled kinematics
    c = int(np.flatnonzero(arm.kin.cap_link == link - 1)[0])
    return sc, arm, A[c], B[c], float(arm.kin.cap_r[c])


def test_spatial_obstacle_inside_a_link_at_start_is_refused():
    pytest.importorskip("mujoco")
    sc, arm, a, b, r = _panda_capsule(4)
    mid = 0.5 * (a + b)
    pos = ", ".join(repr(float(v)) for v in mid)
    msg = _error("panda", ["obstacles.0.motion='static'", f"obstacles.0.position=[{pos}]"])
    assert "obstacles.0: starts inside link 4 (clearance " in msg and "must be > 0" in msg and "\n" not in msg


def test_spatial_start_clearance_matches_the_compiled_kinematics():
    pytest.importorskip("mujoco")
    from avsc.robot.spatial import capsule_points
    from avsc.scenario.geometry import capsule_segments, spatial_initial_clearances

    sc, arm, a, b, r = _panda_capsule(4)
    rng = np.random.default_rng(3)
    for q in [np.array(sc.robot.q0)] + [rng.uniform(-2.5, 2.5, arm.n) for _ in range(5)]:
        A, B = capsule_segments(arm.kin, q)
        A2, B2 = capsule_points(arm.kin, q)
        np.testing.assert_allclose(A, A2, rtol=0, atol=1e-12)
        np.testing.assert_allclose(B, B2, rtol=0, atol=1e-12)
    # a sphere centred on the capsule's end a, 0.3 m out along the normal of its axis
    u = (b - a) / np.linalg.norm(b - a)
    nrm = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    nrm /= np.linalg.norm(nrm)
    ob = sc.obstacles[0].model_copy(update={"motion": "static", "position": list(a + 0.3 * nrm)})
    d = spatial_initial_clearances(arm.kin, sc.robot.q0, ob)
    assert d[3] <= 0.3 - r - ob.radius + 1e-12  # link 4's clearance: at most that capsule's
