"""Planar-arm kinematics: link points, J, dJ/dq, the null-space basis and link clearances."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.robot import kinematics as kin
from helpers import assert_rel, central_diff

PI = np.pi


# --- link points ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "q, expected",
    [
        # stretched along x
        ([0.0, 0.0, 0.0], [[0, 0], [0.5, 0], [0.9, 0], [1.2, 0]]),
        # up, right, up
        ([PI / 2, -PI / 2, PI / 2], [[0, 0], [0, 0.5], [0.4, 0.5], [0.4, 0.8]]),
        # up, left, down (each joint turns +90 deg)
        ([PI / 2, PI / 2, PI / 2], [[0, 0], [0, 0.5], [-0.4, 0.5], [-0.4, 0.2]]),
        # folded back on itself: 0.5 - 0.4 + 0.3 along x
        ([0.0, PI, PI], [[0, 0], [0.5, 0], [0.1, 0], [0.4, 0]]),
        # 45 degrees, then straight
        ([PI / 4, 0.0, 0.0], [[0, 0], [0.5 / np.sqrt(2)] * 2, [0.9 / np.sqrt(2)] * 2, [1.2 / np.sqrt(2)] * 2]),
    ],
)
def test_link_points_known_configurations(q, expected):
    L = np.array([0.5, 0.4, 0.3])
    P = kin.link_points(L, np.array(q))
    np.testing.assert_allclose(P, np.array(expected, dtype=float), atol=1e-15)
    np.testing.assert_allclose(kin.end_effector(L, np.array(q)), expected[-1], atol=1e-15)


def test_link_points_two_link_closed_form():
    # x = l1 cos q1 + l2 cos(q1 + q2), y = l1 sin q1 + l2 sin(q1 + q2)
    rng = np.random.default_rng(0)
    for _ in range(10):
        L = rng.uniform(0.2, 1.0, 2)
        q = rng.uniform(-PI, PI, 2)
        x = L[0] * np.cos(q[0]) + L[1] * np.cos(q[0] + q[1])
        y = L[0] * np.sin(q[0]) + L[1] * np.sin(q[0] + q[1])
        np.testing.assert_allclose(kin.end_effector(L, q), [x, y], rtol=0, atol=1e-15)


# --- Jacobian and its derivative ---------------------------------------------------------


def _dJ(L, q):
    P = kin.link_points(L, q)
    n = len(q)
    dJ = np.empty((n, 2, n))
    kin.jacobian_dq_into(P, dJ)
    return dJ


def _dN(L, q):
    J = kin.jacobian(L, q)
    n = len(q)
    dN = np.empty((n, n, n - 2))
    kin.null_space_dq_into(J, _dJ(L, q), dN)
    return dN


def _random_arm(rng, n):
    return rng.uniform(0.2, 0.8, n), rng.uniform(-PI, PI, n)


@pytest.mark.parametrize("n", [3, 4])
def test_jacobian_matches_finite_differences(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(10):
        L, q = _random_arm(rng, n)
        J = kin.jacobian(L, q)
        Jfd = central_diff(lambda qq: kin.end_effector(L, qq), q)
        assert_rel(J, Jfd, 1e-6, "J")


def test_jacobian_at_stretched_pose():
    # q = 0: every column is z x (x - P_j) = (0, 1.2 - P_jx)
    J = kin.jacobian(np.array([0.5, 0.4, 0.3]), np.zeros(3))
    np.testing.assert_allclose(J, [[0, 0, 0], [1.2, 0.7, 0.3]], atol=1e-15)


@pytest.mark.parametrize("n", [3, 4])
def test_jacobian_dq_matches_finite_differences(n):
    rng = np.random.default_rng(20 + n)
    for _ in range(10):
        L, q = _random_arm(rng, n)
        fd = central_diff(lambda qq: kin.jacobian(L, qq), q)  # (2, n, n_q)
        assert_rel(_dJ(L, q), np.moveaxis(fd, 2, 0), 1e-6, "dJ/dq")


# --- null space ----------------------------------------------------------------------------


@pytest.mark.parametrize("n", [3, 4, 5])
def test_null_space_annihilated_by_J(n):
    rng = np.random.default_rng(30 + n)
    for _ in range(10):
        L, q = _random_arm(rng, n)
        J = kin.jacobian(L, q)
        N = kin.null_space(L, q)
        assert N.shape == (n, n - 2)
        assert np.max(np.abs(J @ N)) <= 1e-14 * max(1.0, np.max(np.abs(N)))
        # a generic configuration: N has full column rank
        assert np.linalg.matrix_rank(N, tol=1e-8) == n - 2


def test_null_space_n3_is_cross_product_of_J_rows():
    rng = np.random.default_rng(33)
    for _ in range(20):
        L, q = _random_arm(rng, 3)
        J = kin.jacobian(L, q)
        N = kin.null_space(L, q)
        np.testing.assert_allclose(N[:, 0], np.cross(J[0], J[1]), rtol=1e-13, atol=1e-15)


def test_null_space_vanishes_at_stretched_singular_pose():
    N = kin.null_space(np.array([0.5, 0.5, 0.5]), np.zeros(3))
    np.testing.assert_array_equal(N, np.zeros((3, 1)))


@pytest.mark.parametrize("n", [3, 4])
def test_null_space_dq_matches_finite_differences(n):
    rng = np.random.default_rng(40 + n)
    for _ in range(10):
        L, q = _random_arm(rng, n)
        fd = central_diff(lambda qq: kin.null_space(L, qq), q)  # (n, k, n_q)
        assert_rel(_dN(L, q), np.moveaxis(fd, 2, 0), 1e-6, "dN/dq")


# --- segment clearance ---------------------------------------------------------------------


def _brute_clearance(P, link, o, R, samples=200_001):
    a, b = P[link], P[link + 1]
    s = np.linspace(0.0, 1.0, samples)[:, None]
    pts = a + s * (b - a)
    return float(np.min(np.linalg.norm(pts - o, axis=1))) - R


def _place_obstacle(rng, P, link, case):
    """A circle centre whose nearest point on the link is clearly interior or clearly an end point."""
    a, b = P[link], P[link + 1]
    u = b - a
    et = u / np.linalg.norm(u)
    en = np.array([-et[1], et[0]])
    if case == "interior":
        t = rng.uniform(0.2, 0.8)
        rho = rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.3)
    elif case == "start":
        t = -rng.uniform(0.2, 0.8)
        rho = rng.uniform(-0.3, 0.3)
    else:
        t = 1.0 + rng.uniform(0.2, 0.8)
        rho = rng.uniform(-0.3, 0.3)
    return a + t * u + rho * en


def _clearance_fn(L, link, R):
    def f(q, o):
        return kin.clearance(L, q, link, o, R)

    return f


CASES = [(n, link, case) for n in (3, 4) for link in range(n) for case in ("interior", "start", "end")]


@pytest.mark.parametrize("n, link, case", CASES)
def test_segment_clearance_value_and_derivatives(n, link, case):
    rng = np.random.default_rng(1000 * n + 10 * link + ("interior", "start", "end").index(case))
    for _ in range(4):
        L, q = _random_arm(rng, n)
        P = kin.link_points(L, q)
        o = _place_obstacle(rng, P, link, case)
        R = rng.uniform(0.01, 0.1)
        f = _clearance_fn(L, link, R)
        d, gq, go, hqq, hqo = f(q, o)

        # value: against a brute-force sampled segment (error of sampling ~1e-11 m)
        assert abs(d - _brute_clearance(P, link, o, R)) < 1e-9
        # gradient in q and in o (an all-zero expectation must be matched exactly)
        assert_rel(gq, central_diff(lambda qq: f(qq, o)[0], q), 1e-6, "grad_q")
        assert_rel(go, central_diff(lambda oo: f(q, oo)[0], o), 1e-6, "grad_o")
        # Hessian in q, mixed derivative in (q, o)
        assert_rel(hqq, central_diff(lambda qq: f(qq, o)[1], q), 1e-6, "hess_qq")
        assert_rel(hqo, central_diff(lambda oo: f(q, oo)[1], o), 1e-6, "hess_qo")
        np.testing.assert_allclose(hqq, hqq.T, rtol=0, atol=1e-14)
        # the mixed derivative is also d/dq of grad_o
        assert_rel(hqo, np.moveaxis(central_diff(lambda qq: f(qq, o)[2], q), 1, 0), 1e-6, "hess_qo (from grad_o)")
        # joints beyond the link do not move it
        np.testing.assert_array_equal(gq[link + 1 :], 0.0)


def test_segment_clearance_gradient_structure():
    """Cases where the answer is known in closed form."""
    L = np.array([0.5, 0.5, 0.5])
    q = np.zeros(3)
    R = 0.05
    # above the middle of link 1 at height 0.2: d = 0.15, moving o up increases d
    d, gq, go, _, hqo = kin.clearance(L, q, 0, np.array([0.25, 0.2]), R)
    assert d == pytest.approx(0.15, abs=1e-15)
    np.testing.assert_allclose(go, [0.0, 1.0], atol=1e-15)
    # rotating joint 1 by +dq lifts the link under the obstacle: d decreases by 0.25 dq
    np.testing.assert_allclose(gq, [-0.25, 0.0, 0.0], atol=1e-15)
    # behind the base: nearest point is the base, which no joint moves
    d, gq, go, hqq, hqo = kin.clearance(L, q, 0, np.array([-0.3, 0.4]), R)
    assert d == pytest.approx(0.5 - R, abs=1e-15)
    np.testing.assert_allclose(go, [-0.6, 0.8], atol=1e-15)
    np.testing.assert_array_equal(gq, 0.0)
    np.testing.assert_array_equal(hqq, 0.0)
    np.testing.assert_array_equal(hqo, 0.0)
    # overlapping: negative clearance
    d, *_ = kin.clearance(L, q, 1, np.array([0.75, -0.02]), R)
    assert d == pytest.approx(0.02 - R, abs=1e-15)
