"""The paper's law on a spatial arm, with MuJoCo as the plant: a scenario in, a Result out.

Per control period ``T`` (time ``t = kT``; zero-order hold, ``plant_substeps`` MuJoCo
steps per period, stepped by address from compiled code as the planar MuJoCo engine is):

1. sphere states at ``t`` (:mod:`avsc.control.spatial_obstacles`); measure ``q, dq``;
2. kinematics (:func:`~avsc.robot.spatial_step.pose_kinematics_into`) and the criterion
   (:func:`~avsc.control.spatial_criterion.criterion_into`, ``Omega`` scaled by
   ``criterion.h_scale``); the extended state (eqs. 1-3) ``X = [p; r; h]``,
   ``Je = [J; dh/dq]``, ``Xdot = [J dq; dh/dq dq + dh/dxo . dxo]``;
3. the reference input ``r(t)`` of the reference model (eq. 8,
   :mod:`avsc.control.spatial_reference`), the law (13)-(16)
   (:func:`avsc.control.controllers.avs.avs_law`) and ``u = Je^T u*`` (eq. 2), clipped
   to the model's torque limits;
4. MuJoCo advances over the period with ``u`` held; the reference model (RK4) and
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
from ..control.spatial_criterion import new_criterion_work
from ..control.spatial_obstacles import sphere_state
from ..control.spatial_osc import new_osc_work
from ..control.spatial_step import SpatialCtlWork, spatial_advance, spatial_control_step, start_xm
from ..robot.spatial_step import new_work
from .spatial_models import LAWS, controller_side, estimated_model, pack_law  # noqa: F401 (re-exported)
from .models import spatial_columns  # noqa: F401 (re-exported: the header lives with the planar one)

STATUS_OK, STATUS_NONFINITE, STATUS_SPEED = 0, 1, 2


@njit(cache=True)
def run_spatial_chunk(k0, k1, kin, cp, crit, q_c, q_w, obs_rows, obs_rad, omask, path, ref_model, R_ref,
                      tau_max, loopset, step_fn, m_addr, d_addr, qpos, qvel, ctrl, mocap_pos,
                      xm, kappa, u_prev, acc, sw, cw, rws, log, est):
    """Control periods ``k0 <= k < k1``; logged rows into ``log``.  Returns ``(status, k_end, n_log, bad)``.

    ``loopset = [T, log_every, substeps, max_speed, law]`` (law 0: the paper's, 1: OSC); ``xm`` (2n,),
    ``kappa`` (8,), ``u_prev`` (n,) and ``acc`` (2,) ``[energy, torque variation]`` are the state carried
    between chunks.  ``est = (fwd_fn, em_addr, ed_addr, e_qpos, e_qvel, e_M, e_bias, rowadr, rownnz,
    colind, gains)`` is OSC's own *estimated* model (a separate MuJoCo model and data, never the
    plant's): ``mj_forward`` of it at the measured state gives its mass matrix (CSR) and bias forces.

    Parameters
    ----------
    k0, k1 : int
        First period and the period to stop before.
    kin : SpatialKin
        The arm's geometry (:class:`avsc.robot.spatial.SpatialKin`), ``c`` capsules.
    cp : float array
        Packed parameters of the paper's law (:func:`pack_law`).
    crit : (5,) float array
        Packed criterion (:func:`avsc.sim.models.criterion_row`).
    q_c, q_w : (n,) float arrays
        Posture centres [rad] and weights [1/rad^2]
        (:func:`~avsc.control.spatial_criterion.posture_from_limits`).
    obs_rows : (m, 19) float array
        The spheres' motions (:func:`~avsc.control.spatial_obstacles.pack_obstacle`).
    obs_rad : (m,) float array
        Sphere radii [m].
    omask : (m, c) float array
        1 where a sphere constrains a capsule.
    path : (9,) float array
        Packed desired position (:func:`~avsc.control.spatial_reference.pack_path`).
    ref_model : (3,) float array
        ``[a1, a2, b]`` of the reference model (eq. 8).
    R_ref : (3, 3) float array
        The reference orientation (the start one).
    tau_max : (n,) float array
        Torque limits [N m]; the torques are clipped to ``[-tau_max, tau_max]``.
    loopset : (5,) float array
        ``[T [s], log_every, substeps, max_speed [rad/s], law]``.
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
        The previous period's torque [N m].
    acc : (2,) float array, in/out
        Running ``[energy [N^2 m^2 s], torque variation [N m]]``.
    sw : SpatialWork
        Kinematics scratch (:func:`avsc.robot.spatial_step.new_work`).
    cw : CriterionWork
        Criterion scratch (:func:`~avsc.control.spatial_criterion.new_criterion_work`).
    rws : (10, 2n) float array
        Reference-model scratch (:func:`~avsc.control.spatial_reference.pose_reference_step`).
    log : (rows, ncol) float array, out
        Logged rows (columns of :func:`spatial_columns`), every ``log_every`` periods.
    est : tuple
        OSC's estimated model (above; :func:`estimated_model`).

    Returns
    -------
    status : int
        ``STATUS_OK``, ``STATUS_NONFINITE`` or ``STATUS_SPEED``.
    k_end : int
        The period after the last one run.
    n_log : int
        Rows written to ``log``.
    bad : int
        The joint (or ``n + g`` for ``kappa_hat`` ``g``) that diverged; -1 if none.
    """
    n = qpos.shape[0]
    m = obs_rows.shape[0]
    c = kin.cap_link.shape[0]
    T, log_every, substeps, vmax = loopset[0], int(loopset[1]), int(loopset[2]), loopset[3]
    q, dq = np.empty(n), np.empty(n)
    cs = SpatialCtlWork(np.zeros(2 * n), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                        np.empty(n), np.empty(n), np.empty(n), np.zeros(8), np.zeros((n, n)), np.zeros(6),
                        new_osc_work(n))
    xs, r, Xd, s, u, dkappa = cs.xs, cs.r, cs.Xd, cs.s, cs.u, cs.dkappa
    opos, ovel = np.empty((m, 3)), np.empty((m, 3))
    law = int(loopset[4])
    n_log = 0
    for k in range(k0, k1):
        t = k * T
        for j in range(m):
            sphere_state(obs_rows[j], t, opos[j], ovel[j])
        for i in range(n):
            q[i], dq[i] = qpos[i], qvel[i]
        spatial_control_step(law, kin, cp, crit, q_c, q_w, obs_rad, omask, path, ref_model, R_ref, tau_max, est,
                             t, q, dq, opos, ovel, xm, kappa, sw, cw, cs)
        e2 = 0.0
        if k % log_every == 0:
            row = log[n_log]
            n_log += 1
            row[0] = t
            for i in range(n):
                row[1 + i], row[1 + n + i], row[1 + 2 * n + i] = q[i], dq[i], u[i]
            o = 1 + 3 * n
            for a in range(3):
                row[o + a], row[o + 3 + a], row[o + 6 + a], row[o + 9 + a] = sw.x[a], Xd[a], xm[a], sw.x[3 + a]
                e2 += sw.x[3 + a] * sw.x[3 + a]
            row[o + 12], row[o + 13] = np.sqrt(e2), xs[6]
            o += 14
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
        for j in range(n):
            acc[0] += T * u[j] * u[j]
            acc[1] += abs(u[j] - u_prev[j])
            u_prev[j] = u[j]
            ctrl[j] = u[j]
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

    from ..robot.load import load_arm
    from ..results.result import Result
    from .simulate import MAX_CHUNK_STEPS, drive_chunks

    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    n, mo = arm.n, len(sc.obstacles)
    m, d = build_plant(sc, arm)
    q0, dq0 = np.asarray(rb.q0, float), np.asarray(rb.dq0, float)
    d.qpos[:], d.qvel[:] = q0, dq0
    mujoco.mj_forward(m, d)
    cs = controller_side(sc, arm)
    kin, R_ref, obs_rows, obs_rad, omask, crit, path, ref_model = (
        cs[k] for k in ("kin", "R_ref", "obs_rows", "obs_rad", "omask", "crit", "path", "ref_model"))
    q_c, q_w, cp = cs["q_c"], cs["q_w"], cs["cp"]
    sw = new_work(kin)
    cw = new_criterion_work(n, mo, kin.cap_link.shape[0])
    xm = np.zeros(2 * n)
    opos, ovel = np.zeros((mo, 3)), np.zeros((mo, 3))
    for j in range(mo):
        sphere_state(obs_rows[j], 0.0, opos[j], ovel[j])
    start_xm(kin, crit, q_c, q_w, obs_rad, omask, path, R_ref, cs["start_desired"], 0.0, q0, dq0, opos, ovel,
             sw, cw, xm)
    kappa = cs["kappa0"].copy()
    u_prev, acc = np.zeros(n), np.zeros(2)
    rws = np.zeros((10, 2 * n))
    sim = sc.simulation
    loopset = np.array([sim.control_period, sim.log_every, sim.plant_substeps, sim.max_joint_speed, cs["law"]],
                       float)
    est, _alive = estimated_model(sc, n)
    cols = spatial_columns(n, mo)
    buf = np.zeros((chunk_rows, len(cols)))
    chunk_steps = min(chunk_rows * sim.log_every, MAX_CHUNK_STEPS)
    step_fn = mj_function_address()

    def advance(k0: int, k1: int, out: np.ndarray):
        return run_spatial_chunk(
            k0, k1, kin, cp, crit, q_c, q_w, obs_rows, obs_rad, omask, path, ref_model, R_ref, cs["tau_max"],
            loopset, step_fn, m._address, d._address, d.qpos, d.qvel, d.ctrl, d.mocap_pos,
            xm, kappa, u_prev, acc, sw, cw, rws, out, est)

    kept, status, message, k, wall = drive_chunks(
        advance, sim.n_steps, sim.control_period, chunk_steps, buf, on_chunk=on_chunk, keep=keep, progress=progress,
        diverged=lambda code, bad, t: _divergence(code, bad, t, d, kappa, n, sim.max_joint_speed),
    )
    data = np.concatenate(kept) if kept else np.zeros((0, len(cols)))
    final = {"q": d.qpos.copy(), "dq": d.qvel.copy(), "xm": xm, "kappa": kappa, "u_hold": u_prev, "acc": acc}
    return Result(scenario=sc, columns=cols, data=data, status=status, message=message,
                  t_end=k * sim.control_period, wall_time=wall, final_state=final)


def _divergence(code: int, bad: int, t: float, d, kappa, n: int, vmax: float) -> str:
    if code == STATUS_NONFINITE:
        what = (f"joint {bad + 1} state is not finite" if bad < n else f"kappa_hat{bad - n + 1} is not finite")
    else:
        what = (f"joint {bad + 1} rate |dq{bad + 1}| = {abs(d.qvel[bad]):.4g} rad/s exceeds "
                f"simulation.max_joint_speed = {vmax:g}")
    return f"diverged at t = {t:.4f} s: {what}"
