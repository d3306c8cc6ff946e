"""The public step kernels of :mod:`avsc.sim.loop` reproduce :func:`avsc.sim.loop.run_chunk` bit for bit.

Other plants (MuJoCo) drive the controller side step by step through the
allocating kernels; ``run_chunk`` uses the workspace versions.  Both must
be the same computation.
"""
from __future__ import annotations

import importlib

import numpy as np

from avsc.sim import loop
from avsc.sim.models import build_models, column_names
from avsc.robot.plant import rk4_step
from avsc.scenario import load_scenario

sim = importlib.import_module("avsc.sim.simulate")


def _tuples(sc):
    md = build_models(sc)
    st = sim._initial_state(md)
    return md, st, sim.loop_tuples(md, st)


def test_step_kernels_called_one_by_one_equal_run_chunk():
    sc = load_scenario("paper", ["simulation.duration=0.05", "faults.q_noise_std=1e-4", "faults.drop_probability=0.1",
                                 "faults.delay_samples=1", "robot.coulomb_friction=0.05"])
    md, st_a, (ctrl, plant, loopset, state_a) = _tuples(sc)
    ncol = len(column_names(md.n, md.m))
    log_a = np.zeros((md.n_steps // md.log_every, ncol))
    code, k_end, n_log, _ = loop.run_chunk(0, md.n_steps, ctrl, plant, loopset, state_a, log_a)
    assert code == loop.STATUS_OK and n_log == len(log_a)

    _, st_b, (_, _, _, state_b) = _tuples(sc)
    log_b = np.zeros_like(log_a)
    tau = np.empty(md.n)
    opos = np.empty((md.m, 2))
    ovel = np.empty((md.m, 2))
    X = np.empty(md.n)
    rows = 0
    for k in range(md.n_steps):
        loop.controller_sample(k, ctrl, loopset, state_b, tau, opos, ovel, X)
        if k % md.log_every == 0:
            loop.log_sample(log_b[rows], k, ctrl, loopset, state_b, tau, opos, X)
            rows += 1
        rk4_step(*plant[:5], state_b[0], state_b[1], tau, md.T, plant[5])
        loop.advance_controller_state(k, ctrl, loopset, state_b)
        assert loop.check_state(loopset, state_b)[0] == loop.STATUS_OK
    assert np.array_equal(log_a, log_b)
    for key in st_a:
        assert np.array_equal(st_a[key], st_b[key], equal_nan=True), key  # NaN: no contact yet


def test_unconstrained_clearances_are_skipped_only_in_the_hot_path():
    """The controller's workspace path leaves unconstrained pairs as NaN; the log has every pair."""
    sc = load_scenario("paper", ["simulation.duration=0.01"])
    md, _, (ctrl, plant, loopset, state) = _tuples(sc)
    ws = loop.controller_workspace(md.n, md.m)
    tau, opos, ovel, X = np.empty(md.n), np.empty((md.m, 2)), np.empty((md.m, 2)), np.empty(md.n)
    loop.controller_sample_ws(0, ctrl, loopset, state, tau, opos, ovel, X, ws, False)
    assert np.isfinite(ws.clear[0, 0]) and np.isnan(ws.clear[0, 1:]).all()  # the paper constrains link 1 only
    row = np.zeros(len(column_names(md.n, md.m)))
    loop.log_sample_ws(row, 0, ctrl, loopset, state, tau, opos, X, ws)
    assert np.isfinite(row).all()
