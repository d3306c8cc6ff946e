"""A collision the law cannot avoid on a spatial arm is reported, and the run goes on tracking.

Two 5 cm spheres close on the Panda's elbow from both sides, or one bounces down onto it (eq. 49 along +y and -y, deepest 5 cm
from the elbow's frame, so they reach into its capsule).  With the paper's criterion (a constant
scale of h, the exact h-rate) the h-row grows with the barrier and the runs diverged at t = 2.26 s and 1.60 s;
with the state-dependent gain of the h-axis and the feed bound (``h_normalize``, ``h_feed_limit``,
the spatial defaults now) the spheres hit the arm and the hand stays on its path.  These runs turn
the clearance dampers off (they avoid the sphere onto the elbow); with the dampers, the default,
neither case diverges either.
"""
from __future__ import annotations

import pytest

from avsc import compute_metrics, load_scenario, simulate

TWO_CLOSING = [
    "simulation.duration=3",
    "obstacles=[{motion='paper', radius=0.05, position=[-0.1651, 0.05, 0.6148], direction=[0.0, 1.0, 0.0], "
    "amplitude=0.2, frequency=0.2, links=[1,2,3,4,5,6,7]}, {motion='paper', radius=0.05, "
    "position=[-0.1651, -0.05, 0.6148], direction=[0.0, -1.0, 0.0], amplitude=0.2, frequency=0.2, "
    "links=[1,2,3,4,5,6,7]}]",
]


# one sphere bouncing down onto the elbow (eq. 49 along +z, deepest 2 cm above the elbow's frame):
# the paper's criterion diverged at t = 1.60 s
ONTO_ELBOW = [
    "simulation.duration=3",
    "obstacles=[{motion='paper', radius=0.05, position=[-0.1651, 0.0, 0.635], direction=[0.0, 0.0, 1.0], "
    "amplitude=0.2, frequency=0.2, links=[1,2,3,4,5,6,7]}]",
]
CASES = {"two-closing": TWO_CLOSING, "onto-elbow": ONTO_ELBOW}


def _run(case, *sets):
    res = simulate(load_scenario("panda", [*CASES[case], *sets]))
    return res, compute_metrics(res)


NO_DAMPERS = ("criterion.damper_force=0", "criterion.damper_damping=0")


@pytest.mark.parametrize("case", sorted(CASES))
def test_spheres_on_the_elbow_collide_without_diverging(case):
    res, m = _run(case, *NO_DAMPERS)
    assert res.status == "collided" and m["t_end"] == pytest.approx(3.0)
    assert m["collision"] and 4 in m["collided_links"]
    assert m["rms_model_error_second_half_m"] < 2e-3  # the hand keeps to the reference model


@pytest.mark.parametrize("case", sorted(CASES))
def test_with_the_clearance_dampers_neither_case_diverges(case):
    res, m = _run(case)
    assert res.status in ("ok", "collided") and m["t_end"] == pytest.approx(3.0)
    assert m["rms_model_error_second_half_m"] < 0.05
    if case == "onto-elbow":
        assert not m["collision"] and m["min_clearance_m"] > 0.0  # avoided


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_paper_criterion_diverges_there(case):
    # the paper's criterion and eq. (16) as printed (the bounded gains alone also keep some cases finite)
    res, _ = _run(case, "criterion.h_normalize=0", "criterion.h_feed_limit=0", "controller.adaptation=eq16", *NO_DAMPERS)
    assert res.status == "diverged"
