"""The rigid-body plant: CRBA mass matrix, RNEA, ABA, RK4, and a cross-check against MuJoCo."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.robot import plant
from avsc.robot.kinematics import link_points
from helpers import assert_rel, central_diff
from mjcf_helpers import planar_arm_mjcf, random_dyn

G = 9.81


def _state(rng, n, scale=2.0):
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-scale, scale, n)


def _arms(seed, n, count):
    """``count`` random ``n``-link arms, each in a random state: ``(rng, dyn, q, dq)``.

    The arms come from ``np.random.default_rng(seed)``; ``rng`` is that generator, for the
    test's own further draws.
    """
    rng = np.random.default_rng(seed)
    for _ in range(count):
        dyn = random_dyn(rng, n)
        q, dq = _state(rng, n)
        yield rng, dyn, q, dq


def _potential(dyn, g, q):
    """Gravity potential sum_i m_i g y_ci, straight from the geometry."""
    P = link_points(dyn[:, 0], q)
    th = np.cumsum(q)
    y_c = P[:-1, 1] + dyn[:, 2] * np.sin(th)
    return float(np.sum(dyn[:, 1] * g * y_c))


# --- closed form for two links --------------------------------------------------------------


def test_two_link_closed_form():
    """The textbook two-link arm (e.g. Spong, Robot Modeling and Control, sec. 7.4)."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        dyn = random_dyn(rng, 2)
        (l1, m1, c1, I1), (l2, m2, c2, I2) = dyn
        q, dq = _state(rng, 2)
        cs2 = np.cos(q[1])
        M = np.array(
            [
                [m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * cs2) + I1 + I2, m2 * (c2**2 + l1 * c2 * cs2) + I2],
                [m2 * (c2**2 + l1 * c2 * cs2) + I2, m2 * c2**2 + I2],
            ]
        )
        hh = -m2 * l1 * c2 * np.sin(q[1])
        Cdq = np.array([hh * dq[1] * dq[1] + 2 * hh * dq[0] * dq[1], -hh * dq[0] * dq[0]])
        Gv = np.array(
            [
                (m1 * c1 + m2 * l1) * G * np.cos(q[0]) + m2 * c2 * G * np.cos(q[0] + q[1]),
                m2 * c2 * G * np.cos(q[0] + q[1]),
            ]
        )
        assert_rel(plant.mass_matrix(dyn, q), M, 1e-13, "M")
        assert_rel(plant.bias_forces(dyn, G, q, np.zeros(2)), Gv, 1e-13, "G")
        assert_rel(plant.bias_forces(dyn, G, q, dq), Cdq + Gv, 1e-13, "C dq + G")


# --- mass matrix and Christoffel structure -------------------------------------------------


@pytest.mark.parametrize("n", [3, 4, 5])
def test_mass_matrix_symmetric_positive_definite(n):
    for _, dyn, q, _ in _arms(100 + n, n, 20):
        M = plant.mass_matrix(dyn, q)
        np.testing.assert_array_equal(M, M.T)
        assert np.min(np.linalg.eigvalsh(M)) > 0.0
        # kinetic energy of a single-joint motion of the last joint: (m c^2 + I) for the last link
        Ln, mn, cn, In = dyn[-1]
        assert M[-1, -1] == pytest.approx(mn * cn**2 + In, rel=1e-13)


def _dM(dyn, q):
    """dM/dq_k by central differences, shape (n_k, n, n)."""
    return np.moveaxis(central_diff(lambda qq: plant.mass_matrix(dyn, qq), q), 2, 0)


def _christoffel_C(dM, dq):
    # C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k
    Gam = 0.5 * (
        np.einsum("kij->ijk", dM) + np.einsum("jik->ijk", dM) - np.einsum("ijk->ijk", dM)
    )
    return Gam @ dq


@pytest.mark.parametrize("n", [3, 4])
def test_christoffel_C_matches_rnea_and_mdot_minus_2c_is_skew(n):
    for _, dyn, q, dq in _arms(200 + n, n, 10):
        dM = _dM(dyn, q)
        Mdot = np.einsum("kij,k->ij", dM, dq)
        C = _christoffel_C(dM, dq)
        # C(q, dq) dq from RNEA with the gravity part removed
        c_rnea = plant.bias_forces(dyn, G, q, dq) - plant.bias_forces(dyn, G, q, np.zeros(n))
        assert_rel(C @ dq, c_rnea, 1e-6, "Christoffel C dq vs RNEA")
        S = Mdot - 2.0 * C
        assert np.max(np.abs(S + S.T)) <= 1e-6 * np.max(np.abs(S))
        # using only the RNEA bias: dq^T (Mdot dq - 2 C dq) = 0 (passivity / energy balance)
        assert abs(dq @ (Mdot @ dq) - 2.0 * dq @ c_rnea) <= 1e-6 * abs(dq @ Mdot @ dq) + 1e-12


@pytest.mark.parametrize("n", [3, 4])
def test_gravity_is_gradient_of_potential(n):
    for _, dyn, q, _ in _arms(300 + n, n, 10):
        g_rnea = plant.bias_forces(dyn, G, q, np.zeros(n))
        assert_rel(g_rnea, central_diff(lambda qq: _potential(dyn, G, qq), q), 1e-6, "G = dV/dq")


# --- forward and inverse dynamics ----------------------------------------------------------


@pytest.mark.parametrize("n", [3, 4, 6])
def test_aba_solves_the_equation_of_motion(n):
    for rng, dyn, q, dq in _arms(400 + n, n, 20):
        tau = rng.uniform(-20, 20, n)
        ddq = plant.forward_dynamics(dyn, G, q, dq, tau)
        M = plant.mass_matrix(dyn, q)
        bias = plant.bias_forces(dyn, G, q, dq)
        assert_rel(ddq, np.linalg.solve(M, tau - bias), 1e-10, "ABA vs M^-1 (tau - bias)")
        assert_rel(plant.inverse_dynamics(dyn, G, q, dq, ddq), tau, 1e-10, "RNEA(ABA(tau))")
        # RNEA is linear in ddq with the mass matrix as coefficient
        e = rng.standard_normal(n)
        assert_rel(
            plant.inverse_dynamics(dyn, G, q, dq, e) - bias, M @ e, 1e-12, "RNEA(ddq) - bias = M ddq"
        )


def test_friction_enters_the_plant_rhs():
    rng = np.random.default_rng(5)
    dyn = random_dyn(rng, 3)
    q, dq = _state(rng, 3)
    tau = rng.uniform(-5, 5, 3)
    visc = np.array([0.3, 0.2, 0.1])
    coul = np.array([0.5, 0.4, 0.0])
    vc = 0.05
    ddq = np.empty(3)
    plant.plant_rhs(dyn, G, visc, coul, vc, q, dq, tau, ddq)
    expected = plant.forward_dynamics(dyn, G, q, dq, tau - visc * dq - coul * np.tanh(dq / vc))
    assert_rel(ddq, expected, 1e-13, "friction")


# --- RK4 --------------------------------------------------------------------------------------


def _rk4(dyn, q0, dq0, T, substeps, tau=None):
    n = len(q0)
    z = np.zeros(n)
    q = q0.copy()
    dq = dq0.copy()
    plant.rk4_step(dyn, G, z, z, 0.01, q, dq, z if tau is None else tau, T, substeps)
    return np.concatenate([q, dq])


def test_rk4_converges_with_order_four():
    rng = np.random.default_rng(0)
    dyn = random_dyn(rng, 3)
    q0 = np.array([0.3, -0.5, 0.8])
    dq0 = np.array([1.0, -0.5, 0.3])
    T = 0.2
    ref = _rk4(dyn, q0, dq0, T, 8000)
    steps = [10, 20, 40, 80]
    err = np.array([np.linalg.norm(_rk4(dyn, q0, dq0, T, s) - ref) for s in steps])
    ratios = err[:-1] / err[1:]
    assert np.all((ratios > 12.0) & (ratios < 20.0)), ratios
    slope = np.polyfit(np.log(T / np.array(steps)), np.log(err), 1)[0]
    assert 3.7 < slope < 4.3


def test_rk4_conserves_energy_of_free_swing():
    rng = np.random.default_rng(7)
    dyn = random_dyn(rng, 3)
    q0, dq0 = _state(rng, 3, scale=1.0)

    def energy(x):
        q, dq = x[:3], x[3:]
        return 0.5 * dq @ plant.mass_matrix(dyn, q) @ dq + _potential(dyn, G, q)

    x0 = np.concatenate([q0, dq0])
    x1 = _rk4(dyn, q0, dq0, 1.0, 1000)
    scale = 0.5 * dq0 @ plant.mass_matrix(dyn, q0) @ dq0 + G * np.sum(dyn[:, 1] * np.cumsum(dyn[:, 0]))
    assert abs(energy(x1) - energy(x0)) < 1e-8 * scale
    assert np.linalg.norm(x1 - x0) > 0.1  # it did swing


def test_rk4_holds_torque_constant():
    """Zero-order hold: stepping by T with torque tau is one RK4 solution of the ODE with tau fixed."""
    rng = np.random.default_rng(8)
    dyn = random_dyn(rng, 3)
    q0, dq0 = _state(rng, 3)
    tau = rng.uniform(-3, 3, 3)
    one = _rk4(dyn, q0, dq0, 0.01, 4, tau)
    # two halves, same torque
    half = _rk4(dyn, q0, dq0, 0.005, 2, tau)
    two = _rk4(dyn, half[:3], half[3:], 0.005, 2, tau)
    np.testing.assert_allclose(one, two, rtol=1e-13, atol=1e-13)


# --- MuJoCo cross-check -------------------------------------------------------------------


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco")


@pytest.mark.parametrize("n", [3, 4])
def test_against_mujoco(mujoco, n):
    rng = np.random.default_rng(500 + n)
    for _ in range(20):
        dyn = random_dyn(rng, n)
        model = mujoco.MjModel.from_xml_string(planar_arm_mjcf(dyn, G))
        data = mujoco.MjData(model)
        assert model.nv == n and model.nu == n
        q, dq = _state(rng, n, scale=3.0)
        tau = rng.uniform(-10, 10, n)

        data.qpos[:] = q
        data.qvel[:] = dq
        data.qfrc_applied[:] = tau
        data.ctrl[:] = 0.0
        mujoco.mj_forward(model, data)
        M_mj = np.zeros((n, n))
        mujoco.mj_fullM(model, data, M_mj)
        assert_rel(plant.mass_matrix(dyn, q), M_mj, 1e-9, "M vs mj_fullM")
        assert_rel(plant.bias_forces(dyn, G, q, dq), data.qfrc_bias, 1e-9, "bias vs qfrc_bias")
        assert_rel(plant.forward_dynamics(dyn, G, q, dq, tau), data.qacc, 1e-9, "ddq vs qacc (qfrc_applied)")

        # the same torque through motors (gear 1)
        data.qfrc_applied[:] = 0.0
        data.ctrl[:] = tau
        mujoco.mj_forward(model, data)
        assert_rel(plant.forward_dynamics(dyn, G, q, dq, tau), data.qacc, 1e-9, "ddq vs qacc (ctrl)")


def test_rk4_matches_mujoco_rk4(mujoco):
    """Same classical RK4, same step, same torque held: the two integrators agree to round-off."""
    rng = np.random.default_rng(600)
    n = 3
    dyn = random_dyn(rng, n)
    model = mujoco.MjModel.from_xml_string(planar_arm_mjcf(dyn, G))
    model.opt.timestep = 1e-3
    data = mujoco.MjData(model)
    q0, dq0 = _state(rng, n, scale=1.0)
    tau = rng.uniform(-2, 2, n)
    data.qpos[:] = q0
    data.qvel[:] = dq0
    data.ctrl[:] = tau
    for _ in range(100):
        mujoco.mj_step(model, data)
    ours = _rk4(dyn, q0, dq0, 0.1, 100, tau)
    assert_rel(ours, np.concatenate([data.qpos, data.qvel]), 1e-9, "RK4 vs MuJoCo RK4")
