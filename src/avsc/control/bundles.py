"""The named bundles of arrays that the compiled law takes (numba passes a ``NamedTuple`` by value).

As in pinocchio's ``Model``/``Data`` and MuJoCo's ``mjModel``/``mjData``, what is
fixed for a run is kept apart from what changes at every sample:

* :class:`Law`, :class:`Geometry` - fixed (built once from the scenario by
  :func:`avsc.sim.models.build_models` and :func:`avsc.sim.simulate.loop_tuples`);
* :class:`Obstacles` - the fixed radii and link masks with the obstacles' measured
  states at the sample;
* :class:`ControlState` - the measurements and the controller's own state at one
  sample (inputs);
* :class:`ControlOut` - what the law writes (outputs);
* :class:`ControllerModel` - the law with the kinematics, the obstacles' motions and the
  reference: everything fixed that the controller may know (the simulator's loop and
  :class:`avsc.Controller` both carry it).

Each field is a float array (or a scalar) of the shape given; the bundles hold
references, never copies, so building one in compiled code costs nothing.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Law(NamedTuple):
    """Which law, its parameters and the model it may use: never the plant's."""

    code: int
    """Dispatch code (:data:`avsc.control.controllers.CONTROLLERS`)."""
    params: np.ndarray
    """The law's packed parameters (flat)."""
    est_dyn: np.ndarray
    """(n, 4) the *estimated* links ``[length, mass, com, inertia]`` of model-based laws."""
    est_aux: np.ndarray
    """``[g, visc...]`` (1 + n,) of the estimated model."""
    ref_model: np.ndarray
    """(3,) ``[a1, a2, b]`` of the reference model (eq. 8), which the model-based laws impose."""


class Geometry(NamedTuple):
    """The kinematics and the criterion the law may see (eqs. 1-3)."""

    L: np.ndarray
    """(n,) link lengths [m]."""
    crit: np.ndarray
    """(5,) criterion ``[c k_q, c k_obs, d0, barrier_power, h_normalize]`` (:func:`avsc.sim.models.criterion_row`;
    a (3,) row reads as power 3, no normalisation)."""


class Obstacles(NamedTuple):
    """The obstacles as the law sees them at one sample."""

    pos: np.ndarray
    """(m, 2) measured centres [m]."""
    vel: np.ndarray
    """(m, 2) measured velocities [m/s]."""
    rad: np.ndarray
    """(m,) radii [m]."""
    mask: np.ndarray
    """(m, n) 1 where the obstacle constrains the link."""


class ControlState(NamedTuple):
    """The law's inputs at one sample: measurements, extended state, reference and its own state."""

    t: float
    """Time [s]."""
    q: np.ndarray
    """(n,) measured joint angles [rad]."""
    dq: np.ndarray
    """(n,) measured joint rates [rad/s]."""
    xs: np.ndarray
    """(2n,) measured extended state ``[X; Xdot]``."""
    Je: np.ndarray
    """(n, n) extended Jacobian."""
    xm: np.ndarray
    """(2n,) reference-model state (eq. 8)."""
    r: np.ndarray
    """(n,) reference input."""
    kappa: np.ndarray
    """(8,) adaptive gains ``kappa_hat`` (eq. 16)."""


class ControlOut(NamedTuple):
    """What the law writes."""

    u: np.ndarray
    """(n,) joint torques [N m]."""
    ustar: np.ndarray
    """(n,) extended control ``u*`` of the laws ``u = Je^T u*`` (codes 0-2; untouched by
    computed torque and OSC, which form their torques in joint space)."""
    dkappa: np.ndarray
    """(8,) adaptive rates (zero for the laws that do not adapt)."""
    s: np.ndarray
    """(n,) switching vector (zero for the laws that have none)."""


class ControllerModel(NamedTuple):
    """What the controller may know: its law, the kinematics, the obstacles' motions, the reference."""

    law: Law
    geometry: Geometry
    obs_rows: np.ndarray
    """(m, k) packed obstacle motions (:func:`avsc.control.obstacles.obstacle_state`)."""
    obs_rad: np.ndarray
    """(m,) obstacle radii [m]."""
    obs_mask: np.ndarray
    """(m, n) 1 where the obstacle constrains the link."""
    path: np.ndarray
    """Packed desired path (:mod:`avsc.control.reference`)."""
    ref_model: np.ndarray
    """(3,) ``[a1, a2, b]`` of the reference model (eq. 8)."""
