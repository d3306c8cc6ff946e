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
    """Which law, its parameters and the model it may use: never the plant's.

    Attributes
    ----------
    code : int
        Dispatch code (:data:`avsc.control.controllers.CONTROLLERS`).
    params : ndarray
        The law's packed parameters (flat).
    est_dyn : ndarray
        (n, 4) the *estimated* links ``[length, mass, com, inertia]`` of model-based laws.
    est_aux : ndarray
        ``[g, visc...]`` (1 + n,) of the estimated model.
    ref_model : ndarray
        (3,) ``[a1, a2, b]`` of the reference model (eq. 8), which the model-based laws impose.
    """

    code: int
    params: np.ndarray
    est_dyn: np.ndarray
    est_aux: np.ndarray
    ref_model: np.ndarray


class Geometry(NamedTuple):
    """The kinematics and the criterion the law may see (eqs. 1-3).

    Attributes
    ----------
    L : ndarray
        (n,) link lengths [m].
    crit : ndarray
        (5,) packed criterion ``[c k_q, c k_obs, d0, p, nu]`` of eq. (3) with ``c`` the
        resolved ``h_scale``, ``p`` the barrier power and ``nu`` the ``h_normalize`` weight
        (:func:`avsc.sim.models.criterion_row`); a (3,) row reads as ``p = 3, nu = 0``.
    """

    L: np.ndarray
    crit: np.ndarray


class Obstacles(NamedTuple):
    """The obstacles as the law sees them at one sample.

    Attributes
    ----------
    pos : ndarray
        (m, 2) measured centres [m].
    vel : ndarray
        (m, 2) measured velocities [m/s].
    rad : ndarray
        (m,) radii [m].
    mask : ndarray
        (m, n) 1 where the obstacle constrains the link.
    """

    pos: np.ndarray
    vel: np.ndarray
    rad: np.ndarray
    mask: np.ndarray


class ControlState(NamedTuple):
    """The law's inputs at one sample: measurements, extended state, reference and its own state.

    Attributes
    ----------
    t : float
        Time [s].
    q : ndarray
        (n,) measured joint angles [rad].
    dq : ndarray
        (n,) measured joint rates [rad/s].
    xs : ndarray
        (2n,) measured extended state ``[X; Xdot]``.
    Je : ndarray
        (n, n) extended Jacobian.
    xm : ndarray
        (2n,) reference-model state (eq. 8).
    r : ndarray
        (n,) reference input.
    kappa : ndarray
        (8,) adaptive gains ``kappa_hat`` (eq. 16).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    xs: np.ndarray
    Je: np.ndarray
    xm: np.ndarray
    r: np.ndarray
    kappa: np.ndarray


class ControlOut(NamedTuple):
    """What the law writes.

    Attributes
    ----------
    u : ndarray
        (n,) joint torques [N m].
    ustar : ndarray
        (n,) extended control ``u*`` of the laws ``u = Je^T u*`` (codes 0-2; untouched by computed
        torque and OSC, which form their torques in joint space).
    dkappa : ndarray
        (8,) adaptive rates (zero for the laws that do not adapt).
    s : ndarray
        (n,) switching vector (zero for the laws that have none).
    """

    u: np.ndarray
    ustar: np.ndarray
    dkappa: np.ndarray
    s: np.ndarray


class ControllerModel(NamedTuple):
    """What the controller may know: its law, the kinematics, the obstacles' motions, the reference.

    Attributes
    ----------
    law : Law
        The law's dispatch code, packed parameters and its own *estimated* model
        (:class:`avsc.control.bundles.Law`).
    geometry : Geometry
        Link lengths and packed criterion (:class:`avsc.control.bundles.Geometry`).
    obs_rows : ndarray
        (m, 19) packed obstacle motions (:func:`avsc.control.obstacles.obstacle_state`).
    obs_rad : ndarray
        (m,) obstacle radii [m].
    obs_mask : ndarray
        (m, n) 1 where the obstacle constrains the link.
    path : ndarray
        Packed desired path (:mod:`avsc.control.reference`).
    ref_model : ndarray
        (3,) ``[a1, a2, b]`` of the reference model (eq. 8).
    """

    law: Law
    geometry: Geometry
    obs_rows: np.ndarray
    obs_rad: np.ndarray
    obs_mask: np.ndarray
    path: np.ndarray
    ref_model: np.ndarray
