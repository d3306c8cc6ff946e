"""Geometry checked at load time, in plain numpy (independent of the compiled kernels)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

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


def desired_path_points(ref: Reference, samples: int = _PATH_SAMPLES) -> np.ndarray:
    """Points of one period of the desired path (samples, 2) [m] (see :mod:`avsc.control.reference`).

    Parameters
    ----------
    ref : Reference
        The ``[reference]`` table.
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


def obstacle_start(ob: Obstacle) -> tuple[float, float]:
    """Centre of an obstacle at t = 0 [m] (see :mod:`avsc.control.obstacles`).

    Parameters
    ----------
    ob : Obstacle
        One ``[[obstacles]]`` entry.
    """
    px, py = ob.position
    if ob.motion == "paper":  # eq. (49): y = py + amplitude (1 - |sin 0|)
        return px, py + ob.amplitude
    if ob.motion == "circular":
        return px + ob.amplitude * math.cos(ob.phase), py + ob.amplitude * math.sin(ob.phase)
    return px, py


def initial_clearances(robot: Robot, ob: Obstacle) -> np.ndarray:
    """Clearance of an obstacle from every link at t = 0 (n,) [m]: distance to the segment minus the radius.

    Parameters
    ----------
    robot : Robot
        The ``[robot]`` table (link lengths and ``q0``).
    ob : Obstacle
        One ``[[obstacles]]`` entry.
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
        d = initial_clearances(robot, ob)
        i = int(np.argmin(d))
        if d[i] < 0.0:
            keys = {"paper": "position/amplitude", "circular": "position/amplitude/phase"}.get(ob.motion, "position")
            raise ValueError(
                f"obstacles.{j}: starts inside link {i + 1} (clearance {d[i]:.4g} m at t = 0); "
                f"change obstacles.{j}.{keys}/radius or robot.q0/link_lengths"
            )
