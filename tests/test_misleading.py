"""Results that say what happened: an obstacle touching a link at t = 0 refused."""
from __future__ import annotations

import numpy as np
import pytest

from avsc import load_scenario
from avsc.scenario import ScenarioError


# --- 6. an obstacle touching a link at t = 0 is refused -----------------------------------------------


def _error(name: str, overrides: list[str]) -> str:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(name, overrides)
    return str(exc.value)


def test_obstacle_touching_a_link_at_start_is_refused():
    # the stretched paper arm lies on the x axis: a static disc of radius 0.05 centred 0.05 above
    # x = 0.75 touches link 2 (clearance exactly 0)
    msg = _error("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.05]"])
    assert "obstacles.0: starts touching link 2 (clearance 0 m at t = 0; must be > 0)" in msg
    assert "\n" not in msg
    # a hair above, it loads
    load_scenario("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.0500001]"])


def _panda_capsule(link: int):
    """The world end points and radius of the first capsule of ``link`` (1-based) at the panda's q0."""
    from avsc.robot.load import load_arm
    from avsc.robot.spatial import capsule_points

    sc = load_scenario("panda")
    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    A, B = capsule_points(arm.kin, np.array(rb.q0))  # the loop's own compiled kinematics
    c = int(np.flatnonzero(arm.kin.cap_link == link - 1)[0])
    return sc, arm, A[c], B[c], float(arm.kin.cap_r[c])


def test_spatial_obstacle_inside_a_link_at_start_is_refused():
    pytest.importorskip("mujoco")
    sc, arm, a, b, r = _panda_capsule(4)
    mid = 0.5 * (a + b)
    pos = ", ".join(repr(float(v)) for v in mid)
    msg = _error("panda", ["obstacles.0.motion='static'", f"obstacles.0.position=[{pos}]"])
    assert "obstacles.0: starts inside link 4 (clearance " in msg and "must be > 0" in msg and "\n" not in msg


def test_spatial_start_clearance_matches_the_compiled_kinematics():
    pytest.importorskip("mujoco")
    from avsc.robot.spatial import capsule_points
    from avsc.scenario.geometry import capsule_segments, spatial_initial_clearances

    sc, arm, a, b, r = _panda_capsule(4)
    rng = np.random.default_rng(3)
    for q in [np.array(sc.robot.q0)] + [rng.uniform(-2.5, 2.5, arm.n) for _ in range(5)]:
        A, B = capsule_segments(arm.kin, q)
        A2, B2 = capsule_points(arm.kin, q)
        np.testing.assert_allclose(A, A2, rtol=0, atol=1e-12)
        np.testing.assert_allclose(B, B2, rtol=0, atol=1e-12)
    # a sphere centred on the capsule's end a, 0.3 m out along the normal of its axis
    u = (b - a) / np.linalg.norm(b - a)
    nrm = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    nrm /= np.linalg.norm(nrm)
    ob = sc.obstacles[0].model_copy(update={"motion": "static", "position": list(a + 0.3 * nrm)})
    d = spatial_initial_clearances(arm.kin, sc.robot.q0, ob)
    assert d[3] <= 0.3 - r - ob.radius + 1e-12  # link 4's clearance: at most that capsule's
