"""Safety first (criterion.safety_*): the task rows of Je yield near contact, the h rows strengthen."""
from __future__ import annotations

import numpy as np
import pytest

from avsc import Controller, load_scenario
from avsc.control.criterion import extended_state
from avsc.control.safety import safety_weights
from avsc.robot.kinematics import link_points
from avsc.scenario import Criterion
from avsc.sim.models import build_models, criterion_row


def _step(d, ds, smin, bmax):
    """The weights written out: w = z^2 (3 - 2 z), z = clip(1 - d/ds, 0, 1)."""
    z = min(max(1.0 - d / ds, 0.0), 1.0)
    w = z * z * (3.0 - 2.0 * z)
    return 1.0 - (1.0 - smin) * w, 1.0 + (bmax - 1.0) * w


def test_weights_are_one_far_away_the_contact_values_inside_and_smooth_at_the_range():
    assert safety_weights(0.3, 0.2, 0.25, 4.0) == (1.0, 1.0)
    assert safety_weights(0.2, 0.2, 0.25, 4.0) == (1.0, 1.0)
    assert safety_weights(0.01, 0.0, 0.25, 4.0) == (1.0, 1.0)  # d_s = 0: off
    assert safety_weights(np.inf, 0.2, 0.25, 4.0) == (1.0, 1.0)  # no constrained pair
    for d in (0.0, -0.01, -0.3):
        assert safety_weights(d, 0.2, 0.25, 4.0) == pytest.approx((0.25, 4.0), abs=1e-15)
    ds = np.linspace(0.0, 0.2, 41)
    sig = np.array([safety_weights(d, 0.2, 0.25, 4.0)[0] for d in ds])
    bet = np.array([safety_weights(d, 0.2, 0.25, 4.0)[1] for d in ds])
    assert np.all(np.diff(sig) > 0.0) and np.all(np.diff(bet) < 0.0)  # monotone in the clearance
    # C1 at both ends: the slope vanishes at d = d_s and at contact
    h = 1e-6
    for d in (0.2, 0.0):
        s1 = safety_weights(d - h, 0.2, 0.25, 4.0)[0]
        s2 = safety_weights(d + h, 0.2, 0.25, 4.0)[0]
        assert abs(s2 - s1) / (2 * h) < 1e-4


def _seg_clear(P, link, c, r):
    a, b = P[link], P[link + 1]
    t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t * (b - a) - c) - r)


@pytest.mark.parametrize("n", [3, 5])
def test_planar_rows_are_weighted_by_the_smallest_constrained_clearance_and_the_state_is_unchanged(n):
    rng = np.random.default_rng(7 + n)
    for trial in range(10):
        L = rng.uniform(0.3, 0.6, n)
        q = rng.uniform(-1.2, 1.2, n)
        dq = rng.uniform(-1.0, 1.0, n)
        P = link_points(L, q)
        # one obstacle near link 1 (constrained), one nearer still to link n (not constrained)
        a, b = P[1], P[2]
        nrm = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        opos = np.array([a + 0.5 * (b - a) + nrm * rng.uniform(0.06, 0.2), P[n - 1] + 0.5 * (P[n] - P[n - 1])])
        ovel = rng.uniform(-0.3, 0.3, (2, 2))
        orad = np.full(2, 0.05)
        mask = np.zeros((2, n))
        mask[0, 1] = 1.0
        off = criterion_row(Criterion(d0=0.2, h_scale=0.5))
        on = criterion_row(Criterion(d0=0.2, h_scale=0.5, safety_range=0.2, safety_task=0.3, safety_h=2.5))
        X0, Xd0, Je0, cl0 = extended_state(L, q, dq, opos, ovel, orad, mask, off)
        X1, Xd1, Je1, cl1 = extended_state(L, q, dq, opos, ovel, orad, mask, on)
        np.testing.assert_array_equal(X1, X0)
        np.testing.assert_array_equal(Xd1, Xd0)
        d = _seg_clear(P, 1, opos[0], 0.05)
        assert cl0[1, n - 1] < 0.0 < d < 0.2  # the unconstrained pair is in contact, and ignored
        sig, bet = _step(d, 0.2, 0.3, 2.5)
        np.testing.assert_allclose(Je1[:2], sig * Je0[:2], rtol=1e-9, atol=1e-13)
        np.testing.assert_allclose(Je1[2:], bet * Je0[2:], rtol=1e-9, atol=1e-13)


def test_the_default_criterion_keeps_the_paper_row_and_model_based_laws_never_get_the_weights():
    assert criterion_row(Criterion(h_scale=1.0))[7] == 0.0
    sets = ["criterion.safety_range=0.15", "criterion.safety_task=0.4", "criterion.safety_h=2"]
    assert build_models(load_scenario("paper-intrude", sets)).crit[7] == 0.15
    ct = build_models(load_scenario("paper-intrude", sets + ['controller.name="computed-torque"']))
    assert ct.crit[7] == 0.0


def test_spatial_torque_is_the_weighted_transpose_of_je_at_the_smallest_masked_clearance():
    sets = ["criterion.safety_range=0.3", "criterion.safety_task=0.4", "criterion.safety_h=3"]
    out = {}
    for name, extra in (("off", []), ("on", sets)):
        # the clearance dampers off: the torque is then the weighted transpose alone
        sc = load_scenario("panda", ["simulation.duration=0.2", "criterion.damper_force=0", "criterion.damper_damping=0",
                                     *extra])
        ctl = Controller.from_scenario(sc)
        q = np.array(sc.robot.q0, float)
        op, ov = np.array([[-0.1651, 0.2, 0.6148]]), np.array([[0.0, 0.04, 0.0]])
        ctl.reset(q, np.zeros(7), 0.0)
        ctl.step(0.0, q, np.zeros(7), op, ov)
        v = ctl._v
        out[name] = {k: np.array(v[k]) for k in ("cs.xs", "cs.Je", "cs.ustar", "cs.ucmd", "cw.clear")}
        out[name]["mask"] = np.array(v["omask"])
    on, off = out["on"], out["off"]
    np.testing.assert_array_equal(on["cs.xs"], off["cs.xs"])
    np.testing.assert_array_equal(on["cs.ustar"], off["cs.ustar"])
    d = float(np.min(np.where(on["mask"] != 0.0, on["cw.clear"], np.inf)))
    assert d < 0.3  # within the range: the weights differ from 1
    sig, bet = _step(d, 0.3, 0.4, 3.0)
    mt = 6 if sc.robot.task == "pose" else 3
    w = np.r_[np.full(mt, sig), np.full(7 - mt, bet)]
    np.testing.assert_allclose(on["cs.ucmd"], (w[:, None] * on["cs.Je"]).T @ on["cs.ustar"], rtol=1e-10, atol=1e-10)
    assert not np.allclose(on["cs.ucmd"], off["cs.ucmd"])
