"""``avsc.Controller``: the control law outside the simulator, one call per control period (planar and spatial arms).

A :class:`Controller` holds only what a controller may know: the arm's
kinematics (link lengths), the criterion, the obstacles' radii and link masks
(and their scenario motion, used only when :meth:`Controller.reset` is given
no obstacle states), the desired path and reference model, the law's gains,
the rated torque limits and, for the model-based baselines, the *estimated*
model of ``[estimate]``.  It never sees the plant.

Each :meth:`Controller.step` runs, in one compiled call and without
allocating, the same kernels as :func:`avsc.simulate` (:mod:`avsc.control.step`,
run by :func:`avsc.control.deployed.controller_step`):

1. the reference model (RK4, eq. 8) and ``kappa_hat`` (Euler, eq. 16, clamped
   at 0) advance from the previous call's time to ``t``, with the rates of the
   previous call held (zero-order hold of the adaptation);
2. ``X, Xdot, Je`` (eqs. 1-3) from the measured ``q, dq`` and obstacle states;
3. the law (e.g. (13)-(16)) gives the torque, clipped to the torque limits.

The torque is meant to be applied and held until the next call (zero-order
hold).  Called at ``t = k T`` with the scenario's measurements it reproduces
``avsc run`` (``tests/test_controller.py``).

This module sits beside the simulator, not inside ``avsc.control``, only because
:meth:`Controller.from_scenario` packs the scenario with :func:`avsc.sim.models.build_models`
(of whose arrays it keeps the controller's side); it imports no plant.

Spatial arms.  :meth:`Controller.from_scenario` on a spatial scene (``panda``, ``iiwa14``,
any MJCF/URDF arm) returns a :class:`~avsc.deploy.spatial_controller.SpatialController`:
the same contract (``reset``, ``step``, ``state``/``set_state``, the hold, the refusals),
with obstacles of shape (m, 3), one compiled call of
:func:`avsc.control.spatial_deployed.spatial_controller_step` running the spatial loop's
own :func:`avsc.control.spatial_step.spatial_control_step` (the paper's law or OSC on its
estimated model).  There the arm's gravity compensation is the robot's firmware
(``plant.gravity_compensation``), not the controller's: the robot adds it to the torque
returned.  Tested against ``avsc run`` in ``tests/test_controller_spatial.py``.
"""
from __future__ import annotations

import math

import numpy as np

from ..control.buffers import pack, views
from ..control.deployed import BAD_INPUT, STEP_HELD, buffer_layout, check_layout, controller_step, measured_xm
from ..control.obstacles import obstacle_state
from ..control.reference import desired, reference_input_into
from .._glossary import DEPLOY


def _array(name: str, value, shape: tuple) -> np.ndarray:
    a = np.ascontiguousarray(value, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: non-finite value")
    return a


class Controller:
    """A registered control law as a callable step, for a user's own loop or a robot.

    Build it with :meth:`from_scenario` (or from its parts, see ``__init__``), call
    :meth:`reset` once, then :meth:`step` once per control period.

    Parameters
    ----------
    L : (n,) array
        Link lengths [m] (planar kinematics).
    crit : (13,) array
        Packed criterion ``[c k_q, c k_obstacle, d0, barrier_power, h_normalize, h_feed_limit,
        h_normalize_exact, safety_range, safety_task, safety_h, damper_force, damper_damping, damper_range]``
        (:func:`avsc.sim.models.criterion_row`; a (10,) row reads as no clearance dampers,
        a (7,) row as no safety weights, a (3,) row reads as power 3,
        no normalisation, a (5,) row as no feed limit).
    obs_rad : (m,) array
        Obstacle radii [m].
    obs_mask : (m, n) array
        1 where obstacle ``j`` constrains link ``i``.
    path : (10,) array
        Packed desired path (:mod:`avsc.control.reference`).
    ref_model : (3,) array
        Reference model ``[a1, a2, b]`` (eq. 8).
    ctrl_code : int
        Dispatch code of the law (:data:`avsc.control.controllers.CONTROLLERS`).
    ctrl_params : array
        The law's packed parameters.
    kappa0 : (8,) array
        ``kappa_hat(0)``.
    T : float
        Nominal control period [s].
    torque_limit : (n,) array, optional
        Rated torque limits [N m]; the torque is clipped to ``[-limit, limit]`` (default: none).
    est_dyn, est_aux : arrays, optional
        The estimated model of the model-based laws ((n, 4) links, ``[g, visc...]``).
    obs_rows : (m, 19) array, optional
        The obstacles' scenario motion, used only by :meth:`reset` without obstacle states.
    start_desired : bool
        Start the reference model on the desired path (``reference.start = "desired"``)
        instead of on the measured state.
    max_gap : float
        Longest time between two calls [s] (default 1 s); a longer one is refused (call :meth:`reset`).
    """

    dim = 2
    """Obstacle coordinates (2 for planar arms)."""
    _step = staticmethod(controller_step)
    """The compiled period on the buffers ``(fb, ib, t, q, dq, obs_pos, obs_vel)``, returning a status code."""
    _zeroed = ("dkappa", "s", "u_last", "tau")
    """The buffer entries :meth:`reset` zeroes."""

    def __init__(self, *, L, crit, obs_rad, obs_mask, path, ref_model, ctrl_code, ctrl_params, kappa0, T,
                 torque_limit=None, est_dyn=None, est_aux=None, obs_rows=None, start_desired=False, max_gap=1.0):
        L = np.ascontiguousarray(L, dtype=float).reshape(-1)
        n = L.shape[0]
        obs_rad = np.ascontiguousarray(obs_rad, dtype=float).reshape(-1)
        m = obs_rad.shape[0]
        self._sizes(n, m, T, max_gap)
        crit = np.ascontiguousarray(crit, dtype=float).reshape(-1)
        if crit.size not in (3, 5, 7, 10, 13):
            raise ValueError(f"crit: expected shape (13,) (or (10,), (7,), (5,), (3,)), got {np.shape(crit)}")
        model = {
            "L": L,
            "crit": crit,
            "params": np.ascontiguousarray(ctrl_params, dtype=float).reshape(-1),
            "est_dyn": np.zeros((n, 4)) if est_dyn is None else est_dyn,
            "est_aux": np.zeros(1 + n) if est_aux is None else est_aux,
            "obs_rows": np.zeros((m, 19)) if obs_rows is None else obs_rows,
            "obs_rad": obs_rad,
            "obs_mask": obs_mask,
            "path": path,
            "ref_model": ref_model,
        }
        expected = {"est_dyn": (n, 4), "est_aux": (1 + n,), "obs_rows": (m, 19), "obs_mask": (m, n), "path": (10,),
                    "ref_model": (3,)}
        for name, shape in expected.items():
            if np.shape(model[name]) != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {np.shape(model[name])}")
        self._allocate(buffer_layout(n, m, model), check_layout,
                       {**model, "torque_limit": torque_limit, "law": [int(ctrl_code)]})
        v = self._v
        if torque_limit is None:
            v["torque_limit"][:] = np.inf
        self._init_state(kappa0, start_desired, s=v["s"], X=v["X"], torque_limit=v["torque_limit"])

    @classmethod
    @DEPLOY
    def from_scenario(cls, scenario, overrides=None, *, max_gap: float = 1.0) -> "Controller":
        """The scenario's law, with only the controller-side arrays of :func:`avsc.sim.models.build_models`.

        Never the plant's parameters (``plant_*``); model-based laws get the estimated model.
        A spatial scene (``robot.model`` an arm file) gives a
        :class:`~avsc.deploy.spatial_controller.SpatialController`, whose obstacles are (m, 3).

        Parameters
        ----------
        scenario : Scenario, str or Path
            A validated scenario, a built-in scene name (``"paper"``, ``"panda"``) or the path
            of a scenario TOML file (:func:`avsc.scenario.as_scenario`).

        Raises
        ------
        ScenarioError
            One line: an unknown name, a file that does not load, a bad override.
        """
        from ..scenario import as_scenario

        sc = as_scenario(scenario, overrides)
        if sc.robot.spatial:
            from .spatial_controller import SpatialController

            return SpatialController.from_scenario(sc, max_gap=max_gap)
        from ..sim.models import build_models

        md = build_models(sc)
        return cls(
            L=md.L, crit=md.crit, obs_rad=md.obs_rad, obs_mask=md.obs_mask, path=md.path, ref_model=md.ref_model,
            ctrl_code=md.ctrl_code, ctrl_params=md.ctrl_params, kappa0=md.kappa0, T=md.T,
            torque_limit=md.torque_limit, est_dyn=md.est_dyn, est_aux=md.est_aux, obs_rows=md.obs_rows,
            start_desired=md.ref_start_desired, max_gap=max_gap,
        )

    # ----------------------------------------------------------------- state
    def reset(self, q, dq, t: float = 0.0, obs_pos=None, obs_vel=None) -> None:
        """Start at time ``t`` [s] from the measured ``q`` (n,) [rad] and ``dq`` (n,) [rad/s].

        ``kappa_hat`` returns to ``kappa_hat(0)``, the held torque to zero and the
        reference model starts on the desired path (or pose) or on the measured extended
        state (``reference.start``); the latter needs the obstacle states
        ``obs_pos, obs_vel`` (m, dim) [m, m/s], taken from the scenario's obstacle
        motion at ``t`` when not given.  On a spatial arm the desired orientation stays
        ``R_ref`` (the scenario's start orientation).
        """
        t = self._time(t)
        q = _array("q", q, self._shape_q)
        dq = _array("dq", dq, self._shape_q)
        self._start_xm(t, q, dq, obs_pos, obs_vel)
        v = self._v
        v["kappa_hat"][:] = self._kappa0
        for name in self._zeroed:
            v[name][...] = 0.0
        self._start_pose(q, dq)
        self._clock[2] = 0.0
        self._resume(t)

    def state(self) -> dict:
        """The controller's state as plain arrays, for :meth:`set_state`.

        Keys: ``t`` (1,) [s], time of the last call; ``xm`` (2n,) reference-model
        state ``[Xm; Xm']``; ``kappa_hat`` (8,); ``dkappa`` (8,), the rates held
        until the next call; ``u_last`` (n,) [N m], the last finite torque before clipping.
        """
        self._require_ready()
        v = self._v
        return {"t": self._clock[:1].copy(), **{k: v[k].copy() for k in ("xm", "kappa_hat", "dkappa", "u_last")}}

    def set_state(self, state: dict) -> None:
        """Restore a state returned by :meth:`state` (the run goes on as if never stopped)."""
        n = self.n
        t = _array("t", state["t"], (1,))
        new = {k: _array(k, state[k], shp) for k, shp in
               (("xm", (2 * n,)), ("kappa_hat", (8,)), ("dkappa", (8,)), ("u_last", (n,)))}
        for k, a in new.items():
            self._v[k][:] = a
        self._resume(float(t[0]))

    @property
    def held_count(self) -> int:
        """Steps since :meth:`reset` whose law gave a non-finite value (the last finite torque was returned)."""
        return int(self._clock[2])

    @property
    def torque_limit(self) -> np.ndarray:
        """The limits (n,) [N m] the torque is clipped to (the rated torques; inf: none); a copy."""
        return self._tlim.copy()

    @property
    def s(self) -> np.ndarray:
        """The switching vector (n,) of the last step (zero for laws without one, e.g. OSC); a view."""
        return self._s

    @property
    def xm(self) -> np.ndarray:
        """The reference-model state ``[Xm; Xm']`` (2n,) at the last call; a view."""
        return self._v["xm"]

    @property
    def kappa_hat(self) -> np.ndarray:
        """The adaptive gains (8,) used by the last step; a view."""
        return self._v["kappa_hat"]

    @property
    def X(self) -> np.ndarray:
        """The measured extended position (n,) of the last step; a view.

        ``[x; h]`` on a planar arm, ``[p; r; h]`` [m, rad, J m^3/rad] on a spatial one.
        """
        return self._X

    def end_effector(self, q=None) -> np.ndarray:
        """The end-effector position [m] in the base frame, from the controller's kinematics.

        Parameters
        ----------
        q : (n,) array, optional
            Joint angles [rad].  Default: the ``q`` measured at the last :meth:`step` (at
            :meth:`reset` before the first step; after :meth:`set_state`, which holds no
            ``q``, give it until the next step), with nothing computed again.

        Returns
        -------
        (dim,) float array
            A new array: ``(2,)`` ``[x, y]`` for a planar arm (the ``x`` of ``X = [x; h]``),
            ``(3,)`` for a spatial arm (its end-effector site or body).

        Raises
        ------
        ValueError
            In one line: a ``q`` of the wrong shape or not finite, or no :meth:`reset` yet.
        """
        if q is None:
            self._require_ready()
            return self.X[: self.dim].copy()
        return self._forward(_array("q", q, self._shape_q))

    def _forward(self, q: np.ndarray) -> np.ndarray:
        """The end-effector position (2,) [m] at ``q`` (n,) [rad] (planar kinematics)."""
        from ..robot.kinematics import end_effector

        return end_effector(self._v["L"], q)

    # ------------------------------------------------------------------ step
    def step(self, t: float, q, dq, obs_pos, obs_vel) -> np.ndarray:
        """The torque to apply from ``t`` until the next call (zero-order hold).

        Parameters
        ----------
        t : float
            Sampling time [s] of the measurements; never before the previous call,
            at most ``max_gap`` after it.  Calls ``T`` apart reproduce the simulator;
            other gaps are integrated in sub-steps no longer than ``T``.
        q, dq : (n,) float64 arrays
            Measured joint positions [rad] and rates [rad/s].
        obs_pos, obs_vel : (m, 2) float64 arrays
            Measured obstacle centres [m] and velocities [m/s] (``m = 0``: shape (0, 2)).
            Anything else (lists, other dtypes, read-only or strided arrays) is
            converted first, which allocates: pass writable C-contiguous float64
            arrays in a real-time loop.

        Returns
        -------
        (n,) float array
            Torque [N m], clipped to the torque limits.  The same array every call
            (overwritten by the next one): copy it to keep it.  It is always finite:
            if the law yields a non-finite torque or rate, the last finite torque is
            returned (zero before any), the rates are zeroed for this period and
            :attr:`held_count` grows; so also when the law divides by zero (a
            degenerate geometry, e.g. an obstacle centre exactly on a joint).

        Raises
        ------
        ValueError
            In one line, before anything changes: wrong shape, non-finite value,
            time before the previous call or more than ``max_gap`` after it, or no :meth:`reset` yet.
        """
        if not self._ready:
            self._require_ready()
        t = float(t)
        t_prev = self._clock[0]
        if not (t >= t_prev):
            raise ValueError(f"t: {t!r} is before the previous call's time {t_prev!r}")
        if t - t_prev > self.max_gap:
            raise ValueError(f"t: {t - t_prev:.6g} s since the previous call exceeds max_gap = {self.max_gap:g} s; "
                             "call reset()")
        q, dq, obs_pos, obs_vel = self._checked(q, dq, obs_pos, obs_vel)
        try:
            code = self._step(self._fb, self._ib, t, q, dq, obs_pos, obs_vel)
        except ZeroDivisionError:  # a degenerate geometry (e.g. an obstacle centre on a link's axis end)
            code = self._hold(t)
        if 0 < code < STEP_HELD:
            raise ValueError(f"{BAD_INPUT[code]}: non-finite value")
        return self._tau

    # ------------------------------------------------------------- internals
    def _sizes(self, n: int, m: int, T: float, max_gap: float) -> None:
        """``n`` joints, ``m`` obstacles, the period ``T`` [s] (checked) and the longest gap [s]."""
        if not (math.isfinite(T) and T > 0.0):
            raise ValueError(f"T: must be a positive period [s]; got {T}")
        self.n, self.m, self.T, self.max_gap = n, m, float(T), float(max_gap)

    def _allocate(self, layout, check, values: dict) -> None:
        """The buffers of ``layout`` (:func:`avsc.control.buffers.pack`), filled and checked.

        ``values`` maps names of the layout to arrays of their size (``None``: left zero);
        ``check(fb, ib, layout)`` is the arm's guard of its carve.
        """
        self._layout = layout
        self._fb, self._ib = pack(layout)
        self._v = v = views(self._fb, self._ib, layout)
        for name, value in values.items():
            if value is None:
                continue
            a = np.asarray(value, dtype=v[name].dtype)
            if a.size != v[name].size:
                raise ValueError(f"{name}: expected shape {v[name].shape}, got {a.shape}")
            v[name][...] = a.reshape(v[name].shape)
        check(self._fb, self._ib, layout)

    def _init_state(self, kappa0, start_desired, *, s, X, torque_limit) -> None:
        """The end of ``__init__`` (planar and spatial): ``kappa_hat(0)`` (8,), the start rule,
        the clock ``[t, T, held]`` in the buffer, the expected input shapes and the views ``s``,
        ``X`` (n,) and ``torque_limit`` (n,) [N m] of the properties; not ready until :meth:`reset`."""
        self._kappa0 = np.array(kappa0, dtype=float).reshape(8)
        self._start_desired = bool(start_desired)
        self._v["clock"][:] = [0.0, self.T, 0.0]
        self._tau = self._v["tau"]
        self._clock = self._v["clock"]
        self._shape_q = (self.n,)
        self._shape_o = (self.m, self.dim)
        self._s, self._X, self._tlim = s, X, torque_limit
        self._ready = False

    def _start_xm(self, t: float, q, dq, obs_pos, obs_vel) -> None:
        """The reference model's start ``xm`` (2n,) at ``t`` [s]: on the desired path or on the measured state."""
        v = self._v
        xm, path = v["xm"], v["path"]
        if self._start_desired:
            Xd, dXd, _ = desired(path, t, self.n)
            xm[: self.n], xm[self.n:] = Xd[0], dXd[0]
        else:
            obs_pos, obs_vel = self._obstacle_states(t, obs_pos, obs_vel, obstacle_state)
            xm[:] = measured_xm(v["L"].copy(), q, dq, obs_pos, obs_vel, v["obs_rad"].copy(), v["obs_mask"].copy(),
                                 v["crit"].copy())

    def _start_pose(self, q, dq) -> None:
        """What :meth:`end_effector` reads before the first step, at ``q`` (n,) [rad]."""
        self._X[: self.dim] = self._forward(q)

    def _obstacle_states(self, t: float, obs_pos, obs_vel, state):
        """The obstacle positions and velocities (m, dim) [m, m/s] for :meth:`reset`, checked.

        When either is not given, both come from the scenario's motion rows at ``t`` [s]
        through ``state(row, t, pos_out, vel_out)`` (one row a obstacle).
        """
        if obs_pos is None or obs_vel is None:
            obs_pos, obs_vel = np.zeros(self._shape_o), np.zeros(self._shape_o)
            for j in range(self.m):
                state(self._v["obs_rows"][j].copy(), t, obs_pos[j], obs_vel[j])
        return _array("obs_pos", obs_pos, self._shape_o), _array("obs_vel", obs_vel, self._shape_o)

    def _resume(self, t: float) -> None:
        """Take ``t`` [s] as the last call's time, with its reference input; ready to step."""
        self._clock[0] = t
        self._r_at(t)
        self._ready = True

    def _r_at(self, t: float) -> None:
        """The reference input ``r`` (eq. 8) at ``t``, read by the next step."""
        v = self._v
        reference_input_into(v["path"].copy(), v["ref_model"].copy(), t, v["ws.r"])

    def _hold(self, t: float) -> int:
        """The step's fallback when the law raised: the last finite torque (clipped), rates zeroed."""
        v = self._v
        v["dkappa"][:] = 0.0
        np.clip(v["u_last"], -self._tlim, self._tlim, out=self._tau)
        self._clock[0] = t
        self._clock[2] += 1.0
        return STEP_HELD

    def _checked(self, q, dq, obs_pos, obs_vel):
        out = []
        for name, a, shape in (("q", q, self._shape_q), ("dq", dq, self._shape_q),
                               ("obs_pos", obs_pos, self._shape_o), ("obs_vel", obs_vel, self._shape_o)):
            if type(a) is not np.ndarray or a.dtype != np.float64 or not (a.flags.c_contiguous and a.flags.writeable):
                a = np.ascontiguousarray(a, dtype=float)
            if a.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
            out.append(a)
        return out

    def _time(self, t) -> float:
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t: must be finite; got {t}")
        return t

    def _require_ready(self) -> None:
        if not self._ready:
            raise ValueError("Controller: call reset(q, dq, t) before step() or state()")
