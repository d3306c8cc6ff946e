"""The named bundles the compiled loop carries: fixed models apart from the mutable state.

As in pinocchio's ``Model``/``Data`` and MuJoCo's ``mjModel``/``mjData``:

* :class:`ControllerModel` - what the controller may know, fixed for a run
  (defined in :mod:`avsc.control.bundles`, which the deployed controller shares);
* :class:`PlantModel` - the true plant, fixed for a run (simulator only);
* :class:`LoopSettings` - the loop's period, logging, limits and faults;
* :class:`LoopState` - everything the loop changes, carried between chunks.

They are built once per run by :func:`avsc.sim.simulate.loop_tuples`; numba
passes a ``NamedTuple`` of arrays by value, so a field costs what a loose
argument costs.  The workspaces (:class:`avsc.sim.loop.LoopWork`) hold the
scratch arrays.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..control.bundles import ControllerModel, Geometry, Law  # noqa: F401 (re-exported)


class PlantModel(NamedTuple):
    """The true plant (:mod:`avsc.robot.plant`): never handed to a controller."""

    dyn: np.ndarray
    """(n, 4) true links ``[length, mass, com, inertia]``, payload merged."""
    g: float
    """Gravity [m/s^2]."""
    visc: np.ndarray
    """(n,) viscous friction [N m s/rad]."""
    coul: np.ndarray
    """(n,) Coulomb friction [N m]."""
    v_coul: float
    """Rate scale of the smoothed Coulomb term [rad/s]."""
    substeps: int
    """RK4 steps per control period."""


class LoopSettings(NamedTuple):
    """The digital loop's settings."""

    T: float
    """Control period [s]."""
    log_every: int
    """A log row every ``log_every`` periods."""
    max_speed: float
    """Joint rate above which the run is diverged [rad/s]."""
    faults: np.ndarray
    """(7,) ``[q_std, dq_std, p_drop, delay, failed joint, failure time, seed]`` (:mod:`avsc.sim.faults`)."""
    torque_limit: np.ndarray
    """(n,) saturation [N m] (inf: none)."""


class LoopState(NamedTuple):
    """The state of the loop, updated in place and carried between chunks."""

    q: np.ndarray
    """(n,) true joint angles [rad]."""
    dq: np.ndarray
    """(n,) true joint rates [rad/s]."""
    xm: np.ndarray
    """(2n,) reference-model state (eq. 8)."""
    kappa: np.ndarray
    """(8,) adaptive gains ``kappa_hat`` (eq. 16)."""
    u_hold: np.ndarray
    """(n,) last torque computed (held when a sample is dropped)."""
    u_pending: np.ndarray
    """(n,) torque waiting one period (one-sample delay)."""
    acc: np.ndarray
    """(2 + n,) control energy, total variation, last applied torque."""
    dkappa: np.ndarray
    """(8,) last adaptive rates."""
    s: np.ndarray
    """(n,) last switching vector."""
