"""Obstacle motions (eq. 49 and the extra kinds): positions, velocities, the kinks of eq. (49)."""
from __future__ import annotations

import numpy as np
import pytest

from avsc.control.obstacles import obstacle_path, pack_obstacle
from avsc.scenario.schema import Obstacle

PI = np.pi


def _row(motion, position, velocity=(0.0, 0.0), amplitude=0.2, frequency=0.5, phase=0.0, **kw):
    """A planar obstacle's packed row, through the scenario's own validation."""
    return pack_obstacle(Obstacle(motion=motion, position=list(position), velocity=list(velocity),
                                  amplitude=amplitude, frequency=frequency, phase=phase, **kw))


PAPER = _row("paper", [0.1, 0.0])


def test_paper_obstacle_positions():
    # x1o = 0.1, x2o = 0.2 (1 - |sin(pi fo t)|), fo = 0.5 Hz: y = 0.2 at t = 0, 2, 4; y = 0 at t = 1, 3
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 3.0])
    pos, _ = obstacle_path(PAPER, t)
    np.testing.assert_allclose(pos[:, 0], 0.1, rtol=0, atol=0)
    s = np.sqrt(0.5)
    np.testing.assert_allclose(pos[:, 1], [0.2, 0.2 * (1 - s), 0.0, 0.2 * (1 - s), 0.2, 0.0], atol=1e-15)


ROWS = {
    "paper": PAPER,
    "static": _row("static", [0.3, -0.2], [9.0, 9.0], 9.0, 9.0, 9.0),
    "linear": _row("linear", [0.3, -0.2], [0.05, -0.1], 0.0, 0.0),
    "circular": _row("circular", [1.0, 0.2], amplitude=0.15, frequency=0.4, phase=0.7),
}


@pytest.mark.parametrize("kind", sorted(ROWS))
def test_velocity_is_derivative_of_position(kind):
    row = ROWS[kind]
    h = 1e-6
    t = np.linspace(0.05, 3.95, 40)
    t = t[np.abs(np.sin(PI * 0.5 * t)) > 1e-3]  # away from the kinks of eq. (49)
    _, vel = obstacle_path(row, t)
    pp, _ = obstacle_path(row, t + h)
    pm, _ = obstacle_path(row, t - h)
    np.testing.assert_allclose(vel, (pp - pm) / (2 * h), rtol=1e-6, atol=1e-9)


def test_circular_and_linear_closed_form():
    pos, _ = obstacle_path(ROWS["circular"], [0.0, 1.25])
    np.testing.assert_allclose(pos[0], [1.0 + 0.15 * np.cos(0.7), 0.2 + 0.15 * np.sin(0.7)], atol=1e-15)
    np.testing.assert_allclose(np.hypot(*(pos[1] - [1.0, 0.2])), 0.15, rtol=1e-14)
    pos, vel = obstacle_path(ROWS["linear"], [2.0])
    np.testing.assert_allclose(pos[0], [0.4, -0.4], atol=1e-15)
    np.testing.assert_allclose(vel[0], [0.05, -0.1], atol=0)
    pos, vel = obstacle_path(ROWS["static"], [0.0, 7.0])
    np.testing.assert_array_equal(pos, [[0.3, -0.2], [0.3, -0.2]])
    np.testing.assert_array_equal(vel, 0.0)


def test_paper_obstacle_velocity_at_start_is_right_hand_derivative():
    # just after t = 0 the obstacle moves down at 0.2 pi fo = 0.314 m/s
    _, vel = obstacle_path(PAPER, [0.0, 1e-9])
    np.testing.assert_allclose(vel[:, 1], -0.2 * PI * 0.5, rtol=1e-12)


@pytest.mark.parametrize("t_kink", [2.0, 4.0, 6.0])
def test_paper_obstacle_velocity_at_later_kinks_is_right_hand_derivative(t_kink):
    _, vel = obstacle_path(PAPER, [t_kink, t_kink + 1e-9])
    # the value just after the kink is unambiguous
    assert vel[1, 1] == pytest.approx(-0.2 * PI * 0.5, rel=1e-6)
    assert vel[0, 1] == pytest.approx(vel[1, 1], rel=1e-6)


@pytest.mark.parametrize("kind", sorted(ROWS))
def test_planar_motion_is_the_spatial_one_in_the_xy_plane(kind):
    # one compiled function moves both arms' obstacles: the first two coordinates of the 3-D
    # motion (z = 0, bounce along +y, orbit about z) are the planar ones, bit for bit
    t = np.linspace(0.0, 3.9, 27)
    p2, v2 = obstacle_path(ROWS[kind], t, dim=2)
    p3, v3 = obstacle_path(ROWS[kind], t, dim=3)
    np.testing.assert_array_equal(p2, p3[:, :2])
    np.testing.assert_array_equal(v2, v3[:, :2])
    np.testing.assert_array_equal(p3[:, 2], 0.0)
    np.testing.assert_array_equal(v3[:, 2], 0.0)


def test_bounce_along_a_direction_and_orbit_about_an_axis():
    d = np.array([1.0, 2.0, -2.0]) / 3.0
    row = pack_obstacle(Obstacle(motion="paper", position=[0.1, 0.2, 0.3], direction=list(3.0 * d)))
    pos, _ = obstacle_path(row, [0.0, 1.0], dim=3)
    np.testing.assert_allclose(pos[0], [0.1, 0.2, 0.3] + 0.2 * d, atol=1e-15)   # t = 0: the top of the bounce
    np.testing.assert_allclose(pos[1], [0.1, 0.2, 0.3], atol=1e-15)             # f t = 1/2: the bottom
    a = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    row = pack_obstacle(Obstacle(motion="circular", position=[0.0, 0.0, 0.5], amplitude=0.1, frequency=0.3,
                                 axis=list(a)))
    pos, vel = obstacle_path(row, np.linspace(0.0, 3.0, 13), dim=3)
    r = pos - [0.0, 0.0, 0.5]
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), 0.1, rtol=1e-14)     # on the orbit
    np.testing.assert_allclose(r @ a, 0.0, atol=1e-15)                          # in the plane normal to a
    np.testing.assert_allclose(vel @ a, 0.0, atol=1e-15)
