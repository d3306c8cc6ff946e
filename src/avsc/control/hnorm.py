"""A state-dependent gain of the h-axis that keeps it as fast near an obstacle as away from it.

Why (docs, "Avoidance where it matters").  The h-row of ``Je`` is
``dh/dq = sum_r dN_r/dq g_r + N^T H`` with ``H`` the Hessian of ``Omega``.  A
constrained obstacle-link pair within ``d0`` adds ``B''(d) dd/dq dd/dq^T + B'(d) d2d/dq2``
to ``H``: as soon as the barrier turns on, the h-row grows with it, which for the
cubic barrier and the paper's arm is 30 times ``k_q`` within 10 mm of the
barrier's range.  The law (13)-(16) applies the same gains to every axis, so the
h-axis loop, whose mobility grows with the square of the row, leaves the sampled
loop's stable region: the run diverges while the obstacle is still far.

The scale.  The paper leaves ``Omega`` free; any positive ``c(q, xo)`` keeps
the zero set of ``h`` (``c h = 0`` iff ``h = 0``).  We use::

    c(q, xo) = 1 / (1 + nu S / k_q)

``nu = criterion.h_normalize`` (0: the paper's law, ``c = 1``).  Two forms.

*Gain form* (the default, ``criterion.h_normalize_exact = false``): ``c`` is a gain
of the h-axis, ``X_h = c h``, ``Je_h = c dh/dq``, ``Xdot_h = c hdot``, with::

    S = sum_{constrained pairs, d < d0} |B''(d)| |dd/dq|^2 + |B'(d)| |d2d/dq2|_F

an upper bound of the stiffness a pair adds to ``H`` along any unit joint
direction, so ``c H`` stays of the size of ``k_q``.  Inside an obstacle
(``d < 0``, a collision) the first term is ``B''(0) (w |dd/dq|^2 + (1 - w) l2)``,
``w = x^2 (3 - 2 x)``, ``x = (d + R) / R``, ``l2`` the sum of the squared reaches
from each joint to the link's end (a constant bound of ``|dd/dq|^2``), and ``B'``
is that of :func:`barrier_in`, which vanishes where the centre is on the link (as
``r``, while ``d2d/dq2`` grows as ``1/r``).  ``S`` is continuous when a link enters
the obstacle.  The terms ``h dc/dq`` and ``h dc/dxo`` of the exact form are left
out: within a few mm of ``d0``, ``c`` falls from 1 to about 1/2 and
``|d ln c / dq|`` reaches 100 /rad, so they make the row many times larger than
the one the scale is meant to bound, and make the h-rate jump with the obstacle's
velocity.

*Exact form* (``h_normalize_exact = true``): regulate the coordinate ``c h`` with
``S = sum B''(d) |dd/dq|^2`` and (eqs. 1-3 with ``c h``)::

    X_h    = c h
    Je_h   = c dh/dq + h dc/dq
    Xdot_h = c hdot + h (dc/dq dq + sum_j dc/dxo_j dxo_j)

with ``dc/dS = -c^2 nu / k_q`` and::

    dS/dq  = sum B''' dd/dq |dd/dq|^2 + 2 B'' d2d/dq2 dd/dq
    dS/dxo = sum B''' dd/dxo |dd/dq|^2 + 2 B'' d2d/dq dxo^T dd/dq

Its derivatives need ``B'''``, which is continuous at ``d = d0`` for a barrier
power ``p >= 4`` (:class:`avsc.scenario.Criterion` asks for ``p >= 4`` with
``h_normalize_exact``).  Inside an obstacle a pair contributes
``beta(d) (w |dd/dq|^2 + (1 - w) l2)`` with ``beta = B''(0) + B'''(0) d`` and ``w``,
``l2`` as above.  At contact ``w = 1``, ``dw/dd = 0`` and ``beta' = B'''(0)``, so
``S`` and its first derivatives, hence the h-row and the h-rate, are continuous
when a link enters the obstacle (a jump there is a jump of ``s``, which the law's
gains turn into a torque spike).  Near a link's end ``d2d/dq2`` grows as ``1/r``,
and ``w ~ 3 x^2`` keeps it out of ``dc/dq`` as the centre reaches the link.

Both forms use kinematics and the criterion only.  :func:`limit_feed_ws` bounds
the obstacle's part of the h-rate (``criterion.h_feed_limit``).  The criterion
itself is continued inside an obstacle by :func:`barrier_in`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..robot.kinematics import segment_clearance, segment_distance


@njit(cache=True)
def barrier_p(d, k_obs, d0, p):
    """``B(d) = k_obs ((d0 - d)_+ / d0)^p`` and its first three derivatives in ``d``.

    Parameters
    ----------
    d : float
        Clearance [m].
    k_obs : float
        Height at contact [J].
    d0 : float
        Range [m].
    p : float
        Power, >= 3 (3 is the cubic of :func:`avsc.criterion.barrier`).

    Returns
    -------
    b, b1, b2, b3 : float
        ``B`` [J], ``B'`` [J/m], ``B''`` [J/m^2], ``B'''`` [J/m^3].
    """
    if d >= d0:
        return 0.0, 0.0, 0.0, 0.0
    z = (d0 - d) / d0
    zp3 = z ** (p - 3.0)
    z2 = z * z
    b3 = -p * (p - 1.0) * (p - 2.0) * k_obs * zp3 / (d0 * d0 * d0)
    b2 = p * (p - 1.0) * k_obs * zp3 * z / (d0 * d0)
    b1 = -p * k_obs * zp3 * z2 / d0
    return k_obs * zp3 * z2 * z, b1, b2, b3


@njit(cache=True)
def barrier_in(d, k_obs, d0, p, R):
    """:func:`barrier_p` (value, first and second derivatives) continued inside the obstacle.

    For ``d < 0`` (the link inside the circle of radius ``R``) the barrier is the
    even quartic ``a0 + a2 r^2 + a4 r^4`` of the distance ``r = d + R`` from the
    centre, matching ``B``, ``B'`` and ``B''`` at contact.  It is flat at ``r = 0``
    (first and third derivatives zero), so ``dOmega/dq`` and ``Je`` stay continuous
    when the centre crosses the link (where ``dd/dq`` flips sign): a collision is
    reported, it does not blow up the loop.  ``d >= 0`` gives :func:`barrier_p`.

    Parameters
    ----------
    d : float
        Clearance [m]; negative inside the obstacle.
    k_obs : float
        Height of the barrier at contact [J].
    d0 : float
        Range of the barrier [m].
    p : float
        Barrier power, >= 3.
    R : float
        Obstacle radius [m], > 0 (the centre is at ``d = -R``).

    Returns
    -------
    b, b1, b2 : float
        ``B`` [J], ``B'`` [J/m], ``B''`` [J/m^2] at ``d``.
    """
    if d >= 0.0:
        b, b1, b2, _ = barrier_p(d, k_obs, d0, p)
        return b, b1, b2
    c0, c1, c2, _ = barrier_p(0.0, k_obs, d0, p)
    a4 = (c2 - c1 / R) / (8.0 * R * R)
    a2 = (c1 - 4.0 * a4 * R * R * R) / (2.0 * R)
    a0 = c0 - a2 * R * R - a4 * R * R * R * R
    r = d + R
    r2 = r * r
    return a0 + a2 * r2 + a4 * r2 * r2, 2.0 * a2 * r + 4.0 * a4 * r2 * r, 2.0 * a2 + 12.0 * a4 * r2


@njit(cache=True, inline="always")
def normalize_h_ws(P, dq, opos, ovel, orad, omask, crit, X, Xdot, Je, touched, gq, go, hqq, hqo, sq, so):
    """Scale ``h``, its row of ``Je`` and its rate by the gain ``c``, or replace them by those of ``c h`` (module docstring).

    Called by :func:`avsc.criterion.extended_state_ws` after ``X``, ``Xdot``, ``Je``
    hold ``h``'s; allocates nothing.

    Parameters
    ----------
    P : (n+1, 2) float array
        Joint positions [m].
    dq : (n,) float array
    opos, ovel : (m, 2) float arrays
    orad : (m,) float array
    omask : (m, n) float array
    crit : (5,) or (7,) float array
        ``[c0 k_q, c0 k_obs, d0, p, nu, omega_f, exact]`` (:func:`avsc.sim.models.criterion_row`);
        ``exact != 0`` selects the exact form (a (5,) row: the gain form).
    X, Xdot : (n,) float arrays, in/out
    Je : (n, n) float array, in/out
    touched : (m,) float array
        From :func:`avsc.criterion.criterion_ws`: 1 where obstacle ``j`` has a pair within ``d0``.
    gq, go, hqq, hqo : scratch of shapes (n,), (2,), (n, n), (n, 2)
    sq : (n,) float array, out
        ``dS/dq`` (exact form only).
    so : (m, 2) float array, out
        ``dS/dxo_j`` (exact form only).

    Returns
    -------
    float
        ``c``.
    """
    n = P.shape[0] - 1
    m = opos.shape[0]
    kq = crit[0]
    kobs = crit[1]
    d0 = crit[2]
    p = crit[3]
    nu = crit[4]
    exact = crit.shape[0] > 6 and crit[6] != 0.0
    S = 0.0
    for i in range(n):
        sq[i] = 0.0
    for j in range(m):
        so[j, 0] = 0.0
        so[j, 1] = 0.0
        if touched[j] == 0.0:
            continue
        for link in range(n):
            if omask[j, link] == 0.0:
                continue
            d = segment_distance(P, link, opos[j], orad[j])
            if d >= d0:
                continue
            segment_clearance(P, link, opos[j], orad[j], gq, go, hqq, hqo, True)
            _, _, b2, b3 = barrier_p(max(d, 0.0), kobs, d0, p)
            g2 = 0.0
            for i in range(link + 1):
                g2 += gq[i] * gq[i]
            if not exact:
                # gain form: S bounds the whole stiffness the pair adds to the Hessian of Omega,
                # B'' dd/dq dd/dq^T + B' d2d/dq2, along any unit joint direction (module docstring)
                _, bb1, _ = barrier_in(d, kobs, d0, p, orad[j])
                hf = 0.0
                for i in range(link + 1):
                    for k in range(link + 1):
                        hf += hqq[i, k] * hqq[i, k]
                S += abs(bb1) * math.sqrt(hf)
                if d >= 0.0:
                    S += b2 * g2
                else:
                    # inside: B''(0) [w |dd/dq|^2 + (1 - w) l2], w = x^2 (3 - 2 x), x = (d + R) / R, with
                    # l2 >= |dd/dq|^2 the squared reaches from each joint to the link's end
                    l2 = 0.0
                    reach = 0.0
                    for i in range(link, -1, -1):
                        reach += math.hypot(P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1])
                        l2 += reach * reach
                    x = max((d + orad[j]) / orad[j], 0.0)
                    w = x * x * (3.0 - 2.0 * x)
                    S += b2 * (w * g2 + (1.0 - w) * l2)
                continue
            if d < 0.0:
                # inside the obstacle (module docstring): beta(d) [w |dd/dq|^2 + (1 - w) l2] with
                # beta = B''(0) + B'''(0) d and w = x^2 (3 - 2 x), x = r / R, r = d + R the distance
                # from the centre; l2 >= |dd/dq|^2 is constant (the reaches from each joint to the
                # link's end).  S and its derivatives are continuous at contact (w = 1, w' = 0,
                # beta' = B'''); d2d/dq2 grows as 1/r near a link's end, and w / r -> 0.
                l2 = 0.0
                reach = 0.0
                for i in range(link, -1, -1):
                    reach += math.hypot(P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1])
                    l2 += reach * reach
                R = orad[j]
                x = (d + R) / R
                if x < 0.0:
                    x = 0.0
                w = x * x * (3.0 - 2.0 * x)
                dw = 6.0 * x * (1.0 - x) / R  # dw/dd
                beta = b2 + b3 * d
                G2 = w * g2 + (1.0 - w) * l2
                S += beta * G2
                for i in range(link + 1):
                    acc = (b3 * G2 + beta * dw * (g2 - l2)) * gq[i]
                    for k in range(link + 1):
                        acc += 2.0 * beta * w * gq[k] * hqq[k, i]
                    sq[i] += acc
                for c in range(2):
                    acc = (b3 * G2 + beta * dw * (g2 - l2)) * go[c]
                    for k in range(link + 1):
                        acc += 2.0 * beta * w * gq[k] * hqo[k, c]
                    so[j, c] += acc
                continue
            S += b2 * g2
            for i in range(link + 1):
                acc = b3 * gq[i] * g2
                for k in range(link + 1):
                    acc += 2.0 * b2 * gq[k] * hqq[k, i]
                sq[i] += acc
            for c in range(2):
                acc = b3 * go[c] * g2
                for k in range(link + 1):
                    acc += 2.0 * b2 * gq[k] * hqo[k, c]
                so[j, c] += acc
    if S == 0.0:
        return 1.0
    a = nu / kq
    cn = 1.0 / (1.0 + a * S)
    f = -cn * cn * a  # dc/dS
    rate = 0.0  # dS/dt
    for i in range(n):
        rate += sq[i] * dq[i]
    for j in range(m):
        rate += so[j, 0] * ovel[j, 0] + so[j, 1] * ovel[j, 1]
    if not exact:
        # c as a gain of the h-axis: X_h = c h, Je_h = c dh/dq, Xdot_h = c hdot (module docstring)
        for r in range(2, n):
            for i in range(n):
                Je[r, i] = cn * Je[r, i]
            Xdot[r] = cn * Xdot[r]
            X[r] = cn * X[r]
        return cn
    for r in range(2, n):
        h = X[r]
        for i in range(n):
            Je[r, i] = cn * Je[r, i] + h * f * sq[i]
        Xdot[r] = cn * Xdot[r] + h * f * rate
        X[r] = cn * h
    return cn


@njit(cache=True, inline="always")
def limit_feed_ws(N, G, touched, ovel, crit, cn, X, Xdot, Je, feed, so):
    """Bound the obstacle's part of the h-rate by ``omega_f |Je_h|`` (``criterion.h_feed_limit``).

    The rate of the regulated coordinate ``X_h`` (``h`` or ``c h``) has the arm's part
    ``Je_h dq`` and the obstacle's part ``F = dX_h/dxo . dxo`` (eq. 2).  ``F`` is the
    h-rate the obstacle imposes whatever the arm does; for an obstacle faster than the
    links (``|dxo|`` above the speed ``|dd/dq| |dq|`` of the nearest link point) it
    dominates, and where the obstacle's velocity jumps (the kinks of eq. 49) it jumps
    with it: ``s_h`` jumps, and the law's gains, which grow with ``|e|_2^2 |xs|_1``
    (eqs. 13-15), turn the jump into torques of ``1e4``-``1e5`` N m.  This replaces
    ``F`` by ``clip(F, -F_max, F_max)``, ``F_max = omega_f |Je_h|_2``: the obstacle may
    move ``X_h`` no faster than the arm itself does at a joint speed ``omega_f``
    [rad/s] along its h-row.  Below the bound the rate is unchanged; above it the law
    sees a rate that is no longer ``dX_h/dt`` (beyond the paper).  It uses kinematics
    and the criterion only.  Allocates nothing.

    Parameters
    ----------
    N : (n, k) float array
        Null-space basis (eq. 3).
    G : (m, n, 2) float array
        ``d2 Omega / dq dxo_j``.
    touched : (m,) float array
        1 where obstacle ``j`` has a constrained pair within ``d0``.
    ovel : (m, 2) float array
        Obstacle velocities [m/s].
    crit : (6,) float array
        ``[c0 k_q, c0 k_obs, d0, p, nu, omega_f]``; ``omega_f`` [rad/s] > 0.
    cn : float
        The scale ``c`` of :func:`normalize_h_ws` (1 when ``nu = 0`` or no pair in range).
    X, Xdot : (n,) float arrays
        ``X`` after the scale; ``Xdot`` in/out (its rows ``2..n-1`` bounded).
    Je : (n, n) float array
        After the scale.
    feed : (>= k,) float array
        Scratch.
    so : (m, 2) float array
        ``dS/dxo_j`` of :func:`normalize_h_ws` (read only when ``nu > 0``).
    """
    n = X.shape[0]
    k = n - 2
    m = ovel.shape[0]
    wf = crit[5]
    nu = crit[4] if crit.shape[0] > 4 else 0.0
    sov = 0.0  # sum_j dS/dxo_j . dxo_j
    if nu > 0.0 and cn != 1.0 and crit.shape[0] > 6 and crit[6] != 0.0:
        for j in range(m):
            sov += so[j, 0] * ovel[j, 0] + so[j, 1] * ovel[j, 1]
    for a in range(k):
        ra = 2 + a
        raw = 0.0  # dh_a/dxo . dxo
        for j in range(m):
            if touched[j] == 0.0:
                continue
            for c in range(2):
                acc = N[0, a] * G[j, 0, c] + N[1, a] * G[j, 1, c] + N[ra, a] * G[j, ra, c]
                raw += acc * ovel[j, c]
        f = cn * raw
        if sov != 0.0:
            # d(c h)/dxo . dxo = c dh/dxo . dxo + h dc/dS dS/dxo . dxo, dc/dS = -c^2 nu / k_q, h = X_h / c
            f -= X[ra] * cn * nu / crit[0] * sov
        feed[a] = f
    for a in range(k):
        ra = 2 + a
        row = 0.0
        for i in range(n):
            row += Je[ra, i] * Je[ra, i]
        fmax = wf * np.sqrt(row)
        f = feed[a]
        if f > fmax:
            Xdot[ra] += fmax - f
        elif f < -fmax:
            Xdot[ra] += -fmax - f
