"""``avsc.Controller``: the law as a step, outside the simulator.

The reference is :func:`avsc.simulate`: a plain Python loop of ``Controller.step``,
the scenario's plant (the compiled RK4 step) and the zero-order hold must give
the same trajectory.  The other tests pin the step's contract: no allocation,
one-line refusals, never a non-finite torque, resumable state, no plant inside.
"""
from __future__ import annotations

import numpy as np
import pytest

from avsc import load_scenario, simulate
from avsc.deploy.controller import Controller
from avsc.control.controllers import CONTROLLERS
from avsc.sim.models import build_models
from avsc.control.obstacles import obstacle_state
from avsc.control.reference import reference_input, reference_step
from avsc.robot.plant import rk4_step
from controller_checks import allocations, check_non_finite_output_is_held, check_refused, ready, resumed


def _python_loop(sc):
    """Controller.step + the scenario's plant + zero-order hold, in Python; logged like ``trajectory.csv``."""
    md = build_models(sc)
    ctl = Controller.from_scenario(sc)
    q, dq = md.q0.copy(), md.dq0.copy()
    ctl.reset(q, dq, 0.0)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    rows = []
    for k in range(md.n_steps):
        t = k * md.T
        for j in range(md.m):
            obstacle_state(md.obs_rows[j], t, opos[j], ovel[j])
        tau = ctl.step(t, q, dq, opos, ovel)
        if k % md.log_every == 0:
            st = ctl.state()
            rows.append(np.concatenate([[t], q, dq, tau, st["xm"][:2], ctl.s, st["kappa_hat"]]))
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, q, dq, tau, md.T, md.substeps)
    return np.array(rows)


def _columns(n):
    return (["t"] + [f"q{i + 1}" for i in range(n)] + [f"dq{i + 1}" for i in range(n)] + [f"tau{i + 1}" for i in range(n)]
            + ["x_m", "y_m"] + [f"s{i + 1}" for i in range(n)] + [f"kappa_hat{g + 1}" for g in range(8)])


@pytest.mark.parametrize(
    "name, duration",
    [("paper", 1.5), ("paper-1khz", 1.5), ("paper-intrude", 6.0), ("fast-obstacle", 0.3)],
)
def test_python_loop_of_controller_step_reproduces_avsc_run(name, duration):
    # paper-intrude has the default criterion (quartic barrier, state-dependent scale of h);
    # fast-obstacle has torque limits (and its obstacle reaches link 1 at t = 0.22 s: the run
    # finishes, 'collided')
    sc = load_scenario(name, [f"simulation.duration={duration}"])
    res = simulate(sc)
    mine = _python_loop(sc)
    ref = res.block(*_columns(sc.robot.n))
    assert mine.shape == ref.shape and res.status == ("collided" if name == "fast-obstacle" else "ok")
    assert np.abs(mine - ref).max() <= 1e-12
    assert np.abs(ref[:, 7:10]).max() > 1.0  # the torques are not trivially zero
    if name == "paper-intrude":  # the obstacle term of the criterion is active
        clear = res.block(*[f"clearance{j + 1}_{i + 1}" for j in range(len(sc.obstacles)) for i in range(sc.robot.n)])
        assert clear.min() < sc.criterion.d0


@pytest.mark.parametrize("law", sorted(CONTROLLERS))
def test_every_registered_law_reproduces_avsc_run(law):
    sc = load_scenario("paper", ["simulation.duration=0.3", f"controller.name={law!r}".replace("'", '"')])
    res = simulate(sc)
    mine = _python_loop(sc)
    ref = res.block(*_columns(sc.robot.n))
    assert np.abs(mine - ref).max() <= 1e-12


def _ready(name="paper"):
    return ready(name, [[1.0, 0.5]], np.zeros((1, 2)))


def test_step_allocates_nothing_and_returns_its_own_buffer():
    allocs, kept, grown = allocations(*_ready(), 5000)
    # the compiled step allocates no array; numba wraps each of its 7 array arguments
    # (buffer, offsets, shapes, q, dq, obs_pos, obs_vel) in a MemInfo on every call, freed on return
    assert allocs <= 7 * 5000 and kept == 0
    assert grown < 1024  # no Python-side growth over 5000 steps


def test_bad_measurements_are_refused_in_one_line_and_change_nothing():
    ctl, q, dq, op, ov = _ready()
    check_refused(ctl, "paper", q, dq, op, ov, [
        ((ctl.T, q[:2], dq, op, ov), "q: expected shape (3,)"),
        ((ctl.T, q, dq, op[:, :1], ov), "obs_pos: expected shape (1, 2)"),
        ((ctl.T, q, np.array([0.0, np.nan, 0.0]), op, ov), "dq: non-finite"),
        ((ctl.T, q, dq, op, np.array([[np.inf, 0.0]])), "obs_vel: non-finite"),
        ((-ctl.T, q, dq, op, ov), "is before the previous call"),
        ((float("nan"), q, dq, op, ov), "is before the previous call"),
        ((5.0, q, dq, op, ov), "exceeds max_gap"),
    ])


def test_a_non_finite_law_output_holds_the_last_finite_torque():
    check_non_finite_output_is_held(*_ready())


def test_state_round_trip_resumes_bit_for_bit():
    ctl, q, dq, op, ov = _ready()
    ctl, other, a, b = resumed("paper", ctl, q, op, ov)
    assert np.array_equal(a, b)
    assert np.array_equal(ctl.state()["kappa_hat"], other.state()["kappa_hat"])


def test_a_longer_gap_is_integrated_in_periods_with_the_rates_held():
    ctl, q, dq, op, ov = _ready()
    T = ctl.T
    ctl.step(0.0, q, dq, op, ov)
    st = ctl.state()
    ctl.step(3 * T, q, dq, op, ov)
    xm = st["xm"].copy()
    for i in range(3):  # the reference model (eq. 8) alone, RK4 period by period
        reference_step(ctl._v["path"].copy(), ctl._v["ref_model"].copy(), i * T, T, xm)  # in place
    np.testing.assert_allclose(ctl.state()["xm"], xm, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ctl.state()["kappa_hat"], np.maximum(st["kappa_hat"] + 3 * T * st["dkappa"], 0.0),
                               rtol=1e-13, atol=0)
    assert reference_input(ctl._v["path"], ctl._v["ref_model"], 0.0).shape == (1, 3)


def test_the_controller_never_sees_the_plant():
    """Changing the plant's masses, friction and payload leaves a model-free controller's torques unchanged."""
    base = load_scenario("paper")
    other = load_scenario("paper", ["robot.viscous_friction=[3.0, 2.0, 1.0]", "robot.coulomb_friction=0.4",
                                    "robot.payload_mass=2.5"])
    assert not np.array_equal(build_models(base).plant_dyn, build_models(other).plant_dyn)
    outs = []
    for sc in (base, other):
        ctl = Controller.from_scenario(sc)
        q = np.array(sc.robot.q0, float)
        ctl.reset(q, np.zeros(3))
        outs.append([ctl.step(k * ctl.T, q + 0.01 * k, np.full(3, 0.1), np.array([[1.0, 0.5]]), np.zeros((1, 2))).copy()
                     for k in range(20)])
    assert np.array_equal(np.array(outs[0]), np.array(outs[1]))
    assert np.abs(np.array(outs[0])).max() > 0.0


def test_the_buffer_follows_the_workspace_constructors_and_the_guard_can_fail():
    from avsc.control.buffers import pack
    from avsc.control.deployed import buffer_layout, check_layout
    from avsc.control.step import controller_workspace

    ctl, *_ = _ready("paper-intrude")
    n, m = ctl.n, ctl.m
    bad = buffer_layout(n, m, {k: ctl._v[k] for k in ("L", "crit", "params", "est_dyn", "est_aux", "obs_rows",
                                                      "obs_rad", "obs_mask", "path", "ref_model")})
    layout = {name: shape for name, shape, _ in bad}
    ws = controller_workspace(n, m)
    assert layout["ws.ext.sq"] == ws.ext.sq.shape == (n,) and layout["ws.ext.so"] == ws.ext.so.shape == (m, 2)
    assert layout["crit"] == (13,) and ctl._v["crit"][4] > 0.0 and ctl._v["crit"][5] > 0.0  # h_normalize, h_feed_limit
    i = [name for name, _, _ in bad].index("ws.ext.so")
    bad[i] = ("ws.ext.so", (m, 2, 1), "f")  # a workspace array of another rank than the carve's
    fb, ib = pack(bad)
    with pytest.raises(RuntimeError, match="ws.ext.so"):
        check_layout(fb, ib, bad)
