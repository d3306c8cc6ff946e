"""The reactive QP baseline "qp-damper": velocity dampers, bounds, computed torque on an estimated model."""
from __future__ import annotations

import numpy as np
import pytest

from avsc import ScenarioError, compute_metrics, load_scenario, simulate
from avsc.control.controllers import CONTROLLERS
from avsc.control.qp_damper import damper_qp_ws, damper_row, new_damper_work
from avsc.control.spatial_step import LAW_CODES, USES_ESTIMATE

# [Kp, Kv, xi, d_i, d_s, max_rate, max_accel, horizon, weight, null_damping, posture, target (3)]
CP = np.array([400.0, 40.0, 0.5, 0.15, 0.005, 3.0, 50.0, 0.01, 1e-3, 10.0, 25.0, 0.0, 0.0, 0.0])
Q = np.zeros(3)


def test_registered_for_planar_and_spatial_arms_as_a_model_based_law():
    assert CONTROLLERS["qp-damper"].model_based
    assert LAW_CODES["qp-damper"] in USES_ESTIMATE


def test_without_active_constraints_the_task_acceleration_is_met():
    """J = [I2 0]: the unconstrained QP gives x = a on the task joints, 0 on the third (dq = 0)."""
    ws = new_damper_work(3, 2)
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ws.a[:2] = [3.0, -4.0]
    assert damper_qp_ws(CP, J, 2, Q, np.zeros(3), 0, ws) == 3
    np.testing.assert_allclose(ws.x, [3.0 / (1 + 1e-3), -4.0 / (1 + 1e-3), 0.0], atol=1e-12)


def test_an_acceleration_beyond_the_bound_is_clipped_to_it():
    ws = new_damper_work(3, 2)
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ws.a[:2] = [1000.0, 0.0]
    damper_qp_ws(CP, J, 2, Q, np.zeros(3), 0, ws)
    np.testing.assert_allclose(ws.x, [50.0, 0.0, 0.0], atol=1e-9)


def test_the_damper_holds_the_approach_speed_to_its_bound():
    """One link 55 mm from an obstacle, d = q1 (gradient e1): the damper allows
    d'(t + h) >= -xi (d - d_s) / (d_i - d_s) = -0.5 * 0.05 / 0.145 m/s, the task asks for more."""
    n = 3
    ws = new_damper_work(n, 2)
    dq = np.array([-0.1, 0.0, 0.0])
    gq = np.array([1.0, 0.0, 0.0])
    nd = damper_row(CP, 0.055, gq, 0.0, dq, 0, ws.A, ws.b)
    assert nd == 1
    assert damper_row(CP, 0.2, gq, 0.0, dq, nd, ws.A, ws.b) == nd   # beyond d_i: no row
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ws.a[:2] = [-40.0, 0.0]                                          # towards the obstacle
    assert damper_qp_ws(CP, J, 2, Q, dq, nd, ws) == 3
    bound = -0.5 * (0.055 - 0.005) / (0.15 - 0.005)
    rate = dq[0] + 0.01 * ws.x[0]
    assert rate == pytest.approx(bound, abs=1e-9)                    # active, exactly at the bound
    assert abs(dq + 0.01 * ws.x).max() <= 3.0 + 1e-12 and abs(ws.x).max() <= 50.0 + 1e-12


def test_an_obstacle_moving_in_shrinks_the_allowed_joint_rate_by_its_speed():
    ws = new_damper_work(1, 1)
    damper_row(CP, 0.055, np.array([1.0]), -0.3, np.zeros(1), 0, ws.A, ws.b)
    # h d/dq x >= bound - rate_o: an obstacle approaching at 0.3 m/s asks 0.3 m/s more of the link
    assert ws.b[2] == pytest.approx(-0.5 * 0.05 / 0.145 + 0.3)      # rows 0, 1: the acceleration bounds


def test_infeasible_dampers_give_way_but_the_acceleration_stays_bounded():
    """An obstacle approaching faster than the bounds let the link retreat: the dampers are dropped,
    never the acceleration bounds (the torque stays bounded)."""
    ws = new_damper_work(1, 1)
    dq = np.zeros(1)
    nd = damper_row(CP, 0.01, np.array([1.0]), -5.0, dq, 0, ws.A, ws.b)   # needs h x >= 5 m/s: x >= 500
    ws.a[0] = 1e4
    assert damper_qp_ws(CP, np.array([[1.0]]), 1, np.zeros(1), dq, nd, ws) == 1
    assert ws.x[0] == pytest.approx(50.0)


def test_the_redundancy_holds_the_posture_target():
    """J = [I2 0]: the third joint, free of the task, gets x3 = -K (q3 - target3) - D dq3."""
    ws = new_damper_work(3, 0)
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ws.a[:2] = 0.0
    cp = CP.copy()
    cp[13] = 0.4
    damper_qp_ws(cp, J, 2, np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 0.2]), 0, ws)
    assert ws.x[2] == pytest.approx(-25.0 * (0.1 - 0.4) - 10.0 * 0.2)


def test_the_default_posture_is_the_working_posture_of_the_paper_criterion():
    from avsc.control.hscale import reference_configuration
    from avsc.control.qp_damper import posture_target

    sc = load_scenario("paper-intrude", ["controller.name='qp-damper'"])
    q = posture_target(sc)
    np.testing.assert_array_equal(q, reference_configuration(np.array(sc.robot.link_lengths), sc.reference.center, sc.criterion.k_q or 1.0))
    assert q[0] < 0.0                          # elbow down: link 1 runs down to the right (docs)
    sc = load_scenario("paper", ["controller.name='qp-damper'", "controller.qp_posture_target=[0.1, 0.2, 0.3]"])
    np.testing.assert_array_equal(posture_target(sc), [0.1, 0.2, 0.3])


def test_a_posture_target_of_the_wrong_length_is_one_clear_line():
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper", ["controller.name='qp-damper'", "controller.qp_posture_target=[0.1]"])
    msg = str(info.value)
    assert "controller.qp_posture_target" in msg and "3" in msg and "\n" not in msg


def test_d_safe_above_d_influence_is_one_clear_line():
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper", ["controller.name='qp-damper'", "controller.qp_d_safe=0.2"])
    msg = str(info.value)
    assert "controller.qp_d_safe" in msg and "qp_d_influence" in msg and "\n" not in msg


@pytest.mark.slow
def test_keeps_the_intruding_obstacle_off_the_arm_at_1khz():
    """paper-intrude-1khz: without the obstacle term the paper's law is hit (docs); the QP keeps clear."""
    sc = load_scenario("paper-intrude-1khz", ["controller.name='qp-damper'", "simulation.duration=6"])
    met = compute_metrics(simulate(sc))
    assert met["status"] == "ok" and met["min_clearance_m"] > 0.0
    assert met["first_contact_time_s"] is None
    assert met["rms_model_error_second_half_m"] < 2e-3


@pytest.mark.slow
def test_runs_on_a_spatial_arm_on_its_estimated_model():
    sc = load_scenario("panda", ["controller.name='qp-damper'", "simulation.duration=3"])
    met = compute_metrics(simulate(sc))
    assert met["status"] == "ok" and met["min_clearance_m"] > 0.0
    assert met["rms_model_error_second_half_m"] < 2e-3
