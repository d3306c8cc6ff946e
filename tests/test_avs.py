"""The paper's adaptive variable-structure law (eqs. 10, 13-16) against a literal hand computation."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.controllers import CONTROLLERS, initial_kappa, pack_avs
from avsc.control.controllers.avs import avs_law, avs_param_size, switch, torques_from_ustar
from avsc.control.bundles import ControlOut, ControlState, Geometry, Law, Obstacles
from avsc.control.controllers.dispatch import control
from avsc.scenario import Controller

N = 3


def _pack(L1, alpha, w, beta, K1b, K2b, K3b, K4b, phi=0.0, use_k4=True, adapt=True):
    cp = np.concatenate(
        [
            np.asarray(L1, float).ravel(),
            alpha,
            w,
            beta,
            K1b,
            np.asarray(K2b, float).ravel(),
            np.asarray(K3b, float).ravel(),
            np.asarray(K4b, float).ravel(),
            [phi, 1.0 if use_k4 else 0.0, 1.0 if adapt else 0.0, 0.0, 1.0, 0.0],  # eq. 16 as printed
        ]
    )
    assert cp.size == avs_param_size(N)
    return cp


def _law(cp, xs, xm, r, kappa):
    n = len(r)
    ustar = np.empty(n)
    dk = np.empty(8)
    s = np.empty(n)
    avs_law(cp, xs, xm, r, kappa, ustar, dk, s)
    return ustar, dk, s


def _sgn(v, phi=0.0):
    v = np.asarray(v, float)
    return np.sign(v) if phi == 0.0 else np.clip(v / phi, -1.0, 1.0)


def paper_law(P, xs, xm, r, kappa, phi=0.0, use_k4=True):
    """u* and the rates of eqs. (10), (13)-(16), written out literally with matrices and sgn()."""
    L1, alpha, w, beta, K1b, K2b, K3b, K4b = P
    n = len(r)
    e = xm - xs  # (9)
    Lam = np.hstack([L1, np.eye(n)])  # Lambda = [Lambda1, I]
    s = Lam @ e  # (10)
    sg = _sgn(s, phi)
    ne2 = np.linalg.norm(e, 2)
    k10, k11, k12, k20, k21, k22, k3, k4 = kappa
    a10, a11, a12, a20, a21, a22, a3, a4 = alpha
    # (15), with the labels as in reading note 3
    dK1 = k10 * (a10 * s + sg) + k11 * (a11 * s + sg) * ne2**1 + k12 * (a12 * s + sg) * ne2**2
    dK2 = k20 * (a20 * s + sg) + k21 * (a21 * s + sg) * ne2**1 + k22 * (a22 * s + sg) * ne2**2
    dK3 = k3 * (a3 * s + sg)
    dK4 = k4 * (a4 * s + sg)
    # (14): matrices built with outer products of sgn of the signals (sgn itself, never the boundary layer)
    K1 = K1b + dK1
    K2 = K2b + np.outer(dK2, np.sign(xs))
    K3 = K3b + np.outer(dK3, np.sign(e))
    K4 = K4b + np.outer(dK4, np.sign(r))
    u = K1 + K2 @ xs + K3 @ e + (K4 @ r if use_k4 else 0.0)  # (13)
    # (16)
    ns1 = np.sum(np.abs(s))
    ns2sq = s @ s
    nx1 = np.sum(np.abs(xs))
    ne1 = np.sum(np.abs(e))
    nr1 = np.sum(np.abs(r))
    reg = [1.0, ne2, ne2**2, nx1, ne2 * nx1, ne2**2 * nx1, ne1, nr1]
    rates = np.array([w[g] * (ns1 - beta[g] * kappa[g] * ns2sq) * reg[g] for g in range(8)])
    if not use_k4:
        rates[7] = 0.0
    return u, rates, s


def _random_case(seed, r_zero_last=False):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((N, N))
    L1 = A @ A.T + N * np.eye(N)  # positive definite, not diagonal: exercises the row-major layout
    alpha = rng.uniform(1, 30, 8)
    w = rng.uniform(0.5, 10, 8)
    beta = rng.uniform(0.5, 10, 8)
    K1b = rng.uniform(-3, 3, N)
    K2b = rng.uniform(-3, 3, (N, 2 * N))
    K3b = rng.uniform(-3, 3, (N, 2 * N))
    K4b = rng.uniform(-3, 3, (N, N))
    xs = rng.uniform(-1, 1, 2 * N)
    xm = xs + rng.uniform(-0.2, 0.2, 2 * N)
    r = rng.uniform(-2, 2, N)
    if r_zero_last:
        r[-1] = 0.0  # the paper's r has a zero third component (sgn(0) = 0)
    kappa = rng.uniform(0.05, 2.0, 8)
    return (L1, alpha, w, beta, K1b, K2b, K3b, K4b), xs, xm, r, kappa


@pytest.mark.parametrize("seed", range(6))
def test_law_matches_paper_equations(seed):
    P, xs, xm, r, kappa = _random_case(seed, r_zero_last=seed % 2 == 1)
    u, dk, s = _law(_pack(*P), xs, xm, r, kappa)
    u_ref, dk_ref, s_ref = paper_law(P, xs, xm, r, kappa)
    np.testing.assert_allclose(s, s_ref, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(u, u_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dk, dk_ref, rtol=1e-12, atol=1e-12)


def test_sign_identity_of_reading_note_6():
    """K2.xs = (K2bar + dK2 sgn(xs)^T) xs = K2bar xs + dK2 |xs|_1, and the same for e and r."""
    rng = np.random.default_rng(1)
    for _ in range(10):
        K = rng.standard_normal((N, 2 * N))
        dK = rng.standard_normal(N)
        v = rng.standard_normal(2 * N)
        v[rng.integers(2 * N)] = 0.0
        lhs = (K + np.outer(dK, np.sign(v))) @ v
        np.testing.assert_allclose(lhs, K @ v + dK * np.sum(np.abs(v)), rtol=1e-13, atol=1e-14)


def test_rates_by_hand_for_a_small_case():
    """Eq. (16) with round numbers, worked out by hand."""
    L1 = np.eye(N)
    ones8 = np.ones(8)
    w = np.arange(1.0, 9.0)  # w10=1, ..., w4=8
    beta = np.full(8, 0.5)
    z = np.zeros
    cp = _pack(L1, ones8, w, beta, z(N), z((N, 2 * N)), z((N, 2 * N)), z((N, N)))
    xs = np.array([1.0, 0.0, 0.0, 0.0, 0.0, -1.0])  # |xs|_1 = 2
    xm = np.array([1.0, 0.0, 0.0, 0.0, 0.0, -1.0]) + np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    # e = [0,0,0,1,0,0]: |e|_1 = |e|_2 = 1; s = L1 eps + eps' = [1, 0, 0]: |s|_1 = |s|_2^2 = 1
    r = np.array([2.0, -1.0, 0.0])  # |r|_1 = 3
    kappa = np.array([0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 4.0, 1.0])
    u, dk, s = _law(cp, xs, xm, r, kappa)
    np.testing.assert_array_equal(s, [1.0, 0.0, 0.0])
    # w_g (1 - 0.5 kappa_g) times the regressor [1, 1, 1, 2, 2, 2, 1, 3]
    expected = [1 * 1.0, 2 * 0.5, 3 * 0.0, 4 * 2.0, 5 * 0.5 * 2, 6 * 0.0 * 2, 7 * (-1.0), 8 * 0.5 * 3]
    np.testing.assert_allclose(dk, expected, rtol=1e-15)
    # u*_1: each gain adds kappa (alpha s + 1) * weights: k11 1*2*1 + k12 2*2*1 + k21 1*2*1*2
    #       + k22 2*2*1*2 + k3 4*2*1 + k4 1*2*3 = 2 + 4 + 4 + 8 + 8 + 6 = 32; rows 2, 3 have s = 0, sgn 0
    np.testing.assert_allclose(u, [32.0, 0.0, 0.0], rtol=1e-15)


def _default_cp(**kw):
    return pack_avs(Controller().with_kappa_max(1e-4), N, **kw)


def test_pack_avs_layout_with_paper_defaults():
    cp = _default_cp()
    o = 0
    np.testing.assert_array_equal(cp[o : o + 9], (10.0 * np.eye(3)).ravel())
    o += 9
    np.testing.assert_array_equal(cp[o : o + 8], 20.0)  # alpha
    np.testing.assert_array_equal(cp[o + 8 : o + 16], 5.0)  # w
    np.testing.assert_array_equal(cp[o + 16 : o + 24], 5.0)  # beta
    o += 24
    np.testing.assert_array_equal(cp[o : o + 3 + 18 + 18 + 9], 2.0)  # K1bar, K2bar, K3bar, K4bar
    o += 48
    # [phi, use_K4, adaptation mode (2: bounded, the default), dead zone (= phi), kappa_max, leak]
    np.testing.assert_array_equal(cp[o:], [0.0, 1.0, 2.0, 0.0, 2.0, 0.03])
    assert cp.size == avs_param_size(3) == o + 6
    np.testing.assert_array_equal(CONTROLLERS["avs-53"].pack(Controller().with_kappa_max(1e-4), 3)[-6:], [0.0, 0.0, 2.0, 0.0, 2.0, 0.03])
    np.testing.assert_array_equal(CONTROLLERS["avs-frozen"].pack(Controller().with_kappa_max(1e-4), 3)[-6:], [0.0, 1.0, 0.0, 0.0, 2.0, 0.03])
    eq16 = pack_avs(Controller(adaptation="eq16", boundary_layer=0.1, kappa_max=7.0), 3)
    np.testing.assert_array_equal(eq16[-6:], [0.1, 1.0, 1.0, 0.1, 7.0, 0.03])
    np.testing.assert_array_equal(initial_kappa(Controller()), np.zeros(8))


def test_zero_kappa_has_no_feedback():
    """kappa = 0 and K2bar = K3bar: u* = K1bar + K3bar xm + K4bar r, whatever xs is."""
    cp = _default_cp()
    rng = np.random.default_rng(3)
    xm = rng.uniform(-1, 1, 6)
    r = rng.uniform(-1, 1, 3)
    expected = 2.0 + 2.0 * np.sum(xm) + 2.0 * np.sum(r)
    for _ in range(5):
        xs = rng.uniform(-1, 1, 6)
        u, dk, _ = _law(cp, xs, xm, r, np.zeros(8))
        np.testing.assert_allclose(u, np.full(3, expected), rtol=1e-14)


def test_without_K4_the_anticipation_term_is_removed():
    P, xs, xm, r, kappa = _random_case(11)
    u_full, dk_full, _ = _law(_pack(*P), xs, xm, r, kappa)
    u53, dk53, _ = _law(_pack(*P, use_k4=False), xs, xm, r, kappa)
    u_ref, dk_ref, _ = paper_law(P, xs, xm, r, kappa, use_k4=False)
    np.testing.assert_allclose(u53, u_ref, rtol=1e-12, atol=1e-12)
    # the difference is exactly K4.r = K4bar r + dK4 |r|_1
    L1, alpha, *_rest = P
    s = np.hstack([L1, np.eye(3)]) @ (xm - xs)
    K4r = P[7] @ r + kappa[7] * (alpha[7] * s + np.sign(s)) * np.sum(np.abs(r))
    np.testing.assert_allclose(u_full - u53, K4r, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(dk53[:7], dk_full[:7], rtol=1e-15)
    assert dk53[7] == 0.0 and dk_full[7] != 0.0


def test_adapt_off_gives_zero_rates_and_same_control():
    P, xs, xm, r, kappa = _random_case(12)
    u1, dk1, _ = _law(_pack(*P), xs, xm, r, kappa)
    u0, dk0, _ = _law(_pack(*P, adapt=False), xs, xm, r, kappa)
    np.testing.assert_array_equal(dk0, np.zeros(8))
    assert np.all(dk1 != 0.0)
    np.testing.assert_array_equal(u0, u1)


def test_boundary_layer():
    P, xs, xm, r, kappa = _random_case(13)
    u_sign, dk_sign, s = _law(_pack(*P), xs, xm, r, kappa)
    smin = np.min(np.abs(s))
    assert smin > 1e-3
    # |s_i| > phi for every i: sat(s/phi) = sgn(s)
    u_bl, dk_bl, _ = _law(_pack(*P, phi=0.5 * smin), xs, xm, r, kappa)
    np.testing.assert_allclose(u_bl, u_sign, rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(dk_bl, dk_sign)
    # phi -> 0 reproduces the sign law
    u_tiny, _, _ = _law(_pack(*P, phi=1e-12), xs, xm, r, kappa)
    np.testing.assert_allclose(u_tiny, u_sign, rtol=1e-14, atol=1e-14)
    # a wide layer: sgn(s) in (15) replaced by s/phi (the sgn of the signals in (14) is unchanged)
    phi = 10.0 * np.max(np.abs(s))
    u_wide, _, _ = _law(_pack(*P, phi=phi), xs, xm, r, kappa)
    u_ref, _, _ = paper_law(P, xs, xm, r, kappa, phi=phi)
    np.testing.assert_allclose(u_wide, u_ref, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(u_wide - u_sign)) > 1e-3


def test_switch_function():
    assert switch(0.3, 0.0) == 1.0 and switch(-0.3, 0.0) == -1.0 and switch(0.0, 0.0) == 0.0
    assert switch(0.05, 0.1) == pytest.approx(0.5)
    assert switch(-0.2, 0.1) == -1.0 and switch(0.2, 0.1) == 1.0


def test_torques_are_Je_transpose_ustar():
    rng = np.random.default_rng(14)
    P, xs, xm, r, kappa = _random_case(14)
    cp = _pack(*P)
    Je = rng.standard_normal((3, 3))
    u = np.empty(3)
    torques_from_ustar(Je, np.array([1.0, -2.0, 0.5]), u)
    np.testing.assert_allclose(u, Je.T @ np.array([1.0, -2.0, 0.5]), rtol=1e-15)
    # through the dispatcher (code 0 is the paper's law)
    ustar = np.empty(3)
    dk = np.empty(8)
    s = np.empty(3)
    q = np.zeros(3)
    L = np.full(3, 0.5)
    opos = np.zeros((1, 2))
    control(
        Law(0, cp, np.zeros((3, 4)), np.zeros(4), np.array([-1.0, -1.0, 1.0])),
        Geometry(L, np.array([1.0, 2.0, 0.1])),
        Obstacles(opos, opos, np.full(1, 0.05), np.zeros((1, 3))),
        ControlState(0.0, q, q, xs, Je, xm, r, kappa),
        ControlOut(u, ustar, dk, s),
    )
    u_ref, dk_ref, _ = paper_law(P, xs, xm, r, kappa)
    np.testing.assert_allclose(ustar, u_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(u, Je.T @ u_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dk, dk_ref, rtol=1e-12, atol=1e-12)
