"""Geometry checked at load time, in plain numpy (independent of the compiled kernels)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from .._glossary import ARM

if TYPE_CHECKING:
    from .schema import Obstacle, Reference, Robot

# --- geometry checked at load time ----------------------------------------------
#
# Two scenarios are refused because no run of them can mean anything: a desired
# path the arm cannot reach (the error would be dominated by geometry, not by the
# law), and an obstacle that overlaps a link at t = 0 (the run would start in
# collision).  Both are checked here in plain numpy, independently of the compiled
# kernels (tests compare the two).

_PATH_SAMPLES = 4096


@ARM
def desired_path_points(ref: Reference, samples: int = _PATH_SAMPLES) -> np.ndarray:
    """Points of one period of the desired path (samples, 2) [m] (see :mod:`avsc.control.reference`).

    Parameters
    ----------
    samples : int, optional
        Number of points over one period.
    """
    u = np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
    (cx, cy), (ax, ay), ph = ref.center, ref.amplitude, ref.phase
    if ref.path == "eight":
        return np.column_stack([cx + ax * np.sin(2.0 * u + ph), cy + ay * np.cos(u + ph)])
    return np.column_stack([cx + ax * np.cos(u + ph), cy + ay * np.sin(u + ph)])


def _check_reach(robot: Robot, ref: Reference) -> None:
    L = np.asarray(robot.link_lengths)
    outer = float(np.sum(L))
    inner = max(0.0, 2.0 * float(np.max(L)) - outer)
    r = np.hypot(*desired_path_points(ref).T)
    far, near = float(np.max(r)), float(np.min(r))
    if far > outer * (1.0 + 1e-12):
        raise ValueError(
            f"reference: the desired path reaches {far:.6g} m from the base, beyond the arm's reach of "
            f"{outer:.6g} m (the sum of robot.link_lengths); change reference.center/amplitude or the links"
        )
    if near < inner * (1.0 - 1e-12):
        raise ValueError(
            f"reference: the desired path passes {near:.6g} m from the base, inside the disc of radius "
            f"{inner:.6g} m the arm cannot reach (2 max(robot.link_lengths) - their sum); "
            "change reference.center/amplitude"
        )


@ARM
def obstacle_start(ob: Obstacle) -> tuple[float, float]:
    """Centre of an obstacle at t = 0 [m] (see :mod:`avsc.control.obstacles`)."""
    px, py = ob.position
    if ob.motion == "paper":  # eq. (49): y = py + amplitude (1 - |sin 0|)
        return px, py + ob.amplitude
    if ob.motion == "circular":
        return px + ob.amplitude * math.cos(ob.phase), py + ob.amplitude * math.sin(ob.phase)
    return px, py


@ARM
def initial_clearances(robot: Robot, ob: Obstacle) -> np.ndarray:
    """Clearance of an obstacle from every link at t = 0 (n,) [m]: distance to the segment minus the radius.

    Parameters
    ----------
    robot : Robot
        The ``[robot]`` table (link lengths and ``q0``).
    """
    L = np.asarray(robot.link_lengths)
    th = np.cumsum(robot.q0)
    P = np.vstack([[0.0, 0.0], np.cumsum(np.column_stack([L * np.cos(th), L * np.sin(th)]), axis=0)])
    o = np.asarray(obstacle_start(ob))
    a, b = P[:-1], P[1:]
    ab = b - a
    t = np.clip(np.sum((o - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    nearest = a + t[:, None] * ab
    return np.hypot(*(o - nearest).T) - ob.radius


def _check_obstacles_clear(robot: Robot, obstacles: list[Obstacle]) -> None:
    for j, ob in enumerate(obstacles):
        _refuse_contact(j, ob, initial_clearances(robot, ob), "robot.q0/link_lengths")


def _refuse_contact(j: int, ob: Obstacle, d: np.ndarray, arm_keys: str) -> None:
    """Refuse obstacle ``j`` if its smallest clearance ``d`` (n,) [m] at t = 0 is not > 0.

    A run that starts with a link touching or inside an obstacle starts in collision: its
    clearance is 0 or negative from the first sample, whatever the law does.
    """
    if not len(d):
        return
    i = int(np.argmin(d))
    if d[i] > 0.0:
        return
    keys = {"paper": "position/amplitude", "circular": "position/amplitude/phase"}.get(ob.motion, "position")
    where = f"starts inside link {i + 1}" if d[i] < 0.0 else f"starts touching link {i + 1}"
    raise ValueError(
        f"obstacles.{j}: {where} (clearance {d[i]:.4g} m at t = 0; must be > 0); "
        f"change obstacles.{j}.{keys}/radius or {arm_keys}"
    )


# --- spatial arms: spheres against the capsules of the links ------------------------------------


def spatial_obstacle_start(ob: Obstacle) -> np.ndarray:
    """Centre (3,) [m] of a sphere at t = 0 (:mod:`avsc.control.obstacles`).

    Parameters
    ----------
    ob : Obstacle
        One ``[[obstacles]]`` entry of a spatial arm (3-entry ``position``).
    """
    p = np.asarray(ob.position, float)
    if ob.motion == "paper":  # p + amplitude (1 - |sin 0|) d
        d = np.asarray(ob.direction, float)
        return p + ob.amplitude * d / np.linalg.norm(d)
    if ob.motion == "circular":
        from ..control.obstacles import orbit_frame  # plain numpy

        e1, e2 = orbit_frame(ob.axis)
        return p + ob.amplitude * (math.cos(ob.phase) * e1 + math.sin(ob.phase) * e2)
    return p


def capsule_segments(kin, q) -> tuple[np.ndarray, np.ndarray]:
    """World end points (c, 3) [m] of every capsule's axis at ``q``, in plain numpy.

    The same frames as :func:`avsc.robot.spatial.frames_into` (each body placed from its
    parent by ``T_pos``/``T_rot``, then turned about its joint axis through ``j_pos`` by
    ``q_i - q_ref_i``), written independently of the compiled kernel.

    Parameters
    ----------
    kin : SpatialKin
        The arm's geometry (:func:`avsc.robot.load.load_arm`).
    q : (n,) array_like
        Joint angles [rad].

    Returns
    -------
    A, B : (c, 3) float arrays
        The ``cap_a`` and ``cap_b`` ends in the world.
    """
    q = np.asarray(q, float)
    n = q.shape[0]
    R, p = [], []
    Rp, pp = np.eye(3), np.zeros(3)
    for i in range(n):
        Rb = Rp @ kin.T_rot[i]
        pb = pp + Rp @ kin.T_pos[i]
        u = kin.j_axis[i]
        th = q[i] - kin.q_ref[i]
        K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        Rq = np.eye(3) * math.cos(th) + math.sin(th) * K + (1.0 - math.cos(th)) * np.outer(u, u)
        Ri = Rb @ Rq
        anchor = pb + Rb @ kin.j_pos[i]
        Rp, pp = Ri, anchor - Ri @ kin.j_pos[i]
        R.append(Rp)
        p.append(pp)
    A, B = np.array(kin.cap_a, float), np.array(kin.cap_b, float)
    for c, L in enumerate(kin.cap_link):
        if L >= 0:
            A[c] = p[L] + R[L] @ kin.cap_a[c]
            B[c] = p[L] + R[L] @ kin.cap_b[c]
    return A, B


@ARM
def spatial_initial_clearances(kin, q0, ob: Obstacle) -> np.ndarray:
    """Clearance (n,) [m] of a sphere from every link of a spatial arm at t = 0.

    Per link, the smallest over its capsules of the distance from the sphere's centre to the
    capsule's axis segment minus both radii, as the loop logs ``clearance{j}_{i}``; a link
    without a capsule is ``inf``.

    Parameters
    ----------
    q0 : (n,) array_like
        Initial joint angles [rad].
    ob : Obstacle
        One ``[[obstacles]]`` entry (3-entry ``position``).
    """
    A, B = capsule_segments(kin, q0)
    o = spatial_obstacle_start(ob)
    u = B - A
    uu = np.sum(u * u, axis=1)
    t = np.where(uu > 1e-24, np.sum((o - A) * u, axis=1) / np.where(uu > 1e-24, uu, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    d = np.linalg.norm(o - (A + t[:, None] * u), axis=1) - np.asarray(kin.cap_r) - ob.radius
    out = np.full(len(q0), math.inf)
    for c, L in enumerate(kin.cap_link):
        if L >= 0:
            out[L] = min(out[L], d[c])
    return out


def _check_spatial_obstacles_clear(kin, q0, obstacles: list[Obstacle]) -> None:
    for j, ob in enumerate(obstacles):
        _refuse_contact(j, ob, spatial_initial_clearances(kin, q0, ob), "robot.q0")
