"""Desired paths and the reference model (eqs. 7-8, Section 4, reading note 1)."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.reference import PATHS, desired, desired_into, reference_input, reference_step

PI = np.pi
FO = 0.5
# packed paths (avsc.control.reference.pack_path): [kind, cx, cy, cz, ax, ay, az, f, phase, dim]
PAPER_PATH = np.array([PATHS["eight"], 1.0, 0.0, 0.0, 0.1, 0.1, 0.0, FO, 0.0, 2])
PAPER_MODEL = np.array([-1.0, -1.0, 1.0])
TIMES = np.linspace(0.0, 4.0, 37)


def _paper_r(t, fo=FO):
    """The reference input as printed in Section 4 of the paper."""
    return np.array(
        [
            1 + 0.1 * np.sin(4 * PI * fo * t) + 0.4 * PI * fo * np.cos(4 * PI * fo * t)
            - 1.6 * PI**2 * fo**2 * np.sin(4 * PI * fo * t),
            0.1 * np.cos(2 * PI * fo * t) - 0.2 * PI * fo * np.sin(2 * PI * fo * t)
            - 0.4 * PI**2 * fo**2 * np.cos(2 * PI * fo * t),
            0.0,
        ]
    )


def test_paper_reference_input_term_by_term():
    r = reference_input(PAPER_PATH, PAPER_MODEL, TIMES, 3)
    for k, t in enumerate(TIMES):
        np.testing.assert_allclose(r[k], _paper_r(t), rtol=1e-13, atol=1e-14)


def test_paper_reference_input_is_xd_plus_derivatives():
    Xd, dXd, ddXd = desired(PAPER_PATH, TIMES, 3)
    r = reference_input(PAPER_PATH, PAPER_MODEL, TIMES, 3)
    np.testing.assert_allclose(r, Xd + dXd + ddXd, rtol=1e-14, atol=1e-14)


def test_paper_desired_path_values():
    # x_d = 1 + 0.1 sin(4 pi fo t), y_d = 0.1 cos(2 pi fo t), h_d = 0
    Xd, _, _ = desired(PAPER_PATH, [0.0, 0.25, 0.5, 1.0], 3)
    np.testing.assert_allclose(
        Xd,
        [[1.0, 0.1, 0.0], [1.1, 0.1 / np.sqrt(2), 0.0], [1.0, 0.0, 0.0], [1.0, -0.1, 0.0]],
        atol=1e-15,
    )
    # period 2 s
    a = desired(PAPER_PATH, TIMES, 3)
    b = desired(PAPER_PATH, TIMES + 2.0, 3)
    for u, v in zip(a, b):
        np.testing.assert_allclose(u, v, atol=1e-13)


def test_general_model_input_keeps_xd_a_solution():
    # r = (Xd'' - a1 Xd - a2 Xd') / b
    model = np.array([-4.0, -2.5, 2.0])
    Xd, dXd, ddXd = desired(PAPER_PATH, TIMES, 4)
    r = reference_input(PAPER_PATH, model, TIMES, 4)
    np.testing.assert_allclose(ddXd, model[0] * Xd + model[1] * dXd + model[2] * r, atol=1e-13)
    np.testing.assert_array_equal(r[:, 2:], 0.0)


PATH_CASES = {
    "eight": np.array([PATHS["eight"], 0.9, -0.2, 0.0, 0.15, 0.08, 0.0, 0.7, 0.4, 2]),
    "circle": np.array([PATHS["circle"], 1.1, 0.3, 0.0, 0.2, 0.12, 0.0, 0.35, -1.1, 2]),
}


@pytest.mark.parametrize("name", sorted(PATH_CASES))
def test_desired_derivatives_match_finite_differences(name):
    path = PATH_CASES[name]
    h = 1e-6
    for t in np.linspace(0.0, 3.0, 13):
        X0, V0, A0 = (a[0] for a in desired(path, t, 3))
        Xp, Vp, _ = (a[0] for a in desired(path, t + h, 3))
        Xm, Vm, _ = (a[0] for a in desired(path, t - h, 3))
        np.testing.assert_allclose(V0, (Xp - Xm) / (2 * h), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(A0, (Vp - Vm) / (2 * h), rtol=1e-6, atol=1e-7)


def test_circle_path_geometry():
    path = np.array([PATHS["circle"], 1.0, 0.5, 0.0, 0.2, 0.2, 0.0, 0.25, 0.0, 2])
    t = np.linspace(0, 4, 41)
    Xd, dXd, _ = desired(path, t, 3)
    np.testing.assert_allclose(np.hypot(Xd[:, 0] - 1.0, Xd[:, 1] - 0.5), 0.2, rtol=1e-14)
    np.testing.assert_allclose(np.hypot(dXd[:, 0], dXd[:, 1]), 0.2 * 2 * PI * 0.25, rtol=1e-14)
    np.testing.assert_allclose(Xd[0, :2], [1.2, 0.5], atol=1e-15)


# --- reference model ------------------------------------------------------------------------


def _integrate(path, model, xm0, dt, steps):
    xm = np.array(xm0, dtype=float)
    out = np.empty((steps + 1, xm.size))
    out[0] = xm
    for k in range(steps):
        reference_step(path, model, k * dt, dt, xm)
        out[k + 1] = xm
    return out


def test_reference_model_started_on_xd_stays_on_xd():
    dt = 1e-4
    steps = 20000  # 2 s
    Xd, dXd, _ = desired(PAPER_PATH, 0.0, 3)
    traj = _integrate(PAPER_PATH, PAPER_MODEL, np.concatenate([Xd[0], dXd[0]]), dt, steps)
    t = np.arange(steps + 1) * dt
    Xd, dXd, _ = desired(PAPER_PATH, t[::100], 3)
    err = np.max(np.abs(traj[::100] - np.hstack([Xd, dXd])))
    assert err < 1e-9


def _closed_form(e0, v0, t):
    """Solution of e'' = -e - e' (eigenvalues -1/2 +- i sqrt(3)/2)."""
    w = np.sqrt(3.0) / 2.0
    c = np.cos(w * t)
    s = np.sin(w * t)
    ex = np.exp(-0.5 * t)
    e = ex * (e0 * c + (v0 + 0.5 * e0) / w * s)
    v = ex * (v0 * c - (e0 + 0.5 * v0) / w * s)
    return e, v


def test_reference_model_from_offset_with_zero_input():
    # a path of zero amplitude at the origin: Xd = 0, so r = 0 and Xm'' = -Xm - Xm'
    path = np.array([PATHS["eight"], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, FO, 0.0, 2])
    e0 = np.array([0.3, -0.2, 0.1])
    v0 = np.array([0.0, 0.5, -1.0])
    dt = 1e-3
    traj = _integrate(path, PAPER_MODEL, np.concatenate([e0, v0]), dt, 6000)
    for k in (500, 2000, 6000):
        e, v = _closed_form(e0, v0, k * dt)
        np.testing.assert_allclose(traj[k, :3], e, rtol=0, atol=1e-11)
        np.testing.assert_allclose(traj[k, 3:], v, rtol=0, atol=1e-11)
    # and it decays like exp(-t/2)
    assert np.max(np.abs(traj[6000])) < 0.06 * np.max(np.abs(np.concatenate([e0, v0])))


def test_reference_model_converges_to_xd_from_offset():
    """The model is linear, so Xm - Xd obeys the homogeneous equation and converges."""
    e0 = np.array([0.5, -0.1, 0.2])
    v0 = np.array([0.0, 0.0, 0.3])
    Xd, dXd, _ = desired(PAPER_PATH, 0.0, 3)
    dt = 1e-3
    steps = 10000
    traj = _integrate(PAPER_PATH, PAPER_MODEL, np.concatenate([Xd[0] + e0, dXd[0] + v0]), dt, steps)
    for k in (1000, 4000, 10000):
        t = k * dt
        Xd, dXd, _ = desired(PAPER_PATH, t, 3)
        e, v = _closed_form(e0, v0, t)
        np.testing.assert_allclose(traj[k, :3] - Xd[0], e, rtol=0, atol=1e-10)
        np.testing.assert_allclose(traj[k, 3:] - dXd[0], v, rtol=0, atol=1e-10)
    Xd, dXd, _ = desired(PAPER_PATH, steps * dt, 3)
    assert np.max(np.abs(traj[-1, :3] - Xd[0])) < 0.01 * np.max(np.abs(e0))


def test_reference_step_is_fourth_order():
    path = PATH_CASES["eight"]
    x0 = np.array([1.0, 0.0, 0.1, 0.2, -0.3, 0.0])
    T = 1.0
    ref = _integrate(path, PAPER_MODEL, x0, T / 4096, 4096)[-1]
    errs = [np.max(np.abs(_integrate(path, PAPER_MODEL, x0, T / s, s)[-1] - ref)) for s in (16, 32)]
    assert 12.0 < errs[0] / errs[1] < 20.0


def test_desired_into_zero_null_space_coordinates():
    Xd = np.full(5, 7.0)
    dXd = np.full(5, 7.0)
    ddXd = np.full(5, 7.0)
    desired_into(PAPER_PATH, 0.3, Xd, dXd, ddXd)
    np.testing.assert_array_equal(Xd[2:], 0.0)
    np.testing.assert_array_equal(dXd[2:], 0.0)
    np.testing.assert_array_equal(ddXd[2:], 0.0)


def test_task_acceleration_on_the_reference_is_xd_second_derivative_less_the_drift():
    """Measured state on the model state on Xd: the PD terms vanish and Xm'' = Xd'' (eq. 8 with r)."""
    from avsc.control.reference import task_acceleration

    model = np.array([-2.0, -3.0, 0.5])
    for t in (0.0, 0.3, 1.7):
        Xd, dXd, ddXd = (a[0] for a in desired(PAPER_PATH, t, 3))
        r = reference_input(PAPER_PATH, model, t, 3)[0]
        xm = np.concatenate([Xd, dXd])
        for i in range(2):
            assert task_acceleration(model, 7.0, 5.0, xm, xm, r, i, 0.25) == pytest.approx(ddXd[i] - 0.25, abs=1e-12)


def test_task_acceleration_adds_the_pd_terms_on_the_tracking_error():
    from avsc.control.reference import task_acceleration

    model = np.array([-1.0, -1.0, 1.0])
    xm = np.array([0.5, -0.2, 0.1, 0.3, 0.4, 0.0])   # n = 3: [Xm; Xm']
    xs = xm.copy()
    xs[1] -= 0.01                                     # position error of row 1: Xm - X = 0.01
    xs[4] -= 0.02                                     # rate error of row 1: Xm' - X' = 0.02
    r = np.array([1.0, 2.0, 3.0])
    base = task_acceleration(model, 100.0, 20.0, xm, xm, r, 1, 0.0)
    assert base == pytest.approx(-(-0.2) * 1.0 - 0.4 + 2.0)          # a1 Xm + a2 Xm' + b r
    assert task_acceleration(model, 100.0, 20.0, xs, xm, r, 1, 0.0) == pytest.approx(base + 100.0 * 0.01 + 20.0 * 0.02)
    row0 = task_acceleration(model, 100.0, 20.0, xm, xm, r, 0, 0.0)
    assert task_acceleration(model, 100.0, 20.0, xs, xm, r, 0, 0.0) == row0      # row 0 has no error


def test_planar_task_drift_is_the_end_effector_acceleration_at_zero_joint_acceleration():
    """(J' q')_c = d^2/ds^2 x_c(q + s q') at s = 0: a central second difference of the kinematics."""
    from avsc.control.reference import planar_task_acceleration_into
    from avsc.robot.kinematics import end_effector, link_points

    L = np.array([0.5, 0.4, 0.3])
    q = np.array([0.3, -0.7, 1.1])
    dq = np.array([1.5, -0.8, 2.0])
    model = np.array([-1.0, -1.0, 1.0])
    xm = np.zeros(6)
    r = np.array([0.2, -0.1, 0.0])                    # Xm'' = b r at Xm = Xm' = 0
    a = np.full(3, 7.0)
    planar_task_acceleration_into(model, 50.0, 10.0, xm, xm, r, link_points(L, q), dq, a)
    s = 1e-4
    drift = (end_effector(L, q + s * dq) - 2.0 * end_effector(L, q) + end_effector(L, q - s * dq)) / s**2
    np.testing.assert_allclose(a[:2], r[:2] - drift, rtol=0, atol=1e-5)
    assert a[2] == 7.0                                # only the two end-effector rows are written


def test_pack_path_of_planar_and_spatial_references():
    from avsc import load_scenario
    from avsc.control.reference import pack_path

    np.testing.assert_array_equal(pack_path(load_scenario("paper").reference), PAPER_PATH)
    ref = load_scenario("panda").reference
    row = pack_path(ref)
    assert row[9] == 3
    np.testing.assert_array_equal(row[1:7], [*ref.center, *ref.amplitude])


@pytest.mark.parametrize("kind", ["eight", "circle"])
def test_planar_path_is_the_spatial_one_without_z(kind):
    # one desired path for every arm: the planar one is the x-y of the spatial one, bit for bit,
    # and leaves the third extended coordinate (a planar arm's h) at zero
    spatial = np.array([PATHS[kind], 0.9, -0.2, 0.4, 0.15, 0.08, 0.05, 0.7, 0.4, 3])
    planar = spatial.copy()
    planar[3] = planar[6] = 0.0
    planar[9] = 2
    t = np.linspace(0.0, 3.0, 31)
    for a3, a2 in zip(desired(spatial, t, 6), desired(planar, t, 3)):
        np.testing.assert_array_equal(a2[:, :2], a3[:, :2])
        np.testing.assert_array_equal(a2[:, 2], 0.0)
        assert np.abs(a3[:, 2]).max() > 0.0
