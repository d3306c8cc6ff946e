"""Clearance dampers: a spring-damper force on each close obstacle-link pair (beyond the paper).

Why (docs/studies/avoidance.md, "Clearance dampers").  The paper's law keeps the links clear
through the h-axis only: ``h = N^T dOmega/dq`` is regulated like the task, and its row of
``Je`` is bounded (:mod:`avsc.control.hnorm`) so that the sampled loop stays stable.  That
bounded axis is too weak to hold a link away from an obstacle against the task torques,
which accelerate the self-motion towards it (the link-2 diagnosis).  The dampers act on the
clearances directly, in joint space, with the kinematics alone::

    z     = clip((d_r - d) / d_r, 0, 1)                  (0 at the range, 1 at contact and inside)
    F     = F_c z^2 + b z max(0, -ddot)                  [N], >= 0
    ddot  = dd/dq . dq + dd/dxo . dxo                    (the obstacle's measured velocity included)
    u    += F dd/dq                                      [N m]

for every constrained pair with ``d < d_r``, added to the law's ``u = Je^T u*`` (eq. 2).  The
force pushes the link along the direction that opens its clearance fastest: a potential
spring (``F_c``, C1 at ``d = d_r``) and a velocity damper on the approach (``b``, the torque
form of Faverjon and Tournassoud's damper).  Nothing of the plant is read: ``dd/dq`` is the
clearance's gradient from the kinematics, ``F`` a force the user sets in newtons, as the
law's own gains.  The dampers are not projected onto the null space: near contact the task
yields to the clearance ("safety first"); the law's task rows take the hand back once the
link is clear.

Shared by the planar and spatial arms: :func:`damper_force` and :func:`add_damper` here; the
planar loop (:func:`avsc.control.step.dampers_ws`) and the spatial step
(:func:`avsc.control.spatial_criterion.dampers_into`) only compute each pair's clearance and
its gradient over their own kinematics.  In the packed criterion row (:func:`avsc.sim.models.criterion_row`) the dampers
are entries 10-12, ``[F_c, b, d_r]``; ``F_c = b = 0`` is off (the paper's law).
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def damper_force(d, ddot, force, damping, rng):
    """The damper's force [N] on one obstacle-link pair at clearance ``d``, approach rate ``ddot``.

    Parameters
    ----------
    d : float
        Clearance [m] (negative inside the obstacle).
    ddot : float
        Its rate [m/s] (negative while the pair closes).
    force : float
        ``F_c``: the spring's force at contact [N], >= 0.
    damping : float
        ``b``: the damper's coefficient at contact [N s/m], >= 0.
    rng : float
        ``d_r``: the range [m], > 0; no force at ``d >= d_r``.

    Returns
    -------
    float
        ``F_c z^2 + b z max(0, -ddot)`` with ``z = clip((d_r - d) / d_r, 0, 1)``; 0 outside the
        range.
    """
    if not d < rng:
        return 0.0
    z = (rng - d) / rng
    if z > 1.0:
        z = 1.0
    f = force * z * z
    if ddot < 0.0:
        f -= damping * z * ddot
    return f


@njit(cache=True)
def dampers_on(crit):
    """Whether the packed criterion row ``crit`` turns the clearance dampers on.

    Parameters
    ----------
    crit : float array
        Packed criterion (:func:`avsc.sim.models.criterion_row`); entries 10-12 ``[F_c, b, d_r]``.
    """
    return crit.shape[0] > 12 and crit[12] > 0.0 and (crit[10] > 0.0 or crit[11] > 0.0)


@njit(cache=True, inline="always")
def add_damper(d, ddot_obstacle, grad, nl, dq, crit, u):
    """Add one pair's damper torque ``F dd/dq`` to ``u`` (n,) [N m]; allocates nothing.

    Parameters
    ----------
    d : float
        The pair's clearance [m].
    ddot_obstacle : float
        The obstacle's part of its rate, ``dd/dxo . dxo`` [m/s].
    grad : (>= nl,) float array
        ``dd/dq`` [m/rad]; entries past ``nl`` are zero (joints that do not move the link).
    nl : int
        Number of joints that move the link.
    dq : (n,) float array
        Measured joint rates [rad/s].
    crit : (13,) float array
        Packed criterion, ``[F_c, b, d_r]`` at entries 10-12.
    u : (n,) float array, in/out
        Joint torques [N m].
    """
    ddot = ddot_obstacle
    for i in range(nl):
        ddot += grad[i] * dq[i]
    f = damper_force(d, ddot, crit[10], crit[11], crit[12])
    for i in range(nl):
        u[i] += f * grad[i]
