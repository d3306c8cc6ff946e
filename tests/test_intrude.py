"""paper-intrude: an obstacle in link 1's sweep, where avoidance decides (README, "Avoidance where it matters")."""
from __future__ import annotations

import pytest

from avsc import compute_metrics, load_scenario, simulate


def _run(name, *sets):
    res = simulate(load_scenario(name, list(sets)))
    return res, compute_metrics(res)


@pytest.mark.parametrize("name, rms_max", [("paper-intrude", 2e-3), ("paper-intrude-1khz", 3e-3)])
def test_avoids_with_the_default_criterion(name, rms_max):
    res, m = _run(name)
    assert res.status == "ok"
    assert not m["collision"]
    assert m["min_clearance_m"] > 0.010
    assert m["rms_error_second_half_m"] <= rms_max


@pytest.mark.parametrize("name", ["paper-intrude", "paper-intrude-1khz"])
def test_collides_without_the_obstacle_term(name):
    _, m = _run(name, "criterion.k_obstacle=0")
    assert m["collision"]
    assert 1 in m["collided_links"]


def test_the_paper_law_as_printed_diverges_there():
    """The reason for the new default: the cubic barrier on h itself (h_scale 1) blows up the loop."""
    res, _ = _run("paper-intrude", "simulation.duration=1", "criterion.h_scale=1", "criterion.barrier_power=3",
                  "criterion.h_normalize=0")
    assert res.status == "diverged"


def test_paper_on_the_new_default_stays_within_ten_percent():
    _, m = _run("paper", "criterion.h_scale='auto'", "criterion.barrier_power=4", "criterion.h_normalize=0.1")
    assert abs(m["rms_error_second_half_m"] - 1.27e-3) <= 0.127e-3
    assert abs(m["min_clearance_m"] - 37.5e-3) <= 3.75e-3
