"""The plants ``avsc robot`` serves: the planar arm of ``avsc run`` and a spatial arm in MuJoCo.

Robot side only (the controller side, :mod:`avsc.deploy.drive`, never imports this
module).  Both plants have the same small interface, read by
:func:`avsc.deploy.robot.run_robot`:

``n, m, dim, T, n_steps``
    joints, obstacles, obstacle coordinates (2 or 3), control period [s], periods
    of the scenario's duration;
``q, dq``
    the true joint state (n,) [rad, rad/s], updated in place by ``advance``;
``torque_limit`` (n,) [N m], ``max_speed`` [rad/s]
    the rated torques (the applied torque is clipped to them) and the speed over
    which the run is reported ``"diverged"``;
``warm()``
    compile (or load) every kernel used per period;
``obstacles(t, opos, ovel)``
    the obstacles' true centres and velocities (m, dim) at ``t`` [s];
``advance(tau, opos)``
    integrate one control period with ``tau`` (n,) [N m] held (the obstacles at
    ``opos`` for the whole period, as in ``avsc run``);
``rows(t, q, dq, tau, o)``
    ``(columns, data)`` of ``trajectory.csv`` from the logged arrays, in the format
    of ``avsc run`` for that arm (NaN where the robot cannot know a column).
"""
from __future__ import annotations

import numpy as np

from .._glossary import DEPLOY


class PlanarPlant:
    """The planar arm of the scenario, integrated as :func:`avsc.simulate` integrates it (RK4).

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated planar scenario.
    """

    dim = 2

    def __init__(self, sc):
        from ..sim.models import build_models

        self.sc = sc
        self.md = md = build_models(sc)
        self.n, self.m, self.T, self.n_steps = md.n, md.m, md.T, md.n_steps
        self.q, self.dq = md.q0.copy(), md.dq0.copy()
        self.torque_limit = md.torque_limit
        self.max_speed = md.max_speed

    def warm(self) -> None:
        from ..robot.plant import rk4_step

        md = self.md
        qw, dqw = md.q0.copy(), md.dq0.copy()
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, qw, dqw, np.zeros(self.n),
                 self.T, md.substeps)
        self.obstacles(0.0, np.empty((self.m, 2)), np.empty((self.m, 2)))

    def obstacles(self, t: float, opos: np.ndarray, ovel: np.ndarray) -> None:
        from ..control.obstacles import obstacle_state

        for j in range(self.m):
            obstacle_state(self.md.obs_rows[j], t, opos[j], ovel[j])

    def advance(self, tau: np.ndarray, opos: np.ndarray) -> None:
        from ..robot.plant import rk4_step

        md = self.md
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, self.q, self.dq, tau, self.T,
                 md.substeps)

    def rows(self, t, q, dq, tau, o):
        from .runlog import build_rows

        return build_rows(self.sc, t, q, dq, tau, o)


@DEPLOY
class SpatialPlant:
    """A spatial arm in MuJoCo, built and stepped as :func:`avsc.sim.spatial_loop.simulate_spatial` does.

    The model is :func:`avsc.sim.spatial_loop.build_plant`'s: torque motors, the
    firmware's gravity compensation on the arm's own bodies (``plant.gravity_compensation``),
    the unknown payload, the obstacles as mocap spheres.  ``mj_step`` runs
    ``plant_substeps`` times per period with the torque in ``ctrl`` and the spheres at
    their period-start positions.
    """

    dim = 3

    def __init__(self, sc):
        import mujoco

        from ..control.obstacles import pack_obstacles
        from ..robot.load import arm_of
        from ..robot.spatial_step import start_orientation
        from ..sim.spatial_loop import build_plant

        self.sc, self._mj = sc, mujoco
        rb = sc.robot
        self.arm = arm = arm_of(rb)
        self.n, self.m = arm.n, len(sc.obstacles)
        sim = sc.simulation
        self.T, self.n_steps, self.substeps = sim.control_period, sim.n_steps, int(sim.plant_substeps)
        self.model, self.data = build_plant(sc, arm)
        d = self.data
        d.qpos[:], d.qvel[:] = np.asarray(rb.q0, float), np.asarray(rb.dq0, float)
        mujoco.mj_forward(self.model, d)
        self.q, self.dq = d.qpos, d.qvel  # views: advance() updates them
        # the motors' limits, or the lower ones of robot.torque_limits, as the spatial loop applies them
        lim = np.asarray(arm.tau_max, float)
        self.torque_limit = np.minimum(lim, rb.torque_limits) if rb.torque_limits else lim
        self.max_speed = sim.max_joint_speed
        self.obs_rows = pack_obstacles(sc.obstacles)
        self.R_ref = start_orientation(arm.kin, rb.q0)  # the start orientation, as the spatial loop takes it

    def warm(self) -> None:
        self.obstacles(0.0, np.empty((self.m, 3)), np.empty((self.m, 3)))

    def obstacles(self, t: float, opos: np.ndarray, ovel: np.ndarray) -> None:
        from ..control.obstacles import obstacle_state

        for j in range(self.m):
            obstacle_state(self.obs_rows[j], t, opos[j], ovel[j])

    def advance(self, tau: np.ndarray, opos: np.ndarray) -> None:
        d = self.data
        d.ctrl[:] = tau
        if self.m:
            d.mocap_pos[:] = opos
        for _ in range(self.substeps):
            self._mj.mj_step(self.model, d)

    def rows(self, t, q, dq, tau, o):
        from .runlog import build_spatial_rows

        return build_spatial_rows(self.sc, self.arm.kin, self.R_ref, t, q, dq, tau, o)


def plant_for(sc):
    """The plant :func:`avsc.deploy.robot.run_robot` serves for ``sc``: :class:`SpatialPlant` or :class:`PlanarPlant`.

    Parameters
    ----------
    sc : Scenario
        The resolved scenario; a spatial ``robot.model`` gives the MuJoCo plant.
    """
    return SpatialPlant(sc) if sc.robot.spatial else PlanarPlant(sc)
