"""The scenario's arm as a MuJoCo model (MJCF text), for the ``mujoco`` plant and the 3-D view.

This module writes text only; it does not import MuJoCo.

The model is the arm of :mod:`avsc.robot.plant`, written in MuJoCo's terms:

* link ``i`` is a body with a hinge joint about ``z`` at its base; the body
  frame's ``x`` axis runs along the link, the next link's body sits at
  ``(L_i, 0, 0)``; the centre of mass is at ``(c_i, 0, 0)`` with mass
  ``m_i`` and rotational inertia ``I_i`` about ``z`` (``diaginertia = I_i I_i
  I_i``: only ``Izz`` acts in planar motion, and equal values satisfy
  MuJoCo's triangle inequality);
* gravity ``(0, -g, 0)``;
* viscous friction ``b_i`` is the joint's ``damping`` (a passive force
  ``-b_i dq_i``, explicit under RK4);
* the smooth Coulomb friction ``-f_i tanh(dq_i / v_c)`` has no MuJoCo
  equivalent (MuJoCo's ``frictionloss`` is a dry-friction constraint, a
  different model), so it is not in the MJCF: the ``mujoco`` plant adds it
  as a generalised force through MuJoCo's passive-force callback, evaluated
  at every RK4 stage (:mod:`avsc.sim.engines.mujoco_plant`);
* the actuators are motors with ``gear = 1`` on every joint, with
  ``forcerange = +-torque_limits`` when limits are given;
* the payload is a point mass in a jointless child body of the last link at
  its tip, so MuJoCo's composite inertia of the last link equals the merged
  link of :func:`avsc.sim.models.link_table`;
* every obstacle is a mocap body carrying a cylinder of its radius along
  ``z``; with ``plant.obstacle_contact`` false (the default) no geom takes
  part in collisions and contact is disabled;
* integrator ``RK4`` with ``timestep = control_period / plant_substeps``; the
  automatic reset on bad numbers is disabled, so a diverging run shows up in
  the state as it does on the built-in plant.

The capsules of the links (radius ``plant.link_radius``), the lights and the
camera are for the 3-D view (and for contact when asked); with
``inertiafromgeom = "false"`` the geoms carry no mass.
"""
from __future__ import annotations

import numpy as np

from ..control.obstacles import obstacle_state, pack_obstacle
from ..scenario import Scenario, ScenarioError
from .._glossary import SPATIAL

MJ_MINVAL = 1e-15
"""MuJoCo's ``mjMINVAL``: the smallest mass and inertia it accepts for a moving body."""

_LINK_RGBA = "0.25 0.45 0.75 1"
_OBSTACLE_RGBA = "0.85 0.3 0.25 0.8"
_PAYLOAD_RGBA = "0.95 0.75 0.2 1"


def _f(x: float) -> str:
    """A float as MJCF text that reads back to the same double."""
    return repr(float(x))


@SPATIAL
def check_representable(sc: Scenario) -> None:
    """Refuse a scenario that MuJoCo cannot represent, with a one-line :class:`ScenarioError`.

    MuJoCo rejects a moving body whose mass or any principal inertia is below
    ``mjMINVAL`` = 1e-15, so a link with ``link_inertias[i] = 0`` (a point mass,
    which the built-in plant accepts) cannot be simulated on MuJoCo.
    """
    rb = sc.robot
    for key in ("link_masses", "link_inertias"):
        for i, v in enumerate(getattr(rb, key)):
            if v < MJ_MINVAL:
                raise ScenarioError(
                    f"robot.{key}[{i}]: MuJoCo (plant.engine = \"mujoco\") needs every link's mass and inertia "
                    f">= {MJ_MINVAL:g}; got {v:g} (use plant.engine = \"builtin\")"
                )


def arm_mjcf(sc: Scenario) -> str:
    """MJCF text of the scenario's arm, obstacles and actuators.

    Parameters
    ----------
    sc : Scenario
        A validated scenario; its ``[robot]``, ``[[obstacles]]``, ``[simulation]``
        and ``[plant]`` tables are used (see the module docstring).

    Returns
    -------
    str
        An MJCF document.  Names: joints and actuators ``joint1..n``, bodies
        ``link1..n``, ``payload`` (when ``payload_mass > 0``) and
        ``obstacle1..m`` (mocap), camera ``front``.

    Raises
    ------
    ScenarioError
        If MuJoCo cannot represent the scenario (:func:`check_representable`).
    """
    check_representable(sc)
    rb = sc.robot
    n = rb.n
    contact = sc.plant.obstacle_contact
    r_link = sc.plant.link_radius
    h = sc.simulation.control_period / sc.simulation.plant_substeps
    # links collide with obstacles only: contype 2 on links, conaffinity 2 on obstacles
    link_col = 'contype="2" conaffinity="0"' if contact else 'contype="0" conaffinity="0"'
    obs_col = 'contype="0" conaffinity="2"' if contact else 'contype="0" conaffinity="0"'

    body = []
    for i in range(n):
        L, m, c, inertia, b = (
            rb.link_lengths[i],
            rb.link_masses[i],
            rb.link_com[i],
            rb.link_inertias[i],
            rb.viscous_friction[i],
        )
        pos = "0 0 0" if i == 0 else f"{_f(rb.link_lengths[i - 1])} 0 0"
        body.append(
            f'<body name="link{i + 1}" pos="{pos}">'
            f'<joint name="joint{i + 1}" type="hinge" axis="0 0 1" damping="{_f(b)}"/>'
            f'<inertial pos="{_f(c)} 0 0" mass="{_f(m)}" diaginertia="{_f(inertia)} {_f(inertia)} {_f(inertia)}"/>'
            f'<geom name="link{i + 1}" type="capsule" fromto="0 0 0 {_f(L)} 0 0" size="{_f(r_link)}" '
            f'rgba="{_LINK_RGBA}" {link_col}/>'
        )
    if rb.payload_mass > 0.0:
        body.append(
            f'<body name="payload" pos="{_f(rb.link_lengths[-1])} 0 0">'
            f'<inertial pos="0 0 0" mass="{_f(rb.payload_mass)}" diaginertia="0 0 0"/>'
            f'<geom type="sphere" size="{_f(1.6 * r_link)}" rgba="{_PAYLOAD_RGBA}" contype="0" conaffinity="0"/>'
            "</body>"
        )
    body.append("</body>" * n)

    obstacles = []
    pos0 = np.empty(2)
    vel0 = np.empty(2)
    for j, ob in enumerate(sc.obstacles):
        obstacle_state(pack_obstacle(ob), 0.0, pos0, vel0)
        obstacles.append(
            f'<body name="obstacle{j + 1}" mocap="true" pos="{_f(pos0[0])} {_f(pos0[1])} 0">'
            f'<geom type="cylinder" size="{_f(ob.radius)} {_f(max(2.0 * r_link, 0.02))}" '
            f'rgba="{_OBSTACLE_RGBA}" {obs_col}/>'
            "</body>"
        )

    actuators = []
    for i in range(n):
        lim = f' forcerange="{_f(-rb.torque_limits[i])} {_f(rb.torque_limits[i])}"' if rb.torque_limits else ""
        actuators.append(f'<motor name="joint{i + 1}" joint="joint{i + 1}" gear="1"{lim}/>')

    reach = float(sum(rb.link_lengths))
    flags = f'<flag contact="{"enable" if contact else "disable"}" constraint="{"enable" if contact else "disable"}" autoreset="disable"/>'
    coulomb = (
        "<!-- Coulomb friction f tanh(dq / v_c) is applied as a generalised force by the avsc mujoco plant: "
        f"f = {list(rb.coulomb_friction)} N m, v_c = {rb.coulomb_velocity!r} rad/s -->"
        if any(f > 0.0 for f in rb.coulomb_friction)
        else ""
    )
    # the front camera looks down the z axis, tilted 15 degrees so the view has depth
    tilt = np.deg2rad(15.0)
    dist = 1.45 * reach
    cam_pos = f"{_f(0.4 * reach)} {_f(dist * np.sin(tilt))} {_f(dist * np.cos(tilt))}"
    cam_axes = f"1 0 0 0 {_f(np.cos(tilt))} {_f(-np.sin(tilt))}"
    return "\n".join(
        [
            f'<mujoco model="avsc-{sc.name}">',
            coulomb,
            '<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
            f'<option timestep="{_f(h)}" integrator="RK4" gravity="0 {_f(-rb.gravity)} 0">{flags}</option>',
            '<visual><global offwidth="1280" offheight="960"/><quality shadowsize="2048"/>'
            '<headlight ambient="0.35 0.35 0.35" diffuse="0.35 0.35 0.35" specular="0 0 0"/></visual>',
            "<worldbody>",
            f'<light pos="0 {_f(reach)} {_f(2 * reach)}" dir="0 -0.4 -1" directional="true" diffuse="0.45 0.45 0.45"/>',
            f'<camera name="front" pos="{cam_pos}" xyaxes="{cam_axes}" fovy="40"/>',
            f'<geom name="backdrop" type="plane" pos="0 0 {_f(-0.2 * reach)}" size="{_f(2 * reach)} {_f(2 * reach)} 0.1" '
            'rgba="0.82 0.84 0.86 1" contype="0" conaffinity="0"/>',
            f'<geom name="base" type="cylinder" size="{_f(2.5 * r_link)} {_f(1.5 * r_link)}" rgba="0.3 0.3 0.3 1" '
            'contype="0" conaffinity="0"/>',
            "".join(body),
            "".join(obstacles),
            "</worldbody>",
            f"<actuator>{''.join(actuators)}</actuator>",
            "</mujoco>",
        ]
    )
