"""The adaptation of kappa_hat (avsc.control.adaptation): eq. (16) as printed, and its bounded form."""
from __future__ import annotations

import tomllib

import numpy as np
import pytest

from avsc.control.adaptation import ADAPT_BOUNDED, ADAPT_EQ16, ADAPT_FROZEN, adaptive_rates, advance_kappa, dead_zone
from avsc.control.controllers import pack_avs
from avsc.scenario import Controller, ScenarioError, load_scenario


def _eq16_by_hand(w, beta, reg, s, kappa, use_k4=True):
    """Eq. (16) written out: k_g' = w_g (|s|_1 - beta_g k_g |s|_2^2) rho_g."""
    ns1 = sum(abs(float(v)) for v in s)          # summed in order, as the loop does
    ns2sq = sum(float(v) * float(v) for v in s)
    out = np.array([w[g] * (ns1 - beta[g] * kappa[g] * ns2sq) * reg[g] for g in range(8)])
    if not use_k4:
        out[7] = 0.0
    return out


def _rates(mode, s, kappa, *, d=0.0, kmax=1e9, leak=0.0, w=None, beta=None, reg=None, use_k4=True):
    w = np.full(8, 2.0) if w is None else w
    beta = np.full(8, 0.5) if beta is None else beta
    reg = (1.0, 0.3, 0.09, 2.0, 0.6, 0.18, 1.5, 0.7) if reg is None else reg
    dk = np.full(8, np.nan)
    adaptive_rates(mode, d, kmax, leak, w, beta, use_k4, reg, np.asarray(s, float), np.asarray(kappa, float), dk)
    return dk


@pytest.mark.parametrize("seed", range(4))
def test_eq16_mode_is_the_printed_formula_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    w, beta = rng.uniform(0.1, 10, 8), rng.uniform(0.1, 10, 8)
    reg = tuple(rng.uniform(0, 3, 8))
    s, kappa = rng.uniform(-1, 1, 7), rng.uniform(0, 5, 8)
    for use_k4 in (True, False):
        got = _rates(ADAPT_EQ16, s, kappa, d=0.3, kmax=0.1, leak=5.0, w=w, beta=beta, reg=reg, use_k4=use_k4)
        # the bounded settings are ignored by eq16: exactly the printed update
        np.testing.assert_array_equal(got, _eq16_by_hand(w, beta, reg, s, kappa, use_k4))


def test_bounded_without_dead_zone_below_the_bound_is_eq16():
    rng = np.random.default_rng(7)
    s, kappa = rng.uniform(-1, 1, 3), rng.uniform(0, 1, 8)
    np.testing.assert_array_equal(_rates(ADAPT_BOUNDED, s, kappa, d=0.0, kmax=2.0), _rates(ADAPT_EQ16, s, kappa))


def test_frozen_mode_has_no_rates():
    np.testing.assert_array_equal(_rates(ADAPT_FROZEN, [0.5, -1.0], np.ones(8)), np.zeros(8))


def test_dead_zone_stops_growth_inside_the_layer():
    kappa = np.full(8, 0.5)
    inside = [0.049, -0.02, 0.0, 0.05]           # every |s_i| <= d = 0.05
    np.testing.assert_array_equal(_rates(ADAPT_BOUNDED, inside, kappa, d=0.05), np.zeros(8))
    assert np.all(_rates(ADAPT_EQ16, inside, kappa) > 0.0)  # eq. 16 grows there
    # outside, the rates are eq. 16's of the distance outside the layer
    s = np.array([0.25, -0.15, 0.01])
    np.testing.assert_allclose(_rates(ADAPT_BOUNDED, s, kappa, d=0.05),
                               _rates(ADAPT_EQ16, [0.2, -0.1, 0.0], kappa), rtol=1e-14)
    assert dead_zone(0.3, 0.1) == pytest.approx(0.2) and dead_zone(-0.3, 0.1) == pytest.approx(-0.2)
    assert dead_zone(0.05, 0.1) == 0.0 and dead_zone(-0.7, 0.0) == -0.7


def test_leak_pulls_the_gains_down_inside_the_layer():
    kappa = np.linspace(0.0, 1.4, 8)
    np.testing.assert_allclose(_rates(ADAPT_BOUNDED, [0.01, 0.0], kappa, d=0.05, leak=0.1), -0.1 * kappa)


def test_kappa_stays_in_its_bound_under_a_persistent_error():
    """A large |s| that never shrinks: eq. 16 grows without end, the bounded gains stop at kappa_max."""
    T, kmax = 1e-3, 0.8
    s = np.array([0.6, -0.4, 0.5])
    kb, ke = np.zeros(8), np.zeros(8)
    dk = np.zeros(8)
    top = 0.0
    for _ in range(20000):                        # 20 s at 1 kHz
        dk[:] = _rates(ADAPT_BOUNDED, s, kb, d=0.05, kmax=kmax, beta=np.full(8, 1e-3))
        top = max(top, float(dk.max()))
        advance_kappa(kb, dk, T)
        advance_kappa(ke, _rates(ADAPT_EQ16, s, ke, beta=np.full(8, 1e-3)), T)
    assert ke.max() > 5 * kmax                    # the printed law runs away
    assert kb.max() <= kmax + T * top             # at most one period's step past the bound
    np.testing.assert_array_equal(_rates(ADAPT_BOUNDED, s, kb, d=0.05, kmax=kmax, beta=np.full(8, 1e-3))[kb >= kmax], 0.0)


def test_advance_kappa_is_euler_clamped_at_zero():
    k = np.array([1.0, 0.5, 0.0, 2.0, 0.0, 0.0, 0.1, 0.0])
    advance_kappa(k, np.array([1.0, -1000.0, 2.0, 0.0, 0.0, 0.0, -0.05, 0.0]), 0.01)
    np.testing.assert_array_equal(k, [1.01, 0.0, 0.02, 2.0, 0.0, 0.0, 0.1 - 0.0005, 0.0])


def test_scenes_and_keys():
    for name in ("paper", "paper-payload", "paper-1khz", "paper-payload-1khz"):
        assert load_scenario(name).controller.adaptation == "eq16", name
    for name in ("panda", "iiwa14", "panda-payload", "four-link"):
        c = load_scenario(name).controller
        assert c.adaptation == "bounded" and c.dead_zone_width == c.boundary_layer, name
    sc = load_scenario("panda", ["controller.adaptation_dead_zone=0.5"])
    assert sc.controller.dead_zone_width == pytest.approx(0.05) and sc.controller.boundary_layer == 0.1
    text = sc.to_toml()
    assert 'adaptation = "bounded"' in text and "adaptation_dead_zone = 0.5" in text and "kappa_max = 2.0" in text
    assert "adaptation_leak = 0.03" in text


@pytest.mark.parametrize("setting, words", [
    ('controller.adaptation="eq15"', "controller.adaptation"),
    ("controller.kappa_max=0", "controller.kappa_max"),
    ("controller.adaptation_dead_zone=-1", "controller.adaptation_dead_zone"),
    ("controller.adaptation_leak=-0.1", "controller.adaptation_leak"),
    ("controller.kappa_hat0=3", "kappa_max"),
])
def test_bad_adaptation_settings_fail_in_one_line(setting, words):
    with pytest.raises(ScenarioError) as exc:
        load_scenario("panda", [setting])
    msg = str(exc.value)
    assert words in msg and "\n" not in msg


def test_closed_loop_gains_stop_at_their_bound_and_eq16_does_not():
    """panda for 3 s: with a small kappa_max the gains stop at it (one period's step at most); eq. 16 passes it."""
    pytest.importorskip("mujoco")
    from avsc.sim.simulate import simulate

    kmax = 0.1
    bounded = simulate(load_scenario("panda", ["simulation.duration=3", f"controller.kappa_max={kmax}",
                                               "controller.adaptation_leak=0"]))
    printed = simulate(load_scenario("panda", ["simulation.duration=3", 'controller.adaptation="eq16"']))
    assert bounded.status == printed.status == "ok"
    kb, ke = bounded.kappa_hat, printed.kappa_hat
    assert ke.max() > 2 * kmax
    steps = np.diff(kb, axis=0).max()
    assert kmax <= kb.max() <= kmax + steps + 1e-15
    # once a gain is at its bound it stays there (no leak): settled, not creeping
    at = kb[:, 0] >= kmax
    assert at.any() and np.all(kb[np.argmax(at):, 0] >= kmax) and np.ptp(kb[np.argmax(at):, 0]) <= steps


def test_auto_kappa_max_scales_with_the_control_period():
    """``kappa_max = "auto"``: 2 at 1 kHz and faster, 2 ms / T beyond; the resolved file holds the number."""
    from avsc.scenario.law import auto_kappa_max
    from avsc.scenario.schema import Scenario

    assert [auto_kappa_max(T) for T in (1e-4, 1e-3, 2e-3, 4e-3)] == [2.0, 2.0, 1.0, 0.5]
    for name, sets, want in (("paper-1khz", [], 2.0), ("four-link", [], 2.0), ("panda", [], 2.0),
                             ("panda", ["simulation.control_period=0.002"], 1.0),
                             ("iiwa14", ["simulation.control_period=0.003"], 2.0 / 3.0)):
        sc = load_scenario(name, sets)
        assert sc.controller.kappa_max == pytest.approx(want, rel=1e-15), (name, sets)
        again = Scenario.model_validate(tomllib.loads(sc.to_toml()))
        assert again == sc and again.controller.kappa_max == sc.controller.kappa_max
    # a number is kept whatever the period
    assert load_scenario("panda", ["simulation.control_period=0.002", "controller.kappa_max=2"]).controller.kappa_max == 2
    with pytest.raises(ScenarioError) as exc:
        load_scenario("panda", ["simulation.control_period=0.002", "controller.kappa_hat0=1.5"])
    msg = str(exc.value)
    assert "controller.kappa_hat0" in msg and "kappa_max = 1" in msg and "\n" not in msg
    with pytest.raises(ValueError, match="kappa_max"):
        pack_avs(Controller(), 3)  # an unresolved table is not packed with a guessed period


def test_auto_kappa_max_keeps_a_slow_loop_off_the_motor_limits():
    """iiwa14 with 3 kg at 2 ms for 30 s: the 1 kHz bound (2) switches between the motors' limits, "auto" (1) does not."""
    pytest.importorskip("mujoco")
    from avsc.results.metrics import compute_metrics
    from avsc.sim.simulate import simulate

    sets = ["robot.payload_mass=3", "simulation.control_period=0.002", "simulation.duration=30"]
    auto = compute_metrics(simulate(load_scenario("iiwa14", sets)))
    fixed = compute_metrics(simulate(load_scenario("iiwa14", [*sets, "controller.kappa_max=2"])))
    print("auto:", auto["status"], auto["saturated_fraction_after_settle"], auto["rms_error_second_half_m"])
    print("2:   ", fixed["status"], fixed["saturated_fraction_after_settle"], fixed["rms_error_second_half_m"])
    assert fixed["status"] == "saturated" and fixed["saturated_fraction_after_settle"] > 0.5
    assert auto["status"] == "ok" and auto["saturated_fraction_after_settle"] == 0.0
    assert auto["rms_error_second_half_m"] < 0.5 * fixed["rms_error_second_half_m"]
