"""The compiled closed loop through simulate(): logging, determinism, divergence, start options."""
from __future__ import annotations

import re

import numpy as np
import pytest

import avsc
from avsc import compute_metrics, load_scenario, simulate
from avsc.control.criterion import extended_state
from avsc.sim.models import build_models, column_names
from avsc.robot import kinematics as kin

PI = np.pi


@pytest.fixture(scope="module")
def short():
    return simulate(load_scenario("paper", ["simulation.duration=0.5"]))


def test_short_run_is_ok(short):
    assert short.status == "ok" and short.message == ""
    assert short.columns == column_names(3, 1)
    assert len(short.columns) == 1 + 3 * 3 + 6 + 1 + 3 + 8 + 2 + 3 + 2 == 35
    assert short.data.shape == (500, 35)  # 0.5 s at 10 kHz, logged every 10th period
    assert np.all(np.isfinite(short.data))
    np.testing.assert_allclose(short.t, np.arange(500) * 1e-3, rtol=0, atol=1e-15)
    assert short.t_end == pytest.approx(0.5, abs=1e-12)
    # the arm moved, and followed the path roughly (0.5 s in, from the stretched pose)
    assert np.max(np.abs(short.q)) > 0.1


def test_column_names_for_more_joints_and_obstacles():
    cols = column_names(5, 2)
    assert cols[:2] == ["t", "q1"] and cols[-2:] == ["energy", "torque_variation"]
    assert ["h1", "h2", "h3"] == [c for c in cols if c.startswith("h")]
    assert "clearance2_5" in cols and "obs2_y" in cols
    assert len(cols) == 1 + 15 + 6 + 3 + 5 + 8 + 4 + 10 + 2


def test_logged_columns_are_consistent(short):
    L = np.array([0.5, 0.5, 0.5])
    t = short.t
    # end effector from the logged joint angles
    x = np.array([kin.end_effector(L, q) for q in short.q])
    np.testing.assert_allclose(short.x, x, rtol=0, atol=1e-14)
    # the desired path and the obstacle of eq. (49)
    np.testing.assert_allclose(short["x_d"], 1 + 0.1 * np.sin(4 * PI * 0.5 * t), atol=1e-14)
    np.testing.assert_allclose(short["y_d"], 0.1 * np.cos(2 * PI * 0.5 * t), atol=1e-14)
    np.testing.assert_allclose(short.obstacle(0)[:, 0], 0.1, atol=0)
    np.testing.assert_allclose(short.obstacle(0)[:, 1], 0.2 * (1 - np.abs(np.sin(PI * 0.5 * t))), atol=1e-14)
    # clearances and h from the logged state
    crit = np.array([1.0, 2.0, 0.1])
    for k in range(0, 500, 50):
        q = short.q[k]
        o = short.obstacle(0)[k]
        for link in range(3):
            assert short.clearance(0)[k, link] == pytest.approx(kin.clearance(L, q, link, o, 0.05)[0], abs=1e-14)
        X, *_ = extended_state(L, q, short.dq[k], o[None], np.zeros((1, 2)), [0.05], [[1.0, 0.0, 0.0]], crit)
        assert short.h[k, 0] == pytest.approx(X[2], rel=1e-12, abs=1e-15)


def test_first_torque_by_hand(short):
    """t = 0, q = 0, kappa = 0, xm = xs: u* = K1bar + K3bar xm + K4bar r and u = Je^T u*.

    xm = [1.5, 0, 0, 0, 0, 0]; r(0) = [1 + 0.2 pi, 0.1 - 0.1 pi^2, 0]; Je = [0; 1.5 1 0.5; 0].
    """
    ustar = 2.0 + 2.0 * 1.5 + 2.0 * (1.0 + 0.2 * PI + 0.1 - 0.1 * PI**2)
    np.testing.assert_allclose(short.tau[0], ustar * np.array([1.5, 1.0, 0.5]), rtol=1e-13)
    np.testing.assert_array_equal(short.s[0], 0.0)  # e = 0 at the start
    np.testing.assert_array_equal(short.kappa_hat[0], 0.0)
    assert np.all(short.kappa_hat >= 0.0)
    assert np.all(short.kappa_hat[-1] > 0.0)  # they adapted


def test_energy_and_torque_variation_accumulators():
    res = simulate(load_scenario("paper", ["simulation.duration=0.05", "simulation.log_every=1"]))
    tau = res.tau
    T = 1e-4
    np.testing.assert_allclose(res["energy"], np.cumsum(np.sum(tau**2, axis=1)) * T, rtol=1e-12)
    tv = np.concatenate([[0.0], np.cumsum(np.sum(np.abs(np.diff(tau, axis=0)), axis=1))])
    np.testing.assert_allclose(res["torque_variation"], tv, rtol=1e-12, atol=1e-12)


def test_determinism_and_chunking(short):
    sc = load_scenario("paper", ["simulation.duration=0.5"])
    again = simulate(sc)
    assert np.array_equal(again.data, short.data)
    chunked = simulate(sc, chunk_rows=7)  # the loop state is carried explicitly between chunks
    assert np.array_equal(chunked.data, short.data)
    for key in short.final_state:
        assert np.array_equal(chunked.final_state[key], short.final_state[key], equal_nan=True)  # NaN: no contact yet


def test_callbacks_see_every_row():
    sc = load_scenario("paper", ["simulation.duration=0.05"])
    chunks = []
    prog = []
    res = simulate(sc, on_chunk=chunks.append, progress=lambda a, b: prog.append((a, b)), chunk_rows=8, keep=False)
    assert res.data.shape == (0, 35)
    assert np.array_equal(np.concatenate(chunks), simulate(sc).data)
    assert prog[-1][0] == pytest.approx(0.05) and prog[-1][1] == pytest.approx(0.05)


DIVERGING = [
    ["simulation.duration=0.5", "controller.Lambda1=1e6"],
    ["simulation.duration=1", "simulation.control_period=5e-3", "simulation.log_every=1"],
]


@pytest.mark.parametrize("overrides", DIVERGING)
def test_diverging_run(overrides):
    sc = load_scenario("paper", overrides)
    res = simulate(sc)
    assert res.status == "diverged"
    m = re.fullmatch(r"diverged at t = ([0-9.]+) s: (.+)", res.message)
    assert m, res.message
    t_div = float(m.group(1))
    assert 0.0 < t_div < sc.simulation.duration
    assert t_div == pytest.approx(res.t_end, abs=1e-4)
    assert re.search(r"\bdq\d\b|kappa_hat\d|joint \d", m.group(2)), m.group(2)
    assert "max_joint_speed" in m.group(2) or "not finite" in m.group(2) or "max_torque" in m.group(2)
    # the log stops at the divergence (a torque stop logs the period it refused to step), and the
    # metrics carry the status
    assert len(res.t) > 0 and res.t[-1] <= res.t_end
    met = compute_metrics(res)
    assert met["status"] == "diverged" and met["message"] == res.message


def test_reference_start_desired():
    res = simulate(load_scenario("paper", ["simulation.duration=0.5", "reference.start='desired'"]))
    assert res.status == "ok"
    np.testing.assert_array_equal(res.x_m[0], res.x_d[0])
    np.testing.assert_allclose(res.x_m[0], [1.0, 0.1], atol=1e-15)
    # Xm = Xd solves the reference model (r = Xd + Xd' + Xd''): it stays on the path
    assert np.max(np.abs(res.x_m - res.x_d)) < 1e-9


def test_reference_start_robot(short):
    np.testing.assert_array_equal(short.x_m[0], short.x[0])
    np.testing.assert_allclose(short.x_m[0], [1.5, 0.0], atol=1e-15)
    md = build_models(load_scenario("paper"))
    assert md.ref_start_desired is False


def test_frozen_and_53_variants():
    frozen = simulate(load_scenario("paper", ["simulation.duration=0.1", "controller.name='avs-frozen'"]))
    assert frozen.status == "ok"
    np.testing.assert_array_equal(frozen.kappa_hat, 0.0)
    full = simulate(load_scenario("paper", ["simulation.duration=0.1"]))
    no_k4 = simulate(load_scenario("paper", ["simulation.duration=0.1", "controller.name='avs-53'"]))
    np.testing.assert_array_equal(no_k4.kappa_hat[:, 7], 0.0)
    assert np.max(np.abs(no_k4.tau - full.tau)) > 1e-3
    # at t = 0 law (53) lacks K4bar r only: u* differs by 2 (r1 + r2) in every row
    d = 2.0 * (1.0 + 0.2 * PI + 0.1 - 0.1 * PI**2)
    np.testing.assert_allclose(full.tau[0] - no_k4.tau[0], d * np.array([1.5, 1.0, 0.5]), rtol=1e-12)


def test_metrics_of_short_run(short):
    met = compute_metrics(short)
    err = np.hypot(short["x"] - short["x_d"], short["y"] - short["y_d"])
    assert met["rms_error_m"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-12)
    assert met["max_error_m"] == pytest.approx(np.max(err), rel=1e-12)
    assert met["rms_error_second_half_m"] == pytest.approx(np.sqrt(np.mean(err[short.t >= 0.25] ** 2)), rel=1e-12)
    assert met["min_clearance_m"] == pytest.approx(np.min(short.clearance(0)), rel=1e-12)
    assert np.min(short.clearance(0)) > 0.0 and met["collision"] is False
    assert met["peak_torque"] == pytest.approx(np.max(np.abs(short.tau)), rel=1e-15)
    assert met["status"] == "ok" and met["all_finite"] is True
    assert isinstance(avsc.__version__, str)


# --- faults ---------------------------------------------------------------------------------------


def test_torque_limit_and_actuator_failure():
    res = simulate(
        load_scenario(
            "paper",
            [
                "simulation.duration=0.2",
                "simulation.log_every=1",
                "robot.torque_limits=[8, 6, 2]",
                "faults.failed_joint=3",
                "faults.failure_time=0.1",
            ],
        )
    )
    lim = np.array([8.0, 6.0, 2.0])
    at_limit = np.any(np.abs(res.tau[res.t >= 0.1 - 1e-12]) >= lim, axis=1).mean()   # logged every period
    assert res.status == ("saturated" if at_limit > 0.01 else "ok")                 # (avsc.sim.saturation)
    assert np.all(np.abs(res.tau) <= lim)
    # at t = 0 the law asks for [9.72, 6.48, 3.24] N m (test_first_torque_by_hand): all saturate
    np.testing.assert_array_equal(res.tau[0], lim)
    after = res.t >= 0.1 - 1e-12
    np.testing.assert_array_equal(res.tau[after, 2], 0.0)
    assert np.any(res.tau[~after, 2] != 0.0)


def test_one_sample_delay():
    base = simulate(load_scenario("paper", ["simulation.duration=0.01", "simulation.log_every=1"]))
    res = simulate(load_scenario("paper", ["simulation.duration=0.01", "simulation.log_every=1", "faults.delay_samples=1"]))
    np.testing.assert_array_equal(res.tau[0], 0.0)
    # the first computed torque (same state, same law) is applied one period later
    np.testing.assert_array_equal(res.tau[1], base.tau[0])


def test_noise_is_seeded_and_chunk_independent():
    ov = ["simulation.duration=0.05", "faults.q_noise_std=1e-3", "faults.dq_noise_std=1e-2", "faults.drop_probability=0.2"]
    a = simulate(load_scenario("paper", ov + ["faults.seed=1"]))
    b = simulate(load_scenario("paper", ov + ["faults.seed=1"]), chunk_rows=3)
    c = simulate(load_scenario("paper", ov + ["faults.seed=2"]))
    clean = simulate(load_scenario("paper", ["simulation.duration=0.05"]))
    assert np.array_equal(a.data, b.data)
    assert not np.array_equal(a.data, c.data)
    assert not np.array_equal(a.data, clean.data)


def test_counter_based_random_numbers():
    from avsc.sim.loop import hash_normal, hash_uniform

    u = np.array([hash_uniform(7, k, 0) for k in range(20000)])
    assert np.all((u > 0.0) & (u < 1.0))
    assert abs(np.mean(u) - 0.5) < 0.01 and abs(np.var(u) - 1 / 12) < 0.003
    z = np.array([hash_normal(7, k, 3) for k in range(20000)])
    assert abs(np.mean(z)) < 0.03 and abs(np.std(z) - 1.0) < 0.03
    assert hash_uniform(7, 5, 1) == hash_uniform(7, 5, 1) != hash_uniform(8, 5, 1)
