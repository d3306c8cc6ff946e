"""A minimal MJCF of the planar arm, for the MuJoCo benchmark only.

Hinge joints about z, link ``i`` from joint ``i`` to joint ``i+1`` along the
body's x axis, centre of mass at ``(com_i, 0, 0)``, inertia about the centre
of mass ``I_i`` (only ``Izz`` acts in the plane), gravity along -y, the RK4
integrator at the control period, no contacts, damping or armature; a motor
of gear 1 per joint.  The payload, if any, is a point mass at the end
effector.  Joint friction is not modelled (the benchmark uses the paper
scenario, which has none).

The package gets its own MJCF generator elsewhere; this file keeps the
benchmark self-contained.
"""
from __future__ import annotations


def arm_mjcf(robot, timestep: float) -> str:
    """MJCF text of ``robot`` (a :class:`avsc.scenario.Robot`) integrated with RK4 at ``timestep`` [s]."""
    if any(robot.viscous_friction) or any(robot.coulomb_friction):
        raise ValueError("robot: the benchmark MJCF models no joint friction")
    bodies, close = "", ""
    for i in range(robot.n):
        pos = "0 0 0" if i == 0 else f"{robot.link_lengths[i - 1]!r} 0 0"
        I = robot.link_inertias[i]
        bodies += (
            f'<body name="link{i + 1}" pos="{pos}">'
            f'<joint name="j{i + 1}" type="hinge" axis="0 0 1"/>'
            f'<inertial pos="{robot.link_com[i]!r} 0 0" mass="{robot.link_masses[i]!r}" diaginertia="{I!r} {I!r} {I!r}"/>'
        )
        close += "</body>"
    if robot.payload_mass > 0.0:
        bodies += (
            f'<body name="payload" pos="{robot.link_lengths[-1]!r} 0 0">'
            f'<inertial pos="0 0 0" mass="{robot.payload_mass!r}" diaginertia="1e-12 1e-12 1e-12"/></body>'
        )
    motors = "".join(f'<motor joint="j{i + 1}" gear="1"/>' for i in range(robot.n))
    return (
        '<mujoco model="planar_arm"><compiler angle="radian" autolimits="false"/>'
        f'<option gravity="0 {-robot.gravity!r} 0" integrator="RK4" timestep="{timestep!r}">'
        '<flag contact="disable"/></option>'
        f"<worldbody>{bodies}{close}</worldbody><actuator>{motors}</actuator></mujoco>"
    )
