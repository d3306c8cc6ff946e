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
                  "criterion.h_normalize=0", "criterion.k_obstacle=2", "criterion.d0=0.1")
    assert res.status == "diverged"


def test_paper_on_the_new_default_stays_within_ten_percent():
    _, m = _run("paper", "criterion.h_scale='auto'", "criterion.barrier_power=4", "criterion.h_normalize=0.1")
    assert abs(m["rms_error_second_half_m"] - 1.27e-3) <= 0.127e-3
    assert abs(m["min_clearance_m"] - 37.5e-3) <= 3.75e-3


def test_the_barrier_defaults_reach_further_on_planar_arms_only():
    """k_obstacle 20 J and d0 0.2 m for a user's planar arm; the paper scenes and spatial arms keep 2 J, 0.1 m."""
    from pathlib import Path

    import avsc.scenario.scenes as scenes

    cr = load_scenario("four-link").criterion
    assert (cr.k_obstacle, cr.d0) == (20.0, 0.2)
    cr = load_scenario("paper").criterion
    assert (cr.k_obstacle, cr.d0) == (2.0, 0.1)
    cr = load_scenario("paper-intrude").criterion
    assert (cr.k_obstacle, cr.d0) == (20.0, 0.2)
    text = (Path(scenes.__file__).parent / "panda.toml").read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if not ln.startswith(("k_obstacle", "d0"))]
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "own-panda.toml"
        f.write_text("\n".join(lines) + "\n", encoding="utf-8")
        cr = load_scenario(str(f)).criterion
    assert (cr.k_obstacle, cr.d0) == (2.0, 0.1)


def test_a_fast_obstacle_onto_link_one_is_avoided():
    """The envelope's cell at 2 m/s, offset 0.3 m: with the barrier of 2 J and 0.1 m it reached 22 mm into link 1."""
    from avsc.studies.envelope import EnvelopeSpec, cell_overrides

    base = load_scenario("paper-intrude")
    res, m = _run("paper-intrude", *cell_overrides(EnvelopeSpec(), base, 2.0, 0.3))
    assert res.status == "ok"
    assert not m["collision"] and m["min_clearance_m"] > 0.010
    assert m["rms_model_error_second_half_m"] <= 3e-3
