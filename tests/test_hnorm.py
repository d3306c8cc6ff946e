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
from test_criterion import CASES, _moving, _setup

NU = 0.7
# k_q, k_obs, d0, p, nu, omega_f (off), exact: the exact form regulates c h (row c dh/dq + h dc/dq)
CRIT5 = np.array([1.0, 2.0, 0.1, 4.0, NU, 0.0, 1.0])
CRIT_GAIN = np.array([1.0, 2.0, 0.1, 4.0, NU])  # the default gain form, no feed limit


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


def _checked_pairs(L, q, opos, orad, omask):
    """``(j, link, d, dd/dq)`` for every obstacle ``j`` and link the mask checks (clearance ``d`` [m])."""
    for j in range(len(orad)):
        for link in range(len(L)):
            if omask[j, link] != 0.0:
                d, gq, _, _, _ = kin.clearance(L, q, link, opos[j], orad[j])
                yield j, link, d, gq


def _c_h(L, q, opos, orad, omask, crit):
    """``c h`` from independent pieces: h = N^T dOmega/dq and c = 1 / (1 + nu S / k_q)."""
    _, g, _, _ = omega(L, q, opos, orad, omask, crit)
    h = kin.null_space(L, q).T @ g
    S = sum(barrier_p(d, crit[1], crit[2], crit[3])[2] * float(gq @ gq)
            for _, _, d, gq in _checked_pairs(L, q, opos, orad, omask))
    return h / (1.0 + crit[4] * S / crit[0]), S


@pytest.mark.parametrize("n, two", CASES)
def test_scaled_X_and_Je_match_finite_differences(n, two):
    for L, q, dq, opos, ovel, orad, omask in _moving(n, 500, two):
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
    for L, q0, dq, o0, ovel, orad, omask in _moving(n, 600, two):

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
    a = criterion_row(Criterion(h_scale=0.3, h_normalize=0.1))
    b = criterion_row(Criterion(h_scale=1.0, h_normalize=0.1))
    L, q, opos, orad, omask = _setup(3, 9)
    Xa = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, a)[0]
    Xb = extended_state(L, q, np.zeros(3), opos, np.zeros_like(opos), orad, omask, b)[0]
    assert Xa[2] == pytest.approx(0.3 * Xb[2], rel=1e-12)


def test_criterion_keys_and_errors():
    cr = Criterion()
    assert (cr.h_scale, cr.barrier_power, cr.h_normalize, cr.h_feed_limit, cr.h_normalize_exact) == (
        "auto", 4.0, "auto", 0.5, False)
    with pytest.raises(ValueError, match="barrier_power >= 4"):
        Criterion(barrier_power=3.0, h_normalize_exact=True)
    Criterion(barrier_power=3.0)  # the gain form takes the cubic (spatial arms)
    Criterion(barrier_power=3.0, h_normalize=0.0)
    with pytest.raises(ValueError, match="k_q > 0"):
        Criterion(k_q=0.0)
    paper = load_scenario("paper").criterion
    assert (paper.h_scale, paper.barrier_power, paper.h_normalize, paper.h_feed_limit) == (1.0, 3.0, 0.0, 0.0)
    # "auto": 0.1 sqrt(T / 0.1 ms)
    assert load_scenario("paper-intrude").criterion.h_normalize == 0.1
    assert load_scenario("paper-intrude-1khz").criterion.h_normalize == pytest.approx(0.1 * 10 ** 0.5, rel=1e-15)
    with pytest.raises(ValueError, match='or "auto"'):
        Criterion(h_normalize="fast")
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


def _s_gain(L, q, opos, orad, omask, crit):
    """``S`` of the gain form from independent pieces: ``|B''| |dd/dq|^2 + |B'| |d2d/dq2|_F`` per pair,
    the clearance's Hessian by finite differences of its gradient (outside the obstacles only)."""
    from avsc.control.hnorm import barrier_in

    S = 0.0
    for j, link, d, gq in _checked_pairs(L, q, opos, orad, omask):
        if d >= crit[2]:
            continue
        assert d > 0.0
        hqq = central_diff(lambda qq: kin.clearance(L, qq, link, opos[j], orad[j])[1], q)
        _, b1, b2 = barrier_in(d, crit[1], crit[2], crit[3], orad[j])
        S += abs(b2) * float(gq @ gq) + abs(b1) * np.linalg.norm(hqq)
    return S


@pytest.mark.parametrize("n, two", CASES)
def test_gain_form_scales_h_its_row_and_its_rate_by_c(n, two):
    """Default form: X_h = c h, Je_h = c dh/dq, Xdot_h = c hdot, c = 1 / (1 + nu S / k_q)."""
    for L, q, dq, opos, ovel, orad, omask in _moving(n, 700, two, 4):
        X, Xdot, Je, _ = extended_state(L, q, dq, opos, ovel, orad, omask, CRIT_GAIN)
        X0, Xdot0, Je0, _ = extended_state(L, q, dq, opos, ovel, orad, omask, np.r_[CRIT_GAIN[:4], 0.0])
        S = _s_gain(L, q, opos, orad, omask, CRIT_GAIN)
        c = 1.0 / (1.0 + NU * S / CRIT_GAIN[0])
        assert c < 0.5
        assert_rel(X[2:], c * X0[2:], 1e-6, "c h")
        assert_rel(Je[2:], c * Je0[2:], 1e-6, "c dh/dq")
        assert_rel(Xdot[2:], c * Xdot0[2:], 1e-6, "c hdot")
        # h itself: the rate of the unscaled h is its time derivative (eq. 2)
        fd = central_diff(lambda qq: extended_state(L, qq, dq, opos, ovel, orad, omask, np.r_[CRIT_GAIN[:4], 0.0])[0][2:], q)
        assert_rel(Je0[2:], fd, 1e-6, "dh/dq")


def _contact_pair(d):
    """The paper's arm with an obstacle at clearance ``d`` [m] from the middle of link 2."""
    L = np.array([0.5, 0.5, 0.5])
    q = np.array([-0.9, 0.7, 0.6])
    P = kin.link_points(L, q)
    u = P[2] - P[1]
    en = np.array([-u[1], u[0]]) / np.linalg.norm(u)
    R = 0.05
    return L, q, np.array([P[1] + 0.4 * u + (R + d) * en]), np.array([R]), np.array([[0.0, 1.0, 0.0]])


@pytest.mark.parametrize("crit", [CRIT5, CRIT_GAIN], ids=["exact", "gain"])
def test_h_row_and_rate_are_continuous_at_contact(crit):
    """A link entering the obstacle (d crosses 0) does not jump X_h, its row or its rate: a jump
    of the rate is a jump of s, which the law's gains turn into a torque spike."""
    dq = np.array([0.4, -0.8, 0.6])
    ovel = np.array([[0.3, -0.5]])
    out = []
    for d in (1e-7, -1e-7):
        L, q, opos, orad, omask = _contact_pair(d)
        X, Xdot, Je, clear = extended_state(L, q, dq, opos, ovel, orad, omask, crit)
        assert clear[0, 1] == pytest.approx(d, abs=1e-12)
        out.append(np.r_[X[2:], Xdot[2:], Je[2]])
    # a 2e-7 m step changes them by O(2e-7) times their derivatives in d (<= 1e3 here)
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=2e-4)
    assert np.max(np.abs(out[0])) > 1e-2


def test_feed_limit_clips_only_the_obstacle_part_of_the_h_rate():
    """criterion.h_feed_limit: Xdot_h = Je_h dq + clip(F, +-omega_f |Je_h|), F the obstacle's part."""
    L, q, opos, orad, omask = _setup(3, 11)
    dq = np.array([0.3, -0.2, 0.5])
    for crit in (CRIT_GAIN, CRIT5):
        base = np.r_[crit, np.zeros(6 - len(crit))] if len(crit) < 6 else crit.copy()
        for speed in (0.05, 5.0):
            ovel = speed * np.array([[0.6, -0.8]])
            _, Xd, Je, _ = extended_state(L, q, dq, opos, ovel, orad, omask, base)
            _, Xd0, _, _ = extended_state(L, q, dq, opos, 0 * ovel, orad, omask, base)
            F = Xd[2] - Xd0[2]
            assert Xd0[2] == pytest.approx(Je[2] @ dq, rel=1e-12)
            for wf in (0.5, 1e6):
                lim = base.copy()
                lim[5] = wf
                _, Xl, Jl, _ = extended_state(L, q, dq, opos, ovel, orad, omask, lim)
                np.testing.assert_array_equal(Jl, Je)
                Fmax = wf * np.linalg.norm(Je[2])
                assert Xl[2] == pytest.approx(Xd0[2] + np.clip(F, -Fmax, Fmax), rel=1e-12, abs=1e-15)
            if speed == 5.0:
                assert abs(F) > 0.5 * np.linalg.norm(Je[2])  # the bound acts
