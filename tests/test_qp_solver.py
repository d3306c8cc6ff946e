"""The compiled dual active-set QP solver against quadprog (Goldfarb-Idnani, a well-kept C library)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avsc.control.qp_solver import QP_INFEASIBLE, QP_OK, new_qp_work, solve_qp, solve_qp_ws

quadprog = pytest.importorskip("quadprog")


def _problem(seed: int, n: int, mc: int, slack: float):
    """A random strictly convex QP whose constraints hold at a random point x0 (so it is feasible)."""
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n, n))
    H = B @ B.T + 0.05 * np.eye(n)
    g = 3.0 * rng.normal(size=n)
    A = rng.normal(size=(mc, n))
    x0 = rng.normal(size=n)
    b = A @ x0 - slack * rng.uniform(0.0, 1.0, size=mc)
    return H, g, A, b


def _reference(H, g, A, b):
    if A.shape[0] == 0:
        return np.linalg.solve(H, -g)
    return quadprog.solve_qp(H, -g, A.T.copy(), b, 0)[0]


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 7), mc=st.integers(0, 40),
       slack=st.sampled_from([0.05, 0.3, 1.0]))
def test_agrees_with_quadprog_on_random_feasible_qps(seed, n, mc, slack):
    H, g, A, b = _problem(seed, n, mc, slack)
    x, status = solve_qp(H, g, A, b)
    assert status == QP_OK
    ref = _reference(H, g, A, b)
    scale = 1.0 + np.abs(ref).max()
    np.testing.assert_allclose(x, ref, atol=1e-7 * scale, rtol=0)
    assert np.all(A @ x >= b - 1e-8 * (1.0 + np.abs(b)))


def test_box_constrained_minimum_is_the_clipped_one():
    """With H = I the QP min 1/2 |x - c|^2 on a box is the clip of c to the box (known in closed form)."""
    c = np.array([2.0, -0.3, -5.0])
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.concatenate([-np.ones(3), -np.ones(3)])        # -1 <= x <= 1
    x, status = solve_qp(np.eye(3), -c, A, b)
    assert status == QP_OK
    np.testing.assert_allclose(x, np.clip(c, -1.0, 1.0), atol=1e-14)


def test_contradictory_constraints_are_reported_infeasible():
    A = np.array([[1.0, 0.0], [-1.0, 0.0]])
    b = np.array([1.0, 0.0])                              # x0 >= 1 and x0 <= 0
    _, status = solve_qp(np.eye(2), np.zeros(2), A, b)
    assert status == QP_INFEASIBLE


def test_rows_past_mc_are_ignored():
    H, g, A, b = _problem(5, 4, 12, 0.5)
    x = np.zeros(4)
    status, _ = solve_qp_ws(H, g, A, b, 6, x, new_qp_work(4), 200)
    assert status == QP_OK
    np.testing.assert_allclose(x, _reference(H, g, A[:6], b[:6]), atol=1e-9)


def test_a_bound_contradicting_a_parallel_active_bound_is_infeasible_not_a_huge_step():
    """A QP met by the baseline (a fast obstacle, 1 kHz): the damper 0.00213 x1 >= 4.85 asks for
    x1 >= 2273 against the box |x| <= 50.  With the box's x1 <= 50 active the damper's primal step
    direction is zero up to round-off (1e-19); it was once taken as a step of 1.7e6 and reported a
    success."""
    H = np.array([[2.238665681834537, 1.4914314059816571, 0.7439613932514189],
                  [1.4914314059816571, 0.996197130128777, 0.4975985650643885],
                  [0.7439613932514189, 0.4975985650643885, 0.25100000000000006]])
    g = np.array([0.012221558161694518, -0.032599360771012956, -0.02169710575063778])
    A = np.vstack([-np.eye(3), np.eye(3), [[0.002133626301535649, 0.0, 0.0]]])
    b = np.array([-50.0] * 6 + [4.850040622453834])
    with pytest.raises(ValueError, match="inconsistent"):
        quadprog.solve_qp(H, -g, A.T.copy(), b, 0)       # the reference agrees: no solution
    _, status = solve_qp(H, g, A, b)
    assert status == QP_INFEASIBLE
