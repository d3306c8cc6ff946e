"""controller.boundary_layer: sgn(s) -> sat(s/phi) in eq. (15), and phi -> 0 gives back the paper's law."""
from __future__ import annotations

import numpy as np
import pytest

import avsc
from avsc.control.controllers import pack_avs
from avsc.control.controllers.avs import avs_law, switch
from avsc.scenario import Controller


def _case(seed, n=3):
    rng = np.random.default_rng(seed)
    xs = rng.normal(0, 0.5, 2 * n)
    xm = xs + rng.normal(0, 0.05, 2 * n)
    r = rng.normal(0, 1.0, n)
    kappa = rng.uniform(0.1, 3.0, 8)
    return xs, xm, r, kappa


def _law(phi, xs, xm, r, kappa):
    n = r.shape[0]
    cp = pack_avs(Controller(boundary_layer=phi, adaptation="eq16"), n)  # the printed eq. (16)
    u, dk, s = np.empty(n), np.empty(8), np.empty(n)
    avs_law(cp, xs, xm, r, kappa, u, dk, s)
    return u, dk, s


def _switching_weight(xs, xm, r, kappa):
    """C = sum of the kappa-weights of sgn(s) in u* (eq. 15 with the norms of eq. 14), by hand."""
    e = xm - xs
    ne2 = np.linalg.norm(e)
    k10, k11, k12, k20, k21, k22, k3, k4 = kappa
    return (k10 + k11 * ne2 + k12 * ne2**2 + (k20 + k21 * ne2 + k22 * ne2**2) * np.abs(xs).sum()
            + k3 * np.abs(e).sum() + k4 * np.abs(r).sum())


def test_switch_tends_to_sgn():
    for v in (-2.0, -1e-3, 1e-6, 0.7):
        for phi in (1.0, 1e-2, 1e-4, 1e-8):
            expected = v / phi if abs(v) < phi else np.sign(v)
            assert switch(v, phi) == pytest.approx(expected, rel=1e-15)
        assert switch(v, 1e-12) == np.sign(v) == switch(v, 0.0)
    assert switch(0.0, 1e-3) == 0.0 == switch(0.0, 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_boundary_layer_changes_only_the_switching_term(seed):
    """u*(phi) - u*(0) = C (sat(s/phi) - sgn(s)) with the hand-computed weight C; the rates of eq. (16) unchanged."""
    xs, xm, r, kappa = _case(seed)
    u0, dk0, s = _law(0.0, xs, xm, r, kappa)
    C = _switching_weight(xs, xm, r, kappa)
    prev = np.inf
    for phi in (1.0, 0.1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-9, 1e-12):
        u, dk, s_phi = _law(phi, xs, xm, r, kappa)
        np.testing.assert_array_equal(s_phi, s)
        np.testing.assert_array_equal(dk, dk0)
        sat = np.clip(s / phi, -1.0, 1.0)
        np.testing.assert_allclose(u - u0, C * (sat - np.sign(s)), rtol=1e-9, atol=1e-12 * (1 + C))
        gap = np.max(np.abs(u - u0))
        assert gap <= prev + 1e-12
        prev = gap
        if phi < np.min(np.abs(s)):
            np.testing.assert_allclose(u, u0, rtol=1e-14, atol=1e-13)
    assert prev < 1e-12


def test_closed_loop_with_vanishing_layer_is_the_paper_law():
    """A 0.5 s closed-loop run with phi = 1e-12 reproduces the sgn law's run exactly."""
    base = ["simulation.duration=0.5"]
    ref = avsc.simulate(avsc.load_scenario("paper", base))
    thin = avsc.simulate(avsc.load_scenario("paper", base + ["controller.boundary_layer=1e-12"]))
    np.testing.assert_array_equal(thin.data, ref.data)
    wide = avsc.simulate(avsc.load_scenario("paper", base + ["controller.boundary_layer=0.05"]))
    assert np.max(np.abs(wide.tau - ref.tau)) > 1e-3


def test_boundary_layer_reduces_chattering_at_1khz():
    """paper-1khz (h_scale auto) over 5 s: phi = 0.05 lowers the torque variation against phi = 0."""
    m = {}
    for phi in (0.0, 0.05):
        sc = avsc.load_scenario("paper-1khz", ["simulation.duration=5", f"controller.boundary_layer={phi}"])
        m[phi] = avsc.compute_metrics(avsc.simulate(sc))
        assert m[phi]["status"] == "ok"
    assert m[0.05]["torque_variation_per_s"] < 0.8 * m[0.0]["torque_variation_per_s"]
