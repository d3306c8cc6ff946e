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
    """The true plant (:mod:`avsc.robot.plant`): never handed to a controller.

    Attributes
    ----------
    dyn : ndarray
        (n, 4) true links ``[length, mass, com, inertia]``, payload merged.
    g : float
        Gravity [m/s^2].
    visc : ndarray
        (n,) viscous friction [N m s/rad].
    coul : ndarray
        (n,) Coulomb friction [N m].
    v_coul : float
        Rate scale of the smoothed Coulomb term [rad/s].
    substeps : int
        RK4 steps per control period.
    """

    dyn: np.ndarray
    g: float
    visc: np.ndarray
    coul: np.ndarray
    v_coul: float
    substeps: int


class LoopSettings(NamedTuple):
    """The digital loop's settings.

    Attributes
    ----------
    T : float
        Control period [s].
    log_every : int
        A log row every ``log_every`` periods.
    max_speed : float
        Joint rate above which the run is diverged [rad/s].
    faults : ndarray
        (7,) ``[q_std, dq_std, p_drop, delay, failed joint, failure time, seed]``
        (:mod:`avsc.sim.faults`).
    torque_limit : ndarray
        (n,) saturation [N m] (inf: none).
    max_torque : float
        A commanded torque above this [N m] stops the run as diverged before it is applied
        (``simulation.max_torque``).
    """

    T: float
    log_every: int
    max_speed: float
    faults: np.ndarray
    torque_limit: np.ndarray
    max_torque: float


class LoopState(NamedTuple):
    """The state of the loop, updated in place and carried between chunks.

    Attributes
    ----------
    q : ndarray
        (n,) true joint angles [rad].
    dq : ndarray
        (n,) true joint rates [rad/s].
    xm : ndarray
        (2n,) reference-model state (eq. 8).
    kappa : ndarray
        (8,) adaptive gains ``kappa_hat`` (eq. 16).
    u_hold : ndarray
        (n,) last torque computed (held when a sample is dropped).
    u_pending : ndarray
        (n,) torque waiting one period (one-sample delay).
    acc : ndarray
        (2 + n,) control energy, total variation, last applied torque.
    dkappa : ndarray
        (8,) last adaptive rates.
    s : ndarray
        (n,) last switching vector.
    """

    q: np.ndarray
    dq: np.ndarray
    xm: np.ndarray
    kappa: np.ndarray
    u_hold: np.ndarray
    u_pending: np.ndarray
    acc: np.ndarray
    dkappa: np.ndarray
    s: np.ndarray
