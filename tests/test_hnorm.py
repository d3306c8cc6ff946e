"""The state-dependent scale c(q, xo) of h (avsc.control.hnorm) and the barrier power.

Every derivative is checked against central finite differences of the quantity it
differentiates; ``c h`` against ``c`` and ``h`` computed independently here.
"""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.criterion import barrier, extended_state, omega
from avsc.control.hnorm import barrier_p
from avsc.sim.models import criterion_row
from avsc.robot import kinematics as kin
from avsc.scenario import Criterion, load_scenario
from helpers import assert_rel, central_diff
from test_criterion import CASES, _setup

NU = 0.7
CRIT5 = np.array([1.0, 2.0, 0.1, 4.0, NU])  # k_q, k_obs, d0, p, nu


@pytest.mark.parametrize("p", [3.0, 4.0, 5.5])
@pytest.mark.parametrize("d", [-0.03, 0.0, 0.02, 0.05, 0.09, 0.0999])
def test_barrier_p_derivatives_match_finite_differences(p, d):
    k, d0, e = 2.0, 0.1, 1e-7
    b = barrier_p(d, k, d0, p)
    for r in range(3):
        fd = (barrier_p(d + e, k, d0, p)[r] - barrier_p(d - e, k, d0, p)[r]) / (2 * e)
        assert b[r + 1] == pytest.approx(fd, rel=1e-6, abs=1e-7)
    assert b[0] == pytest.approx(k * ((d0 - d) / d0) ** p, rel=1e-13)
    assert barrier_p(d0, k, d0, p) == (0.0, 0.0, 0.0, 0.0)


def test_barrier_p_at_power_3_is_the_cubic():
    for d in (-0.02, 0.01, 0.07):
        np.testing.assert_allclose(barrier_p(d, 2.0, 0.1, 3.0)[:3], barrier(d, 2.0, 0.1), rtol=1e-13)


def test_power_4_third_derivative_vanishes_at_the_range():
    # B''' -> 0 at d0 for p >= 4: c(q, xo) and hence Je are continuous where the barrier turns on
    assert abs(barrier_p(0.1 - 1e-9, 2.0, 0.1, 4.0)[3]) < 1e-3
    assert abs(barrier_p(0.1 - 1e-9, 2.0, 0.1, 3.0)[3]) > 1e3


def _c_h(L, q, opos, orad, omask, crit):
    """``c h`` from independent pieces: h = N^T dOmega/dq and c = 1 / (1 + nu S / k_q)."""
    _, g, _, _ = omega(L, q, opos, orad, omask, crit)
    h = kin.null_space(L, q).T @ g
    S = 0.0
    for j in range(len(orad)):
        for link in range(len(L)):
            if omask[j, link] == 0.0:
                continue
            d, gq, _, _, _ = kin.clearance(L, q, link, opos[j], orad[j])
            S += barrier_p(d, crit[1], crit[2], crit[3])[2] * float(gq @ gq)
    return h / (1.0 + crit[4] * S / crit[0]), S


@pytest.mark.parametrize("n, two", CASES)
def test_scaled_X_and_Je_match_finite_differences(n, two):
    for seed in range(5):
        L, q, opos, orad, omask = _setup(n, 500 + seed, two)
        rng = np.random.default_rng(seed)
        dq = rng.uniform(-1, 1, n)
        ovel = rng.uniform(-0.3, 0.3, opos.shape)
        X, _, Je, _ = extended_state(L, q, dq, opos, ovel, orad, omask, CRIT5)
        ch, S = _c_h(L, q, opos, orad, omask, CRIT5)
        assert S > 0.5  # the barrier is on and c is well below 1
        assert_rel(X[2:], ch, 1e-12, "c h")
        np.testing.assert_allclose(Je[:2], kin.jacobian(L, q), rtol=0, atol=1e-15)
        fd = central_diff(lambda qq: extended_state(L, qq, dq, opos, ovel, orad, omask, CRIT5)[0][2:], q)
        assert_rel(Je[2:], fd, 1e-6, "d(c h)/dq")


@pytest.mark.parametrize("n, two", CASES)
def test_scaled_rate_along_a_trajectory(n, two):
    """Xdot's h part is d/dt (c h)(q(t), xo(t)) for q(t) = q0 + dq t and obstacles in linear motion."""
    for seed in range(5):
        L, q0, o0, orad, omask = _setup(n, 600 + seed, two)
        rng = np.random.default_rng(seed)
        dq = rng.uniform(-1, 1, n)
        ovel = rng.uniform(-0.3, 0.3, o0.shape)

        def x_of_t(t):
            return extended_state(L, q0 + dq * t, dq, o0 + ovel * t, ovel, orad, omask, CRIT5)[0][2:]

        _, Xdot, _, _ = extended_state(L, q0, dq, o0, ovel, orad, omask, CRIT5)
        assert_rel(Xdot[2:], central_diff(lambda tt: x_of_t(tt[0]), np.array([0.0]))[..., 0], 1e-6, "d(c h)/dt")


def test_scale_keeps_the_zero_set_and_is_1_out_of_range():
    L, q, opos, orad, omask = _setup(3, 7)
    X5 = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, CRIT5)[0]
    X3 = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, np.r_[CRIT5[:4], 0.0])[0]
    assert 0.0 < X5[2] / X3[2] < 1.0  # same sign, smaller: a positive scale below 1
    far = opos + 5.0
    Xa = extended_state(L, q, np.zeros(3), far, np.zeros_like(far), orad, omask, CRIT5)[0]
    Xb = extended_state(L, q, np.zeros(3), far, np.zeros_like(far), orad, omask, CRIT5[:3])[0]
    np.testing.assert_array_equal(Xa, Xb)


def test_scale_ratio_does_not_depend_on_h_scale():
    a = criterion_row(Criterion(h_scale=0.3))
    b = criterion_row(Criterion(h_scale=1.0))
    L, q, opos, orad, omask = _setup(3, 9)
    Xa = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, a)[0]
    Xb = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, b)[0]
    assert Xa[2] == pytest.approx(0.3 * Xb[2], rel=1e-12)


def test_criterion_keys_and_errors():
    cr = Criterion()
    assert (cr.h_scale, cr.barrier_power, cr.h_normalize) == ("auto", 4.0, 0.1)
    with pytest.raises(ValueError, match="barrier_power >= 4"):
        Criterion(barrier_power=3.0)
    Criterion(barrier_power=3.0, h_normalize=0.0)
    with pytest.raises(ValueError, match="k_q > 0"):
        Criterion(k_q=0.0)
    paper = load_scenario("paper").criterion
    assert (paper.h_scale, paper.barrier_power, paper.h_normalize) == (1.0, 3.0, 0.0)
    assert "h_normalize = 0.1" in load_scenario("paper-intrude").to_toml()


@pytest.mark.parametrize("d", [-0.049, -0.03, -0.01, -1e-4])
def test_barrier_inside_matches_finite_differences_and_contact(d):
    from avsc.control.hnorm import barrier_in

    k, d0, p, R, e = 2.0, 0.1, 4.0, 0.05, 1e-7
    b = barrier_in(d, k, d0, p, R)
    for r in range(2):
        fd = (barrier_in(d + e, k, d0, p, R)[r] - barrier_in(d - e, k, d0, p, R)[r]) / (2 * e)
        assert b[r + 1] == pytest.approx(fd, rel=1e-6, abs=1e-6)
    # C2 at contact, flat where the centre is on the link (r = d + R = 0)
    np.testing.assert_allclose(barrier_in(-1e-12, k, d0, p, R), barrier_p(0.0, k, d0, p)[:3], rtol=1e-8)
    assert abs(barrier_in(-R, k, d0, p, R)[1]) < 1e-12


def test_criterion_inside_an_obstacle_matches_finite_differences():
    """A link inside the obstacle (d < 0): Omega's gradient and Je of c h still match finite differences."""
    L = np.array([0.5, 0.5, 0.5])
    q = np.array([-0.7, 0.9, 0.8])
    P = kin.link_points(L, q)
    u = P[1] - P[0]
    en = np.array([-u[1], u[0]]) / np.linalg.norm(u)
    opos = np.array([P[0] + 0.5 * u + 0.02 * en])  # centre 20 mm from link 1: clearance -30 mm
    orad = np.array([0.05])
    omask = np.array([[1.0, 0.0, 0.0]])
    _, g, H, _ = omega(L, q, opos, orad, omask, CRIT5)
    assert_rel(g, central_diff(lambda qq: np.array([omega(L, qq, opos, orad, omask, CRIT5)[0]]), q)[0], 1e-6, "grad")
    assert_rel(H, central_diff(lambda qq: omega(L, qq, opos, orad, omask, CRIT5)[1], q), 1e-6, "hess")
    dq = np.array([0.3, -0.2, 0.5])
    _, _, Je, clear = extended_state(L, q, dq, opos, np.zeros_like(opos), orad, omask, CRIT5)
    assert clear[0, 0] == pytest.approx(-0.03, abs=1e-9)
    fd = central_diff(lambda qq: extended_state(L, qq, dq, opos, np.zeros_like(opos), orad, omask, CRIT5)[0][2:], q)
    assert_rel(Je[2:], fd, 1e-6, "d(c h)/dq inside")
