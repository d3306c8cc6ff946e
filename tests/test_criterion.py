"""The criterion Omega(q, xo), its derivatives, and the extended task space X = [x; h] (eqs. 1-3)."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.criterion import barrier, extended_state, omega
from avsc.robot import kinematics as kin
from helpers import assert_rel, central_diff

CRIT = np.array([1.0, 2.0, 0.1])  # k_q, k_obs, d0 (the scenario defaults)


# --- barrier ----------------------------------------------------------------------------------


def test_barrier_values():
    k, d0 = 2.0, 0.1
    assert barrier(0.0, k, d0) == pytest.approx((k, -3 * k / d0, 6 * k / d0**2), rel=1e-15)
    assert barrier(d0, k, d0) == (0.0, 0.0, 0.0)
    assert barrier(0.5, k, d0) == (0.0, 0.0, 0.0)
    # half way: k (1/2)^3
    assert barrier(0.05, k, d0)[0] == pytest.approx(k / 8, rel=1e-15)
    # inside the obstacle (d < 0) it keeps growing
    assert barrier(-0.05, k, d0)[0] == pytest.approx(k * 1.5**3, rel=1e-15)


@pytest.mark.parametrize("d", [-0.03, 0.0, 0.02, 0.05, 0.09, 0.0999])
def test_barrier_derivatives_match_finite_differences(d):
    k, d0 = 2.0, 0.1
    h = 1e-7
    b, b1, b2 = barrier(d, k, d0)
    assert b1 == pytest.approx((barrier(d + h, k, d0)[0] - barrier(d - h, k, d0)[0]) / (2 * h), rel=1e-6, abs=1e-9)
    assert b2 == pytest.approx((barrier(d + h, k, d0)[1] - barrier(d - h, k, d0)[1]) / (2 * h), rel=1e-6, abs=1e-9)


def test_barrier_is_c2_at_its_range():
    k, d0 = 2.0, 0.1
    eps = 1e-9
    z = eps / d0
    b, b1, b2 = barrier(d0 - eps, k, d0)
    # value, slope and curvature all tend to 0 at d0: z^3, z^2, z
    assert b == pytest.approx(k * z**3, rel=1e-6)
    assert b1 == pytest.approx(-3 * k * z**2 / d0, rel=1e-6)
    assert b2 == pytest.approx(6 * k * z / d0**2, rel=1e-6)
    assert abs(b2) < 2e-5


# --- criterion -----------------------------------------------------------------------------


def _brute_distance(P, link, o, samples=200_001):
    a, b = P[link], P[link + 1]
    s = np.linspace(0.0, 1.0, samples)[:, None]
    return float(np.min(np.linalg.norm(a + s * (b - a) - o, axis=1)))


def _setup(n, seed, two_obstacles=False):
    """An arm with an obstacle at clearance 0.03-0.07 m from the middle of link 1 (barrier active)."""
    rng = np.random.default_rng(seed)
    L = rng.uniform(0.35, 0.6, n)
    q = rng.uniform(-1.2, 1.2, n)
    P = kin.link_points(L, q)
    u = P[1] - P[0]
    et = u / np.linalg.norm(u)
    en = np.array([-et[1], et[0]])
    R = 0.05
    side = rng.choice([-1.0, 1.0])
    o1 = P[0] + rng.uniform(0.3, 0.7) * u + side * (R + rng.uniform(0.03, 0.07)) * en
    opos = [o1]
    orad = [R]
    omask = [[1.0] + [0.0] * (n - 1)]
    if two_obstacles:
        # a second one near the middle of the last link, constraining every link
        v = P[n] - P[n - 1]
        tv = v / np.linalg.norm(v)
        nv = np.array([-tv[1], tv[0]])
        opos.append(P[n - 1] + 0.5 * v + (0.04 + 0.05) * nv)
        orad.append(0.04)
        omask.append([1.0] * n)
    return L, q, np.array(opos), np.array(orad), np.array(omask)


def _moving(n, base, two, count=5):
    """``count`` arms of :func:`_setup` (seeds ``base + k``), each with random rates ``dq`` and
    obstacle velocities: ``(L, q, dq, opos, ovel, orad, omask)``."""
    for seed in range(count):
        L, q, opos, orad, omask = _setup(n, base + seed, two)
        rng = np.random.default_rng(seed)
        dq = rng.uniform(-1, 1, n)
        ovel = rng.uniform(-0.3, 0.3, opos.shape)
        yield L, q, dq, opos, ovel, orad, omask


CASES = [(3, False), (4, False), (3, True), (4, True)]


@pytest.mark.parametrize("n, two", CASES)
def test_criterion_value_against_independent_formula(n, two):
    for seed in range(5):
        L, q, opos, orad, omask = _setup(n, seed, two)
        P = kin.link_points(L, q)
        kq, kobs, d0 = CRIT
        expected = 0.5 * kq * q @ q
        active = 0
        for j in range(len(orad)):
            for link in range(n):
                if omask[j, link]:
                    d = _brute_distance(P, link, opos[j]) - orad[j]
                    if d < d0:
                        expected += kobs * ((d0 - d) / d0) ** 3
                        active += 1
        assert active >= 1
        val, *_ = omega(L, q, opos, orad, omask, CRIT)
        assert val == pytest.approx(expected, rel=1e-9)
        assert val > 0.5 * kq * q @ q + 1e-3  # the barrier contributes


@pytest.mark.parametrize("n, two", CASES)
def test_criterion_derivatives_match_finite_differences(n, two):
    for seed in range(5):
        L, q, opos, orad, omask = _setup(n, 100 + seed, two)
        val, g, H, Gmix = omega(L, q, opos, orad, omask, CRIT)
        assert Gmix.shape == (len(orad), n, 2)
        assert_rel(g, central_diff(lambda qq: omega(L, qq, opos, orad, omask, CRIT)[0], q), 1e-6, "grad")
        assert_rel(H, central_diff(lambda qq: omega(L, qq, opos, orad, omask, CRIT)[1], q), 1e-6, "hess")
        np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12)
        for j in range(len(orad)):

            def grad_of_oj(oj, j=j):
                op = opos.copy()
                op[j] = oj
                return omega(L, q, op, orad, omask, CRIT)[1]

            assert_rel(Gmix[j], central_diff(grad_of_oj, opos[j]), 1e-6, f"mixed[{j}]")


def test_criterion_without_obstacle_in_range_is_joint_energy():
    L = np.array([0.5, 0.5, 0.5])
    q = np.array([0.2, -0.3, 0.4])
    kq = 1.7
    crit = np.array([kq, 2.0, 0.1])
    val, g, H, Gmix = omega(L, q, np.array([[3.0, 3.0]]), np.array([0.05]), np.ones((1, 3)), crit)
    assert val == pytest.approx(0.5 * kq * q @ q, rel=1e-15)
    np.testing.assert_allclose(g, kq * q, rtol=1e-15)
    np.testing.assert_allclose(H, kq * np.eye(3), rtol=1e-15)
    np.testing.assert_array_equal(Gmix, 0.0)


def test_masked_link_is_ignored():
    L, q, opos, orad, omask = _setup(3, 7)
    val_on, *_ = omega(L, q, opos, orad, omask, CRIT)
    val_off, g_off, _, G_off = omega(L, q, opos, orad, np.zeros_like(omask), CRIT)
    assert val_off == pytest.approx(0.5 * q @ q, rel=1e-15)
    assert val_on > val_off
    np.testing.assert_array_equal(G_off, 0.0)


# --- extended task space ----------------------------------------------------------------------


def _h(L, q, opos, orad, omask):
    _, g, _, _ = omega(L, q, opos, orad, omask, CRIT)
    return kin.null_space(L, q).T @ g


@pytest.mark.parametrize("n, two", CASES)
def test_extended_state_X_and_Je(n, two):
    for L, q, dq, opos, ovel, orad, omask in _moving(n, 200, two):
        X, Xdot, Je, clear = extended_state(L, q, dq, opos, ovel, orad, omask, CRIT)
        P = kin.link_points(L, q)
        J = kin.jacobian(L, q)
        h = _h(L, q, opos, orad, omask)
        np.testing.assert_allclose(X[:2], P[-1], rtol=0, atol=1e-15)
        assert_rel(X[2:], h, 1e-13, "h = N^T dOmega/dq")
        np.testing.assert_allclose(Je[:2], J, rtol=0, atol=1e-15)
        assert_rel(Je[2:], central_diff(lambda qq: _h(L, qq, opos, orad, omask), q), 1e-6, "dh/dq")
        np.testing.assert_allclose(Xdot[:2], J @ dq, rtol=1e-14, atol=1e-15)
        # every obstacle-link clearance is reported, masked or not
        for j in range(len(orad)):
            for link in range(n):
                assert clear[j, link] == pytest.approx(_brute_distance(P, link, opos[j]) - orad[j], abs=1e-9)


@pytest.mark.parametrize("n, two", CASES)
def test_extended_state_hdot_along_a_trajectory(n, two):
    """Xdot's h part is d/dt h(q(t), xo(t)) for q(t) = q0 + dq t and obstacles in linear motion."""
    for L, q0, dq, o0, ovel, orad, omask in _moving(n, 300, two):

        def h_of_t(t):
            return _h(L, q0 + dq * t, o0 + ovel * t, orad, omask)

        _, Xdot, _, _ = extended_state(L, q0, dq, o0, ovel, orad, omask, CRIT)
        hdot_fd = central_diff(lambda tt: h_of_t(tt[0]), np.array([0.0]))[..., 0]
        assert_rel(Xdot[2:], hdot_fd, 1e-6, "hdot")
        # the obstacle's motion matters: a static obstacle gives a different hdot
        _, Xdot_static, _, _ = extended_state(L, q0, dq, o0, np.zeros_like(ovel), orad, omask, CRIT)
        assert np.max(np.abs(Xdot_static[2:] - Xdot[2:])) > 1e-6 * np.max(np.abs(Xdot[2:]))


def test_extended_state_at_stretched_pose_is_rank_deficient():
    """At q = 0 (stretched) J = [0; l1+l2+l3, l2+l3, l3] has rank 1 and N = 0, so h = 0.

    With the obstacle out of range, dOmega/dq = k_q q = 0 too, so the h-row of Je
    (dN^T dOmega/dq + N^T d2Omega/dq2) vanishes and Je has rank 1 (not 2, as the
    reading notes say: that would need dOmega/dq != 0 at the start).
    """
    L = np.array([0.5, 0.5, 0.5])
    X, Xdot, Je, _ = extended_state(
        L, np.zeros(3), np.zeros(3), np.array([[0.1, 0.2]]), np.zeros((1, 2)), np.array([0.05]), np.array([[1.0, 0, 0]]), CRIT
    )
    np.testing.assert_allclose(X, [1.5, 0.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(Xdot, 0.0)
    np.testing.assert_allclose(Je, [[0, 0, 0], [1.5, 1.0, 0.5], [0, 0, 0]], atol=1e-15)
    assert np.linalg.matrix_rank(Je) == 1
