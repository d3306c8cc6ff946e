"""The comparison laws against answers known independently.

* (51) and (52): the first torque of a run equals ``Je^T u*`` computed by hand with numpy
  (planar kinematics written out, the h-row of Je by finite differences);
* computed torque: with an exact model and no obstacle term it tracks a smooth trajectory to
  1e-6 m, and what is left is the sample-and-hold error, first order in the control period;
* operational-space control: the null-space torque leaves the end-effector acceleration
  unchanged, and the FIRAS torque is minus the gradient of its potential.
"""
from __future__ import annotations

import numpy as np
import pytest

import avsc
from avsc.control.controllers.computed_torque import extended_drift_into
from avsc.control.controllers.osc import (
    avoidance_torque_into,
    null_space_torque_into,
    osc_law,
    task_inertia_into,
)
from avsc.control.controllers import pack_osc
from avsc.control.criterion import extended_state
from avsc.results.metrics import tracking_error
from avsc.sim.models import build_models
from avsc.robot import rigid_body
from avsc.robot.kinematics import clearance, link_points
from avsc.scenario import Controller

L3 = np.array([0.5, 0.5, 0.5])
FAR = ["obstacles.0.motion='static'", "obstacles.0.position=[5.0, 5.0]"]


# --- hand-written planar kinematics (numpy only) -------------------------------------------


def _fk(L, q):
    th = np.cumsum(q)
    return np.array([np.sum(L * np.cos(th)), np.sum(L * np.sin(th))])


def _jac(L, q):
    th = np.cumsum(q)
    n = len(q)
    return np.array(
        [[-np.sum(L[j:] * np.sin(th[j:])) for j in range(n)], [np.sum(L[j:] * np.cos(th[j:])) for j in range(n)]]
    )


def _h_free(L, q, k_q):
    """h = N^T dOmega/dq with Omega = k_q |q|^2 / 2 and N the cross product of J's rows (n = 3)."""
    J = _jac(L, q)
    return float(np.cross(J[0], J[1]) @ (k_q * q))


def _hand_extended(L, q, dq, k_q):
    X = np.append(_fk(L, q), _h_free(L, q, k_q))
    dh = np.array([(_h_free(L, q + 1e-6 * e, k_q) - _h_free(L, q - 1e-6 * e, k_q)) / 2e-6 for e in np.eye(3)])
    Je = np.vstack([_jac(L, q), dh])
    return X, Je @ dq, Je


def _xd0(f=0.5):
    """The paper's eight at t = 0 and its rate: (1 + 0.1 sin 4 pi f t, 0.1 cos 2 pi f t)."""
    return np.array([1.0, 0.1, 0.0]), np.array([0.1 * 4 * np.pi * f, 0.0, 0.0])


# --- (51) and (52) ----------------------------------------------------------------------------


def _first_sample(name, sets):
    q0 = [-0.8, 0.9, 1.2]
    dq0 = [0.3, -0.2, 0.1]
    sc = avsc.load_scenario(
        "paper",
        FAR
        + [
            f"controller.name='{name}'",
            "reference.start='desired'",
            f"robot.q0={q0}",
            f"robot.dq0={dq0}",
            "simulation.duration=2e-4",
            "simulation.log_every=1",
        ]
        + sets,
    )
    res = avsc.simulate(sc)
    return np.array(q0), np.array(dq0), res.tau[0], res.s[0]


def test_pd_sign_51_first_torque_by_hand():
    Kp, Kv, rho = 150.0, 12.0, 35.0
    q, dq, tau, s = _first_sample("pd-sign", [f"controller.Kp={Kp}", f"controller.Kv={Kv}", f"controller.rho={rho}"])
    X, Xdot, Je = _hand_extended(L3, q, dq, 1.0)
    Xm, dXm = _xd0()
    e, de = Xm - X, dXm - Xdot
    ustar = Kp * e + Kv * de + rho * np.sign(e)
    np.testing.assert_allclose(tau, Je.T @ ustar, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(s, e, rtol=1e-7, atol=1e-9)
    assert np.abs(tau).max() > 10.0


def test_pd_sliding_52_first_torque_by_hand():
    Kp, Kv, ups, zeta = 170.0, 14.0, 25.0, 7.0
    sets = [f"controller.Kp={Kp}", f"controller.Kv={Kv}", f"controller.upsilon={ups}", f"controller.zeta={zeta}"]
    q, dq, tau, s = _first_sample("pd-sliding", sets)
    X, Xdot, Je = _hand_extended(L3, q, dq, 1.0)
    Xm, dXm = _xd0()
    e, de = Xm - X, dXm - Xdot
    sig = de + zeta * e
    ustar = Kp * e + Kv * de + ups * np.sign(sig)
    np.testing.assert_allclose(tau, Je.T @ ustar, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(s, sig, rtol=1e-7, atol=1e-9)
    # the sign term is really there: without it the torque differs by Je^T ups sgn(sig)
    assert np.abs(Je.T @ (ups * np.sign(sig))).max() > 1.0


# --- computed torque -------------------------------------------------------------------------


def _on_trajectory_start(sets):
    """q0, dq0 with X(q0) = Xd(0) (h = 0) and Xdot = Xd'(0), by Newton on the extended map."""
    sc = avsc.load_scenario("paper", sets)
    md = build_models(sc)
    from avsc.control.reference import desired

    Xd, dXd, _ = desired(md.path, 0.0, 3)
    opos, ovel = md.obs_rows[:, 1:3], np.zeros((1, 2))
    q = np.array([-0.5, 1.0, 1.0])
    for _ in range(30):
        X, _, Je, _ = extended_state(md.L, q, np.zeros(3), opos, ovel, md.obs_rad, md.obs_mask, md.crit)
        q = q + np.linalg.solve(Je, Xd[0] - X)
    X, _, Je, _ = extended_state(md.L, q, np.zeros(3), opos, ovel, md.obs_rad, md.obs_mask, md.crit)
    assert np.abs(X - Xd[0]).max() < 1e-14
    assert np.linalg.svd(Je)[1].min() > sc.controller.dls_sigma  # damping inactive: exact inverse
    return q, np.linalg.solve(Je, dXd[0])


def _ct_run(extra):
    sets = ["criterion.k_obstacle=0", "reference.start='desired'", "controller.name='computed-torque'"] + extra
    q0, dq0 = _on_trajectory_start(sets)
    sc = avsc.load_scenario("paper", sets + [f"robot.q0={q0.tolist()!r}", f"robot.dq0={dq0.tolist()!r}"])
    res = avsc.simulate(sc)
    assert res.status == "ok"
    return res


def test_computed_torque_exact_model_tracks_to_a_micrometre():
    """Exact model, no obstacle term, slow eight (0.2 Hz), 100 kHz loop: error < 1e-6 m."""
    res = _ct_run(
        [
            "reference.frequency=0.2",
            "simulation.duration=1.0",
            "simulation.control_period=1e-5",
            "simulation.log_every=50",
        ]
    )
    assert tracking_error(res).max() < 1e-6
    assert np.abs(res.h).max() < 1e-6


def test_computed_torque_error_is_the_first_order_sample_and_hold_error():
    """On the paper's eight the residual error scales with the control period T (ZOH lag)."""
    errs = []
    for T in (1e-3, 2e-4):
        res = _ct_run(["simulation.duration=2.0", f"simulation.control_period={T}", f"simulation.log_every={int(1e-3 / T)}"])
        errs.append(tracking_error(res).max())
    assert errs[0] < 2e-4
    assert errs[0] / errs[1] == pytest.approx(5.0, rel=0.05)


def test_computed_torque_uses_its_own_estimate():
    """A 30 % mass error in [estimate] (plant unchanged) costs more than 500 times the accuracy."""
    exact = tracking_error(_ct_run(["simulation.duration=1.0"])).max()
    wrong = tracking_error(_ct_run(["simulation.duration=1.0", "estimate.mass_scale=1.3"])).max()
    assert exact < 2e-5
    assert wrong > 500 * exact


def test_extended_drift_against_closed_form_and_time_derivative():
    """Je' q' (+ obstacle term) for q'' = 0 and a linearly moving obstacle inside the barrier's range."""
    L = L3
    q = np.array([-0.9, 1.1, 0.8])
    dq = np.array([0.7, -0.4, 0.9])
    o0 = np.array([[0.12, -0.02]])
    w = np.array([[0.05, 0.2]])
    rad = np.array([0.05])
    mask = np.array([[1.0, 0.0, 0.0]])
    crit = np.array([1.0, 2.0, 0.1])

    def xdot(t):
        return extended_state(L, q + t * dq, dq, o0 + t * w, w, rad, mask, crit)[1]

    _, _, _, cl = extended_state(L, q, dq, o0, w, rad, mask, crit)
    assert 0.0 < cl[0, 0] < 0.1  # the barrier is active
    c = np.empty(3)
    extended_drift_into(L, q, dq, o0, w, rad, mask, crit, 1e-5, c)
    # x rows in closed form: x'' = -sum l_i cos(th_i) th_i'^2 at q'' = 0
    th, dth = np.cumsum(q), np.cumsum(dq)
    np.testing.assert_allclose(c[:2], [-np.sum(L * np.cos(th) * dth**2), -np.sum(L * np.sin(th) * dth**2)], rtol=1e-8)
    # all rows: a five-point derivative of X'(t) with a step 100 times larger
    d = 1e-3
    five = (-xdot(2 * d) + 8 * xdot(d) - 8 * xdot(-d) + xdot(-2 * d)) / (12 * d)
    np.testing.assert_allclose(c, five, rtol=1e-6, atol=1e-8)
    assert abs(c[2]) > 1e-2


# --- operational-space control ---------------------------------------------------------------


def _random_dyn(rng, n):
    Ls = rng.uniform(0.3, 0.7, n)
    m = rng.uniform(0.5, 2.0, n)
    return np.column_stack([Ls, m, rng.uniform(0.2, 0.8, n) * Ls, m * Ls**2 / 12 * rng.uniform(0.5, 1.5, n)])


@pytest.mark.parametrize("n", [3, 4])
def test_osc_null_space_torque_does_not_accelerate_the_end_effector(n):
    """J M^-1 (I - J^T Jbar^T) tau0 = 0 for the dynamically consistent Jbar (Khatib 1987)."""
    rng = np.random.default_rng(20 + n)
    for _ in range(5):
        dyn = _random_dyn(rng, n)
        q = rng.uniform(-1.5, 1.5, n)
        J = _jac(dyn[:, 0], q)
        Minv = np.linalg.inv(rigid_body.mass_matrix(dyn, q))
        Lam = np.empty((2, 2))
        Jbar = np.empty((n, 2))
        task_inertia_into(J, Minv, 1e-3, 1e-3, Lam, Jbar)
        np.testing.assert_allclose(Lam, np.linalg.inv(J @ Minv @ J.T), rtol=1e-10)
        tau0 = rng.normal(size=n) * 10.0
        out = np.empty(n)
        null_space_torque_into(J, Jbar, tau0, out)
        moved = np.abs(J @ Minv @ tau0).max()
        assert moved > 1e-1
        assert np.abs(J @ Minv @ out).max() < 1e-12 * moved
        assert np.abs(out - tau0).max() > 1e-3  # the projection did something


def test_osc_with_zero_error_accelerates_as_the_reference_model_with_or_without_the_null_space_term():
    rng = np.random.default_rng(7)
    n = 3
    dyn = np.column_stack([L3, [1.0, 1.0, 1.0], [0.25] * 3, [1 / 48] * 3])
    g = 9.81
    q = np.array([-0.9, 1.0, 1.3])
    dq = rng.normal(size=n)
    opos = np.array([[0.1, 0.0]])
    orad = np.array([0.05])
    omask = np.array([[1.0, 0.0, 0.0]])
    assert 0.0 < clearance(L3, q, 0, opos[0], 0.05)[0] < 0.1  # FIRAS active
    ref_model = np.array([-1.0, -1.0, 1.0])
    x, J = _fk(L3, q), _jac(L3, q)
    xs = np.concatenate([x, [0.0], J @ dq, [0.0]])
    xm = xs.copy()  # no error
    r = np.array([0.3, -0.2, 0.0])
    xdd_m = ref_model[0] * xm[:2] + ref_model[1] * xm[3:5] + ref_model[2] * r[:2]
    est_aux = np.array([g, 0.0, 0.0, 0.0])
    th, dth = np.cumsum(q), np.cumsum(dq)
    jdq = np.array([-np.sum(L3 * np.cos(th) * dth**2), -np.sum(L3 * np.sin(th) * dth**2)])
    results = []
    for null_on in (True, False):
        c = Controller(
            osc_eta=0.05 if null_on else 0.0,
            osc_posture=3.0 if null_on else 0.0,
            osc_null_damping=2.0 if null_on else 0.0,
        )
        u = np.empty(n)
        osc_law(pack_osc(c, n), dyn, est_aux, L3, opos, orad, omask, ref_model, xs, xm, r, q, dq, u)
        ddq = rigid_body.forward_dynamics(dyn, g, q, dq, u)
        results.append((ddq, J @ ddq + jdq))
    (ddq_on, xdd_on), (ddq_off, xdd_off) = results
    np.testing.assert_allclose(xdd_on, xdd_m, rtol=0, atol=1e-10)
    np.testing.assert_allclose(xdd_off, xdd_m, rtol=0, atol=1e-10)
    assert np.abs(ddq_on - ddq_off).max() > 1.0  # the null-space term moves the joints


def test_firas_torque_is_minus_the_potential_gradient():
    q = np.array([-0.6, 1.2, 0.9])
    opos = np.array([[0.2, 0.0]])
    orad = np.array([0.05])
    omask = np.array([[1.0, 1.0, 0.0]])
    eta, d0 = 0.02, 0.1

    def U(qq):
        tot = 0.0
        for link in range(2):
            d = clearance(L3, qq, link, opos[0], 0.05)[0]
            if d < d0:
                tot += 0.5 * eta * (1 / d - 1 / d0) ** 2
        return tot

    assert U(q) > 0.0
    grad = np.array([(U(q + 1e-7 * e) - U(q - 1e-7 * e)) / 2e-7 for e in np.eye(3)])
    tau0 = np.empty(3)
    avoidance_torque_into(link_points(L3, q), q, np.zeros(3), opos, orad, omask, eta, d0, 0.0, 0.0, tau0)
    np.testing.assert_allclose(tau0, -grad, rtol=1e-6)
    # posture and damping terms
    dq = np.array([0.2, -0.1, 0.3])
    tau1 = np.empty(3)
    avoidance_torque_into(link_points(L3, q), q, dq, opos, orad, omask, eta, d0, 2.0, 3.0, tau1)
    np.testing.assert_allclose(tau1 - tau0, -2.0 * q - 3.0 * dq, rtol=1e-12)
