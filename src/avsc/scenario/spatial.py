"""What a scenario's arm decides: the planar chain's 2-D keys, or a spatial arm resolved.

:func:`check_planar` refuses the spatial-only keys on a planar arm (and resolves
``plant.gravity_compensation`` to off).  :func:`resolve_spatial` loads the spatial arm
(:func:`avsc.robot.load.load_arm`, a MuJoCo compile of a few milliseconds) and writes
into the validated scenario what the resolved ``scenario.toml`` must hold: the
model and package folders as absolute paths, the controlled joints by name, the end
effector, the joints' ``armature``, ``damping`` and ``frictionloss`` (the default armature
noted, :mod:`avsc.scenario.notes`, when the model has none), ``q0`` (the model's home pose
when absent; :func:`check_start` refuses one outside the limits or singular) and ``dq0``,
the gains ``controller.K3_diagonal`` and the plant's gravity compensation (on by default),
so that re-running the file reproduces the run.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._glossary import ARM
from .geometry import _check_spatial_obstacles_clear
from .notes import note

DEFAULT_K3_DIAGONAL = [1500.0, 60.0, 5.0, 80.0, 4.0, 0.5]
"""Hand-chosen stiffness and damping for a 17 kg arm at 1 kHz: position, orientation, h."""

SPATIAL_LAWS = ("avs", "computed-torque", "osc", "qp-damper")
"""The laws the spatial loop runs (:data:`avsc.sim.spatial_loop.LAWS`)."""
POSE_ONLY_LAWS = ("osc",)
"""The spatial laws written for the pose task only (``robot.task = "pose"``)."""


def spatial_laws(task: str) -> tuple[str, ...]:
    """The laws the spatial loop runs for a task.

    Parameters
    ----------
    task : str
        ``robot.task``: ``"pose"`` or ``"position"``.

    Returns
    -------
    tuple of str
        ``controller.name`` values: :data:`SPATIAL_LAWS`, without :data:`POSE_ONLY_LAWS` for
        the position task.
    """
    return SPATIAL_LAWS if task == "pose" else tuple(nm for nm in SPATIAL_LAWS if nm not in POSE_ONLY_LAWS)


@ARM
def spatial_auto_h_normalize(control_period: float, k_q: float) -> float:
    """``criterion.h_normalize = "auto"`` on a spatial arm: ``(c k_q / 5 J) sqrt(T / 1 ms)``, ``c = h_scale``.

    The state-dependent gain ``c_s = 1 / (1 + nu S / k_q)`` of the h-axis (:mod:`avsc.control.hnorm`)
    bounds the stiffness the barrier adds to the h-row by ``c k_q / nu``.  With ``nu``
    proportional to ``c k_q`` that bound, ``5 sqrt(1 ms / T)`` J/rad^2, depends neither on the
    posture weight nor on the scale of h: ``c k_q`` sets how firmly the posture is held along the
    self-motion, the bound how fast the h-axis may become near an obstacle, and the sampled
    h-loop (its gain grows with the square of the row times ``T``) gets the ``sqrt(T)`` of the
    planar rule.  At ``c k_q = 0.05`` (the panda scene before ``h_scale = "auto"``) this is the
    earlier 0.01 at 1 kHz, chosen among 0.01, 0.03 and 0.316 on the panda scene and two spheres
    hitting its elbow (docs, "Avoidance where it matters"); with a posture term 10 times firmer
    and ``nu`` kept at 0.01, ``avsc envelope panda`` diverged in 27 of 48 cells, against none
    with the bound kept (the soak page, "The posture along the self-motion").

    Parameters
    ----------
    control_period : float
        ``T`` [s].
    k_q : float
        The posture weight as the kernels see it, ``h_scale x criterion.k_q`` [J], > 0.

    Returns
    -------
    float
        ``nu`` (0.01 at ``c k_q = 0.05`` and 1 kHz).
    """
    return k_q / 5.0 * math.sqrt(control_period / 1e-3)


@ARM
def spatial_auto_h_scale(arm, q0, task: str) -> float:
    """``criterion.h_scale = "auto"`` on a spatial arm: ``1 / |N(q0)|`` for the 7-joint pose task, else 1.

    The pose task of a 7-joint arm takes its null-space vector from the generalized cross product
    of the rows of ``J`` (:mod:`avsc.robot.spatial_null`), whose length is
    ``|N| = sqrt(det(J J^T))`` [m^3]: 0.080 on the Panda and 0.119 on the iiwa 14 at their
    start postures, so ``h = N^T dOmega/dq`` is 8-13 times smaller than with a unit vector, and
    the posture term (``k_q``) that much weaker along the self-motion than the same ``k_q``
    with the block basis of the other tasks (whose columns hold an identity block).  Dividing
    by ``|N(q0)|`` (kinematics only) gives the pose task the scale of a unit null vector at the
    start; it is a constant, so the zero set of h is unchanged.  Measured on the soak page
    ("The posture along the self-motion"): with the unit scale the self-motion drifted under
    the sphere's passes, and the adaptive gains with it.

    Parameters
    ----------
    arm : avsc.robot.load.LoadedArm
        The loaded arm.
    q0 : (n,) sequence of float
        The start posture [rad] (checked: within the limits, not singular).
    task : {"pose", "position"}
        ``robot.task``.

    Returns
    -------
    float
        ``c`` [1/m^3] for the cross-product basis, 1 for the block basis.
    """
    if (task, arm.n) != ("pose", 7):
        return 1.0
    J = _end_jacobian(arm, np.asarray(q0, float))
    return float(1.0 / math.sqrt(np.linalg.det(J @ J.T)))


def _end_jacobian(arm, q: np.ndarray) -> np.ndarray:
    """The end effector's geometric Jacobian (6, n) [m/rad; 1] of ``arm`` at ``q`` [rad]."""
    from ..robot import spatial as S

    _, p, w, o = S.frames(arm.kin, q)
    J = np.empty((6, arm.n))
    S.geometric_jacobian_into(p[arm.n], w, o, J)
    return J


def _set(sc, table: str, **update) -> None:
    """Swap in a copy of the frozen table ``sc.<table>`` with ``update``, once, at validation time.

    A copy, never the table itself: default tables are shared between scenarios."""
    object.__setattr__(sc, table, getattr(sc, table).model_copy(update=update))


def check_planar(sc) -> None:
    """Refuse keys that only a spatial arm reads; resolve ``plant.gravity_compensation``.

    Parameters
    ----------
    sc : Scenario
        A scenario with ``robot.model = "planar"``, changed in place
        (``plant.gravity_compensation`` resolved to False).

    Raises
    ------
    ValueError
        With one line naming the field (a spatial-only key, or an obstacle whose
        ``position`` or ``velocity`` does not have 2 entries, a ``direction`` out of the x-y plane
        or an ``axis`` other than z).
    """
    if sc.plant.gravity_compensation is True:
        raise ValueError('plant.gravity_compensation: only for spatial arms (robot.model = "panda", '
                         '"iiwa14" or a file); the planar arms have none')
    _set(sc, "plant", gravity_compensation=False)
    rb = sc.robot
    for key in ("joints", "end_effector", "package_paths", "armature", "damping", "frictionloss"):
        if getattr(rb, key):
            raise ValueError(f'robot.{key}: only for spatial arms (robot.model); got it with robot.model = "planar"')
    if rb.task != "pose":
        raise ValueError(f'robot.task: "position" is for spatial arms; planar arms track their planar '
                         f'position (leave robot.task unset); got {rb.task!r}')
    for j, ob in enumerate(sc.obstacles):
        for key in ("position", "velocity"):
            if len(getattr(ob, key)) != 2:
                raise ValueError(f"obstacles.{j}.{key}: needs 2 entries on a planar arm; got {len(getattr(ob, key))}")
        if ob.direction[2] != 0.0:
            raise ValueError(f"obstacles.{j}.direction: a planar arm's obstacles bounce in the x-y plane "
                             f"(a z entry of 0); got {ob.direction}")
        if ob.axis[0] != 0.0 or ob.axis[1] != 0.0:
            raise ValueError(f"obstacles.{j}.axis: a planar arm's obstacles orbit about z ([0, 0, 1] or "
                             f"[0, 0, -1]); got {ob.axis}")
    for key in ("center", "amplitude"):
        if len(getattr(sc.reference, key)) != 2:
            raise ValueError(f"reference.{key}: needs 2 entries on a planar arm; got {len(getattr(sc.reference, key))}")
    if sc.controller.K3_diagonal:
        raise ValueError("controller.K3_diagonal: only for spatial arms; planar arms use K3_bar")


SINGULAR_START_RATIO = 1e-3
"""A start posture is singular for the task when the smallest singular value of its task Jacobian
(the end effector's, pose or position rows) is below this fraction of the largest."""


def check_start(arm, q0, task: str, given: bool) -> None:
    """Refuse a start posture outside the joint limits or singular for the task, in one line.

    Parameters
    ----------
    arm : avsc.robot.load.LoadedArm
        The loaded arm (its geometry and joint limits).
    q0 : (n,) sequence of float
        The start joint angles [rad].
    task : {"pose", "position"}
        ``robot.task``.
    given : bool
        Whether ``q0`` is the scenario's ``robot.q0`` (else the model's default start,
        :attr:`~avsc.robot.load.LoadedArm.q_home`), for the message.

    Raises
    ------
    ValueError
        ``robot.q0: ...`` naming the joint, its value and its range, or the singular value.
    """
    from ..robot.spatial_step import TASK_ROWS

    q = np.asarray(q0, float)
    what = "" if given else f" (not given: the default start of {arm.name}; set robot.q0)"
    for i, (x, lo, hi) in enumerate(zip(q, arm.q_min, arm.q_max)):
        if not lo <= x <= hi:
            raise ValueError(f"robot.q0[{i}]: joint {arm.joints[i]} at {x:g} rad is outside its range "
                             f"[{lo:g}, {hi:g}] rad{what}")
    sv = np.linalg.svd(_end_jacobian(arm, q)[:TASK_ROWS[task]], compute_uv=False)
    if not sv[-1] >= SINGULAR_START_RATIO * sv[0]:
        raise ValueError(f"robot.q0: the start posture is singular for the {task} task (smallest singular "
                         f"value of the end effector's Jacobian {sv[-1]:.2g}, below {SINGULAR_START_RATIO:g} of "
                         f"the largest, {sv[0]:.3g}){what}; choose another start posture")


def resolve_spatial(sc) -> None:
    """Load the arm of ``sc.robot.model`` and resolve what depends on it (module docstring).

    Parameters
    ----------
    sc : Scenario
        A scenario with a spatial ``robot.model`` (``panda``, ``iiwa14`` or an MJCF/URDF
        path), changed in place.

    Raises
    ------
    ValueError
        With one line naming the field.
    """
    from ..robot.load import BUILTIN, DEFAULT_ARMATURE, RobotModelError, load_arm

    rb = sc.robot
    # files as absolute paths, so that the resolved scenario re-runs from any folder
    if rb.model not in BUILTIN and Path(rb.model).expanduser().is_file():
        _set(sc, "robot", model=str(Path(rb.model).expanduser().resolve()))
    if rb.package_paths:
        _set(sc, "robot", package_paths=[str(Path(p).expanduser().resolve()) for p in rb.package_paths])
    rb = sc.robot
    try:
        arm = load_arm(rb.model, joints=rb.joints or None, end_effector=rb.end_effector or None,
                       capsules=rb.capsules, capsule_radius=rb.capsule_radius, package_paths=rb.package_paths,
                       armature=rb.armature or None, damping=rb.damping or None,
                       frictionloss=rb.frictionloss or None, default_armature=DEFAULT_ARMATURE)
    except RobotModelError as exc:
        raise ValueError(str(exc)) from None
    except ImportError:
        raise ValueError("robot.model: spatial arms need MuJoCo (pip install 'avsc[mujoco]')") from None
    n = arm.n
    m_task = 6 if rb.task == "pose" else 3
    if n - m_task < 1:
        raise ValueError(f"robot.joints: {n} joints give k = n - {m_task} = {n - m_task} null-space "
                         f"coordinates for the {rb.task} task; it needs at least {m_task + 1} joints")
    if len(rb.q0) in (0, n):
        check_start(arm, rb.q0 or arm.q_home, rb.task, given=bool(rb.q0))
        if (m_task, n) != (6, 7):       # the block basis' column split must exist there too
            from ..robot.spatial_step import task_columns
            try:
                task_columns(arm.kin, rb.q0 or arm.q_home, m_task)
            except ValueError as exc:
                raise ValueError(f"robot.q0: {exc} (robot.task = {rb.task!r}); choose another start posture") from None
    problems = []
    for key in ("q0", "dq0"):
        v = getattr(rb, key)
        if v and len(v) != n:
            problems.append(f"robot.{key}: needs {n} entries, one per joint of {arm.name}; got {len(v)}")
        for i, x in enumerate(v):
            if abs(x) > 1e3:
                problems.append(f"robot.{key}[{i}]: must be within [-1000, 1000]; got {x}")
    for key in ("viscous_friction", "coulomb_friction"):
        if getattr(rb, key):
            problems.append(f"robot.{key}: not for spatial arms; use robot.damping (viscous, N m s/rad) "
                            f"and robot.frictionloss (dry, N m), or the model file's")
    # robot.torque_limits (the saturation fault): one number or one per joint, within the motors'
    # own limits, which the plant applies anyway; resolved to n entries
    lim = list(rb.torque_limits)
    if len(lim) == 1:
        lim = lim * n
    if lim and len(lim) != n:
        problems.append(f"robot.torque_limits: needs {n} entries, one per joint of {arm.name}, or one number; "
                        f"got {len(lim)}")
    elif lim:
        for i, (x, top) in enumerate(zip(lim, arm.tau_max)):
            if not 0.0 < x <= top:
                problems.append(f"robot.torque_limits[{i}]: must be > 0 and <= {top:g} N m (the motor's own "
                                f"limit in {arm.name}); got {x}")
                break
    for j, ob in enumerate(sc.obstacles):
        if len(ob.position) != 3:
            problems.append(f"obstacles.{j}.position: needs 3 entries [m] on a spatial arm; got {len(ob.position)}")
        if len(ob.velocity) != 3 and not (ob.velocity == [0.0, 0.0] and "velocity" not in ob.model_fields_set):
            problems.append(f"obstacles.{j}.velocity: needs 3 entries [m/s] on a spatial arm; got {len(ob.velocity)}")
        for li in ob.links:
            if not 1 <= li <= n:
                problems.append(f"obstacles.{j}.links: link numbers run from 1 to {n}; got {li}")
    for key in ("center", "amplitude"):
        if len(getattr(sc.reference, key)) != 3:
            problems.append(f"reference.{key}: needs 3 entries (x, y, z) on a spatial arm; "
                            f"got {len(getattr(sc.reference, key))}")
    # The spatial criterion (avsc.control.spatial_criterion) keeps the paper's cubic barrier (a
    # quartic one resolves to it when unset and is refused when given) and a constant scale of h,
    # h_scale: a number, or "auto", the unit null vector's scale at q0 (spatial_auto_h_scale).  The
    # state-dependent gain of the h-axis (h_normalize, gain form) and the bound of the obstacle's
    # part of the h-rate (h_feed_limit) are those of the planar arms
    # (avsc.control.spatial_step.h_rows_into).
    cr = sc.criterion
    given = cr.model_fields_set
    if cr.barrier_power != 3.0 and "barrier_power" in given:
        problems.append(f"criterion.barrier_power: spatial arms use the paper's cubic barrier so far (3); "
                        f"got {cr.barrier_power!r}")
    if cr.h_normalize_exact:
        problems.append("criterion.h_normalize_exact: spatial arms use the gain form of h_normalize; got true")
    if not problems and len(rb.q0) in (0, n):
        h = spatial_auto_h_scale(arm, rb.q0 or arm.q_home, rb.task) if cr.h_scale == "auto" else cr.h_scale
        _set(sc, "criterion", h_scale=h, barrier_power=3.0)
    if not problems and cr.h_normalize == "auto" and sc.criterion.h_scale != "auto":
        # the state-dependent gain of the h-axis (gain form), with the spatial arms' own "auto"
        _set(sc, "criterion", h_normalize=spatial_auto_h_normalize(sc.simulation.control_period,
                                                                   sc.criterion.h_scale * cr.k_q))
    # the planar barrier defaults (k_obstacle 20, d0 0.2) lean on h_normalize; unset, the cubic keeps 2 J, 0.1 m
    barrier = {k: v for k, v in (("k_obstacle", 2.0), ("d0", 0.1)) if k not in given}
    if not problems and barrier:
        _set(sc, "criterion", **barrier)
    ct = sc.controller
    if ct.name not in SPATIAL_LAWS:
        problems.append(f"controller.name: spatial arms run {', '.join(SPATIAL_LAWS)} so far; got {ct.name!r}")
    elif ct.name not in spatial_laws(rb.task):
        problems.append(f'controller.name: "{ct.name}" runs the pose task only so far; got robot.task = {rb.task!r}')
    if ct.K3_diagonal and len(ct.K3_diagonal) != 6:
        problems.append(f"controller.K3_diagonal: needs 6 values (Kp position, orientation, h, Kd position, "
                        f"orientation, h; the orientation pair unused by robot.task = \"position\"); "
                        f"got {len(ct.K3_diagonal)}")
    for i, x in enumerate(ct.K3_diagonal):
        if not 0.0 <= x <= 1e8:
            problems.append(f"controller.K3_diagonal[{i}]: must be >= 0 and <= 1e8; got {x}")
    if "engine" in sc.plant.model_fields_set and sc.plant.engine != "mujoco":
        problems.append(f'plant.engine: spatial arms run on "mujoco"; got "{sc.plant.engine}"')
    if problems:
        raise ValueError("; ".join(problems))
    object.__setattr__(sc, "obstacles", [ob if len(ob.velocity) == 3 else ob.model_copy(update={"velocity": [0.0] * 3})
                                         for ob in sc.obstacles])
    _set(sc, "robot", joints=list(arm.joints), end_effector=arm.end_effector, torque_limits=[float(x) for x in lim],
         q0=list(rb.q0) or [float(v) for v in arm.q_home], dq0=list(rb.dq0) or [0.0] * n,
         armature=[float(x) for x in arm.armature], damping=[float(x) for x in arm.damping],
         frictionloss=[float(x) for x in arm.frictionloss])
    if arm.armature_defaulted:
        note(f"robot.armature: {arm.name} gives its joints no armature (rotor inertia); using "
             f"{DEFAULT_ARMATURE:g} kg m^2 on each (the documented default; set robot.armature to change it)")
    _check_spatial_obstacles_clear(arm.kin, sc.robot.q0, sc.obstacles)
    if not ct.K3_diagonal:
        _set(sc, "controller", K3_diagonal=list(DEFAULT_K3_DIAGONAL))
    _set(sc, "plant", engine="mujoco",
         gravity_compensation=True if sc.plant.gravity_compensation == "auto" else sc.plant.gravity_compensation)
