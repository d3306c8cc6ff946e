"""Safety first: the task yields near contact, the h-axis takes over (beyond the paper).

Why (docs/studies/avoidance.md, "Avoidance on link 2").  The law applies its command
through ``u = Je^T u*`` (eq. 2) with the same gains on every axis.  Near contact the
torques of the task rows, ``J^T u*_x``, which hold the hand on its path, accelerate the
self-motion towards the obstacle several times harder than the h-torque
``Je_h^T u*_h`` pushes it away: the law never sees the inertia that couples them, and it
may not (it is model-free).  So, as the smallest constrained clearance ``d`` falls below
a range ``d_s``, the torque rows of the task are weakened and those of ``h``
strengthened::

    z     = clip(1 - d / d_s, 0, 1),   w(z) = z^2 (3 - 2 z)      (0 far, 1 at contact)
    sigma = 1 - (1 - sigma_min) w      (task rows of Je, in the torques only)
    beta  = 1 + (beta_max - 1) w       (h rows of Je, in the torques only)
    u     = [sigma J; beta Je_h]^T u*

The extended state ``X, Xdot`` the law regulates is left as it is (the reference model,
the error ``e`` and ``s`` are those of eqs. 9-10), only the map from ``u*`` to the
joint torques changes, so the law stays ``u = Je'^T u*`` with a row-weighted Jacobian:
no inverse dynamics, no plant parameter.  ``w`` is C1 in ``d``, so the torques do not
jump when a link enters the range.  Inside an obstacle (``d < 0``) the weights hold their
contact values: a collision the law cannot avoid is reported and the hand keeps being
tracked, with the weakened task rows.  Far from every obstacle (``d >= d_s``) the law
is the paper's (``sigma = beta = 1``).

The weights are shared by the planar and the spatial criteria
(:func:`avsc.control.criterion.extended_state_ws`,
:func:`avsc.control.spatial_step.spatial_control_step`).  In the packed criterion row
(:func:`avsc.sim.models.criterion_row`) they are entries 7-9:
``[d_s, sigma_min, beta_max]``; ``d_s = 0`` is off (the paper's law).
"""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def safety_weights(d, ds, sigma_min, beta_max):
    """The torque weights ``(sigma, beta)`` of the task and h rows at clearance ``d``.

    Parameters
    ----------
    d : float
        Smallest clearance of a constrained obstacle-link pair [m] (negative inside;
        ``inf`` with no pair).
    ds : float
        Range of the safety weights [m]; 0 turns them off.
    sigma_min : float
        Weight of the task rows at contact, in (0, 1].
    beta_max : float
        Weight of the h rows at contact, >= 1.

    Returns
    -------
    sigma, beta : float
        ``1, 1`` at ``d >= ds`` (or ``ds = 0``); ``sigma_min, beta_max`` at ``d <= 0``.
    """
    if not ds > 0.0 or d >= ds:
        return 1.0, 1.0
    z = 1.0 - d / ds
    if z > 1.0:
        z = 1.0
    w = z * z * (3.0 - 2.0 * z)
    return 1.0 - (1.0 - sigma_min) * w, 1.0 + (beta_max - 1.0) * w


@njit(cache=True, inline="always")
def weight_rows(Je, n_task, sigma, beta):
    """Scale rows ``0..n_task-1`` of ``Je`` by ``sigma`` and the others by ``beta``, in place.

    Parameters
    ----------
    Je : (n, n) float array, in/out
        Extended Jacobian ``[J; dh/dq]`` (task rows first), after its rates were formed.
    n_task : int
        Number of task rows (2 planar, 3 or 6 spatial).
    sigma, beta : float
        From :func:`safety_weights`.
    """
    if sigma == 1.0 and beta == 1.0:
        return
    n = Je.shape[0]
    ncol = Je.shape[1]
    for r in range(n):
        f = sigma if r < n_task else beta
        for i in range(ncol):
            Je[r, i] = f * Je[r, i]
