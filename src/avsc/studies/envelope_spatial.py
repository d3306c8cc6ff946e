"""The envelope's cells on a spatial arm: sphere obstacles bouncing onto points along the arm.

A spatial arm has no "abscissa along links 1-2": an offset ``o`` in (0, 1] is a fraction of the
length of the arm's capsule chain at ``robot.q0`` (the capsules' axes in order, from the base;
a capsule of a body that does not move, ``cap_link < 0``, is skipped).  At the point ``p(o)`` of
that chain, on the capsule with axis ``u``, the sphere bounces (eq. 49) along the direction
``d`` normal to the axis and horizontal (``d = u x z`` normalised; ``x`` made normal to ``u``
where the axis is vertical), from ``amplitude`` m in front of the axis to ``depth`` m beyond it::

    xo(t) = p(o) - depth d + A (1 - |sin(pi f t)|) d,   A = amplitude + depth,   f = speed / (pi A)

so, as on a planar arm, it reaches through the arm; it starts further out than on a planar arm
(``amplitude`` instead of ``amplitude - depth``) because a spatial arm's capsules are thick (6 to
9 cm on the Panda) and the sphere must start clear of them.  Every link is constrained
(``obstacles.links`` = 1..n) unless links are given.
"""
from __future__ import annotations

import math

import numpy as np


def approach_point(sc, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The point ``p(o)`` [m] on the arm's capsule chain at ``robot.q0`` and the bounce direction ``d``.

    Parameters
    ----------
    sc : Scenario
        A validated spatial scenario (``robot``).
    offset : float
        Fraction of the chain's length from the base, in (0, 1].

    Returns
    -------
    point : (3,) float array
        The point on the capsules' axes [m].
    direction : (3,) float array
        Unit direction of the bounce, normal to the axis there.

    Raises
    ------
    ValueError
        If ``offset`` is not in (0, 1].
    """
    from ..robot.load import load_arm
    from ..robot.spatial_step import new_work, pose_kinematics_into, start_orientation

    if not 0.0 < offset <= 1.0:
        raise ValueError(f"--offsets: spatial arms take fractions of the arm's length in (0, 1]; got {offset:g}")
    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    q0 = np.asarray(rb.q0, float)
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q0, np.zeros_like(q0), start_orientation(arm.kin, q0), sw)
    segs = [(sw.cap_A[l].copy(), sw.cap_B[l].copy()) for l in range(arm.kin.cap_link.shape[0])
            if arm.kin.cap_link[l] >= 0 and np.linalg.norm(sw.cap_B[l] - sw.cap_A[l]) > 1e-9]
    lengths = np.array([np.linalg.norm(b - a) for a, b in segs])
    s = offset * lengths.sum()
    i = int(min(np.searchsorted(np.cumsum(lengths), s), len(segs) - 1))
    a, b = segs[i]
    u = (b - a) / lengths[i]
    point = a + (s - (np.cumsum(lengths)[i] - lengths[i])) * u
    d = np.cross(u, [0.0, 0.0, 1.0])
    if np.linalg.norm(d) < 0.3:                  # a vertical axis: the horizontal x, made normal to u
        d = np.array([1.0, 0.0, 0.0]) - u[0] * u
    return point, d / np.linalg.norm(d)


def spatial_cell_obstacle(spec, sc, speed: float, offset: float) -> str:
    """The ``obstacles=[...]`` override of one cell on a spatial arm (module docstring).

    Parameters
    ----------
    spec : EnvelopeSpec
        The map's axes and the obstacle's motion.
    sc : Scenario
        The base spatial scenario.
    speed : float
        Peak speed of the sphere [m/s].
    offset : float
        Fraction of the arm's length, in (0, 1].

    Returns
    -------
    str
        The TOML override.
    """
    point, d = approach_point(sc, offset)
    amp = spec.amplitude + spec.depth
    f = speed / (math.pi * amp)
    p = point - spec.depth * d
    links = spec.links or tuple(range(1, sc.robot.n + 1))
    return (
        f"obstacles=[{{motion='paper', position=[{', '.join(repr(float(v)) for v in p)}], "
        f"direction=[{', '.join(repr(float(v)) for v in d)}], amplitude={amp!r}, frequency={f!r}, "
        f"radius={spec.radius!r}, links=[{','.join(str(li) for li in links)}]}}]"
    )
