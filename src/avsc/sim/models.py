"""Scenario -> plain arrays for the compiled loop (the "models" of the data flow).

Everything the loop needs is packed once here, into a frozen :class:`Models`.
The plant's parameters (``plant_*``) and the controller's inputs
(kinematics ``L``, criterion, reference, controller parameters and the
*estimated* model ``est_*``) are kept apart, so that the controller can be
handed only what it may know.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.controllers import CONTROLLERS, initial_kappa
from ..control.controllers.dispatch import CODE_AVS, CODE_PD_SIGN, CODE_PD_SLIDING
from ..control.obstacles import pack_obstacles
from ..control.reference import pack_path
from ..control.qp_damper import pack_qp, posture_target
from ..scenario import Criterion, Robot, Scenario
from ..scenario.schema import auto_h_normalize
from .._glossary import ARM


def link_table(robot: Robot, *, payload: float = 0.0, mass_scale: float = 1.0) -> np.ndarray:
    """Pack links as a ``(n, 4)`` array ``[length, mass, com, inertia]``.

    A point ``payload`` [kg] at the end effector is merged into the last link
    (mass, centre of mass and inertia by the parallel-axis theorem).

    Parameters
    ----------
    robot : Robot
        The ``[robot]`` table.
    payload : float, optional
        Point mass at the end effector [kg], merged into the last link.
    mass_scale : float, optional
        Factor on every mass and inertia (an estimated model).
    """
    dyn = np.column_stack(
        [
            np.asarray(robot.link_lengths, float),
            np.asarray(robot.link_masses, float) * mass_scale,
            np.asarray(robot.link_com, float),
            np.asarray(robot.link_inertias, float) * mass_scale,
        ]
    )
    if payload > 0.0:
        L, m, c, I = dyn[-1]
        mt = m + payload
        ct = (m * c + payload * L) / mt
        It = I + m * (c - ct) ** 2 + payload * (L - ct) ** 2
        dyn[-1] = [L, mt, ct, It]
    return np.ascontiguousarray(dyn)


# the laws whose torques are u = Je^T u* (the safety weights of avsc.control.safety act on Je's rows)
_JE_T_LAWS = (CODE_AVS, CODE_PD_SIGN, CODE_PD_SLIDING)


def criterion_row(cr: Criterion, safety: bool = True) -> np.ndarray:
    """The packed criterion ``[c k_q, c k_obstacle, d0, p, nu, omega_f, exact, d_s, sigma_min, beta_max, F_c, b, d_r]`` (13,), ``c = h_scale``.

    Scaling both weights by ``c`` scales ``Omega`` and hence ``h = N^T dOmega/dq``,
    its Jacobian row and its rate by ``c`` (:mod:`avsc.control.hscale`); ``d0`` is a length
    and stays.  ``h_scale`` must be resolved (a number) by now; an unresolved
    ``h_normalize = "auto"`` (a bare :class:`Criterion`, no control period) reads as its value at
    0.1 ms (:func:`avsc.scenario.schema.auto_h_normalize`).  ``p`` is
    ``barrier_power`` and ``nu`` is ``h_normalize`` (:mod:`avsc.control.hnorm`; the ratio
    ``S / k_q`` it uses does not depend on ``c``); ``omega_f`` is ``h_feed_limit``
    (:func:`avsc.control.hnorm.limit_feed_ws`, 0: off) and ``exact`` is ``h_normalize_exact``
    (1 or 0).  The kernels read a (3,) row as
    ``p = 3, nu = 0`` and a (5,) row as ``omega_f = 0`` and the gain form.  ``d_s, sigma_min,
    beta_max`` are ``safety_range``, ``safety_task`` and ``safety_h`` (:mod:`avsc.control.safety`;
    ``d_s = 0``: off), and ``F_c, b, d_r`` are ``damper_force``, ``damper_damping`` and
    ``damper_range`` (:mod:`avsc.control.dampers`; ``F_c = b = 0``: off, and so with
    ``k_obstacle = 0``), both read by the laws that map ``u = Je^T u*`` only.

    Parameters
    ----------
    cr : Criterion
        The ``[criterion]`` table, ``h_scale`` resolved.
    safety : bool, optional
        False for the model-based laws, which form their torques in joint space: ``d_s = 0``,
        ``F_c = b = 0``.
    """
    c = float(cr.h_scale)
    dampers = safety and cr.k_obstacle > 0.0      # k_obstacle = 0: no obstacle term at all
    nu = auto_h_normalize() if cr.h_normalize == "auto" else cr.h_normalize
    return np.array(
        [c * cr.k_q, c * cr.k_obstacle, cr.d0, float(cr.barrier_power), float(nu), float(cr.h_feed_limit),
         float(cr.h_normalize_exact), float(cr.safety_range) if safety else 0.0, float(cr.safety_task),
         float(cr.safety_h), float(cr.damper_force) if dampers else 0.0,
         float(cr.damper_damping) if dampers else 0.0, float(cr.damper_range)]
    )


@dataclass(frozen=True)
class Models:
    """Packed arrays of one scenario.  Shapes use ``n`` joints, ``k = n - 2``, ``m`` obstacles.

    Attributes
    ----------
    n : int
        Number of joints.
    m : int
        Number of obstacles.
    L : (n,) array
        Link lengths [m]; kinematics, shared by the controller and the plant.
    plant_dyn : (n, 4) array
        The true plant's links ``[length, mass, com, inertia]`` (payload merged into the
        last link; simulator only).
    plant_g : float
        Gravity [m/s^2] (plant).
    plant_visc : (n,) array
        Viscous friction [N m s/rad] (plant).
    plant_coul : (n,) array
        Coulomb friction [N m] (plant).
    plant_vc : float
        Velocity scale of the smooth Coulomb model [rad/s] (plant).
    torque_limit : (n,) array
        Actuator limits [N m], inf for none.
    est_dyn : (n, 4) array
        The estimated links, for model-based baselines only (``[estimate]``).
    est_aux : (1 + n,) array
        ``[g, visc...]`` of the estimated model.
    obs_rows : (m, 19) array
        Packed obstacle motions (:mod:`avsc.control.obstacles`).
    obs_rad : (m,) array
        Obstacle radii [m].
    obs_mask : (m, n) array
        1 where the criterion keeps link l clear of obstacle j.
    crit : (3,) array
        ``[c k_q, c k_obstacle, d0]`` with ``c = criterion.h_scale`` (Omega scaled by
        c).
    path : (10,) array
        Packed desired path (:mod:`avsc.control.reference`).
    ref_model : (3,) array
        ``[a1, a2, b]`` of the reference model (eq. 8).
    ref_start_desired : bool
        Whether ``xm(0)`` is the desired state (else the robot's).
    ctrl_code : int
        The law's code in :data:`avsc.control.controllers.CONTROLLERS`.
    ctrl_params : array
        The law's packed parameters.
    kappa0 : (8,) array
        Initial adaptive gains.
    q0 : (n,) array
        Initial joint angles [rad].
    dq0 : (n,) array
        Initial joint rates [rad/s].
    T : float
        Control period [s].
    substeps : int
        RK4 steps of the plant per period.
    n_steps : int
        Control periods in the run.
    log_every : int
        Log stride in control periods.
    max_speed : float
        Joint rate above which the run counts as diverged [rad/s].
    max_torque : float
        Commanded torque above which the run counts as diverged [N m] (not applied).
    faults : (7,) array
        ``[q_std, dq_std, p_drop, delay, failed_joint (0-based, -1 none), t_fail,
        seed]``.
    """

    n: int
    m: int
    # kinematics, shared by the controller and the plant
    L: np.ndarray  # (n,) [m]
    # the true plant (simulator only)
    plant_dyn: np.ndarray  # (n, 4)
    plant_g: float
    plant_visc: np.ndarray  # (n,)
    plant_coul: np.ndarray  # (n,)
    plant_vc: float
    torque_limit: np.ndarray  # (n,), inf for none
    # the estimated model (model-based baselines only)
    est_dyn: np.ndarray  # (n, 4)
    est_aux: np.ndarray  # (1 + n,) [g, visc...]
    # obstacles, criterion, reference
    obs_rows: np.ndarray  # (m, 19) (avsc.control.obstacles.pack_obstacle)
    obs_rad: np.ndarray  # (m,)
    obs_mask: np.ndarray  # (m, n)
    crit: np.ndarray  # (5,) [c k_q, c k_obstacle, d0, p, nu], c = criterion.h_scale: Omega scaled by c
    path: np.ndarray  # (10,) (avsc.control.reference.pack_path)
    ref_model: np.ndarray  # (3,)
    ref_start_desired: bool
    # controller
    ctrl_code: int
    ctrl_params: np.ndarray
    kappa0: np.ndarray  # (8,)
    # loop
    q0: np.ndarray
    dq0: np.ndarray
    T: float
    substeps: int
    n_steps: int
    log_every: int
    max_speed: float
    max_torque: float  # [N m], above it a commanded torque stops the run
    faults: np.ndarray  # (7,) [q_std, dq_std, p_drop, delay, failed_joint(0-based, -1 none), t_fail, seed]


@ARM
def build_models(sc: Scenario) -> Models:
    """Pack a validated scenario into arrays."""
    rb = sc.robot
    n = rb.n
    m = len(sc.obstacles)
    obs_rows = pack_obstacles(sc.obstacles)
    obs_rad = np.zeros(m)
    obs_mask = np.zeros((m, n))
    for j, ob in enumerate(sc.obstacles):
        obs_rad[j] = ob.radius
        for li in ob.links:
            obs_mask[j, li - 1] = 1.0
    ref = sc.reference
    path = pack_path(ref)
    info = CONTROLLERS[sc.controller.name]
    est_visc = np.asarray(rb.viscous_friction, float) if sc.estimate.include_friction else np.zeros(n)
    f = sc.faults
    return Models(
        n=n,
        m=m,
        L=np.asarray(rb.link_lengths, float),
        plant_dyn=link_table(rb, payload=rb.payload_mass),
        plant_g=float(rb.gravity),
        plant_visc=np.asarray(rb.viscous_friction, float),
        plant_coul=np.asarray(rb.coulomb_friction, float),
        plant_vc=float(rb.coulomb_velocity),
        torque_limit=np.asarray(rb.torque_limits, float) if rb.torque_limits else np.full(n, np.inf),
        est_dyn=link_table(rb, mass_scale=sc.estimate.mass_scale),
        est_aux=np.concatenate([[rb.gravity], est_visc]),
        obs_rows=obs_rows,
        obs_rad=obs_rad,
        obs_mask=obs_mask,
        crit=criterion_row(sc.criterion, safety=info.code in _JE_T_LAWS),
        path=path,
        ref_model=np.asarray(ref.model, float),
        ref_start_desired=ref.start == "desired",
        ctrl_code=info.code,
        ctrl_params=(pack_qp(sc.controller, posture_target(sc)) if sc.controller.name == "qp-damper"  # its posture
                     else info.pack(sc.controller, n)),                                  # needs the arm
        kappa0=initial_kappa(sc.controller),
        q0=np.asarray(rb.q0, float),
        dq0=np.asarray(rb.dq0, float),
        T=float(sc.simulation.control_period),
        substeps=int(sc.simulation.plant_substeps),
        n_steps=sc.simulation.n_steps,
        log_every=int(sc.simulation.log_every),
        max_speed=float(sc.simulation.max_joint_speed),
        max_torque=float(sc.simulation.max_torque),
        faults=np.array(
            [
                f.q_noise_std,
                f.dq_noise_std,
                f.drop_probability,
                float(f.delay_samples),
                float(f.failed_joint - 1),
                f.failure_time,
                float(f.seed),
            ]
        ),
    )


@ARM
def scenario_columns(sc: Scenario) -> list[str]:
    """Header of ``trajectory.csv`` for a scenario, planar (:func:`column_names`) or spatial.

    Returns
    -------
    list of str
        :func:`column_names` for a planar arm, :func:`avsc.sim.spatial_loop.spatial_columns`
        for a spatial one.
    """
    if sc.robot.spatial:
        n = sc.robot.n
        return spatial_columns(n, len(sc.obstacles), n - (3 if sc.robot.task == "position" else 6))
    return column_names(sc.robot.n, len(sc.obstacles))


@ARM
def spatial_columns(n: int, m: int, k: int = 1) -> list[str]:
    """Header of a spatial arm's ``trajectory.csv`` for ``n`` joints, ``m`` spheres and ``k`` h's.

    Parameters
    ----------
    m : int
        Number of obstacles (spheres).
    k : int, default 1
        Number of null-space coordinates (``n - 6`` for the pose task, ``n - 3`` for the
        position task): one column ``h``, or ``h1..hk``.

    Returns
    -------
    list of str
        ``t``, ``q, dq, tau`` per joint, the end-effector, desired and reference-model
        positions ``x..z, x_d..z_d, x_m..z_m`` [m], the orientation error ``rx, ry, rz``
        and its norm [rad] (logged for the position task too, which does not control it),
        ``h`` (``h1..hk`` when ``k > 1``), ``s`` per joint, ``kappa_hat1..8``, the spheres' centres,
        the clearances per sphere and joint [m], ``energy`` and ``torque_variation``.
    """
    cols = ["t"] + [f"q{i + 1}" for i in range(n)] + [f"dq{i + 1}" for i in range(n)]
    cols += [f"tau{i + 1}" for i in range(n)]
    cols += ["x", "y", "z", "x_d", "y_d", "z_d", "x_m", "y_m", "z_m", "rx", "ry", "rz", "orientation_error"]
    cols += ["h"] if k == 1 else [f"h{i + 1}" for i in range(k)]
    cols += [f"s{i + 1}" for i in range(n)] + [f"kappa_hat{g + 1}" for g in range(8)]
    for j in range(m):
        cols += [f"obs{j + 1}_x", f"obs{j + 1}_y", f"obs{j + 1}_z"]
    for j in range(m):
        cols += [f"clearance{j + 1}_{i + 1}" for i in range(n)]
    return cols + ["energy", "torque_variation"]


@ARM
def column_names(n: int, m: int) -> list[str]:
    """Header of ``trajectory.csv`` for ``n`` joints and ``m`` obstacles."""
    k = n - 2
    cols = ["t"]
    cols += [f"q{i + 1}" for i in range(n)]
    cols += [f"dq{i + 1}" for i in range(n)]
    cols += [f"tau{i + 1}" for i in range(n)]
    cols += ["x", "y", "x_d", "y_d", "x_m", "y_m"]
    cols += ["h"] if k == 1 else [f"h{i + 1}" for i in range(k)]
    cols += [f"s{i + 1}" for i in range(n)]
    cols += [f"kappa_hat{i + 1}" for i in range(8)]
    for j in range(m):
        cols += [f"obs{j + 1}_x", f"obs{j + 1}_y"]
    for j in range(m):
        cols += [f"clearance{j + 1}_{i + 1}" for i in range(n)]
    cols += ["energy", "torque_variation"]
    return cols
