"""A plain NumPy implementation of the closed loop: a cross-check of the compiled one.

This is the code one writes first: NumPy arrays, a Python loop over the
control periods, the paper's equations as matrix expressions.  It shares no
code with the compiled kernels (it reads the :class:`~avsc.scenario.Scenario`
directly, not :mod:`avsc.sim.models`), and where the kernels take a shortcut it
takes the textbook route:

* the plant is ``M(q) ddq = tau - b(q, dq)`` solved with ``numpy.linalg.solve``,
  with ``M`` and ``b`` assembled from the centre-of-mass Jacobians (the
  kernels use the articulated-body algorithm), and the payload as a separate
  point mass (the kernels merge it into the last link);
* the null-space basis, its derivative and the criterion's derivatives are
  dense arrays (the kernels skip their structural zeros);
* ``e = xm - xs`` is a vector, norms are ``numpy.linalg.norm``.

The tests run both over 0.5 s of the paper scenario and require agreement to
1e-9 (relative, or absolute below 1); ``benchmarks/`` times both.  Nothing
in the package imports this module.

Supported: the ``avs`` family of laws, every obstacle motion, friction,
payload and torque limits; measurement noise, drop-outs, delay and actuator
failure are not (the compiled loop is tested against those separately).
"""
# One piece on purpose (~420 lines): the whole closed loop in plain NumPy, a second and
# independent implementation that is checked line by line against the kernels, in one file.
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .models import column_names
from ..scenario import Scenario
from .._glossary import ARM


_ROT90 = np.array([-1.0, 1.0])


def perp(v: np.ndarray) -> np.ndarray:
    """``z x v`` for planar vectors ``v`` (..., 2).

    Parameters
    ----------
    v : (..., 2) float array
        Planar vectors.
    """
    return v[..., ::-1] * _ROT90


@ARM
def link_points(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint positions (n+1, 2) [m]; joint 0 at the origin, row n the end effector."""
    th = np.cumsum(q)
    steps = L[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


@ARM
def point_jacobian(P: np.ndarray, p: np.ndarray, upto: int) -> np.ndarray:
    """Jacobian (2, n) of a point ``p`` fixed to link ``upto - 1``: column i is ``z x (p - P_i)`` for i < upto.

    Parameters
    ----------
    p : (2,) float array
        The point [m].
    upto : int
        The point moves with joints 0 .. upto-1.
    """
    Jp = np.zeros((2, P.shape[0] - 1))
    Jp[:, :upto] = perp(p - P[:upto]).T
    return Jp


# --- obstacles, desired path, reference input --------------------------------------


@ARM
def obstacle_state(ob, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre (2,) [m] and velocity (2,) [m/s] of one obstacle at ``t`` (eq. 49 for ``paper``).

    A planar arm's obstacle: the bounce along ``direction`` (in the x-y plane), the orbit about
    ``axis`` (z: counter-clockwise, -z: clockwise).
    """
    p = np.array(ob.position, float)
    if ob.motion == "paper":
        w = math.pi * ob.frequency
        sn = math.sin(w * t)
        sign = 1.0 if sn >= 0.0 else -1.0  # right-hand derivative at the kinks
        d = np.array(ob.direction[:2], float) / math.hypot(*ob.direction[:2])
        return p + ob.amplitude * (1.0 - abs(sn)) * d, -ob.amplitude * w * math.cos(w * t) * sign * d
    if ob.motion == "static":
        return p, np.zeros(2)
    if ob.motion == "linear":
        v = np.array(ob.velocity, float)
        return p + v * t, v
    w = 2.0 * math.pi * ob.frequency
    ph = w * t + ob.phase
    turn = 1.0 if ob.axis[2] > 0.0 else -1.0
    return (p + ob.amplitude * np.array([math.cos(ph), turn * math.sin(ph)]),
            ob.amplitude * w * np.array([-math.sin(ph), turn * math.cos(ph)]))


@ARM
def desired(ref, t: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Xd, Xd', Xd''`` (n,) at ``t``: the path for x, zero for h (eq. 50).

    Parameters
    ----------
    n : int
        Number of extended coordinates (joints).
    """
    c = np.array(ref.center, float)
    a = np.array(ref.amplitude, float)
    w = 2.0 * math.pi * ref.frequency
    if ref.path == "eight":
        ang = np.array([2.0 * w * t + ref.phase, w * t + ref.phase])
        om = np.array([2.0 * w, w])
        x = c + a * np.array([math.sin(ang[0]), math.cos(ang[1])])
        dx = a * om * np.array([math.cos(ang[0]), -math.sin(ang[1])])
        ddx = -a * om**2 * np.array([math.sin(ang[0]), math.cos(ang[1])])
    else:
        ph = w * t + ref.phase
        x = c + a * np.array([math.cos(ph), math.sin(ph)])
        dx = a * w * np.array([-math.sin(ph), math.cos(ph)])
        ddx = -a * w**2 * np.array([math.cos(ph), math.sin(ph)])
    z = np.zeros(n - 2)
    return np.concatenate([x, z]), np.concatenate([dx, z]), np.concatenate([ddx, z])


@ARM
def reference_input(ref, t: float, n: int) -> np.ndarray:
    """``r = (Xd'' - a1 Xd - a2 Xd') / b`` (n,), so that ``Xm = Xd`` solves eq. (8).

    Parameters
    ----------
    n : int
        Number of extended coordinates (joints).
    """
    a1, a2, b = ref.model
    Xd, dXd, ddXd = desired(ref, t, n)
    return (ddXd - a1 * Xd - a2 * dXd) / b


# --- criterion and extended task space (eqs. 1-3) ---------------------------------------


@ARM
def clearance(P: np.ndarray, link: int, o: np.ndarray, R: float):
    """Clearance ``d`` [m] of circle (o, R) from a link, with ``dd/dq`` (n,), ``dd/do`` (2,),
    ``d2d/dq2`` (n, n) and ``d2d/dq do`` (n, 2).
    """
    n = P.shape[0] - 1
    A, B = P[link], P[link + 1]
    u = B - A
    t = np.dot(o - A, u) / np.dot(u, u)
    H = np.zeros((n, n))
    if 0.0 < t < 1.0:
        # nearest point inside the link: distance to its line
        et = u / np.linalg.norm(u)
        en = perp(et)
        rho = np.dot(en, o - A)
        sg = 1.0 if rho >= 0.0 else -1.0
        idx = np.arange(link + 1)
        g = np.zeros(n)
        g[idx] = -sg * (o - P[idx]) @ et
        mn = np.minimum.outer(idx, idx)
        H[np.ix_(idx, idx)] = -sg * (o - P[mn]) @ en
        Hqo = np.zeros((n, 2))
        Hqo[idx] = -sg * et
        return sg * rho - R, g, sg * en, H, Hqo
    # nearest point is an end of the link
    jp = link if t <= 0.0 else link + 1
    p = P[jp]
    v = o - p
    r = np.linalg.norm(v)
    nh = v / r
    Jp = point_jacobian(P, p, jp)
    g = -nh @ Jp
    proj = (np.eye(2) - np.outer(nh, nh)) / r
    idx = np.arange(jp)
    mx = np.maximum.outer(idx, idx)
    H = Jp.T @ proj @ Jp
    H[np.ix_(idx, idx)] += (p - P[mx]) @ nh  # -nh . d2p/dqi dqj, d2p/dqi dqj = -(p - P_max(i,j))
    return r - R, g, nh, H, -Jp.T @ proj


@ARM
def criterion(sc: Scenario, P, q, opos):
    """``Omega``'s gradient (n,), Hessian (n, n) and mixed derivative (m, n, 2), over the constrained pairs.

    Parameters
    ----------
    sc : Scenario
        The scenario (criterion, obstacles and their links).
    """
    cr = sc.criterion
    n = q.size
    grad = cr.k_q * q
    hess = cr.k_q * np.eye(n)
    mixed = np.zeros((len(sc.obstacles), n, 2))
    for j, ob in enumerate(sc.obstacles):
        for link in (li - 1 for li in ob.links):
            d, g, go, Hqq, Hqo = clearance(P, link, opos[j], ob.radius)
            if d >= cr.d0:
                continue
            z = (cr.d0 - d) / cr.d0
            b1 = -3.0 * cr.k_obstacle * z**2 / cr.d0  # B'(d)
            b2 = 6.0 * cr.k_obstacle * z / cr.d0**2  # B''(d)
            grad = grad + b1 * g
            hess = hess + b2 * np.outer(g, g) + b1 * Hqq
            mixed[j] += b2 * np.outer(g, go) + b1 * Hqo
    return grad, hess, mixed


def null_space(J: np.ndarray, dJ: np.ndarray):
    """``N = [-adj(Ja) Jb; det(Ja) I]`` (n, n-2) and ``dN/dq_i`` (n, n, n-2), with ``dJ[i] = dJ/dq_i``.

    Parameters
    ----------
    J : (2, n) float array
        End-effector Jacobian.
    dJ : (n, 2, n) float array
        ``dJ[i] = dJ/dq_i``.
    """
    n = J.shape[1]

    def adj(A):
        return np.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]])

    Ja, Jb = J[:, :2], J[:, 2:]
    N = np.vstack([-adj(Ja) @ Jb, np.linalg.det(Ja) * np.eye(n - 2)])
    dN = np.zeros((n, n, n - 2))
    for i in range(n):
        dJa, dJb = dJ[i][:, :2], dJ[i][:, 2:]
        ddet = np.trace(adj(Ja) @ dJa)
        dN[i] = np.vstack([-(adj(dJa) @ Jb + adj(Ja) @ dJb), ddet * np.eye(n - 2)])
    return N, dN


@ARM
def extended_state(sc: Scenario, q, dq, opos, ovel):
    """``X = [x; h]``, ``Xdot`` and ``Je = [J; dh/dq]`` (eqs. 1-3).

    Parameters
    ----------
    sc : Scenario
        The scenario.
    """
    L = np.array(sc.robot.link_lengths, float)
    n = q.size
    P = link_points(L, q)
    x = P[n]
    J = point_jacobian(P, x, n)
    # d J[:, j] / d q_i = -(x - P_max(i, j))
    ij = np.arange(n)
    dJ = -(x - P[np.maximum.outer(ij, ij)]).transpose(0, 2, 1)
    N, dN = null_space(J, dJ)
    g, H, G = criterion(sc, P, q, opos)
    h = N.T @ g
    Jh = np.einsum("ira,r->ai", dN, g) + N.T @ H
    hdot = Jh @ dq + sum(N.T @ G[j] @ ovel[j] for j in range(len(opos)))
    X = np.concatenate([x, h])
    Xdot = np.concatenate([J @ dq, hdot])
    return X, Xdot, np.vstack([J, Jh])


# --- the law (eqs. 10, 13-16) -----------------------------------------------------------------


@dataclass(frozen=True)
class Gains:
    """The ``[controller]`` table as arrays (eqs. 10, 14-16).

    Attributes
    ----------
    Lambda1 : ndarray
        (n, n) sliding-surface matrix (eq. 10).
    alpha : ndarray
        (8,) in the order k10, k11, k12, k20, k21, k22, k3, k4.
    w : ndarray
        (8,) adaptation rates.
    beta : ndarray
        (8,) sigma-modification weights.
    K1 : ndarray
        (n,) K1bar.
    K2 : ndarray
        (n, 2n) K2bar.
    K3 : ndarray
        (n, 2n) K3bar.
    K4 : ndarray
        (n, n) K4bar.
    phi : float
        Boundary layer, 0 for sgn.
    use_k4 : bool
        False: law (53).
    adapt : bool
        False: kappa_hat frozen.
    """

    Lambda1: np.ndarray  # (n, n)
    alpha: np.ndarray  # (8,) in the order k10, k11, k12, k20, k21, k22, k3, k4
    w: np.ndarray  # (8,)
    beta: np.ndarray  # (8,)
    K1: np.ndarray  # (n,)
    K2: np.ndarray  # (n, 2n)
    K3: np.ndarray  # (n, 2n)
    K4: np.ndarray  # (n, n)
    phi: float  # boundary layer, 0 for sgn
    use_k4: bool  # False: law (53)
    adapt: bool  # False: kappa_hat frozen

    @classmethod
    def from_scenario(cls, sc: Scenario) -> "Gains":
        c = sc.controller
        n = sc.robot.n

        def eight(v):
            return np.full(8, float(v)) if np.isscalar(v) else np.array(v, float)

        lam = np.full(n, float(c.Lambda1)) if np.isscalar(c.Lambda1) else np.array(c.Lambda1, float)
        return cls(
            np.diag(lam), eight(c.alpha), eight(c.w), eight(c.beta), np.full(n, c.K1_bar),
            np.full((n, 2 * n), c.K2_bar), np.full((n, 2 * n), c.K3_bar), np.full((n, n), c.K4_bar),
            c.boundary_layer, c.name != "avs-53", c.name != "avs-frozen",
        )


@ARM
def avs_control(gains: Gains, xs, xm, r, Je, kappa):
    """Torques ``u = Je^T u*`` (n,), switching vector ``s`` (n,) and ``d kappa_hat/dt`` (8,).

    Parameters
    ----------
    gains : Gains
        The law's gains.
    Je : (n, n) float array
        Extended Jacobian.
    kappa : (8,) float array
        Adaptive gains kappa_hat.
    """
    n = r.size
    G = gains
    e = xm - xs  # eq. (9)
    s = G.Lambda1 @ e[:n] + e[n:]  # eq. (10)
    sgn = np.sign(s) if G.phi == 0.0 else np.clip(s / G.phi, -1.0, 1.0)
    ne1, ne2, nx1, nr1 = np.abs(e).sum(), np.linalg.norm(e), np.abs(xs).sum(), np.abs(r).sum()
    # eqs. (13)-(15), with sgn(v)^T v = |v|_1 in eq. (14)
    reg = np.array([1.0, ne2, ne2**2, nx1, ne2 * nx1, ne2**2 * nx1, ne1, nr1 if G.use_k4 else 0.0])
    ustar = G.K1 + G.K2 @ xs + G.K3 @ e + (G.K4 @ r if G.use_k4 else 0.0)
    ustar = ustar + (kappa * reg) @ (np.outer(G.alpha, s) + sgn)
    # eq. (16)
    dkappa = G.w * (np.abs(s).sum() - G.beta * kappa * (s @ s)) * reg
    if not G.use_k4:
        dkappa[7] = 0.0
    if not G.adapt:
        dkappa[:] = 0.0
    return Je.T @ ustar, s, dkappa


# --- the plant --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Arm:
    """The true arm as arrays: ``n`` links plus, if any, the payload as a point mass at the end effector.

    Body ``k`` (a link or the payload) of mass ``m_k`` and inertia ``I_k``
    about its centre ``c_k`` moves with the joints ``j`` where ``moves[k, j] = 1``.

    Attributes
    ----------
    L : ndarray
        (n,) [m].
    com : ndarray
        (n,) joint to centre of mass [m].
    mass : ndarray
        (bodies,) [kg].
    inertia : ndarray
        (bodies,) [kg m^2].
    moves : ndarray
        (bodies, n).
    payload : bool
        Whether the last body is the payload (a point mass at the end effector).
    visc : ndarray
        (n,) [N m s/rad].
    coul : ndarray
        (n,) [N m].
    v_coul : float
        [rad/s].
    gravity : ndarray
        (2,) [0, g] [m/s^2].
    """

    L: np.ndarray  # (n,) [m]
    com: np.ndarray  # (n,) joint to centre of mass [m]
    mass: np.ndarray  # (bodies,) [kg]
    inertia: np.ndarray  # (bodies,) [kg m^2]
    moves: np.ndarray  # (bodies, n)
    payload: bool
    visc: np.ndarray  # (n,) [N m s/rad]
    coul: np.ndarray  # (n,) [N m]
    v_coul: float  # [rad/s]
    gravity: np.ndarray  # (2,) [0, g] [m/s^2]

    @classmethod
    def from_robot(cls, rb) -> "Arm":
        n = rb.n
        mass = np.array(rb.link_masses, float)
        inertia = np.array(rb.link_inertias, float)
        moves = np.tril(np.ones((n, n)))
        payload = rb.payload_mass > 0.0
        if payload:
            mass = np.append(mass, rb.payload_mass)
            inertia = np.append(inertia, 0.0)
            moves = np.vstack([moves, np.ones(n)])
        return cls(
            np.array(rb.link_lengths, float), np.array(rb.link_com, float), mass, inertia, moves, payload,
            np.array(rb.viscous_friction, float), np.array(rb.coulomb_friction, float), rb.coulomb_velocity,
            np.array([0.0, rb.gravity]),
        )


@ARM
def plant_acceleration(arm: Arm, q, dq, tau):
    """``ddq = M(q)^-1 (tau + friction - b(q, dq))`` from the centre-of-mass Jacobians.

    ``Jc_k[:, j] = z x (c_k - P_j)`` and ``Jw_k[j] = 1`` for the joints body
    ``k`` moves with; ``M = sum_k m_k Jc_k^T Jc_k + I_k Jw_k^T Jw_k`` and, by
    the principle of virtual work, ``b = sum_k m_k Jc_k^T (dJc_k/dt dq + [0, g])``
    with ``dJc_k/dt dq = sum_j z x (v_ck - v_Pj) dq_j``.

    Parameters
    ----------
    arm : Arm
        The true arm.
    """
    n = q.size
    P = link_points(arm.L, q)
    th = np.cumsum(q)
    omega = np.cumsum(dq)
    vP = np.vstack([np.zeros(2), np.cumsum(omega[:, None] * perp(np.diff(P, axis=0)), axis=0)])
    c = P[:n] + arm.com[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
    vc = vP[:n] + omega[:, None] * perp(c - P[:n])
    if arm.payload:
        c = np.vstack([c, P[n]])
        vc = np.vstack([vc, vP[n]])
    moves = arm.moves[:, :, None]
    Jc = perp(c[:, None, :] - P[None, :n, :]) * moves  # (bodies, n, 2)
    dJc_dq = perp(np.einsum("kjr,j->kr", (vc[:, None, :] - vP[None, :n, :]) * moves, dq))
    M = np.einsum("k,kir,kjr->ij", arm.mass, Jc, Jc) + np.einsum("k,ki,kj->ij", arm.inertia, arm.moves, arm.moves)
    b = np.einsum("k,kir,kr->i", arm.mass, Jc, dJc_dq + arm.gravity)
    friction = -arm.visc * dq - arm.coul * np.tanh(dq / arm.v_coul)
    return np.linalg.solve(M, tau + friction - b)


def rk4(f, y, dt):
    """One classical Runge-Kutta step of ``y' = f(y)``.

    Parameters
    ----------
    f : callable
        ``f(y) -> y'``.
    y : float array
        The state.
    dt : float
        Step.
    """
    k1 = f(y)
    k2 = f(y + 0.5 * dt * k1)
    k3 = f(y + 0.5 * dt * k2)
    k4 = f(y + dt * k3)
    return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@ARM
def reference_model_step(xm, r0, r_half, r_end, model, dt):
    """One RK4 step of ``Xm'' = a1 Xm + a2 Xm' + b r`` (eq. 8), ``r`` taken at t, t + dt/2, t + dt.

    Parameters
    ----------
    r0 : (n,) float array
        r(t).
    r_half : (n,) float array
        r(t + dt/2).
    r_end : (n,) float array
        r(t + dt).
    """
    a1, a2, b = model
    n = r0.size

    def f(z, r):
        return np.concatenate([z[n:], a1 * z[:n] + a2 * z[n:] + b * r])

    k1 = f(xm, r0)
    k2 = f(xm + 0.5 * dt * k1, r_half)
    k3 = f(xm + 0.5 * dt * k2, r_half)
    k4 = f(xm + dt * k3, r_end)
    return xm + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# --- the loop ---------------------------------------------------------------------------------


def simulate(sc: Scenario, duration: float | None = None) -> tuple[list[str], np.ndarray]:
    """Run the closed loop of ``sc`` for ``duration`` [s] (default: the scenario's).

    Returns the column names and the logged rows, in the layout of
    ``trajectory.csv`` (:func:`avsc.sim.models.column_names`).

    Parameters
    ----------
    sc : Scenario
        The scenario.
    duration : float, optional
        Simulated time [s] (default: ``simulation.duration``).
    """
    name = sc.controller.name
    if name not in ("avs", "avs-53", "avs-frozen"):
        raise ValueError(f"controller.name: the oracle implements avs, avs-53 and avs-frozen; got {name!r}")
    f = sc.faults
    if f.q_noise_std or f.dq_noise_std or f.drop_probability or f.delay_samples or f.failed_joint:
        raise ValueError("faults: the oracle runs without injected faults")
    gains = Gains.from_scenario(sc)
    arm = Arm.from_robot(sc.robot)
    sim, rb, ref = sc.simulation, sc.robot, sc.reference
    n = rb.n
    T = sim.control_period
    steps = int(round((sim.duration if duration is None else duration) / T))
    h = T / sim.plant_substeps
    L = np.array(rb.link_lengths, float)
    limit = np.array(rb.torque_limits, float) if rb.torque_limits else np.full(n, np.inf)
    q = np.array(rb.q0, float)
    dq = np.array(rb.dq0, float)
    kappa = np.full(8, float(sc.controller.kappa_hat0)) if np.isscalar(sc.controller.kappa_hat0) else np.array(sc.controller.kappa_hat0, float)

    def obstacles(t):
        states = [obstacle_state(ob, t) for ob in sc.obstacles]
        return np.array([s[0] for s in states]).reshape(-1, 2), np.array([s[1] for s in states]).reshape(-1, 2)

    if ref.start == "desired":
        Xd, dXd, _ = desired(ref, 0.0, n)
        xm = np.concatenate([Xd, dXd])
    else:
        X0, Xdot0, _ = extended_state(sc, q, dq, *obstacles(0.0))
        xm = np.concatenate([X0, Xdot0])
    energy = 0.0
    variation = 0.0
    tau_prev = np.zeros(n)
    rows = []
    for k in range(steps):
        t = k * T
        opos, ovel = obstacles(t)
        X, Xdot, Je = extended_state(sc, q, dq, opos, ovel)
        r = reference_input(ref, t, n)
        u, s, dkappa = avs_control(gains, np.concatenate([X, Xdot]), xm, r, Je, kappa)
        tau = np.clip(u, -limit, limit)
        energy += tau @ tau * T
        if k > 0:
            variation += np.abs(tau - tau_prev).sum()
        tau_prev = tau
        if k % sim.log_every == 0:
            P = link_points(L, q)
            clear = np.array([[clearance(P, li, opos[j], ob.radius)[0] for li in range(n)] for j, ob in enumerate(sc.obstacles)])
            Xd, _, _ = desired(ref, t, n)
            rows.append(np.concatenate([[t], q, dq, tau, P[n], Xd[:2], xm[:2], X[2:], s, kappa, opos.ravel(), clear.ravel(), [energy, variation]]))
        # plant (zero-order hold over the period), reference model (eq. 8), adaptive gains (eq. 16)
        y = np.concatenate([q, dq])
        for _ in range(sim.plant_substeps):
            y = rk4(lambda z: np.concatenate([z[n:], plant_acceleration(arm, z[:n], z[n:], tau)]), y, h)
        q, dq = y[:n], y[n:]
        xm = reference_model_step(xm, r, reference_input(ref, t + 0.5 * T, n), reference_input(ref, t + T, n), ref.model, T)
        kappa = np.maximum(kappa + T * dkappa, 0.0)
    return column_names(n, len(sc.obstacles)), np.array(rows)
