"""A self-contained MJCF writer for the planar arm, used to cross-check the plant against MuJoCo.

The arm is the one of :mod:`avsc.robot.plant`: hinge joints about z, link ``i`` from joint ``i``
to joint ``i+1`` along the body's x axis, centre of mass at ``(c_i, 0, 0)`` in the link's frame,
inertia ``I_i`` about the centre of mass (about z), gravity along -y.  No damping, armature,
friction loss or contacts, so MuJoCo's smooth dynamics must equal the plant's exactly.
"""
from __future__ import annotations

import numpy as np


def planar_arm_mjcf(dyn: np.ndarray, g: float = 9.81) -> str:
    """MJCF text of a planar arm.

    Parameters
    ----------
    dyn : (n, 4) array
        ``[length, mass, com, inertia]`` per link (the layout of :mod:`avsc.robot.plant`).
    g : float
        Gravity [m/s^2] along -y.
    """
    dyn = np.asarray(dyn, dtype=float)
    n = dyn.shape[0]
    body_xml = ""
    close = ""
    for i in range(n):
        L, m, c, I = (repr(float(v)) for v in dyn[i])
        pos = "0 0 0" if i == 0 else f"{float(dyn[i - 1, 0])!r} 0 0"
        # Ixx = Iyy = Izz = I satisfies the triangle inequality; only Izz matters in the plane
        body_xml += (
            f'<body name="link{i + 1}" pos="{pos}">'
            f'<joint name="j{i + 1}" type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0"/>'
            f'<inertial pos="{c} 0 0" mass="{m}" diaginertia="{I} {I} {I}"/>'
        )
        close += "</body>"
    actuators = "".join(
        f'<motor name="m{i + 1}" joint="j{i + 1}" gear="1" ctrllimited="false"/>' for i in range(n)
    )
    return (
        '<mujoco model="planar_arm">'
        '<compiler angle="radian" autolimits="false"/>'
        f'<option gravity="0 {-float(g)!r} 0" integrator="RK4" timestep="1e-4">'
        '<flag contact="disable"/>'
        "</option>"
        f"<worldbody>{body_xml}{close}</worldbody>"
        f"<actuator>{actuators}</actuator>"
        "</mujoco>"
    )


def random_dyn(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random but physical link parameters ``(n, 4)``: com within the link, inertia > 0."""
    L = rng.uniform(0.2, 0.8, n)
    m = rng.uniform(0.3, 3.0, n)
    c = L * rng.uniform(0.0, 1.0, n)
    I = rng.uniform(0.002, 0.2, n)
    return np.ascontiguousarray(np.column_stack([L, m, c, I]))
