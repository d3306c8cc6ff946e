"""The built-in 1 kHz scenarios meet the acceptance numbers, and stay bounded over 120 s."""
from __future__ import annotations

import numpy as np
import pytest

import avsc
from avsc.results.metrics import tracking_error

LIMIT_M = {"paper-1khz": 3e-3, "paper-payload-1khz": 4e-3}


def test_scene_keys():
    a = avsc.load_scenario("paper-1khz")
    b = avsc.load_scenario("paper-payload-1khz")
    auto = avsc.load_scenario("paper", ["criterion.h_scale=auto"]).criterion.h_scale
    for sc in (a, b):
        assert sc.simulation.control_period == 1e-3 and sc.simulation.log_every == 1
        assert sc.criterion.h_scale == auto and sc.controller.boundary_layer == 0.05
        assert sc.obstacles == avsc.load_scenario("paper").obstacles
    assert b.robot.payload_mass == 1.0 and b.robot.viscous_friction == [0.5, 0.5, 0.5]
    assert a.robot == avsc.load_scenario("paper").robot


def test_paper_law_unchanged_diverges_at_1khz():
    """The original law (h_scale = 1, sgn) is still there, and at 1 ms it diverges."""
    sc = avsc.load_scenario("paper-1khz", ["criterion.h_scale=1", "controller.boundary_layer=0", "simulation.duration=2"])
    res = avsc.simulate(sc)
    assert res.status == "diverged" and res.t_end < 1.0


@pytest.mark.parametrize("name", sorted(LIMIT_M))
def test_acceptance_over_the_default_run(name):
    m = avsc.compute_metrics(avsc.simulate(avsc.load_scenario(name)))
    assert m["status"] == "ok"
    assert m["rms_error_second_half_m"] <= LIMIT_M[name], m["rms_error_second_half_m"]
    assert not m["collision"] and m["min_clearance_m"] > 0.03


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(LIMIT_M))
def test_stable_with_bounded_kappa_over_120_s(name):
    sc = avsc.load_scenario(name, ["simulation.duration=120"])
    res = avsc.simulate(sc)
    assert res.status == "ok", res.message
    t, e = res.t, tracking_error(res)
    for a in range(20, 120, 20):  # every 20 s window after the first transient
        win = (t >= a) & (t < a + 20)
        assert np.sqrt(np.mean(e[win] ** 2)) <= LIMIT_M[name]
    K = res.kappa_hat
    late = t >= 60.0
    # sigma-modification (16): every gain tends to |s|_1 / (beta |s|_2^2) from below; k10 (regressor 1)
    # sits at it on average (it swings by about 10 % as the obstacle passes). kappa_hat stays below
    # 1.25 times that equilibrium ...
    s = res.s[late]
    k_eq = np.mean(np.abs(s).sum(axis=1)) / (sc.controller.beta * np.mean((s**2).sum(axis=1)))
    assert K[late].max() <= 1.25 * k_eq
    assert np.mean(K[late, 0]) == pytest.approx(k_eq, rel=0.05)
    # ... and the total gain grows more slowly over [90, 120] s than over [30, 60] s (the slow gains,
    # with regressors |e|_2^j, still climb towards the equilibrium, ever more slowly)
    total = {ts: K[np.searchsorted(t, ts)].sum() for ts in (30.0, 60.0, 90.0)}
    assert K[-1].sum() - total[90.0] < 0.75 * (total[60.0] - total[30.0])
