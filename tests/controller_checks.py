"""Checks that the planar and the spatial avsc.Controller share: the tests of each call them."""
from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from numba.core.runtime import nrt, rtsys

from avsc import Controller, load_scenario

_nrt = nrt._nrt  # NRT allocation counters (numba.core.runtime.nrt)


def ready(name, op, ov, sets=()):
    """A controller of scenario ``name`` reset at its q0 at rest: ``(ctl, q, dq, op, ov)``."""
    sc = load_scenario(name, list(sets))
    ctl = Controller.from_scenario(sc)
    q = np.array(sc.robot.q0, float)
    dq = np.zeros(q.shape[0])
    ctl.reset(q, dq, 0.0)
    return ctl, q, dq, np.array(op, float), np.array(ov, float)


def allocations(ctl, q, dq, op, ov, calls):
    """Step ``calls`` periods after a warm-up: NRT allocations, NRT ones not freed, Python growth [B].

    Every step must return the controller's own buffer (asserted here).
    """
    T = ctl.T
    first = ctl.step(0.0, q, dq, op, ov)
    for k in range(1, 50):  # warm up
        ctl.step(k * T, q, dq, op, ov)
    _nrt.memsys_enable_stats()
    s0 = rtsys.get_allocation_stats()
    tracemalloc.start()
    c0, _ = tracemalloc.get_traced_memory()
    for k in range(50, 50 + calls):
        assert ctl.step(k * T, q, dq, op, ov) is first
    c1, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    s1 = rtsys.get_allocation_stats()
    _nrt.memsys_disable_stats()
    return s1.alloc - s0.alloc, (s1.alloc - s1.free) - (s0.alloc - s0.free), c1 - c0


def check_refused(ctl, name, q, dq, op, ov, cases):
    """Every ``(args, message)`` of ``cases`` is a one-line ValueError that changes no state."""
    ctl.step(0.0, q, dq, op, ov)
    before = ctl.state()
    for args, msg in cases:
        with pytest.raises(ValueError, match=msg.replace("(", r"\(").replace(")", r"\)")) as ei:
            ctl.step(*args)
        assert "\n" not in str(ei.value)
        after = ctl.state()
        for key in before:
            assert np.array_equal(before[key], after[key]), (msg, key)
    with pytest.raises(ValueError, match="call reset"):
        Controller.from_scenario(load_scenario(name)).step(0.0, q, dq, op, ov)


def check_non_finite_output_is_held(ctl, q, dq, op, ov):
    """An overflowing law output leaves the last finite torque applied and the gains frozen."""
    good = ctl.step(0.0, q, dq, op, ov).copy()
    assert np.abs(good).max() > 0.0
    st = ctl.state()
    st["xm"][:] = 1e308  # an absurd reference-model state: the law overflows
    ctl.set_state(st)
    tau = ctl.step(ctl.T, q, dq, op, ov)
    assert ctl.held_count == 1
    assert np.isfinite(tau).all() and np.array_equal(tau, good)
    assert np.array_equal(ctl.state()["dkappa"], np.zeros(8))


def resumed(name, ctl, q, op, ov):
    """30 noisy periods, then 30 more both on ``ctl`` and on a new controller given its state.

    Returns the two controllers and their torques over the last 30 periods.
    """
    n = q.shape[0]
    rng = np.random.default_rng(0)
    meas = [(q + 0.01 * rng.standard_normal(n), 0.1 * rng.standard_normal(n)) for _ in range(60)]
    T = ctl.T
    for k in range(30):
        ctl.step(k * T, *meas[k], op, ov)
    saved = ctl.state()
    a = [ctl.step(k * T, *meas[k], op, ov).copy() for k in range(30, 60)]
    other = Controller.from_scenario(load_scenario(name))
    other.set_state(saved)
    b = [other.step(k * T, *meas[k], op, ov).copy() for k in range(30, 60)]
    return ctl, other, np.array(a), np.array(b)
