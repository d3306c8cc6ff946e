"""What the controller of a spatial scenario may know, packed as arrays: shared by the spatial
loop (:mod:`avsc.sim.spatial_loop`) and :meth:`avsc.Controller.from_scenario`.

As :mod:`avsc.sim.models` for the planar arm: :func:`controller_side` keeps the arm's geometry,
the criterion, the obstacles, the reference, the gains and the rated torque limits, never the
plant's dynamics; :func:`estimated_model` is the baselines' (OSC, computed torque) own model of
the arm.  Nothing here builds or steps the plant (:func:`avsc.sim.spatial_loop.build_plant` does).
"""
from __future__ import annotations

import numpy as np

from ..control.controllers import adaptation_tail
from ..control.controllers.avs import avs_param_size
from ..control.native import mj_function_address
from ..control.qp_damper import pack_qp, posture_target
from ..control.spatial_criterion import posture_from_limits
from ..control.obstacles import pack_obstacles
from ..control.reference import pack_path
from ..control.spatial_step import LAW_AVS, LAW_CODES, USES_ESTIMATE
from ..robot.spatial_step import TASK_ROWS, start_orientation, task_columns
from .._glossary import ARM


def pack_law(ct, n: int, m: int = 6) -> np.ndarray:
    """Packed parameters of :func:`avsc.control.controllers.avs.avs_law` on a spatial arm.

    ``Lambda1`` (scalar or n), ``alpha, w, beta`` (1 or 8), ``K3bar = [diag(Kp) | diag(Kd)]``
    from ``controller.K3_diagonal = [Kp_p, Kp_r, Kp_h, Kd_p, Kd_r, Kd_h]`` over the rows of
    ``X``: position (3), orientation (3, the pose task only), h (``n - m``); the orientation
    pair is unused by the position task (``m = 3``).  ``K1bar = K2bar = K4bar = 0``;
    ``phi = boundary_layer``; the adaptation of ``controller.adaptation``
    (:func:`~avsc.control.controllers.adaptation_tail`).

    Parameters
    ----------
    ct : avsc.scenario.Controller
        The validated ``controller`` table of the scenario.
    n : int
        Number of joints (``n > m``).
    m : int, default 6
        Task rows: 6 (pose) or 3 (position).

    Returns
    -------
    float array
        The packed parameters, :func:`~avsc.control.controllers.avs.avs_param_size` ``(n)`` long.
    """
    lam = np.asarray(ct.Lambda1, float) * np.ones(n)
    g = ct.K3_diagonal
    groups = np.array([0] * 3 + [1] * (m - 3) + [2] * (n - m))
    K3 = np.hstack([np.diag(np.asarray(g[:3])[groups]), np.diag(np.asarray(g[3:])[groups])])
    eight = [np.asarray(v, float) * np.ones(8) for v in (ct.alpha, ct.w, ct.beta)]
    cp = np.concatenate([np.diag(lam).ravel(), *eight, np.zeros(n), np.zeros(2 * n * n), K3.ravel(),
                         np.zeros(n * n), adaptation_tail(ct, use_k4=False)])
    assert cp.size == avs_param_size(n)
    return cp


LAWS = LAW_CODES
"""The laws the spatial loop runs, by ``controller.name``."""


@ARM
def estimated_model(sc, n: int):
    """The baselines' own model (OSC, computed torque): ``(tuple for the kernel, keep-alive objects)``;
    a dummy for the paper's law.

    The estimate is the arm's file compiled on its own: the nominal robot, every body's mass and
    inertia times ``estimate.mass_scale``, without the payload, and without gravity when the arm's
    firmware compensates it.  Its joints' armature, damping and friction loss are the scenario's
    ``robot.armature``, ``robot.damping`` and ``robot.frictionloss`` as resolved (the nominal robot's,
    as a built-in file's own armature is), not scaled.  It never reads the plant's model.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated spatial scenario (``controller``, ``estimate.mass_scale``, ``robot``).

    Returns
    -------
    est : tuple
        ``(fwd_fn, em_addr, ed_addr, e_qpos, e_qvel, e_M, e_bias, rowadr, rownnz, colind, gains,
        e_passive)`` as :func:`avsc.sim.spatial_loop.run_spatial_chunk` reads it; ``gains`` are
        OSC's ``[Kp [1/s^2], Kv [1/s], D [N m s/rad]]`` or computed torque's ``[ct_Kp [1/s^2],
        ct_Kv [1/s], dls_sigma, dls_damping]`` or the QP baseline's
        (:func:`avsc.control.qp_damper.pack_qp`); ``e_passive`` the passive (joint damping) forces.
    keep_alive : tuple
        The estimated ``mjModel`` and ``mjData`` whose addresses ``est`` holds (empty for the
        paper's law); keep it referenced while ``est`` is used.
    """
    i64 = np.int64
    if LAW_CODES.get(sc.controller.name) not in USES_ESTIMATE:
        z, zi = np.zeros(n), np.zeros(n, i64)
        return (0, 0, 0, z, z, np.zeros(1), z, zi, zi, zi, np.zeros(3), z), ()
    import mujoco

    from ..robot.load import arm_of

    rb = sc.robot
    arm = arm_of(rb)
    em = arm.model
    em.body_mass[:] *= sc.estimate.mass_scale
    em.body_inertia[:] *= sc.estimate.mass_scale
    if sc.plant.gravity_compensation:
        em.opt.gravity[:] = 0.0
    ed = mujoco.MjData(em)
    ct = sc.controller
    if ct.name == "qp-damper":
        gains = list(pack_qp(ct, posture_target(sc)))
    else:
        gains = ([ct.osc_Kp, ct.osc_Kv, ct.osc_null_damping] if ct.name == "osc" else
                 [ct.ct_Kp, ct.ct_Kv, ct.dls_sigma, ct.dls_damping])
    est = (mj_function_address("mj_forward"), em._address, ed._address, ed.qpos, ed.qvel, ed.M, ed.qfrc_bias,
           np.asarray(em.M_rowadr, i64), np.asarray(em.M_rownnz, i64), np.asarray(em.M_colind, i64),
           np.array(gains, float), ed.qfrc_passive)
    return est, (em, ed)


def controller_side(sc, arm) -> dict:
    """What the controller of a spatial scenario may know, as arrays: shared by the loop and
    :meth:`avsc.Controller.from_scenario`.

    Geometry, criterion, obstacles' radii, masks and scenario motion, reference, the law's
    packed gains, ``kappa_hat(0)`` and the rated torque limits; none of the plant's masses,
    inertias, damping or payload (the baselines' estimated model is :func:`estimated_model`).

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated spatial scenario.
    arm : avsc.robot.load.LoadedArm
        Its loaded arm; only ``kin``, ``q_min``, ``q_max`` and ``tau_max`` are read.

    Returns
    -------
    dict
        ``kin`` (SpatialKin); ``R_ref`` (3, 3), the desired orientation (the one at ``robot.q0``);
        ``q_c, q_w`` (n,) posture centres [rad] and weights [1/rad^2]; ``obs_rows`` (m, 19),
        ``obs_rad`` (m,) [m], ``omask`` (m, c); ``crit`` (13,); ``path`` (10,); ``ref_model`` (3,);
        ``cp`` (the paper's law, :func:`pack_law`); ``task_m`` (rows of the task, 6 or 3) and
        ``cols`` (n,) (the null-space basis' column split,
        :func:`avsc.robot.spatial_step.task_columns`); ``law`` (code of :data:`LAWS`); ``kappa0`` (8,);
        ``tau_max`` (n,) [N m]; ``start_desired`` (bool, ``reference.start = "desired"``).
    """
    from ..control.controllers import initial_kappa
    from .models import criterion_row

    rb = sc.robot
    n, mo = arm.n, len(sc.obstacles)
    kin = arm.kin
    q0, dq0 = np.asarray(rb.q0, float), np.asarray(rb.dq0, float)
    mt = TASK_ROWS[rb.task]
    cols = np.arange(n, dtype=np.int64) if (mt, n) == (6, 7) else task_columns(kin, q0, mt)
    c = kin.cap_link.shape[0]
    q_c, q_w = posture_from_limits(arm.q_min, arm.q_max)
    omask = np.zeros((mo, c))
    for j, ob in enumerate(sc.obstacles):
        for l in range(c):
            omask[j, l] = 1.0 if kin.cap_link[l] + 1 in ob.links else 0.0
    crit = criterion_row(sc.criterion)
    if LAWS[sc.controller.name] != LAW_AVS:
        # the baselines model the unscaled h (their drift is that of h0): no gain of the h-axis, no feed
        # bound, no safety weights and no clearance dampers (these act on the paper's law only)
        crit[4] = crit[5] = crit[7] = crit[10] = crit[11] = 0.0
    return {
        "kin": kin,
        "R_ref": start_orientation(kin, q0),    # the constant desired orientation: the start one
        "q_c": q_c,
        "q_w": q_w,
        "obs_rows": pack_obstacles(sc.obstacles),
        "obs_rad": np.array([ob.radius for ob in sc.obstacles], float),
        "omask": omask,
        "crit": crit,
        "path": pack_path(sc.reference),
        "ref_model": np.asarray(sc.reference.model, float),
        "cp": pack_law(sc.controller, n, mt),
        "task_m": mt,
        "cols": cols,
        "law": LAWS[sc.controller.name],
        "kappa0": initial_kappa(sc.controller).copy(),
        "tau_max": np.asarray(arm.tau_max, float),
        "start_desired": sc.reference.start == "desired",
    }
