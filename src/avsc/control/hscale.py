"""The scale of the extended coordinate h, and its ``"auto"`` value.

The law (13)-(16) applies the same scalar gains to every axis of the extended
state ``X = [x; h]``, ``u = Je^T u*``.  Along axis ``i`` the loop closes through
the mobility ``(Je M^-1 Je^T)_ii`` (``M`` the joint inertia): an axis with a
larger mobility has a faster loop and meets the sampled-data stability limit
first.  For the paper's arm the self-motion behind ``h`` moves mostly the
light distal links, so the h-axis is the fastest (about 7.5 against 2.9 and
1.0 for x and y at the reference configuration below): it is what diverges at
a 1 ms control period.

The scale of ``h`` is ours to choose.  ``criterion.h_scale = c`` regulates
``c h`` instead of ``h`` (``c > 0``), which is the same as using ``c Omega`` as
the criterion: the zero set of ``h``, hence the goal of the self-motion, is
unchanged, while the h-row of ``Je`` and the mobility along h scale by ``c``
and ``c^2``.  ``c = 1`` is the paper's law.

``"auto"`` chooses ``c`` from the kinematics and the criterion only (never the
plant: masses, inertias, friction and payload are not read), so that the
h-axis is no faster than the slowest task axis::

    c^2 max_a (H G^-1 H^T)_aa = min_r (J G^-1 J^T)_rr

at the reference configuration ``q_ref`` (below), with ``H = dh/dq``
(n-2, n) at ``c = 1`` and ``G`` the kinetic-energy metric of the arm's links
taken as uniform rods of unit density (mass ``L_i``, inertia ``L_i^3/12``
about the midpoint): a function of ``robot.link_lengths`` alone, and only its
shape matters (``c`` does not change if every rod is made heavier by the same
factor).  It is a geometric stand-in for ``M``, not a model of the plant.

The reference configuration ``q_ref`` is the one the law regulates to at the
centre of the desired path with no obstacle in range: ``x(q_ref) =
reference.center`` and ``h(q_ref) = N^T k_q q_ref = 0``, i.e. the stationary
point of ``|q|^2`` on the self-motion manifold through the centre (the
smallest ``|q|`` when several).  The start ``q0 = 0`` cannot serve: there ``J``
is singular and the h-row vanishes.  Near an obstacle the barrier enlarges the
h-row (2.5 times at the paper's closest approach), which the stability map
(``avsc stability``) shows the 1 ms loop absorbs; ``auto`` does not look at it.
"""
from __future__ import annotations

import math

import numpy as np

from .criterion import extended_state
from ..robot.kinematics import link_points

_STARTS_DEG = (20.0, 40.0, 60.0, 80.0)


def rod_metric(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Kinetic-energy metric ``G`` (n, n) of the links as uniform rods of unit density.

    ``G = sum_i (L_i Jc_i^T Jc_i + L_i^3/12 jw_i^T jw_i)`` with ``Jc_i`` (2, n)
    the Jacobian of link ``i``'s midpoint and ``jw_i`` (n,) its angular-rate
    row (``1`` for joints ``0..i``).  Units [m^3] per unit density; it depends
    on the link lengths ``L`` (n,) [m] and angles ``q`` (n,) [rad] only.

    Parameters
    ----------
    L : (n,) array
        Link lengths [m].
    q : (n,) array
        Joint angles [rad].
    """
    L = np.asarray(L, dtype=float)
    n = L.shape[0]
    P = link_points(L, q)
    G = np.zeros((n, n))
    for i in range(n):
        c = 0.5 * (P[i] + P[i + 1])
        Jc = np.zeros((2, n))
        for j in range(i + 1):
            Jc[0, j] = -(c[1] - P[j, 1])
            Jc[1, j] = c[0] - P[j, 0]
        jw = np.zeros(n)
        jw[: i + 1] = 1.0
        G += L[i] * Jc.T @ Jc + (L[i] ** 3 / 12.0) * np.outer(jw, jw)
    return G


def _joint_only(L: np.ndarray, q: np.ndarray, k_q: float):
    """``X = [x; h]`` (n,) and ``Je`` (n, n) with the joint-energy term only (no obstacle)."""
    n = L.shape[0]
    X, _, Je, _ = extended_state(
        L, q, np.zeros(n), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, n)),
        np.array([k_q, 0.0, 1.0]),
    )
    return X, Je


def reference_configuration(L, center, k_q: float = 1.0) -> np.ndarray:
    """``q_ref`` (n,) [rad]: ``x(q_ref) = center`` and ``h(q_ref) = 0`` without obstacles.

    Solved by damped Newton steps on ``X(q) = [center; 0]`` from a few bent
    starting poses (both elbow signs); the solution with the smallest ``|q|``
    is returned.

    Parameters
    ----------
    L : (n,) array
        Link lengths [m].
    center : (2,) array
        Centre of the desired path [m].
    k_q : float, optional
        Joint-energy weight of the criterion [N m/rad].

    Raises
    ------
    ValueError
        If no start converges (the centre out of reach, or only singular solutions).
    """
    L = np.asarray(L, dtype=float)
    n = L.shape[0]
    target = np.zeros(n)
    target[:2] = center
    best = None
    for sign in (1.0, -1.0):
        for deg in _STARTS_DEG:
            a = sign * math.radians(deg)
            q = np.full(n, a)
            q[0] = -0.5 * a
            sol = _newton(L, q, target, k_q)
            if sol is not None and (best is None or np.linalg.norm(sol) < np.linalg.norm(best) - 1e-12):
                best = sol
    if best is None:
        raise ValueError(
            f"'auto' needs a regular configuration with x = reference.center and h = 0; none found, got center = {list(center)}"
        )
    return best


def _newton(L, q, target, k_q, iters: int = 60):
    def resid(q):
        X, Je = _joint_only(L, q, k_q)
        return X - target, Je

    r, Je = resid(q)
    for _ in range(iters):
        if np.linalg.norm(r) < 1e-13:
            break
        try:
            step = np.linalg.solve(Je, r)
        except np.linalg.LinAlgError:
            return None
        lam = 1.0
        while lam > 1e-4:
            q1 = q - lam * step
            r1, Je1 = resid(q1)
            if np.linalg.norm(r1) < np.linalg.norm(r):
                q, r, Je = q1, r1, Je1
                break
            lam *= 0.5
        else:
            return None
    if np.linalg.norm(r) > 1e-10 or np.linalg.svd(Je[:2], compute_uv=False)[-1] < 1e-6:
        return None
    return np.mod(q + np.pi, 2.0 * np.pi) - np.pi


def axis_mobilities(L, q, k_q: float = 1.0) -> np.ndarray:
    """Diagonal of ``Je G^-1 Je^T`` (n,): the mobility of each axis of X under :func:`rod_metric`.

    ``Je`` is taken at ``h_scale = 1`` with the joint-energy term only.

    Parameters
    ----------
    L : (n,) array
        Link lengths [m].
    q : (n,) array
        Joint angles [rad].
    k_q : float, optional
        Joint-energy weight of the criterion [N m/rad].
    """
    L = np.asarray(L, dtype=float)
    _, Je = _joint_only(L, np.asarray(q, dtype=float), k_q)
    A = Je @ np.linalg.solve(rod_metric(L, q), Je.T)
    return np.diag(A).copy()


def auto_h_scale(L, center, k_q: float) -> float:
    """The ``"auto"`` value of ``criterion.h_scale`` (module docstring).

    Parameters
    ----------
    L : (n,) array
        ``robot.link_lengths`` [m].
    center : (2,) array
        ``reference.center`` [m].
    k_q : float
        ``criterion.k_q`` [N m/rad], > 0 (``c k_q`` does not depend on ``k_q``).

    Returns
    -------
    float
        ``c > 0`` such that ``c^2`` times the largest h-axis mobility equals the
        smallest task-axis mobility at ``q_ref``; 1 for a non-redundant arm (``n = 2``: no h, so
        nothing to scale).
    """
    if len(L) <= 2:
        return 1.0
    if not k_q > 0.0:
        raise ValueError(f"'auto' needs criterion.k_q > 0 (it defines h away from obstacles); got k_q = {k_q}")
    q_ref = reference_configuration(L, center, k_q)
    mob = axis_mobilities(L, q_ref, k_q)
    with np.errstate(divide="ignore", over="ignore"):  # a k_q so small that the h-row underflows: inf
        return float(math.sqrt(min(mob[0], mob[1]) / np.max(mob[2:])))
