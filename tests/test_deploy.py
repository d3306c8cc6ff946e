"""``avsc robot`` and ``avsc drive`` over loopback: faults across the process boundary.

Every test runs on 127.0.0.1 only, is bounded in time and stops by itself.
The robot serves a second or so of ``paper-1khz`` in real time.
"""
from __future__ import annotations

import ast
import json
import os
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from avsc.deploy import protocol as P

SRC = Path(__file__).resolve().parents[1] / "src" / "avsc"
CLI = "import sys; from avsc.cli import main; sys.exit(main(sys.argv[1:]))"
LIMIT = 600  # s: a cold numba compile on a busy machine included


def _cli(*args):
    return [sys.executable, "-c", CLI, *args]


def _start_robot(tmp_path, *extra, duration=1.0, scene="paper-1khz"):
    tok = tmp_path / "token"
    proc = subprocess.Popen(
        _cli("robot", scene, "--listen", "127.0.0.1:0", "--token-file", str(tok), "--out",
             str(tmp_path / "robot"), "--set", f"simulation.duration={duration}", "--no-report", "--no-figures",
             "--connect-timeout", str(LIMIT), *extra),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t_end = time.time() + LIMIT
    port = None
    while time.time() < t_end:
        line = proc.stdout.readline()
        if not line:
            break
        if "listening on" in line:
            port = int(line.strip().rsplit(":", 1)[1])
            break
    if port is None:
        proc.kill()
        pytest.fail(f"the robot did not start: {proc.stderr.read()}")
    return proc, port, tok


def _drive(tmp_path, port, tok, *extra, duration=1.0, scene="paper-1khz"):
    """``avsc drive`` against the robot at ``port``; ``duration=None`` keeps the scene's own."""
    length = [] if duration is None else ["--set", f"simulation.duration={duration}"]
    return subprocess.Popen(
        _cli("drive", scene, "--robot", f"udp://127.0.0.1:{port}", "--token-file", str(tok), "--out",
             str(tmp_path / "drive"), *length, "--no-report", "--no-figures", *extra),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc):
    try:
        out, err = proc.communicate(timeout=LIMIT)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"did not stop by itself: {err}")
    return proc.returncode, out, err


def _deploy(folder):
    return json.loads((folder / "deploy.json").read_text())


def _session(tmp_path, watchdog: str):
    """A 30 s robot and its drive, one second into their session: ``(robot, drive, token file)``."""
    robot, port, tok = _start_robot(tmp_path, "--watchdog", watchdog, duration=30.0)
    drive = _drive(tmp_path, port, tok, duration=30.0)
    t_end = time.time() + LIMIT
    while "session opened" not in robot.stdout.readline():
        assert time.time() < t_end and robot.poll() is None
    time.sleep(1.0)
    return robot, drive, tok


@pytest.mark.slow
def test_a_killed_controller_makes_the_robot_stop_safely(tmp_path):
    robot, drive, tok = _session(tmp_path, "20")
    assert stat.S_IMODE(os.stat(tok).st_mode) == 0o600
    drive.kill()
    drive.wait(timeout=60)
    code, out, err = _finish(robot)
    rep = _deploy(tmp_path / "robot")
    assert code == 1 and rep["status"] == "safe-stop", err
    assert "watchdog" in err and rep["safe_stop_at_s"] < 30.0
    met = json.loads((tmp_path / "robot" / "metrics.json").read_text())
    assert met["status"] == "safe-stop"
    data = np.loadtxt(tmp_path / "robot" / "trajectory.csv", delimiter=",", skiprows=1)
    k_stop = int(round(rep["safe_stop_at_s"] / 1e-3))
    dq, tau = data[k_stop + 1:, 4:7], data[k_stop + 1:, 7:10]
    np.testing.assert_allclose(tau, -5.0 * dq, rtol=1e-12, atol=1e-12)  # zero torque plus damping


@pytest.mark.slow
def test_a_drive_whose_robot_goes_silent_ends_link_lost_not_interrupted(tmp_path):
    robot, drive, _ = _session(tmp_path, "500")
    robot.kill()
    robot.wait(timeout=60)
    code, _, err = _finish(drive)
    rep = _deploy(tmp_path / "drive")
    met = json.loads((tmp_path / "drive" / "metrics.json").read_text())
    assert code == 1 and rep["status"] == met["status"] == "link-lost", err  # 130 is a Ctrl-C only
    assert "no packet from the robot" in err


@pytest.mark.slow
def test_dropped_delayed_and_stalled_torques_are_counted_and_the_run_goes_on(tmp_path):
    robot, port, tok = _start_robot(tmp_path, "--watchdog", "500")
    drive = _drive(tmp_path, port, tok, "--inject-drop", "0.02", "--inject-delay", "0.02", "--inject-delay-ms", "3",
                   "--inject-stall", "0.5:100")
    dcode, _, derr = _finish(drive)
    rcode, _, rerr = _finish(robot)
    r, d = _deploy(tmp_path / "robot"), _deploy(tmp_path / "drive")
    assert rcode == 0 and dcode == 0, (rerr, derr, r)
    assert r["status"] == "ok" and r["periods"] == 1000
    injected = d["packets"]["injected_drop"], d["packets"]["injected_delay"]
    assert min(injected) > 5
    assert r["periods_without_torque"] >= sum(injected)  # a withheld or late torque leaves the period without one
    # a torque delayed by 3 periods arrives after its period: held if it is still newer than the torque
    # held (late), dropped if a newer one came meanwhile (out of order: loopback keeps the order of
    # the others); only the last few may arrive after the robot stopped
    pk = r["packets"]
    assert pk["out_of_order"] <= d["packets"]["injected_delay"]
    assert pk["late"] + pk["out_of_order"] + pk["stale"] >= d["packets"]["injected_delay"] - 3
    assert r["packets"]["accepted"] + r["periods_without_torque"] == 1000
    # the stall (100 ms; fewer periods if the robot process was itself off the core meanwhile, its
    # plant waiting for it): a long run of periods without a torque from about period 500 on
    runs = r["runs_without_torque"]
    assert sum(length for _, length in runs) == r["periods_without_torque"]
    assert d["packets"]["injected_stall"] == 1
    assert any(500 <= k0 <= 560 and length >= 10 for k0, length in runs), [g for g in runs if g[0] >= 490]
    # a period without its torque gets the first-order low-pass filter (10 ms) of the on-time torques
    data = np.loadtxt(tmp_path / "robot" / "trajectory.csv", delimiter=",", skiprows=1)
    tau = data[:, 7:10]
    missing = np.zeros(len(tau), bool)
    for k0, length in runs:
        missing[k0:k0 + length] = True
    a, lp = 1.0 - np.exp(-1e-3 / 10e-3), np.zeros(3)
    for k in range(len(tau)):
        if missing[k]:
            np.testing.assert_allclose(tau[k], lp, rtol=0, atol=1e-12)
        else:
            lp += a * (tau[k] - lp)
    assert np.abs(lp).max() > 1.0  # the filter held torques, not zeros


@pytest.mark.slow
def test_a_garbage_flood_at_the_port_crashes_nothing(tmp_path):
    robot, port, tok = _start_robot(tmp_path, "--watchdog", "500")
    drive = _drive(tmp_path, port, tok)
    stop = threading.Event()
    sent = [0]

    def flood():
        rng = np.random.default_rng(1)
        token = bytes.fromhex(tok.read_text().strip())
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        while not stop.is_set():
            kind = sent[0] % 4
            if kind == 0:
                data = rng.bytes(int(rng.integers(0, 300)))
            elif kind == 1:  # well-formed, wrong token
                data = P.pack(P.TORQUE, 3, 1, 5, 0.0, b"\0" * 16, np.full(3, 1e3))
            elif kind == 2:  # the right token from another sender: not the session's controller
                data = P.pack(P.TORQUE, 3, 1, sent[0], 0.0, token, np.full(3, 1e3))
            else:  # truncated
                data = P.pack(P.TORQUE, 3, 1, 5, 0.0, token, np.full(3, 1e3))[:-3]
            try:
                s.sendto(data, ("127.0.0.1", port))
            except OSError:
                pass
            sent[0] += 1
            time.sleep(1e-4)
        s.close()

    th = threading.Thread(target=flood, daemon=True)
    th.start()
    dcode, _, derr = _finish(drive)
    stop.set()
    th.join(timeout=10)
    rcode, _, rerr = _finish(robot)
    assert rcode == 0 and dcode == 0, rerr + derr
    pk = _deploy(tmp_path / "robot")["packets"]
    assert pk["malformed"] > 0 and pk["foreign"] > 0
    data = np.loadtxt(tmp_path / "robot" / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.abs(data[:, 7:10]).max() < 1e3  # no flooded torque was ever applied


@pytest.mark.slow
def test_the_panda_robot_serves_its_mujoco_plant_with_the_firmware_gravity_compensation(tmp_path):
    """Zero torque from the controller: the firmware's gravity compensation holds the arm still."""
    proc, port, tok = _start_robot(tmp_path, duration=0.3, scene="panda")
    t_end = time.time() + LIMIT
    token = bytes.fromhex(tok.read_text().strip())
    n, m = 7, 1
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.2)
    c, states, planar = P.Counters(), [], 0
    try:
        while True:  # open the session
            assert time.time() < t_end and proc.poll() is None
            s.sendto(P.pack(P.HELLO, n, m, 0, 0.0, token, dim=3), ("127.0.0.1", port))
            try:
                data, addr = s.recvfrom(65536)
                break
            except socket.timeout:
                pass
        s.settimeout(10.0)
        while True:
            if P.parse(data, n, m, token, P.Counters(), dim=2) is None:
                planar += 1  # a 3-D packet is not a planar one
            pk = P.parse(data, n, m, token, c, dim=3)
            assert pk is not None
            if pk.kind == P.END:
                break
            states.append(np.array(pk.body))
            s.sendto(P.pack(P.TORQUE, n, m, pk.seq, pk.t, token, np.zeros(n), dim=3), addr)
            data, addr = s.recvfrom(65536)
    finally:
        s.close()
    code, out, err = _finish(proc)
    assert code == 0, err
    S = np.array(states)
    assert len(S) == 300 and planar == len(S) + 1
    q0 = np.array([0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398])  # Franka's "ready" pose
    np.testing.assert_allclose(S[:, :n], np.tile(q0, (len(S), 1)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(S[:, n:2 * n], 0.0, atol=1e-9)
    # the sphere bounces (eq. 49) along y: y = 0.1 + 0.2 (1 - sin(pi 0.2 t)) m at x = -0.1651, z = 0.6148 m
    t = np.arange(len(S)) * 1e-3
    np.testing.assert_allclose(S[:, 2 * n:2 * n + 3], np.column_stack(
        [np.full(len(S), -0.1651), 0.1 + 0.2 * (1.0 - np.sin(np.pi * 0.2 * t)), np.full(len(S), 0.6148)]), atol=1e-12)
    np.testing.assert_allclose(S[:, 2 * n + 3:], np.column_stack(
        [np.zeros(len(S)), -0.2 * np.pi * 0.2 * np.cos(np.pi * 0.2 * t), np.zeros(len(S))]), atol=1e-12)
    data = np.loadtxt(tmp_path / "robot" / "trajectory.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 22:25], np.tile([0.3069, 0.0, 0.5903], (len(data), 1)), atol=2e-4)  # flange


@pytest.mark.slow
def test_avsc_drive_drives_the_panda_with_the_spatial_controller(tmp_path):
    robot, port, tok = _start_robot(tmp_path, "--watchdog", "500", duration=0.5, scene="panda")
    drive = _drive(tmp_path, port, tok, duration=None, scene="panda")
    dcode, _, derr = _finish(drive)
    rcode, _, rerr = _finish(robot)
    assert rcode == 0 and dcode == 0, (rerr, derr)
    r, d = _deploy(tmp_path / "robot"), _deploy(tmp_path / "drive")
    assert r["status"] == "ok" and r["periods"] == 500 and d["packets"]["lost"] == 0
    rob = np.loadtxt(tmp_path / "robot" / "trajectory.csv", delimiter=",", skiprows=1)
    drv = np.loadtxt(tmp_path / "drive" / "trajectory.csv", delimiter=",", skiprows=1)
    assert rob.shape[1] == drv.shape[1] == 1 + 3 * 7 + 14 + 7 + 8 + 3 + 7 + 2  # the spatial columns
    k = np.rint(drv[:, 0] / 1e-3).astype(int)
    np.testing.assert_array_equal(drv[:, 1:15], rob[k, 1:15])  # the controller measured the robot's state
    missing = np.zeros(500, bool)
    for k0, length in r["runs_without_torque"]:
        missing[k0:k0 + length] = True
    on_time = ~missing[k]  # there the robot applied the controller's torque for that period
    assert on_time.sum() > 250
    np.testing.assert_array_equal(rob[k[on_time], 15:22], drv[on_time, 15:22])
    assert np.abs(drv[:, 15:22]).max() > 0.1  # the law acted


def _count_from_log(folder, limit, t_s):
    """Rows after ``t_s``, the fraction with a torque at ``limit`` and the largest torque step, from the CSV."""
    with open(folder / "trajectory.csv", encoding="utf-8") as fh:
        head = fh.readline().strip().split(",")
    a = np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    tau = a[:, [i for i, c in enumerate(head) if c in ("tau1", "tau2", "tau3")]]
    after = np.flatnonzero(a[:, 0] >= t_s)
    return len(after), np.any(np.abs(tau[after]) >= limit, axis=1).mean(), np.abs(tau[after] - tau[after - 1]).max()


def test_a_deploy_run_log_counts_saturation_as_avsc_run_does(tmp_path):
    """write_run on a made-up log: the figures of the logged torques, the status above 1 %."""
    from avsc import load_scenario
    from avsc.deploy.runlog import build_rows, write_run

    sc = load_scenario("paper-1khz", ["simulation.duration=0.2", "obstacles=[]"])
    rng = np.random.default_rng(3)
    r, lim = 200, np.array([5.0, 4.0, 3.0])
    t = np.arange(r) * 1e-3
    tau = np.clip(rng.normal(0.0, 3.0, (r, 3)), -lim, lim)   # some periods at a limit, not all
    q = np.tile([0.2, 0.3, 0.4], (r, 1))                    # the arm still: no collision
    cols, data = build_rows(sc, t, q, np.zeros((r, 3)), tau, np.zeros((r, 0)))
    folder, met = write_run(tmp_path / "log", sc, cols, data, status="ok", message="", t_end=0.2,
                            deploy={"status": "ok"}, torque_limit=lim, figures=False, report=False)
    after = t >= 0.1                                        # settle time: half of the 0.2 s
    at = np.any(np.abs(tau) >= lim, axis=1)[after]
    steps = np.abs(np.diff(tau, axis=0)).max(axis=1)[after[1:]]
    assert 0.01 < at.mean() < 1.0
    saved = json.loads((folder / "metrics.json").read_text())
    assert saved["periods_after_settle"] == after.sum() == 100
    assert saved["saturated_fraction_after_settle"] == pytest.approx(at.mean(), abs=1e-12)
    assert saved["max_torque_step_after_settle_Nm"] == pytest.approx(steps.max(), rel=1e-12)
    assert saved["status"] == met["status"] == _deploy(folder)["status"] == "saturated"
    # with the limits out of reach nothing is counted at a limit and the run stays ok
    _, met = write_run(tmp_path / "far", sc, cols, data, status="ok", message="", t_end=0.2, deploy={},
                       torque_limit=np.full(3, np.inf), figures=False, report=False)
    assert met["status"] == "ok" and met["saturated_fraction_after_settle"] == 0.0


CROSSING = ["--set", "obstacles=[{motion='linear', position=[0.3, -0.25], velocity=[0.0, 5.0], radius=0.02, links=[1]}]",
            "--set", "criterion.k_obstacle=0"]
"""A small obstacle crossing link 1 at t = 0.05 s, nothing avoiding it: the run collides (tests/test_contact.py)."""


@pytest.mark.slow
@pytest.mark.parametrize("case, sets, code", [
    ("saturated", ["--set", "robot.torque_limits=[8.0, 8.0, 8.0]"], 4),
    ("collided", CROSSING, 3),
])
def test_robot_and_drive_exit_with_the_status_of_avsc_run(tmp_path, case, sets, code):
    robot, port, tok = _start_robot(tmp_path, "--watchdog", "500", *sets)
    drive = _drive(tmp_path, port, tok, *sets)
    dcode, dout, derr = _finish(drive)
    rcode, rout, rerr = _finish(robot)
    assert (rcode, dcode) == (code, code), (rerr, derr)
    for side, out, err in (("robot", rout, rerr), ("drive", dout, derr)):
        met = json.loads((tmp_path / side / "metrics.json").read_text())
        assert met["status"] == _deploy(tmp_path / side)["status"] == case
        assert f"avsc {side}: {case}: " in err and "torque limits: " in out
        if case == "saturated":  # the figures of avsc run, counted on the logged torques (one row a period)
            rows, frac, step = _count_from_log(tmp_path / side, 8.0, 0.5)
            assert met["settle_time_s"] == 0.5 and met["periods_after_settle"] == rows
            assert rows == 500 if side == "robot" else 400 < rows <= 500  # the drive: the states it answered
            assert met["saturated_fraction_after_settle"] == pytest.approx(frac, abs=1e-12)
            assert met["max_torque_step_after_settle_Nm"] == pytest.approx(step, rel=1e-12)
            assert frac > 0.01 and step > 0.0


def test_a_non_loopback_address_is_refused_without_the_flag(tmp_path):
    res = subprocess.run(_cli("robot", "paper", "--listen", "0.0.0.0:0", "--token-file", str(tmp_path / "t")),
                         capture_output=True, text=True, timeout=LIMIT)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "not a loopback address" in res.stderr and "--allow-remote" in res.stderr
    assert not (tmp_path / "t").exists()


def test_parse_drops_and_counts_bad_datagrams():
    tok = bytes(range(16))
    c = P.Counters()
    good = P.pack(P.STATE, 3, 1, 7, 0.007, tok, np.arange(10.0))
    pk = P.parse(good, 3, 1, tok, c)
    assert pk.seq == 7 and pk.t == 0.007 and np.array_equal(pk.body, np.arange(10.0)) and c.accepted == 0
    bad = [good[:-1], good + b"x", b"", b"AVSD" + good[4:], good[:4] + b"\x01" + good[5:],
           P.pack(P.STATE, 3, 2, 7, 0.0, tok, np.zeros(14)), P.pack(P.STATE, 3, 1, 7, 0.0, tok, np.full(10, np.nan)),
           P.pack(P.STATE, 3, 1, 7, float("inf"), tok, np.zeros(10))]
    for d in bad:
        assert P.parse(d, 3, 1, tok, c) is None
    assert c.malformed == len(bad)
    assert P.parse(P.pack(P.STATE, 3, 1, 7, 0.0, b"\1" * 16, np.zeros(10)), 3, 1, tok, c) is None and c.foreign == 1
    rng = np.random.default_rng(0)
    for _ in range(2000):
        assert P.parse(rng.bytes(int(rng.integers(0, 200))), 3, 1, tok, c) is None


@pytest.mark.parametrize("module", ["deploy/controller.py", "control/deployed.py", "control/step.py", "deploy/drive.py",
                                    "deploy/protocol.py", "deploy/runlog.py", "cli/deploy.py"])
def test_the_controller_side_never_imports_the_plant(module):
    tree = ast.parse((SRC / module).read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names.add((node.module or "") + ":" + ",".join(a.name for a in node.names))
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    for name in names:
        for banned in ("plant", "loop", "simulate", "engines", "mujoco", "rigid_body"):
            assert banned not in name, (module, name)


def test_the_spatial_robot_applies_robot_torque_limits_as_the_spatial_loop_does():
    """robot.torque_limits (the saturation fault of avsc run, at most the motors' own) bound the served torques."""
    pytest.importorskip("mujoco")
    from avsc.deploy.plants import SpatialPlant
    from avsc.robot.load import arm_of
    from avsc.scenario import load_scenario

    limits = [5.0, 87.0, 5.0, 87.0, 5.0, 12.0, 5.0]
    sc = load_scenario("panda", [f"robot.torque_limits={limits}"])
    rated = np.asarray(arm_of(sc.robot).tau_max, float)
    assert np.any(np.array(limits) < rated)
    np.testing.assert_array_equal(SpatialPlant(sc).torque_limit, limits)
    np.testing.assert_array_equal(SpatialPlant(load_scenario("panda")).torque_limit, rated)


@pytest.mark.slow
def test_a_spatial_deploy_run_log_gets_the_spatial_figures(tmp_path):
    """write_run draws a spatial arm's log with the figures avsc run draws for it, not the planar set."""
    pytest.importorskip("mujoco")
    from avsc import load_scenario
    from avsc.deploy.runlog import build_spatial_rows, spatial_geometry, write_run

    sc = load_scenario("panda", ["simulation.duration=0.1"])
    kin, R_ref = spatial_geometry(sc)
    r, n = 50, 7
    t = np.arange(r) * 2e-3
    q = np.tile(np.asarray(sc.robot.q0, float), (r, 1))
    opos = np.tile(np.asarray(sc.obstacles[0].position, float), (r, 1))
    cols, data = build_spatial_rows(sc, kin, R_ref, t, q, np.zeros((r, n)), np.zeros((r, n)), opos)
    folder, _ = write_run(tmp_path / "log", sc, cols, data, status="ok", message="", t_end=float(t[-1]),
                          deploy={}, torque_limit=np.full(n, 87.0), figures=True, report=False)
    pngs = {p.stem for p in folder.glob("*.png")}
    assert {"spatial_path", "spatial_joints", "spatial_clearance"} <= pngs and not any(
        p.startswith("fig") for p in pngs)
