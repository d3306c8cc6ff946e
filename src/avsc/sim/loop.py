"""The compiled digital loop: sample -> control -> hold -> integrate.

One call of :func:`run_chunk` advances the loop over control periods
``k0 <= k < k1`` and writes the logged samples into a caller-provided buffer,
so the Python side can stream the log to disk, show progress and stop
cleanly between chunks.  No Python object is touched per step.

Per control period ``k`` (time ``t = k T``):

1. obstacle states at ``t``; measurement of ``q, dq`` (optional noise);
2. the controller (unless the sample is dropped) from measurements,
   kinematics and the reference only: ``X, Xdot, Je`` (eqs. 1-3), then
   ``u = Je^T u*`` (eqs. 13-15) and the adaptive rates (eq. 16); model-based
   baselines also get their own *estimated* model, never the plant's;
3. the torque is delayed, saturated and cut on a failed joint as the faults
   say, then held constant over the period (zero-order hold);
4. the plant is integrated with RK4 (``substeps`` per period);
5. the reference model (eq. 8) with RK4 and ``kappa_hat`` with forward Euler
   (clamped at 0, which the continuous-time law preserves) advance by ``T``.

The state carried between chunks is explicit: plant ``(q, dq)``, reference
model ``xm``, adaptive gains ``kappa``, the held and pending torques and the
accumulators ``acc``: control energy, total variation of the torque, the previous torque, the
per-period saturation counts of :mod:`avsc.sim.saturation`, then the contact record of
:mod:`avsc.sim.contact` (every period's true clearance, not only the logged ones).

Speed.  Each step kernel has an allocating form (``controller_sample``,
``log_sample``, ``advance_controller_state``; convenient from Python) and a
``*_ws`` form that takes preallocated scratch arrays (:func:`loop_workspace`)
and allocates nothing.  :func:`run_chunk_ws` uses the latter through borrowed
views (:mod:`avsc.control.borrow`), and the ``*_ws`` kernels are inlined into it, so
that a step costs no heap allocation and no reference counting; the result is
bit-identical to the allocating forms (``tests/test_loop_kernels.py``).
"""
# One piece on purpose (~430 lines): the step kernels (steps 1-5 above), their workspaces and
# run_chunk_ws, which inlines them, are one algorithm read top to bottom; the other plants
# (engines/) call the same step kernels, and the controller side of a period is
# avsc.control.step, which avsc.Controller runs too.
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from ..control.criterion import extended_state_into
from ..control.step import ControllerWork, advance_ws, controller_workspace, law_ws, sense_ws  # noqa: F401 (re-exported)
from .faults import hash_normal, hash_uniform, sample_dropped  # noqa: F401 (hash_uniform re-exported)
from .saturation import SAT_FIELDS, count_saturation
from ..control.obstacles import obstacle_state
from ..control.reference import desired_into, reference_input_into
from ..robot.kinematics import link_points_into, segment_distance
from ..robot.plant import Rk4Work, rk4_step_ws, rk4_workspace
from ..control.borrow import borrowed
from .contact import record_contact

STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_SPEED = 2
STATUS_TORQUE = 3


@njit(cache=True)
def controller_sample(k, ctrl, loopset, state, tau, opos, ovel, X):
    """Steps 1-3 of the loop at period ``k``: measure, control, actuate.

    Parameters
    ----------
    k : int
        Control period index (time ``k T``).
    ctrl : ControllerModel
        What the controller may know (:mod:`avsc.sim.bundles`).
    loopset : LoopSettings
        Period, logging, limits and faults.
    state : LoopState
        ``q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s``, updated in place.
    tau : (n,) float array, out
        Torque applied over ``[kT, (k+1)T)`` [N m].
    opos, ovel : (m, 2) float arrays, out
        Obstacle states at ``kT``.
    X : (n,) float array, out
        Measured extended position ``[x; h]``.
    """
    ws = controller_workspace(state.q.shape[0], ctrl.obs_rows.shape[0])
    controller_sample_ws(k, ctrl, loopset, state, tau, opos, ovel, X, ws, False)


@njit(cache=True, inline="always")
def controller_sample_ws(k, ctrl, loopset, state, tau, opos, ovel, X, ws, measure_only):
    """:func:`controller_sample` with scratch arrays ``ws`` (:func:`controller_workspace`); allocates nothing.

    Leaves ``r(kT)`` and ``Xd(kT)`` in ``ws`` for :func:`advance_controller_state_ws`
    and :func:`log_sample_ws`.  With ``measure_only`` it only measures the true state,
    without noise, and sets the reference-model state ``state.xm`` to the measured
    ``[X; Xdot]`` (``reference.start = "measured"``, :func:`run_chunk_ws`).

    Parameters
    ----------
    k : int
        Index of the control period (time ``k T``).
    ctrl : tuple
        What the controller may see (:func:`avsc.sim.simulate.loop_tuples`): kinematics,
        estimated model, obstacles, criterion, reference, law and its parameters.
    loopset : tuple
        Loop settings ``(T, log_every, max_speed, faults, torque_limit)``
        (:func:`avsc.sim.simulate.loop_tuples`).
    state : tuple
        Loop state ``(q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s)``, updated in
        place.
    tau : (n,) float array
        Output: the torque to apply over the period [N m].
    opos : (m, 2) float array
        Output: obstacle centres at kT [m].
    ovel : (m, 2) float array
        Output: obstacle velocities at kT [m/s].
    X : (n,) float array
        Output: the measured ``[x; h]``.
    ws : ControllerWork
        Scratch arrays (:func:`controller_workspace`).
    measure_only : bool
        Measure the true state and start the reference model there (nothing else).
    """
    obs_rows = ctrl.obs_rows
    T = loopset.T
    faults = loopset.faults
    torque_limit = loopset.torque_limit
    q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s = state
    n = q.shape[0]
    m = obs_rows.shape[0]
    t = k * T
    for j in range(m):
        obstacle_state(obs_rows[j], t, opos[j], ovel[j])
    # 1. measurement
    qm = ws.qm
    dqm = ws.dqm
    for i in range(n):
        qm[i] = q[i]
        dqm[i] = dq[i]
    q_std = faults[0]
    dq_std = faults[1]
    seed = int(faults[6])
    if (q_std > 0.0 or dq_std > 0.0) and not measure_only:
        for i in range(n):
            qm[i] += q_std * hash_normal(seed, k, i)
            dqm[i] += dq_std * hash_normal(seed, k, n + i)
    dropped = sample_dropped(seed, k, n, faults[2])
    # 2. controller: measurements, kinematics, reference (and an estimated model for model-based laws)
    sense_ws(ctrl, t, qm, dqm, opos, ovel, X, ws)
    if measure_only:
        for i in range(2 * n):
            xm[i] = ws.xs[i]
        return
    u = ws.u
    if dropped:
        for i in range(n):
            u[i] = u_hold[i]
        for g in range(8):
            dkappa[g] = 0.0
    else:
        law_ws(ctrl, t, qm, dqm, opos, ovel, xm, kappa, u, dkappa, s, ws)
        for i in range(n):
            u_hold[i] = u[i]
    # 3. actuation: delay, saturation, failure; held over the period
    delay = faults[3] != 0.0
    failed = int(faults[4])
    for i in range(n):
        if delay:
            tau[i] = u_pending[i]
            u_pending[i] = u[i]
        else:
            tau[i] = u[i]
        lim = torque_limit[i]
        if tau[i] > lim:
            tau[i] = lim
        elif tau[i] < -lim:
            tau[i] = -lim
        if i == failed and t >= faults[5]:
            tau[i] = 0.0
    count_saturation(acc, 2 + n, t, tau, acc, 2, torque_limit, k == 0)
    e_k = 0.0
    tv_k = 0.0
    for i in range(n):
        e_k += tau[i] * tau[i]
        if k > 0:
            tv_k += abs(tau[i] - acc[2 + i])
        acc[2 + i] = tau[i]
    acc[0] += e_k * T
    acc[1] += tv_k


@njit(cache=True)
def log_sample(row, k, ctrl, loopset, state, tau, opos, X):
    """Write the logged sample at period ``k`` into ``row`` (see :func:`avsc.sim.models.column_names`).

    The state logged is the true one before the step; ``tau`` is the torque
    applied over the following period.

    Parameters
    ----------
    row : (ncol,) float array
        Output: one row of ``trajectory.csv``.
    k : int
        Index of the control period (time ``k T``).
    ctrl : tuple
        What the controller may see (:func:`avsc.sim.simulate.loop_tuples`): kinematics,
        estimated model, obstacles, criterion, reference, law and its parameters.
    loopset : tuple
        Loop settings ``(T, log_every, max_speed, faults, torque_limit)``
        (:func:`avsc.sim.simulate.loop_tuples`).
    state : tuple
        Loop state ``(q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s)``, updated in
        place.
    tau : (n,) float array
        The torque applied over the period [N m].
    opos : (m, 2) float array
        Obstacle centres at kT [m].
    X : (n,) float array
        The measured ``[x; h]``.
    """
    n = state.q.shape[0]
    ws = controller_workspace(n, opos.shape[0])
    desired_into(ctrl.path, k * loopset.T, ws.Xd, ws.dXd, ws.ddXd)
    log_sample_ws(row, k, ctrl, loopset, state, tau, opos, X, ws)


@njit(cache=True, inline="always")
def log_sample_ws(row, k, ctrl, loopset, state, tau, opos, X, ws):
    """:func:`log_sample` after :func:`controller_sample_ws` at the same ``k`` (uses its ``ws.Xd``).

    Parameters
    ----------
    row : (ncol,) float array
        Output: one row of ``trajectory.csv``.
    k : int
        Index of the control period (time ``k T``).
    ctrl : ControllerModel
        What the controller may see (:mod:`avsc.sim.bundles`): the law, the geometry,
        the obstacles' motions, the desired path and the reference model.
    loopset : LoopSettings
        ``T, log_every, max_speed, faults, torque_limit`` (:mod:`avsc.sim.bundles`).
    state : LoopState
        ``q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s`` (:mod:`avsc.sim.bundles`),
        updated in place.
    tau : (n,) float array
        The torque applied over the period [N m].
    opos : (m, 2) float array
        Obstacle centres at kT [m].
    X : (n,) float array
        The measured ``[x; h]``.
    ws : ControllerWork
        The scratch of :func:`controller_sample_ws` at the same ``k``.
    """
    L = ctrl.geometry.L
    obs_rad = ctrl.obs_rad
    T = loopset.T
    q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s = state
    n = q.shape[0]
    m = opos.shape[0]
    t = k * T
    c = 0
    row[c] = t
    c += 1
    for i in range(n):
        row[c + i] = q[i]
        row[c + n + i] = dq[i]
        row[c + 2 * n + i] = tau[i]
    c += 3 * n
    Xd = ws.Xd
    P = ws.Plog
    link_points_into(L, q, P)
    row[c] = P[n, 0]
    row[c + 1] = P[n, 1]
    row[c + 2] = Xd[0]
    row[c + 3] = Xd[1]
    row[c + 4] = xm[0]
    row[c + 5] = xm[1]
    c += 6
    for a in range(n - 2):
        row[c + a] = X[2 + a]
    c += n - 2
    for i in range(n):
        row[c + i] = s[i]
    c += n
    for g in range(8):
        row[c + g] = kappa[g]
    c += 8
    for j in range(m):
        row[c] = opos[j, 0]
        row[c + 1] = opos[j, 1]
        c += 2
    for j in range(m):
        for li in range(n):
            row[c] = segment_distance(P, li, opos[j], obs_rad[j])
            c += 1
    row[c] = acc[0]
    row[c + 1] = acc[1]


@njit(cache=True, inline="always")
def contact_ws(k, ctrl, loopset, state, opos, P):
    """Record the true state's contact at period ``k`` (:mod:`avsc.sim.contact`) in ``state.acc[2 + n + SAT_FIELDS:]``.

    Parameters
    ----------
    k : int
        Index of the control period (time ``k T``).
    ctrl : ControllerModel
        Its link lengths and obstacle radii are read.
    loopset : LoopSettings
        Its period ``T``.
    state : LoopState
        The true ``q``; the record is in ``acc`` after the energy, variation, last torques and
        saturation counts.
    opos : (m, 2) float array
        Obstacle centres at ``kT`` [m].
    P : (n + 1, 2) float array
        Scratch: the true link points [m].
    """
    q = state.q
    n = q.shape[0]
    m = opos.shape[0]
    if m == 0:
        return
    link_points_into(ctrl.geometry.L, q, P)
    dmin = np.inf
    jmin = 0
    lmin = 0
    for j in range(m):
        for li in range(n):
            d = segment_distance(P, li, opos[j], ctrl.obs_rad[j])
            if d < dmin:
                dmin, jmin, lmin = d, j, li
    record_contact(state.acc, 2 + n + SAT_FIELDS, k * loopset.T, dmin, lmin, jmin)


@njit(cache=True)
def advance_controller_state(k, ctrl, loopset, state):
    """Step 5: the reference model (RK4) and kappa_hat (forward Euler, clamped at 0) over one period.

    Parameters
    ----------
    k : int
        Index of the control period (time ``k T``).
    ctrl : ControllerModel
        What the controller may see (:mod:`avsc.sim.bundles`): the law, the geometry,
        the obstacles' motions, the desired path and the reference model.
    loopset : LoopSettings
        ``T, log_every, max_speed, faults, torque_limit`` (:mod:`avsc.sim.bundles`).
    state : LoopState
        ``q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s`` (:mod:`avsc.sim.bundles`),
        updated in place.
    """
    n = state.q.shape[0]
    ws = controller_workspace(n, ctrl.obs_rows.shape[0])
    reference_input_into(ctrl.path, ctrl.ref_model, k * loopset.T, ws.r)
    advance_controller_state_ws(k, ctrl, loopset, state, ws)


@njit(cache=True, inline="always")
def advance_controller_state_ws(k, ctrl, loopset, state, ws):
    """:func:`advance_controller_state` after :func:`controller_sample_ws` at the same ``k`` (uses its ``ws.r``).

    Parameters
    ----------
    k : int
        Index of the control period (time ``k T``).
    ctrl : ControllerModel
        What the controller may see (:mod:`avsc.sim.bundles`): the law, the geometry,
        the obstacles' motions, the desired path and the reference model.
    loopset : LoopSettings
        ``T, log_every, max_speed, faults, torque_limit`` (:mod:`avsc.sim.bundles`).
    state : LoopState
        ``q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s`` (:mod:`avsc.sim.bundles`),
        updated in place.
    ws : ControllerWork
        The scratch of :func:`controller_sample_ws` at the same ``k``.
    """
    advance_ws(ctrl.path, ctrl.ref_model, k * loopset.T, loopset.T, state.xm, state.kappa, state.dkappa, ws.r, ws.ref)


@njit(cache=True)
def check_state(loopset, state):
    """Divergence test after a step: ``(status, index of the offending quantity)``.

    Parameters
    ----------
    loopset : LoopSettings
        ``T, log_every, max_speed, faults, torque_limit`` (:mod:`avsc.sim.bundles`).
    state : LoopState
        ``q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s`` (:mod:`avsc.sim.bundles`),
        updated in place.
    """
    max_speed = loopset.max_speed
    q = state.q
    dq = state.dq
    kappa = state.kappa
    n = q.shape[0]
    for i in range(n):
        if not (np.isfinite(q[i]) and np.isfinite(dq[i])):
            return STATUS_NONFINITE, i
        if abs(dq[i]) > max_speed:
            return STATUS_SPEED, i
    for g in range(8):
        if not np.isfinite(kappa[g]):
            return STATUS_NONFINITE, n + g
    return STATUS_OK, -1


@njit(cache=True)
def run_chunk(k0, k1, ctrl, plant, loopset, state, log):
    """Advance the loop over control periods ``k0 <= k < k1`` on the built-in plant.

    Parameters
    ----------
    k0, k1 : int
    ctrl, loopset, state : ControllerModel, LoopSettings, LoopState
        See :func:`controller_sample`.
    plant : PlantModel
        The true plant: ``dyn, g, visc, coul, v_coul, substeps``.
    log : (rows, ncol) float array, out
        Logged samples.

    Returns
    -------
    status : int
        0 ok, 1 non-finite state, 2 joint rate above ``max_speed``.
    k_end : int
        First period not run (``k1`` when status is 0).
    n_logged : int
        Rows written into ``log``.
    bad : int
        Index of the offending quantity when status is not 0.
    """
    ws = loop_workspace(state.q.shape[0], ctrl.obs_rows.shape[0])
    return run_chunk_ws(k0, k1, ctrl, plant, loopset, state, log, ws, False)


class LoopWork(NamedTuple):
    """Scratch arrays of :func:`run_chunk_ws` (see :func:`loop_workspace`).

    Attributes
    ----------
    tau : ndarray
        (n,) torque held over the period.
    opos : ndarray
        (m, 2) obstacle centres.
    ovel : ndarray
        (m, 2) obstacle velocities.
    X : ndarray
        (n,) measured [x; h].
    ctrl : ControllerWork
        Scratch of the controller side (:class:`ControllerWork`).
    plant : Rk4Work
        Scratch of the plant step (:class:`avsc.robot.plant.Rk4Work`).
    """

    tau: np.ndarray  # (n,) torque held over the period
    opos: np.ndarray  # (m, 2) obstacle centres
    ovel: np.ndarray  # (m, 2) obstacle velocities
    X: np.ndarray  # (n,) measured [x; h]
    ctrl: ControllerWork
    plant: Rk4Work


@scratch
def loop_workspace(n, m):
    """Allocate the scratch arrays of :func:`run_chunk_ws` for ``n`` joints, ``m`` obstacles.

    Parameters
    ----------
    n : int
        Number of joints.
    m : int
        Number of obstacles.
    """
    return LoopWork(
        np.zeros(n), np.empty((m, 2)), np.empty((m, 2)), np.empty(n), controller_workspace(n, m), rk4_workspace(n)
    )


@njit(cache=True, inline="always")
def check_torque(loopset, tau):
    """Divergence test before a step: ``(STATUS_TORQUE, joint)`` if a torque to apply exceeds ``max_torque``.

    An unstable sampled loop multiplies the torques by orders of magnitude from one control
    period to the next (3.7, 3.4e3, 5.7e10 N m); stopping before such a torque is applied keeps
    the state finite and the message about its cause.

    Parameters
    ----------
    loopset : LoopSettings
        Its ``max_torque`` [N m] (:mod:`avsc.sim.bundles`).
    tau : (n,) float array
        The torques about to be applied over the period [N m].
    """
    lim = loopset.max_torque
    for i in range(tau.shape[0]):
        if not abs(tau[i]) <= lim:  # also catches NaN
            return STATUS_TORQUE, i
    return STATUS_OK, -1


@njit(cache=True)
def run_chunk_ws(k0, k1, ctrl, plant, loopset, state, log, ws, start):
    """:func:`run_chunk` with scratch arrays ``ws`` (:func:`loop_workspace`); the steps allocate nothing.

    Every array is used through a borrowed view (:func:`avsc.control.borrow.borrowed`):
    the caller keeps the arguments alive for the whole call.

    With ``start`` the reference model is first started on the extended state measured
    (noise-free) at ``k0`` (``reference.start = "measured"``): the loop's own sensing
    code, so that the criterion is compiled once; ``run_chunk_ws(0, 0, ..., True)`` does
    only that.

    Parameters
    ----------
    k0 : int
        First control period of the chunk.
    k1 : int
        One past the last control period.
    ctrl : tuple
        What the controller may see (:func:`avsc.sim.simulate.loop_tuples`): kinematics,
        estimated model, obstacles, criterion, reference, law and its parameters.
    plant : tuple
        The true plant (:func:`avsc.sim.simulate.loop_tuples`): links, gravity,
        friction, substeps.
    loopset : tuple
        Loop settings ``(T, log_every, max_speed, faults, torque_limit)``
        (:func:`avsc.sim.simulate.loop_tuples`).
    state : tuple
        Loop state ``(q, dq, xm, kappa, u_hold, u_pending, acc, dkappa, s)``, updated in
        place.
    log : (rows, ncol) float array
        Output: the logged rows of the chunk.
    ws : LoopWork
        Scratch arrays (:func:`loop_workspace`).
    start : bool
        Set ``state.xm`` to the measured ``[X; Xdot]`` at ``k0`` before the first period.

    Returns
    -------
    status, k_end, n_logged, bad : int
        As for :func:`run_chunk`.
    """
    ctrl = borrowed(ctrl)
    plant = borrowed(plant)
    loopset = borrowed(loopset)
    state = borrowed(state)
    log = borrowed(log)
    ws = borrowed(ws)
    plant_dyn, plant_g, plant_visc, plant_coul, plant_vc, substeps = plant
    T = loopset.T
    log_every = loopset.log_every
    q = state.q
    dq = state.dq
    tau = ws.tau
    opos = ws.opos
    ovel = ws.ovel
    X = ws.X
    cws = ws.ctrl
    pws = ws.plant
    n_logged = 0
    # with start, one pass more before k0 that only measures (one inlined copy of the sensing code)
    for kk in range(k0 - 1 if start else k0, k1):
        k = max(kk, k0)
        controller_sample_ws(k, ctrl, loopset, state, tau, opos, ovel, X, cws, kk < k0)
        if kk < k0:
            continue
        contact_ws(k, ctrl, loopset, state, opos, cws.Plog)
        if k % log_every == 0:
            log_sample_ws(log[n_logged], k, ctrl, loopset, state, tau, opos, X, cws)
            n_logged += 1
        status, bad = check_torque(loopset, tau)
        if status != STATUS_OK:
            return status, k, n_logged, bad
        rk4_step_ws(plant_dyn, plant_g, plant_visc, plant_coul, plant_vc, q, dq, tau, T, substeps, pws)
        advance_controller_state_ws(k, ctrl, loopset, state, cws)
        status, bad = check_state(loopset, state)
        if status != STATUS_OK:
            return status, k + 1, n_logged, bad
    return STATUS_OK, k1, n_logged, -1


@njit(cache=True)
def initial_extended_state(L, q, dq, obs_rows, obs_rad, obs_mask, crit, t):
    """``xs = [X; Xdot]`` (2n,) at time ``t`` for joint state ``(q, dq)``.

    Parameters
    ----------
    L : (n,) float array
        Link lengths [m].
    q : (n,) float array
        Joint angles [rad].
    dq : (n,) float array
        Joint rates [rad/s].
    obs_rows : (m, 19) float array
        Packed obstacle motions.
    obs_rad : (m,) float array
        Obstacle radii [m].
    obs_mask : (m, n) float array
        Constrained obstacle-link pairs.
    crit : (3,) float array
        ``[c k_q, c k_obstacle, d0]`` (:func:`avsc.sim.models.criterion_row`).
    t : float
        Time [s].
    """
    n = q.shape[0]
    m = obs_rows.shape[0]
    opos = np.empty((m, 2))
    ovel = np.empty((m, 2))
    for j in range(m):
        obstacle_state(obs_rows[j], t, opos[j], ovel[j])
    X = np.empty(n)
    Xdot = np.empty(n)
    Je = np.empty((n, n))
    clear = np.empty((m, n))
    extended_state_into(L, q, dq, opos, ovel, obs_rad, obs_mask, crit, X, Xdot, Je, clear)
    xs = np.empty(2 * n)
    xs[:n] = X
    xs[n:] = Xdot
    return xs
