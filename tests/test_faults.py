"""Faults on the loop: each one does exactly what it says, and the run's metrics report it.

The unit tests call :func:`avsc.sim.loop.controller_sample` directly on a copy of the
loop state, with and without the fault, so the effect of the fault is isolated
exactly: noise is "the law sees q + sigma z", a delay shifts the torque by one
period, saturation clips, a failed actuator gives zero.  The run tests read
the logged torques and the metrics.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from avsc import compute_metrics, load_scenario, simulate
from avsc.sim.faults import count_dropped, hash_normal, hash_uniform, sample_dropped
from avsc.sim.loop import advance_controller_state, controller_sample
from avsc.sim.models import build_models
from avsc.robot.kinematics import clearance
from avsc.robot.plant import rk4_step
from avsc.sim.simulate import _initial_state, loop_tuples


def _loop(overrides):
    sc = load_scenario("paper", overrides)
    md = build_models(sc)
    st = _initial_state(md)
    return sc, md, st, loop_tuples(md, st)


def _copy(state):
    return state._make(a.copy() for a in state)


def _sample(k, ctrl, loopset, state):
    n = state[0].shape[0]
    m = ctrl.obs_rows.shape[0]
    tau, X = np.empty(n), np.empty(n)
    controller_sample(k, ctrl, loopset, state, tau, np.empty((m, 2)), np.empty((m, 2)), X)
    return tau, X


def _with_faults(loopset, **kw):
    """``loopset`` with some entries of the packed faults array replaced."""
    f = loopset[3].copy()
    names = ["q_std", "dq_std", "p_drop", "delay", "failed", "t_fail", "seed"]
    for key, v in kw.items():
        f[names.index(key)] = v
    return loopset._replace(faults=f)


def _step(k, md, ctrl, plant, loopset, state, tau):
    rk4_step(*plant[:5], state[0], state[1], tau, md.T, plant[5])
    advance_controller_state(k, ctrl, loopset, state)


# --- the counter-based generator --------------------------------------------------------------------


def _ks_normal(z: np.ndarray) -> float:
    """Kolmogorov-Smirnov distance between the sample ``z`` and N(0, 1)."""
    z = np.sort(z)
    cdf = 0.5 * (1.0 + np.array([math.erf(v / math.sqrt(2.0)) for v in z]))
    i = np.arange(1, z.size + 1)
    return float(max(np.max(i / z.size - cdf), np.max(cdf - (i - 1) / z.size)))


def test_noise_streams_are_independent_standard_normals():
    """The streams the loop uses, z(seed, k, i) for i < 2n, over k: N(0, 1), uncorrelated."""
    N, n = 20000, 3
    Z = np.array([[hash_normal(7, k, i) for i in range(2 * n)] for k in range(N)])  # (N, 2n)
    tol = 4.0 / math.sqrt(N)  # 4 sigma of a sample mean or correlation
    assert np.all(np.abs(Z.mean(axis=0)) < tol)
    assert np.all(np.abs(Z.std(axis=0) - 1.0) < 4.0 * math.sqrt(0.5 / N))
    for i in range(2 * n):
        assert _ks_normal(Z[:, i]) < 1.63 / math.sqrt(N)  # the 1 % critical value
        assert abs(np.corrcoef(Z[:-1, i], Z[1:, i])[0, 1]) < tol  # no correlation from one sample to the next
    C = np.corrcoef(Z.T)
    assert np.max(np.abs(C - np.eye(2 * n))) < tol  # q and dq noises of all joints independent
    other_seed = np.array([hash_normal(8, k, 0) for k in range(N)])
    assert abs(np.corrcoef(Z[:, 0], other_seed)[0, 1]) < tol
    # fourth moment of a normal is 3 (tails are right, not only the variance)
    assert abs(np.mean(Z**4) - 3.0) < 0.1


def test_drop_decisions_are_bernoulli_and_counted():
    p, n, N = 0.3, 3, 50000
    d = np.array([hash_uniform(11, k, 4 * n + 7) < p for k in range(N)])
    assert np.array_equal(d, [sample_dropped(11, k, n, p) for k in range(N)])
    assert abs(d.mean() - p) < 4 * math.sqrt(p * (1 - p) / N)
    # runs of drops are geometric: P(drop | previous dropped) = p
    assert abs(d[1:][d[:-1]].mean() - p) < 4 * math.sqrt(p * (1 - p) / d[:-1].sum())
    assert count_dropped(11, n, p, N) == int(d.sum())
    assert count_dropped(11, n, 0.0, N) == 0 and not sample_dropped(11, 5, n, 0.0)


# --- each fault, isolated at one sample -------------------------------------------------------------


def test_noise_is_exactly_a_perturbed_measurement():
    sc, md, st, (ctrl, plant, loopset, state) = _loop(["faults.q_noise_std=0.01", "faults.dq_noise_std=0.1",
                                                       "faults.seed=3", "robot.q0=[-0.5, 1.0, 0.4]",
                                                       "robot.dq0=[0.2, -0.1, 0.3]"])
    clean = _with_faults(loopset, q_std=0.0, dq_std=0.0)
    n = md.n
    for k in (0, 1, 977, 123456):
        z = np.array([hash_normal(3, k, i) for i in range(2 * n)])
        noisy_state = _copy(state)
        tau, X = _sample(k, ctrl, loopset, noisy_state)
        seen = _copy(state)
        seen[0][:] = state[0] + 0.01 * z[:n]
        seen[1][:] = state[1] + 0.1 * z[n:]
        tau_ref, X_ref = _sample(k, ctrl, clean, seen)
        np.testing.assert_array_equal(tau, tau_ref)
        np.testing.assert_array_equal(X, X_ref)
        np.testing.assert_array_equal(noisy_state[7], seen[7])  # the adaptive rates see the same thing
        # and the true state is untouched
        np.testing.assert_array_equal(noisy_state[0], state[0])


def test_saturation_clips_and_failure_zeroes():
    sc, md, st, (ctrl, plant, loopset, state) = _loop(
        ["robot.torque_limits=[8, 1, 2]", "faults.failed_joint=2", "faults.failure_time=0.05"]
    )
    free = _with_faults(loopset, failed=-1.0)._replace(torque_limit=np.full(3, np.inf))
    lim = np.array([8.0, 1.0, 2.0])
    tau_free = None
    for k in range(1000):
        tau_free, _ = _sample(k, ctrl, free, _copy(state))
        tau, _ = _sample(k, ctrl, loopset, state)
        expected = np.clip(tau_free, -lim, lim)
        if k * md.T >= 0.05:
            expected[1] = 0.0
        np.testing.assert_array_equal(tau, expected)
        _step(k, md, ctrl, plant, loopset, state, tau)
    assert np.any(np.abs(tau_free) > lim)  # the limits did bite


def test_delay_shifts_the_torque_by_exactly_one_period():
    sc, md, st, (ctrl, plant, loopset, state) = _loop(["faults.delay_samples=1"])
    now = _with_faults(loopset, delay=0.0)
    previous = np.zeros(3)
    for k in range(2000):
        commanded, _ = _sample(k, ctrl, now, _copy(state))  # what the law asks for at k
        tau, _ = _sample(k, ctrl, loopset, state)  # what the delayed loop applies at k
        np.testing.assert_array_equal(tau, previous)
        previous = commanded
        _step(k, md, ctrl, plant, loopset, state, tau)


# --- whole runs: the log and the metrics ------------------------------------------------------------


def test_dropped_samples_hold_the_last_torque_in_the_log():
    p, seed = 0.3, 5
    res = simulate(load_scenario("paper", ["simulation.duration=0.3", "simulation.log_every=1",
                                           f"faults.drop_probability={p}", f"faults.seed={seed}"]))
    N = len(res.t)
    dropped = np.array([hash_uniform(seed, k, 4 * 3 + 7) < p for k in range(N)])
    tau, kap = res.tau, res.kappa_hat
    same_tau = np.all(tau[1:] == tau[:-1], axis=1)
    np.testing.assert_array_equal(same_tau[dropped[1:]], True)  # held
    assert np.mean(same_tau[~dropped[1:]]) < 0.01  # computed afresh otherwise
    # kappa_hat does not move over a dropped period (no measurement, no adaptation)
    np.testing.assert_array_equal(kap[1:][dropped[:-1]], kap[:-1][dropped[:-1]])
    assert np.all(np.any(kap[1:][~dropped[:-1]] != kap[:-1][~dropped[:-1]], axis=1))
    f = compute_metrics(res)["faults"]
    assert f["active"] == ["dropped_samples"]
    assert f["dropped_samples"] == int(dropped.sum()) and f["control_samples"] == N == 3000
    assert abs(f["dropped_fraction"] - p) < 4 * math.sqrt(p * (1 - p) / N)


def test_metrics_report_saturation_and_failure():
    res = simulate(load_scenario("paper", ["simulation.duration=2", "robot.torque_limits=[30, 20, 10]",
                                           "faults.failed_joint=3", "faults.failure_time=1.5"]))
    at_limit = np.any(np.abs(res.tau[res.t >= 1.0]) >= [30.0, 20.0, 10.0], axis=1).mean()  # second half
    assert res.status == ("saturated" if at_limit > 0.01 else "ok")
    met = compute_metrics(res)
    f = met["faults"]
    lim = np.array([30.0, 20.0, 10.0])
    at = np.abs(res.tau) >= lim
    assert f["active"] == ["torque_saturation", "actuator_failure"]
    assert f["torque_limits"] == [30.0, 20.0, 10.0]
    assert f["saturated_fraction"] == pytest.approx(np.mean(np.any(at, axis=1)), abs=0)
    np.testing.assert_allclose(f["saturated_fraction_per_joint"], at.mean(axis=0), rtol=0, atol=0)
    assert 0.0 < f["saturated_fraction"] < 1.0
    after = res.t >= 1.5
    assert f["failed_joint"] == 3 and f["failure_time_s"] == 1.5
    assert f["failed_joint_peak_torque_after_failure"] == 0.0
    np.testing.assert_array_equal(res.tau[after, 2], 0.0)
    err = np.hypot(*(res.x - res.x_d).T)
    assert f["rms_error_after_failure_m"] == pytest.approx(math.sqrt(np.mean(err[after] ** 2)), rel=1e-12)
    assert met["peak_torque"] <= 30.0


def test_metrics_list_noise_and_delay():
    res = simulate(load_scenario("paper", ["simulation.duration=0.5", "faults.q_noise_std=1e-4",
                                           "faults.dq_noise_std=1e-3", "faults.delay_samples=1", "faults.seed=9"]))
    f = compute_metrics(res)["faults"]
    assert f["active"] == ["measurement_noise", "delay"]
    assert (f["q_noise_std"], f["dq_noise_std"], f["seed"], f["delay_samples"]) == (1e-4, 1e-3, 9, 1)
    assert f["dropped_samples"] == 0 and f["torque_limits"] is None and f["failed_joint"] is None
    clean = compute_metrics(simulate(load_scenario("paper", ["simulation.duration=0.5"])))["faults"]
    assert clean["active"] == [] and clean["rms_error_after_failure_m"] is None


# --- an obstacle faster than the arm ---------------------------------------------------------------


def test_fast_obstacle_collision_is_reported():
    """5 m/s through link 1 with 50 N m actuators: the arm cannot get away; the run finishes, collided."""
    sc = load_scenario("fast-obstacle", ["simulation.duration=1"])
    res = simulate(sc)
    assert res.status == "collided" and res.t_end == pytest.approx(1.0)
    met = compute_metrics(res)
    assert met["collision"] is True and met["collided_links"] == [1]
    t1 = met["first_collision_time_s"]
    # the disc (r = 0.05) falling from y = 1 at 5 m/s can touch link 1 (|y| <= 0.5) only for t in [0.09, 0.31] s
    assert 0.09 <= t1 <= 0.31
    # the metric agrees with the clearance recomputed from the logged joint angles and obstacle centre
    L = np.array([0.5, 0.5, 0.5])
    i = int(np.flatnonzero(res.t == t1)[0])
    assert clearance(L, res.q[i], 0, res.obstacle(0)[i], 0.05)[0] < 0.0
    assert clearance(L, res.q[i - 1], 0, res.obstacle(0)[i - 1], 0.05)[0] >= 0.0
    inside = np.any(np.stack([res.clearance(0)]) < 0.0, axis=(0, 2))
    assert met["collision_time_s"] == pytest.approx(inside.sum() * 1e-3)
    assert 0.0 < met["collision_time_s"] < 0.2  # it passes through
    assert met["min_clearance_m"] >= -0.05 - 1e-9  # a clearance cannot go below minus the radius
    assert met["faults"]["active"] == ["torque_saturation"]


def test_fast_obstacle_without_torque_limits_stops_cleanly_as_diverged(tmp_path):
    from avsc.cli import run_scenario_to_folder

    sc = load_scenario("fast-obstacle", ["robot.torque_limits=[]", "simulation.duration=1"])
    res, met = run_scenario_to_folder(sc, tmp_path / "run", figures=False, quiet=True)
    assert res.status == "diverged" and met["status"] == "diverged"
    # the exploding torque (2e7 N m) is refused before it is applied
    assert 0.1 < res.t_end < 0.3 and "exceeds simulation.max_torque" in res.message
    assert met["collision"] is False and met["min_clearance_m"] > 0.0  # it diverged before contact
    lines = (tmp_path / "run" / "trajectory.csv").read_text().splitlines()
    assert len(lines) - 1 == met["samples"] and all(len(ln.split(",")) == 35 for ln in lines)


# --- spatial arms: the same faults in the MuJoCo loop ------------------------------------------------


def _spatial_reference(sc):
    """The faults written out in Python around ``avsc.Controller`` (which reproduces the fault-free
    spatial loop to 1e-12, tests/test_controller_spatial.py) and the scene's MuJoCo plant."""
    mujoco = pytest.importorskip("mujoco")
    from avsc import Controller
    from avsc.control.obstacles import obstacle_state as sphere_state, pack_obstacle
    from avsc.robot.load import load_arm
    from avsc.sim.spatial_loop import build_plant

    rb, f, n = sc.robot, sc.faults, 7
    ctl = Controller.from_scenario(sc)
    m, d = build_plant(sc, load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector))
    d.qpos[:], d.qvel[:] = rb.q0, rb.dq0
    mujoco.mj_forward(m, d)
    rows = np.array([pack_obstacle(ob) for ob in sc.obstacles]).reshape(-1, 19)
    op, ov = np.zeros((len(rows), 3)), np.zeros((len(rows), 3))
    ctl.reset(d.qpos.copy(), d.qvel.copy(), 0.0)
    lim = np.asarray(rb.torque_limits) if rb.torque_limits else np.full(n, np.inf)
    T, pending, out = sc.simulation.control_period, np.zeros(n), []
    for k in range(sc.simulation.n_steps):
        t = k * T
        for j in range(len(rows)):
            sphere_state(rows[j], t, op[j], ov[j])
        z = np.array([hash_normal(f.seed, k, i) for i in range(2 * n)])
        u = ctl.step(t, d.qpos + f.q_noise_std * z[:n], d.qvel + f.dq_noise_std * z[n:], op, ov).copy()
        tau = pending.copy() if f.delay_samples else u
        pending = u
        tau = np.clip(tau, -lim, lim)
        if f.failed_joint and t >= f.failure_time:
            tau[f.failed_joint - 1] = 0.0
        out.append(np.concatenate([d.qpos, d.qvel, tau]))
        d.ctrl[:], d.mocap_pos[:] = tau, op
        for _ in range(sc.simulation.plant_substeps):
            mujoco.mj_step(m, d)
    return np.array(out)


@pytest.mark.parametrize("sets, active", [
    (["faults.q_noise_std=2e-4", "faults.dq_noise_std=2e-3", "faults.seed=7"], ["measurement_noise"]),
    (["faults.delay_samples=1"], ["delay"]),
    (["robot.torque_limits=0.2", "faults.failed_joint=2", "faults.failure_time=0.1"],
     ["torque_saturation", "actuator_failure"]),
])
def test_spatial_faults_do_what_they_say(sets, active):
    pytest.importorskip("mujoco")
    sc = load_scenario("panda", ["simulation.duration=0.3"] + sets)
    res = simulate(sc)
    cols = [f"{p}{i + 1}" for p in ("q", "dq", "tau") for i in range(7)]
    ref = _spatial_reference(sc)
    at_limit = np.any(np.abs(res.tau[res.t >= 0.15]) >= 0.2, axis=1).mean() if "robot.torque_limits=0.2" in sets else 0
    assert res.status == ("saturated" if at_limit > 0.01 else "ok")  # the second half at the limit: "saturated"
    assert np.abs(res.block(*cols) - ref).max() <= 1e-12
    clean = simulate(load_scenario("panda", ["simulation.duration=0.3"]))
    assert not np.array_equal(res.tau, clean.tau)                       # the fault did something
    assert compute_metrics(res)["faults"]["active"] == active
    if "delay" in active:
        np.testing.assert_array_equal(res.tau[0], 0.0)
        np.testing.assert_array_equal(res.tau[1], clean.tau[0])
    if "torque_saturation" in active:
        assert np.abs(res.tau).max() == 0.2 and np.any(np.abs(clean.tau) > 0.2)
        np.testing.assert_array_equal(res.tau[res.t >= 0.1, 1], 0.0)
    if "measurement_noise" in active:                                   # the log is the true state
        from avsc.robot.load import load_arm
        from avsc.robot.spatial_step import new_work, pose_kinematics_into

        kin = load_arm("panda").kin
        sw = new_work(kin)
        for i in (0, 150, 299):
            pose_kinematics_into(kin, res.q[i], res.dq[i], np.eye(3), sw)
            np.testing.assert_allclose([res["x"][i], res["y"][i], res["z"][i]], sw.x[:3], rtol=0, atol=1e-15)


def test_spatial_dropped_samples_hold_the_torque_and_freeze_kappa():
    pytest.importorskip("mujoco")
    p, seed, n = 0.3, 5, 7
    # eq. (16) as printed: kappa_hat moves at every period it is not frozen (the bounded form's dead
    # zone would also stop it inside the boundary layer)
    res = simulate(load_scenario("panda", ["simulation.duration=0.3", f"faults.drop_probability={p}",
                                           f"faults.seed={seed}", 'controller.adaptation="eq16"']))
    N = len(res.t)
    dropped = np.array([hash_uniform(seed, k, 4 * n + 7) < p for k in range(N)])
    tau, kap = res.tau, res.kappa_hat
    same_tau = np.all(tau[1:] == tau[:-1], axis=1)
    np.testing.assert_array_equal(same_tau[dropped[1:]], True)
    assert np.mean(same_tau[~dropped[1:]]) < 0.01
    np.testing.assert_array_equal(kap[1:][dropped[:-1]], kap[:-1][dropped[:-1]])
    adapting = ~dropped[1:-1]                 # from k = 1 on (at k = 0 the error, and so the rate, is zero)
    assert np.all(np.any(kap[2:][adapting] != kap[1:-1][adapting], axis=1))
    f = compute_metrics(res)["faults"]
    assert f["active"] == ["dropped_samples"] and f["dropped_samples"] == int(dropped.sum())
