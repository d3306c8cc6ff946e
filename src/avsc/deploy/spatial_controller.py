""":class:`avsc.Controller` on a spatial arm (Panda, iiwa14, any MJCF/URDF arm): :class:`SpatialController`.

The same contract as the planar controller (:mod:`avsc.deploy.controller`): one compiled,
allocation-free call per control period (:func:`avsc.control.spatial_deployed.spatial_controller_step`),
which runs the kernels :func:`avsc.simulate` runs on a spatial scene
(:func:`avsc.control.spatial_step.spatial_control_step` and
:func:`~avsc.control.spatial_step.spatial_advance`); obstacles are spheres, ``(m, 3)``.

It holds only what a controller may know: the arm's geometry
(:class:`~avsc.robot.spatial.SpatialKin`: frames, axes, capsules; no mass or inertia), the
joint ranges (as the posture term's centres and weights), the criterion, the spheres' radii
and link masks (and their scenario motion, used only when :meth:`SpatialController.reset` is
given no obstacle states), the desired pose and reference model, the law's gains and the rated
torque limits; for OSC and computed torque, their own *estimated* model (the arm's file on its
own, masses times ``estimate.mass_scale``, no payload).  It never gets the plant.

Gravity.  On a spatial scene the gravity compensation (``plant.gravity_compensation``, on by
default) is the arm's firmware, as on a Franka or KUKA arm: the plant adds it to the torque it
receives.  The controller does not: **the user's robot (or simulator) must add its own gravity
compensation to the returned torque**, as ``avsc run`` does inside MuJoCo (``gravcomp``).  With
``plant.gravity_compensation = false`` the baselines' estimated model includes gravity and the
paper's law has to reject it as a disturbance.
"""
from __future__ import annotations

import numpy as np

from ..control.controllers.avs import avs_param_size
from ..control.spatial_deployed import check_spatial_layout, spatial_controller_step, spatial_layout
from ..control.obstacles import obstacle_state
from ..control.reference import reference_input_ws
from ..control.spatial_step import LAW_CODES, USES_ESTIMATE, SpatialCtlWork, start_xm
from ..robot.spatial import SpatialKin
from ..robot.spatial_step import SpatialWork, new_work, pose_kinematics_into
from ..control.spatial_criterion import CriterionWork
from ..control.spatial_osc import OscWork
from ..control.qp_damper import DamperWork
from ..control.qp_solver import QpWork
from .controller import Controller, _array
from .._glossary import DEPLOY


class SpatialController(Controller):
    """A registered law for a spatial arm as a callable step; see :class:`avsc.Controller`.

    Build it with :meth:`avsc.Controller.from_scenario` (which returns this class for a spatial
    scene) or from its parts; call :meth:`reset` once, then :meth:`step` once per period.
    Only the pose task on 7-joint arms (one extended coordinate ``h``, ``n - 6 = 1``) so far; the
    simulator also runs ``robot.task = "position"`` and other ``k``.

    Parameters
    ----------
    kin : SpatialKin
        The arm's geometry (:class:`avsc.robot.spatial.SpatialKin`), ``n = 7`` joints, ``c`` capsules.
    crit : (7,) array
        Packed criterion (:func:`avsc.sim.models.criterion_row`).
    q_c, q_w : (n,) arrays
        Posture centres [rad] and weights [1/rad^2]
        (:func:`~avsc.control.spatial_criterion.posture_from_limits` of the joint ranges).
    obs_rad : (m,) array
        Sphere radii [m].
    obs_mask : (m, c) array
        1 where sphere ``j`` constrains capsule ``l``.
    path : (10,) array
        Packed desired position (:func:`avsc.control.reference.pack_path`).
    ref_model : (3,) array
        Reference model ``[a1, a2, b]`` (eq. 8).
    R_ref : (3, 3) array
        Desired (constant) end-effector orientation, a rotation matrix.
    law : int
        A code of :data:`~avsc.control.spatial_step.LAW_CODES` (0: the paper's law, 1: OSC,
        2: computed torque).
    ctrl_params : array
        The paper's law's packed parameters (:func:`avsc.sim.spatial_models.pack_law`).
    kappa0 : (8,) array
        ``kappa_hat(0)``.
    T : float
        Nominal control period [s].
    torque_limit : (n,) array, optional
        Rated torque limits [N m] (default: none).
    estimate : tuple, optional
        The baselines' estimated model, ``(est, keep_alive)`` of
        :func:`avsc.sim.spatial_models.estimated_model`; required by OSC and computed torque, ignored
        by the paper's law.
    obs_rows : (m, 19) array, optional
        The spheres' scenario motion (:func:`~avsc.control.obstacles.pack_obstacle`),
        used only by :meth:`reset` without obstacle states.
    start_desired : bool
        Start the reference model on the desired pose instead of on the measured state.
    max_gap : float
        Longest time between two calls [s] (default 1 s).

    Notes
    -----
    The hold is the planar one: a non-finite torque or rate from the law (or a division by
    zero) returns the last finite torque, zeroes the rates for that period and counts in
    :attr:`held_count`.  ``state()["u_last"]`` is that torque after the clip (the spatial step
    clips inside the compiled kernel, as the loop does).

    :meth:`step` is :meth:`avsc.Controller.step` with ``obs_pos, obs_vel`` of shape (m, 3)
    [m, m/s] (``m = 0``: shape (0, 3)).  Its torque [N m] (n,) is the law's, without gravity:
    the robot adds its own gravity compensation (its firmware), as the scenario's plant does.
    """

    dim = 3
    """Obstacle coordinates (3 for spatial arms)."""
    _step = staticmethod(spatial_controller_step)
    _zeroed = ("dkappa", "u_last", "tau", "cs.s", "cs.xs")

    def __init__(self, *, kin, crit, q_c, q_w, obs_rad, obs_mask, path, ref_model, R_ref, law, ctrl_params,
                 kappa0, T, torque_limit=None, estimate=None, obs_rows=None, start_desired=False, max_gap=1.0):
        if not isinstance(kin, SpatialKin):
            raise ValueError(f"kin: expected a SpatialKin, got {type(kin).__name__}")
        n = kin.j_axis.shape[0]
        if n != 7:
            raise ValueError(f"kin: the spatial controller needs 7 joints (one extended coordinate h); got {n}")
        obs_rad = np.ascontiguousarray(obs_rad, dtype=float).reshape(-1)
        m, c = obs_rad.shape[0], kin.cap_link.shape[0]
        self._sizes(n, m, T, max_gap)
        law = int(law)
        if law not in LAW_CODES.values():
            allowed = ", ".join(f"{c} ({nm})" for nm, c in LAW_CODES.items())
            raise ValueError(f"law: must be one of {allowed}; got {law}")
        if law in USES_ESTIMATE and estimate is None:
            raise ValueError("estimate: this law needs its estimated model (avsc.sim.spatial_models.estimated_model)")
        self.law = law
        model = {
            "kin": kin, "cp": ctrl_params, "crit": crit, "q_c": q_c, "q_w": q_w, "obs_rad": obs_rad,
            "omask": obs_mask, "path": path, "ref_model": ref_model, "R_ref": R_ref, "tau_max": torque_limit,
            "obs_rows": np.zeros((m, 19)) if obs_rows is None else obs_rows,
        }
        expected = {"cp": (avs_param_size(n),), "crit": (13,), "q_c": (n,), "q_w": (n,), "omask": (m, c),
                    "path": (10,), "ref_model": (3,), "R_ref": (3, 3), "tau_max": (n,), "obs_rows": (m, 19)}
        for name, shape in expected.items():
            if model[name] is None:
                continue
            a = np.asarray(model[name], dtype=float)
            if a.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
            model[name] = a
        if model["tau_max"] is None:
            model["tau_max"] = np.full(n, np.inf)
        # the baselines' estimated model: its arrays are MuJoCo's own (addresses in est.ptr); the paper's law
        # gets dummies
        i64 = np.int64
        if law in USES_ESTIMATE:
            est, alive = estimate
            self._est_alive = (est, alive)
        else:
            z = np.zeros(n)
            est = (0, 0, 0, z, z.copy(), np.zeros(1), z.copy(), np.zeros(n, i64), np.zeros(n, i64),
                   np.zeros(n, i64), np.zeros(3), z.copy())
            self._est_alive = (est,)
        model["est.gains"] = np.asarray(est[10], float)
        model["est.rowadr"], model["est.rownnz"], model["est.colind"] = (np.asarray(est[i], i64) for i in (7, 8, 9))
        for a in (*est[3:7], est[11]):
            if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous):
                raise ValueError("estimate: the estimated model's arrays must be C-contiguous float64")
        ptr = [est[0], est[1], est[2], *(a.__array_interface__["data"][0] for a in est[3:7]), est[5].size,
               est[11].__array_interface__["data"][0]]
        model["est.ptr"] = np.array(ptr, i64)
        model["law"] = np.array([law], i64)
        for name, shape in (("xm", (2 * n,)), ("kappa_hat", (8,)), ("dkappa", (8,)), ("u_last", (n,)),
                            ("clock", (3,)), ("tau", (n,)), ("rws", (10, 2 * n))):
            model[name] = np.zeros(shape)
        values = {**{"kin." + f: getattr(kin, f) for f in SpatialKin._fields},
                  **{name: a for name, a in model.items() if name != "kin"}}
        self._allocate(spatial_layout(model, n, m), check_spatial_layout, values)
        v = self._v
        fields = lambda p, nt: nt(*(v[p + f] for f in nt._fields))  # noqa: E731
        self._kin = fields("kin.", SpatialKin)
        self._sw = fields("sw.", SpatialWork)
        self._cw = fields("cw.", CriterionWork)
        qp = DamperWork(*(v["cs.qp." + f] for f in DamperWork._fields[:-1]), fields("cs.qp.qp.", QpWork))
        self._cs = SpatialCtlWork(*(v["cs." + f] for f in SpatialCtlWork._fields[:-2]), fields("cs.osc.", OscWork), qp)
        self._init_state(kappa0, start_desired, s=v["cs.s"], X=v["cs.xs"][:n], torque_limit=v["tau_max"])

    @classmethod
    @DEPLOY
    def from_scenario(cls, scenario, overrides=None, *, max_gap: float = 1.0) -> "SpatialController":
        """The scenario's law, with only the controller's side of :func:`avsc.sim.spatial_models.controller_side`.

        The arm file is loaded for its geometry, joint ranges and rated torque limits only; the
        plant (:func:`avsc.sim.spatial_loop.build_plant`: gravity compensation, payload) is never
        built.  OSC and computed torque get their estimated model
        (:func:`avsc.sim.spatial_models.estimated_model`).

        Parameters
        ----------
        scenario : Scenario, str or Path
            A spatial scenario, a built-in scene name (``"panda"``, ``"iiwa14"``) or the path of
            a scenario TOML file (:func:`avsc.scenario.as_scenario`).

        Raises
        ------
        ScenarioError
            One line: an unknown name, a file that does not load, a bad override, or a planar scene.
        """
        from ..robot.load import load_arm
        from ..scenario import ScenarioError
        from ..scenario import as_scenario
        from ..sim.spatial_models import controller_side, estimated_model

        sc = as_scenario(scenario, overrides)
        if not sc.robot.spatial:
            raise ScenarioError(f"robot.model: {sc.robot.model!r} is a planar arm; use avsc.Controller.from_scenario")
        rb = sc.robot
        if rb.task != "pose":
            raise ValueError(f'robot.task: avsc.Controller runs the pose task (7 joints) on spatial arms so far; '
                             f'got {rb.task!r}')
        arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                       capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
        cs = controller_side(sc, arm)
        n = arm.n
        del arm                                   # only its controller-side arrays are kept
        estimate = estimated_model(sc, n) if cs["law"] in USES_ESTIMATE else None
        return cls(kin=cs["kin"], crit=cs["crit"], q_c=cs["q_c"], q_w=cs["q_w"], obs_rad=cs["obs_rad"],
                   obs_mask=cs["omask"], path=cs["path"], ref_model=cs["ref_model"], R_ref=cs["R_ref"],
                   law=cs["law"], ctrl_params=cs["cp"], kappa0=cs["kappa0"], T=sc.simulation.control_period,
                   torque_limit=cs["tau_max"], estimate=estimate, obs_rows=cs["obs_rows"],
                   start_desired=cs["start_desired"], max_gap=max_gap)

    def end_effector_rotation(self, q=None) -> np.ndarray:
        """The end-effector orientation, a rotation matrix from its frame to the world frame.

        Parameters
        ----------
        q : (n,) array, optional
            Joint angles [rad].  Default: the ``q`` measured at the last :meth:`step` (at
            :meth:`reset` before the first step).

        Returns
        -------
        (3, 3) float array
            A new array ``R`` (MuJoCo's ``site_xmat`` or ``xmat`` of the end effector); its
            columns are the frame's axes in world coordinates.

        Raises
        ------
        ValueError
            In one line: a ``q`` of the wrong shape or not finite, or no :meth:`reset` yet.
        """
        if q is None:
            self._require_ready()
            return self._sw.R[self.n].copy()
        return self._pose(_array("q", q, self._shape_q))[1]

    # ------------------------------------------------------------- internals
    def _start_xm(self, t: float, q, dq, obs_pos, obs_vel) -> None:
        v = self._v
        obs_pos, obs_vel = self._obstacle_states(t, obs_pos, obs_vel, obstacle_state)
        start_xm(self._kin, v["crit"], v["q_c"], v["q_w"], v["obs_rad"], v["omask"], v["path"], v["R_ref"],
                 self._start_desired, t, q, dq, obs_pos, obs_vel, self._sw, self._cw, v["xm"])

    def _start_pose(self, q, dq) -> None:
        # the pose at q for end_effector() and end_effector_rotation() (the step recomputes all of sw)
        pose_kinematics_into(self._kin, q, dq, self._v["R_ref"], self._sw)
        self._X[:3] = self._sw.p[self.n]

    def _pose(self, q: np.ndarray):
        """End-effector position (3,) [m] and rotation (3, 3) at ``q``, on a work of their own."""
        if getattr(self, "_ee_work", None) is None:
            self._ee_work = new_work(self._kin)
        w = self._ee_work
        pose_kinematics_into(self._kin, q, np.zeros(self.n), self._v["R_ref"], w)
        return w.p[self.n].copy(), w.R[self.n].copy()

    def _forward(self, q: np.ndarray) -> np.ndarray:
        return self._pose(q)[0]

    def _r_at(self, t: float) -> None:
        cs = self._cs
        reference_input_ws(self._v["path"], self._v["ref_model"], t, cs.r, cs.Xd, cs.dXd, cs.ddXd)

    def _hold(self, t: float) -> int:
        """The planar fallback (whose clip leaves ``u_last``, clipped already here, unchanged), then ``r(t)``."""
        status = super()._hold(t)
        self._r_at(t)
        return status
