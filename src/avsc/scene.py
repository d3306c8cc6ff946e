"""A scene's plant, obstacle motion and model file, for a loop that is not avsc's.

:class:`avsc.Controller` is the control law alone; a user's own loop also needs what the
simulator builds around it.  These are the simulator's own builders, as public API:

* :func:`obstacle_states` and :class:`ObstacleMotion`: the obstacles' centres and
  velocities at time ``t``, as the simulator moves them (the "measurement" of a simulated loop);
* :func:`mujoco_plant`: the scene's MuJoCo model and data, built as the simulator builds
  them (for a spatial arm: torque motors, the firmware's gravity compensation, the payload,
  the obstacles as mocap spheres);
* :func:`plant`: the scene's plant as an object with ``q, dq`` and ``advance(tau, opos)``
  (the planar arm's RK4 or the spatial arm in MuJoCo), the one ``avsc robot`` serves;
* :func:`model_file`: the arm's resolved MJCF or URDF file.

Every function takes a :class:`~avsc.scenario.Scenario`, a built-in scene name or the path
of a scenario TOML file (:func:`~avsc.scenario.as_scenario`).

Gravity compensation in MuJoCo.  A body's ``gravcomp`` must be set on the model
*specification* (``mujoco.MjSpec``, or ``gravcomp="1"`` in the MJCF) before it is compiled.
Setting ``model.body_gravcomp`` on a compiled ``MjModel`` is silently ignored: MuJoCo
counts the bodies with gravity compensation (``model.ngravcomp``) when it compiles and skips
the compensation when that count is 0.  :func:`mujoco_plant` sets it on the spec, on the
arm's own bodies only (not on the payload), when ``plant.gravity_compensation`` is on.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .scenario import ScenarioError, as_scenario
from ._glossary import ARM


def model_file(scenario) -> Path:
    """The arm's model file (MJCF or URDF) that the simulator loads, as an absolute path.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A spatial scene (``robot.model`` a built-in arm or a file); see :func:`~avsc.scenario.as_scenario`.

    Returns
    -------
    Path
        The built-in arm's MJCF inside the installed package (``panda``, ``iiwa14``), or the
        scenario's own file, resolved.

    Raises
    ------
    ScenarioError
        For a planar arm (``robot.model = "planar"``), which has no model file.
    """
    sc = as_scenario(scenario)
    model = sc.robot.model
    if not sc.robot.spatial:
        raise ScenarioError(f'robot.model: {model!r} is a planar arm, which has no model file '
                            "(mujoco_plant() builds its MJCF)")
    from .robot.load import BUILTIN, builtin_path

    return builtin_path(model) if model in BUILTIN else Path(model).expanduser().resolve()


@ARM
def mujoco_plant(scenario):
    """The scene's MuJoCo plant, built as :func:`avsc.simulate` builds it, at the start state.

    Spatial arms: the arm's file with one torque motor per controlled joint, the firmware's
    gravity compensation (``gravcomp = 1`` on the arm's bodies, set on the spec before
    compiling, when ``plant.gravity_compensation`` is on), the payload
    (``robot.payload_mass`` [kg] at the end effector, not compensated) and one mocap sphere per
    obstacle (``data.mocap_pos``, contact only with ``plant.obstacle_contact``).  Planar arms:
    the MJCF of ``plant.engine = "mujoco"`` (joint damping for the viscous friction).  The time
    step is ``simulation.control_period / plant_substeps``: call ``mujoco.mj_step``
    ``plant_substeps`` times per control period with the torque [N m] in ``data.ctrl``.

    Returns
    -------
    model : mujoco.MjModel
        The plant (``nq = nv = nu = n``).
    data : mujoco.MjData
        Its data at ``robot.q0`` [rad], ``robot.dq0`` [rad/s], after ``mj_forward``.

    Raises
    ------
    ScenarioError
        One line: MuJoCo is missing, or a planar arm with Coulomb friction (which MuJoCo
        has no element for; the simulator adds it by a callback).
    """
    sc = as_scenario(scenario)
    try:
        import mujoco
    except ImportError:
        raise ScenarioError("robot.model: the MuJoCo plant needs MuJoCo (pip install 'avsc[mujoco]')") from None
    rb = sc.robot
    if rb.spatial:
        from .robot.load import arm_of
        from .sim.spatial_loop import build_plant

        arm = arm_of(rb)
        model, data = build_plant(sc, arm)
    else:
        if any(f > 0.0 for f in rb.coulomb_friction):
            raise ScenarioError("robot.coulomb_friction: MuJoCo has no element for the smooth Coulomb friction; "
                                "the planar MuJoCo plant needs robot.coulomb_friction = 0 (or use plant())")
        from .sim.engines.mujoco_plant import build_model

        model, data, _xml = build_model(sc)
    data.qpos[:], data.qvel[:] = np.asarray(rb.q0, float), np.asarray(rb.dq0, float)
    mujoco.mj_forward(model, data)
    return model, data


@ARM
def plant(scenario):
    """The scene's plant as an object, integrated as :func:`avsc.simulate` integrates it.

    The object has ``n``, ``m``, ``dim``, ``T`` [s], ``n_steps``; ``q, dq`` (n,), the true
    joint state [rad, rad/s], updated in place; ``obstacles(t, opos, ovel)``, the obstacles'
    states (m, dim) at ``t`` [s], in place; and ``advance(tau, opos)``, one control period with
    the torque ``tau`` (n,) [N m] held and the obstacles at ``opos``.  A planar arm is the
    built-in RK4 plant (:class:`avsc.deploy.plants.PlanarPlant`), a spatial arm the MuJoCo
    plant of :func:`mujoco_plant` (:class:`avsc.deploy.plants.SpatialPlant`, with its
    ``model`` and ``data``).

    Returns
    -------
    PlanarPlant or SpatialPlant
    """
    from .deploy.plants import plant_for

    return plant_for(as_scenario(scenario))


class ObstacleMotion:
    """The obstacles' scenario motion: their centres [m] and velocities [m/s] at any time.

    The same compiled motion the simulator evaluates once per control period (the planar
    motions of :func:`avsc.control.obstacles.obstacle_state`).

    Parameters
    ----------
    scenario : Scenario, str or Path
        See :func:`~avsc.scenario.as_scenario`.

    Attributes
    ----------
    m : int
        Number of obstacles.
    dim : int
        Coordinates per obstacle: 2 for a planar arm, 3 for a spatial one.
    """

    def __init__(self, scenario):
        sc = as_scenario(scenario)
        self.m = len(sc.obstacles)
        from .control.obstacles import obstacle_state, pack_obstacles

        self.dim = 3 if sc.robot.spatial else 2
        self._state = obstacle_state
        self._rows = pack_obstacles(sc.obstacles)

    @ARM
    def __call__(self, t: float, pos: Optional[np.ndarray] = None, vel: Optional[np.ndarray] = None):
        """The obstacles' states at ``t``.

        Parameters
        ----------
        pos, vel : (m, dim) float64 arrays, optional
            Filled in place when given (nothing is allocated then: for a real-time loop);
            new arrays otherwise.

        Returns
        -------
        pos : (m, dim) array
            Centres [m].
        vel : (m, dim) array
            Velocities [m/s].
        """
        shape = (self.m, self.dim)
        pos = np.empty(shape) if pos is None else pos
        vel = np.empty(shape) if vel is None else vel
        for a, name in ((pos, "pos"), (vel, "vel")):
            if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64):
                raise ValueError(f"{name}: expected a float64 array of shape {shape}, got "
                                 f"{getattr(a, 'shape', type(a).__name__)}")
        t = float(t)
        for j in range(self.m):
            self._state(self._rows[j], t, pos[j], vel[j])
        return pos, vel


@ARM
def obstacle_states(scenario, t: float):
    """The obstacles' centres [m] and velocities [m/s] at time ``t``, as the simulator moves them.

    For many calls (a loop), build :class:`ObstacleMotion` once and call it.

    Returns
    -------
    pos : (m, dim) array
        Centres [m] (``dim`` 2 for a planar arm, 3 for a spatial one).
    vel : (m, dim) array
        Velocities [m/s].
    """
    return ObstacleMotion(scenario)(t)
