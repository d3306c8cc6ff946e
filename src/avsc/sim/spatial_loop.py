"""The paper's law on a spatial arm, with MuJoCo as the plant: a scenario in, a Result out.

Per control period ``T`` (time ``t = kT``; zero-order hold, ``plant_substeps`` MuJoCo
steps per period, stepped by address from compiled code as the planar MuJoCo engine is):

1. sphere states at ``t`` (:mod:`avsc.control.obstacles`); measure ``q, dq`` (with
   the noise of ``[faults]``; a dropped sample holds the last torque and freezes ``kappa_hat``);
2. kinematics (:func:`~avsc.robot.spatial_step.pose_kinematics_into`) and the criterion
   (:func:`~avsc.control.spatial_criterion.criterion_into`, ``Omega`` scaled by
   ``criterion.h_scale``); the extended state (eqs. 1-3) ``X = [p; r; h]`` (``robot.task =
   "pose"``) or ``[p; h]`` (``"position"``),
   ``Je = [J; dh/dq]``, ``Xdot = [J dq; dh/dq dq + dh/dxo . dxo]``;
3. the reference input ``r(t)`` of the reference model (eq. 8,
   :mod:`avsc.control.reference`), the law (13)-(16)
   (:func:`avsc.control.controllers.avs.avs_law`) and ``u = Je^T u*`` (eq. 2); or a baseline
   on its own estimated model (:mod:`avsc.control.spatial_osc`, :mod:`avsc.control.spatial_ct`);
   clipped to the model's torque limits.  A commanded torque above ``simulation.max_torque``
   stops the run before it is applied; the torque is delayed, clipped to ``robot.torque_limits``
   and cut on a failed actuator as ``[faults]`` says (:mod:`avsc.sim.faults`);
4. MuJoCo advances over the period with the torque held; the reference model (RK4) and
   ``kappa_hat`` (forward Euler, clamped at 0) advance by ``T``.

Steps 2-3 and the advance of step 4 (everything but the plant) are one compiled function,
:func:`avsc.control.spatial_step.spatial_control_step` and
:func:`~avsc.control.spatial_step.spatial_advance`, which :class:`avsc.Controller` calls too.

Gravity compensation (``plant.gravity_compensation``) stands for the arm's firmware:
MuJoCo's ``gravcomp`` on every body of the arm file, never on the payload body
(``robot.payload_mass`` at the end effector), which no controller knows.  The
controller side reads only ``kin`` (geometry), the measured state and the reference.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 300 lines, which read as one piece.
from __future__ import annotations

import numpy as np
from numba import njit

from ..control.native import call_void_pp, mj_function_address
from ..control.spatial_criterion import criterion_into, new_criterion_work
from ..control.obstacles import obstacle_state
from ..control.spatial_step import new_ctl_work, spatial_advance, spatial_control_step, start_xm
from ..robot.spatial_step import new_work, pose_kinematics_into
from .contact import CONTACT_SLOTS, new_contact, record_contact  # noqa: F401 (CONTACT_SLOTS: documented size)
from .faults import hash_normal, sample_dropped
from .saturation import SAT_FIELDS, count_saturation, settle_time
from .spatial_models import LAWS, controller_side, estimated_model, pack_law  # noqa: F401 (re-exported)
from .models import spatial_columns  # noqa: F401 (re-exported: the header lives with the planar one)

STATUS_OK, STATUS_NONFINITE, STATUS_SPEED, STATUS_TORQUE = 0, 1, 2, 3


@njit(cache=True)
def run_spatial_chunk(k0, k1, kin, cp, crit, q_c, q_w, obs_rows, obs_rad, omask, path, ref_model, R_ref,
                      tau_max, tau_lim, loopset, step_fn, m_addr, d_addr, qpos, qvel, ctrl, mocap_pos,
                      xm, kappa, u_prev, uh, acc, sw, cw, cs, rws, log, est):
    """Control periods ``k0 <= k < k1``; logged rows into ``log``.  Returns ``(status, k_end, n_log, bad)``.

    ``loopset`` packs the settings (:func:`pack_loopset`; law 0: the paper's, 1: OSC, 2: computed
    torque); ``xm`` (2n,), ``kappa`` (8,), ``u_prev`` (n,), ``uh`` (2, n) and ``acc``
    ``[energy, torque variation, saturation (4), contact record...]`` are the state carried between chunks.  ``est = (fwd_fn, em_addr,
    ed_addr, e_qpos, e_qvel, e_M, e_bias, rowadr, rownnz, colind, gains, e_passive)`` is the
    baselines' own *estimated* model (a separate MuJoCo model and data, never the plant's):
    ``mj_forward`` of it at the measured state gives its mass matrix (CSR), bias forces and passive
    forces (the file's joint damping, which computed torque cancels as the planar one cancels
    its estimated friction; OSC does not use them).

    The faults of :mod:`avsc.sim.faults` act as on the planar loop: noise on the measured
    ``q, dq`` (the log keeps the true state), dropped samples (the last commanded torque held,
    ``kappa_hat`` frozen), a one-sample delay, ``robot.torque_limits`` and a failed actuator.
    A commanded torque above ``max_torque`` (or not finite) stops the run before it is applied
    (``STATUS_TORQUE``), as :func:`avsc.sim.loop.check_torque` does on the planar loop.

    Parameters
    ----------
    k0, k1 : int
        First period and the period to stop before.
    kin : SpatialKin
        The arm's geometry (:class:`avsc.robot.spatial.SpatialKin`), ``c`` capsules.
    cp : float array
        Packed parameters of the paper's law (:func:`pack_law`).
    crit : (13,) float array
        Packed criterion (:func:`avsc.sim.models.criterion_row`).
    q_c, q_w : (n,) float arrays
        Posture centres [rad] and weights [1/rad^2]
        (:func:`~avsc.control.spatial_criterion.posture_from_limits`).
    obs_rows : (m, 19) float array
        The spheres' motions (:func:`~avsc.control.obstacles.pack_obstacle`).
    obs_rad : (m,) float array
        Sphere radii [m].
    omask : (m, c) float array
        1 where a sphere constrains a capsule.
    path : (10,) float array
        Packed desired position (:func:`~avsc.control.reference.pack_path`).
    ref_model : (3,) float array
        ``[a1, a2, b]`` of the reference model (eq. 8).
    R_ref : (3, 3) float array
        The reference orientation (the start one).
    tau_max : (n,) float array
        The motors' rated torque limits [N m]; the controller clips its torque to them.
    tau_lim : (n,) float array
        The actuators' limits [N m] (``robot.torque_limits``, else ``tau_max``), applied after
        the delay.
    loopset : (13,) float array
        ``[T [s], log_every, substeps, max_speed [rad/s], law, max_torque [N m], q_std [rad],
        dq_std [rad/s], p_drop, delay (0/1), failed joint (0-based, -1 none), t_fail [s], seed]``
        (:func:`pack_loopset`).
    step_fn : int
        Address of MuJoCo's ``mj_step``.
    m_addr, d_addr : int
        Addresses of the plant's ``mjModel`` and ``mjData``.
    qpos, qvel : (n,) float arrays
        The plant's joint state (views of its ``mjData``), read as the measurement.
    ctrl : (n,) float array
        The plant's motor inputs (view of ``mjData.ctrl``), written [N m].
    mocap_pos : (m, 3) float array
        The spheres' mocap positions (view of ``mjData.mocap_pos``), written [m].
    xm : (2n,) float array, in/out
        Reference-model state ``[Xm; Xm']``.
    kappa : (8,) float array, in/out
        Adaptive gains ``kappa_hat`` (eq. 16).
    u_prev : (n,) float array, in/out
        The previous period's applied torque [N m].
    uh : (2, n) float array, in/out
        The last computed torque (held over a dropped sample) and the one pending under a
        one-sample delay [N m].
    acc : (2 + SAT_FIELDS + CONTACT_SLOTS,) float array, in/out
        Running ``[energy [N^2 m^2 s], torque variation [N m]]``, then the saturation
        accumulators of :mod:`avsc.sim.saturation` (``acc[2]``: the settle time, set before the run),
        then the contact record of every period's true clearances (:mod:`avsc.sim.contact`).
    sw : SpatialWork
        Kinematics scratch (:func:`avsc.robot.spatial_step.new_work`).
    cw : CriterionWork
        Criterion scratch (:func:`~avsc.control.spatial_criterion.new_criterion_work`).
    cs : SpatialCtlWork
        The controller step's outputs and scratch (:func:`~avsc.control.spatial_step.new_ctl_work`).
    rws : (10, 2n) float array
        Reference-model scratch (:func:`~avsc.control.reference.reference_step_rows`).
    log : (rows, ncol) float array, out
        Logged rows (columns of :func:`spatial_columns`), every ``log_every`` periods.
    est : tuple
        The baselines' estimated model (above; :func:`estimated_model`).

    Returns
    -------
    status : int
        ``STATUS_OK``, ``STATUS_NONFINITE``, ``STATUS_SPEED`` or ``STATUS_TORQUE``.
    k_end : int
        The period after the last one run (for ``STATUS_TORQUE``: the period whose torque was
        not applied).
    n_log : int
        Rows written to ``log``.
    bad : int
        The joint (or ``n + g`` for ``kappa_hat`` ``g``) that diverged; -1 if none.
    """
    n = qpos.shape[0]
    m = obs_rows.shape[0]
    c = kin.cap_link.shape[0]
    T, log_every, substeps, vmax = loopset[0], int(loopset[1]), int(loopset[2]), loopset[3]
    law, max_torque = int(loopset[4]), loopset[5]
    q_std, dq_std, p_drop, delay = loopset[6], loopset[7], loopset[8], loopset[9] != 0.0
    failed, t_fail, seed = int(loopset[10]), loopset[11], int(loopset[12])
    noisy = q_std > 0.0 or dq_std > 0.0
    u_hold, u_pending = uh[0], uh[1]
    q, dq, tau, qt, dqt = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    xs, r, Xd, s, u, dkappa, ucmd = cs.xs, cs.r, cs.Xd, cs.s, cs.u, cs.dkappa, cs.ucmd
    opos, ovel = np.empty((m, 3)), np.empty((m, 3))
    n_log = 0
    for k in range(k0, k1):
        t = k * T
        for j in range(m):
            obstacle_state(obs_rows[j], t, opos[j], ovel[j])
        for i in range(n):
            q[i], dq[i] = qpos[i], qvel[i]
        if noisy:                              # the controller sees q + q_std z, dq + dq_std z (sim.faults)
            for i in range(n):
                q[i] += q_std * hash_normal(seed, k, i)
                dq[i] += dq_std * hash_normal(seed, k, n + i)
        spatial_control_step(law, kin, cp, crit, q_c, q_w, obs_rad, omask, path, ref_model, R_ref, tau_max, est,
                             t, q, dq, opos, ovel, xm, kappa, sw, cw, cs)
        dropped = sample_dropped(seed, k, n, p_drop)
        if dropped:                            # the sample is lost: the last torque held, kappa_hat frozen
            for j in range(n):
                u[j] = u_hold[j]
            for g in range(8):
                dkappa[g] = 0.0
        else:
            for j in range(n):
                u_hold[j] = u[j]
        for j in range(n):                     # actuation: one-sample delay, the actuators' limits, a failure
            if delay:
                tj = u_pending[j]
                u_pending[j] = u[j]
            else:
                tj = u[j]
            tau[j] = min(tau_lim[j], max(-tau_lim[j], tj))
            if j == failed and t >= t_fail:
                tau[j] = 0.0
        e2 = 0.0
        if noisy:                              # the log and the contact record hold the true state
            for i in range(n):
                qt[i], dqt[i] = qpos[i], qvel[i]
            pose_kinematics_into(kin, qt, dqt, R_ref, sw)
            criterion_into(kin, sw, qt, opos, obs_rad, omask, crit, q_c, q_w, cw)
        if m > 0:                              # contact at every period (sim.contact), not only at the log rows
            dmin, lmin, jmin = np.inf, 0, 0
            for jo in range(m):
                for l in range(c):
                    if kin.cap_link[l] >= 0 and cw.clear[jo, l] < dmin:
                        dmin, lmin, jmin = cw.clear[jo, l], kin.cap_link[l], jo
            record_contact(acc, 2 + SAT_FIELDS, t, dmin, lmin, jmin)
        if k % log_every == 0:
            row = log[n_log]
            n_log += 1
            row[0] = t
            for i in range(n):
                row[1 + i], row[1 + n + i], row[1 + 2 * n + i] = qpos[i], qvel[i], tau[i]
            o = 1 + 3 * n
            for a in range(3):
                row[o + a], row[o + 3 + a], row[o + 6 + a], row[o + 9 + a] = sw.x[a], Xd[a], xm[a], sw.x[3 + a]
                e2 += sw.x[3 + a] * sw.x[3 + a]
            row[o + 12] = np.sqrt(e2)
            o += 13
            for a in range(cw.h0.shape[0]):
                row[o + a] = cw.h0[a]
            o += cw.h0.shape[0]
            for i in range(n):
                row[o + i] = s[i]
            o += n
            for g in range(8):
                row[o + g] = kappa[g]
            o += 8
            for jo in range(m):
                for a in range(3):
                    row[o + 3 * jo + a] = opos[jo, a]
            o += 3 * m
            for jo in range(m):
                for i in range(n):
                    row[o + jo * n + i] = np.inf
                for l in range(c):
                    li = kin.cap_link[l]
                    if li >= 0:
                        row[o + jo * n + li] = min(row[o + jo * n + li], cw.clear[jo, l])
            o += m * n
            row[o], row[o + 1] = acc[0], acc[1]
        if not dropped:                        # the torque guard: an exploding torque is never applied
            for j in range(n):
                if not abs(ucmd[j]) <= max_torque:     # (also catches NaN)
                    return STATUS_TORQUE, k, n_log, j
        count_saturation(acc, 2, t, tau, u_prev, 0, tau_lim, k == 0)
        for j in range(n):
            acc[0] += T * tau[j] * tau[j]
            acc[1] += abs(tau[j] - u_prev[j])
            u_prev[j] = tau[j]
            ctrl[j] = tau[j]
        for jo in range(m):
            for a in range(3):
                mocap_pos[jo, a] = opos[jo, a]
        for _ in range(substeps):
            call_void_pp(step_fn, m_addr, d_addr)
        spatial_advance(path, ref_model, t, T, xm, kappa, dkappa, r, rws)
        for i in range(n):
            if not (np.isfinite(qpos[i]) and np.isfinite(qvel[i])):
                return STATUS_NONFINITE, k + 1, n_log, i
        for g in range(8):
            if not np.isfinite(kappa[g]):
                return STATUS_NONFINITE, k + 1, n_log, n + g
        for i in range(n):
            if abs(qvel[i]) > vmax:
                return STATUS_SPEED, k + 1, n_log, i
    return STATUS_OK, k1, n_log, -1


def pack_loopset(sc) -> np.ndarray:
    """The settings array of :func:`run_spatial_chunk`: period, logging, limits, law and faults.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated spatial scenario (``simulation``, ``controller.name``, ``faults``).

    Returns
    -------
    (13,) float array
        ``[T [s], log_every, substeps, max_speed [rad/s], law, max_torque [N m], q_noise_std [rad],
        dq_noise_std [rad/s], drop_probability, delay_samples, failed joint (0-based, -1 none),
        failure_time [s], seed]``.
    """
    sim, f = sc.simulation, sc.faults
    return np.array([sim.control_period, sim.log_every, sim.plant_substeps, sim.max_joint_speed,
                     LAWS[sc.controller.name], sim.max_torque, f.q_noise_std, f.dq_noise_std,
                     f.drop_probability, f.delay_samples, f.failed_joint - 1, f.failure_time, f.seed], float)


def build_plant(sc, arm):
    """The MuJoCo model and data of ``sc``: the arm's torque motors, its firmware's gravity
    compensation, the unknown payload and the mocap spheres (no contact unless asked).

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated spatial scenario (``robot.payload_mass`` [kg], ``plant``, obstacles,
        ``simulation.control_period`` [s] and ``plant_substeps``).
    arm : avsc.robot.load.LoadedArm
        The loaded arm (:func:`avsc.robot.load.load_arm`); its spec is copied, not changed.

    Returns
    -------
    model : mujoco.MjModel
        The plant, with time step ``control_period / plant_substeps``.
    data : mujoco.MjData
        Its data.

    Raises
    ------
    ValueError
        If the compiled plant has other joints than the arm's controlled ones, or mocap bodies.
    """
    import mujoco

    sp = arm.spec.copy()
    if sc.plant.gravity_compensation:      # the arm's own links only (set before the payload is added)
        for b in sp.bodies:
            b.gravcomp = 1.0
    m0 = arm.model
    sid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_SITE, arm.end_effector)
    if sid >= 0:
        ee_body, ee_pos = m0.body(m0.site_bodyid[sid]).name, m0.site_pos[sid].copy()
    else:
        ee_body, ee_pos = arm.end_effector, np.zeros(3)
    if sc.robot.payload_mass > 0.0:
        pb = sp.body(ee_body).add_body(name="avsc_payload", pos=ee_pos)
        pb.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], mass=sc.robot.payload_mass,
                    contype=0, conaffinity=0, rgba=[0.9, 0.7, 0.1, 1.0])
    contact = 1 if sc.plant.obstacle_contact else 0
    for j, ob in enumerate(sc.obstacles):
        body = sp.worldbody.add_body(name=f"avsc_obstacle{j}", mocap=True, pos=list(ob.position))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[ob.radius, 0, 0], contype=contact,
                      conaffinity=contact, rgba=[0.8, 0.2, 0.2, 0.6])
    m = sp.compile()
    if m.nq != arm.n or m.nv != arm.n or m.nmocap != len(sc.obstacles):
        raise ValueError(f"robot.model: the plant must have exactly the {arm.n} controlled joints "
                         f"(got nq = {m.nq}) and no mocap body of its own")
    m.opt.timestep = sc.simulation.control_period / sc.simulation.plant_substeps
    return m, mujoco.MjData(m)


def simulate_spatial(sc, *, progress=None, on_chunk=None, keep: bool = True, chunk_rows: int = 1000):
    """Simulate a validated spatial scenario; arguments and result as :func:`avsc.sim.simulate.simulate`.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated scenario with a spatial ``robot.model``.
    progress : callable, optional
        ``progress(t_done, t_total)`` [s], called after every chunk.
    on_chunk : callable, optional
        ``on_chunk(rows)`` receives each chunk of logged rows ``(r, ncol)`` as it is produced.
    keep : bool, default True
        Keep the logged rows in the returned result.
    chunk_rows : int, default 1000
        Logged rows per compiled call at most.

    Returns
    -------
    Result
        Logged trajectory (columns of :func:`spatial_columns`), status (``"ok"``,
        ``"diverged"`` or ``"interrupted"``), message and final loop state.
    """
    import mujoco

    from ..robot.load import arm_of
    from ..results.result import Result
    from .simulate import MAX_CHUNK_STEPS, drive_chunks

    rb = sc.robot
    arm = arm_of(rb)
    n, mo = arm.n, len(sc.obstacles)
    m, d = build_plant(sc, arm)
    q0, dq0 = np.asarray(rb.q0, float), np.asarray(rb.dq0, float)
    d.qpos[:], d.qvel[:] = q0, dq0
    mujoco.mj_forward(m, d)
    cs = controller_side(sc, arm)
    kin, R_ref, obs_rows, obs_rad, omask, crit, path, ref_model = (
        cs[k] for k in ("kin", "R_ref", "obs_rows", "obs_rad", "omask", "crit", "path", "ref_model"))
    q_c, q_w, cp = cs["q_c"], cs["q_w"], cs["cp"]
    mt = cs["task_m"]
    sw = new_work(kin, mt, cs["cols"])
    cw = new_criterion_work(n, mo, kin.cap_link.shape[0], n - mt)
    xm = np.zeros(2 * n)
    opos, ovel = np.zeros((mo, 3)), np.zeros((mo, 3))
    for j in range(mo):
        obstacle_state(obs_rows[j], 0.0, opos[j], ovel[j])
    start_xm(kin, crit, q_c, q_w, obs_rad, omask, path, R_ref, cs["start_desired"], 0.0, q0, dq0, opos, ovel,
             sw, cw, xm)
    kappa = cs["kappa0"].copy()
    u_prev, uh = np.zeros(n), np.zeros((2, n))
    acc = np.concatenate([np.zeros(2 + SAT_FIELDS), new_contact()])
    acc[2] = settle_time(sc.simulation.duration)
    rws = np.zeros((10, 2 * n))
    sim = sc.simulation
    loopset = pack_loopset(sc)
    ctw = new_ctl_work(n, mo, kin.cap_link.shape[0])
    # the actuators: the motors' limits, or the lower ones of robot.torque_limits (the saturation fault)
    tau_lim = np.minimum(cs["tau_max"], rb.torque_limits) if rb.torque_limits else cs["tau_max"]
    est, _alive = estimated_model(sc, n)
    cols = spatial_columns(n, mo, n - mt)
    buf = np.zeros((chunk_rows, len(cols)))
    chunk_steps = min(chunk_rows * sim.log_every, MAX_CHUNK_STEPS)
    step_fn = mj_function_address()

    def advance(k0: int, k1: int, out: np.ndarray):
        return run_spatial_chunk(
            k0, k1, kin, cp, crit, q_c, q_w, obs_rows, obs_rad, omask, path, ref_model, R_ref, cs["tau_max"],
            tau_lim, loopset, step_fn, m._address, d._address, d.qpos, d.qvel, d.ctrl, d.mocap_pos,
            xm, kappa, u_prev, uh, acc, sw, cw, ctw, rws, out, est)

    kept, status, message, k, wall = drive_chunks(
        advance, sim.n_steps, sim.control_period, chunk_steps, buf, on_chunk=on_chunk, keep=keep, progress=progress,
        diverged=lambda code, bad, t: _divergence(code, bad, t, d, ctw.ucmd, n, sim, m.dof_armature),
    )
    data = np.concatenate(kept) if kept else np.zeros((0, len(cols)))
    final = {"q": d.qpos.copy(), "dq": d.qvel.copy(), "xm": xm, "kappa": kappa, "u_hold": u_prev,
             "u_commanded": uh[0], "u_pending": uh[1], "acc": acc,
             "saturation": acc[2:2 + SAT_FIELDS].copy(), "contact": acc[2 + SAT_FIELDS:].copy(),
             "light_joints": np.array(light_joints(m.dof_armature, n), dtype=np.int64)}
    return Result(scenario=sc, columns=cols, data=data, status=status, message=message,
                  t_end=k * sim.control_period, wall_time=wall, final_state=final)


SPATIAL_DIVERGENCE_HINT = (
    "the sampled loop is unstable at these gains and this rate: try a shorter simulation.control_period, "
    "lower gains (controller.K3_diagonal and Lambda1; ct_Kp, ct_Kv or osc_Kp, osc_Kv for the baselines) "
    "or controller.boundary_layer > 0"
)
"""What a spatial run's divergence message suggests (the planar hint's ``h_scale = "auto"`` is not
for spatial arms)."""


LIGHT_ARMATURE = 1e-2
"""Armature [kg m^2] below which a divergence message names the joints' armature first."""


def _divergence(code: int, bad: int, t: float, d, u_cmd, n: int, sim, armature=None) -> str:
    if code == STATUS_NONFINITE:
        what = (f"joint {bad + 1} state is not finite" if bad < n else f"kappa_hat{bad - n + 1} is not finite")
    elif code == STATUS_TORQUE:
        what = (f"the torque of joint {bad + 1} (commanded {abs(u_cmd[bad]):.4g} N m) exceeds "
                f"simulation.max_torque = {sim.max_torque:g} N m; it was not applied")
    else:
        what = (f"joint {bad + 1} rate |dq{bad + 1}| = {abs(d.qvel[bad]):.4g} rad/s exceeds "
                f"simulation.max_joint_speed = {sim.max_joint_speed:g}")
    light = [] if armature is None else light_joints(armature, n)
    if light:
        return f"diverged at t = {t:.4f} s: {what}; {armature_hint(light)}; else {SPATIAL_DIVERGENCE_HINT}"
    return f"diverged at t = {t:.4f} s: {what}; {SPATIAL_DIVERGENCE_HINT}"


def light_joints(armature, n: int) -> list:
    """The joints (1-based) whose armature is below :data:`LIGHT_ARMATURE`.

    Parameters
    ----------
    armature : (n,) array_like
        The plant's joint armature [kg m^2].
    n : int
        Number of joints.
    """
    return [i + 1 for i in range(n) if armature[i] < LIGHT_ARMATURE]


def armature_hint(light) -> str:
    """Why a run with the joints ``light`` (1-based) diverges or sits at its torque limits, and the fix.

    Light links without rotor inertia ring at the sampling rate whatever the gains.

    Parameters
    ----------
    light : sequence of int
        The joints with almost no armature (:func:`light_joints`).
    """
    joints = ", ".join(str(i) for i in light)
    return (f"joint(s) {joints} have almost no armature (robot.armature < {LIGHT_ARMATURE:g} kg m^2): a geared "
            "joint's rotor inertia, about 0.1 kg m^2, is what keeps light links from ringing at the sampling rate "
            "(set robot.armature)")
