"""avsc envelope: the outcome map of moving obstacles (avsc.envelope)."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from avsc import load_scenario
from avsc.cli import main
from avsc.studies.envelope import EnvelopeSpec, cell_overrides, link_height


def test_cell_obstacle_reaches_below_the_working_posture_at_the_requested_speed():
    sc = load_scenario("paper-intrude")
    spec = EnvelopeSpec()
    cell = load_scenario("paper-intrude", cell_overrides(spec, sc, 2.0, 0.3))
    ob = cell.obstacles[0]
    assert ob.motion == "paper" and ob.links == [1, 2]
    assert ob.position[0] == 0.3
    assert ob.position[1] == pytest.approx(link_height(sc, 0.3) - spec.depth)
    # peak speed of y = p + A (1 - |sin(pi f t)|) is A pi f
    assert ob.amplitude * np.pi * ob.frequency == pytest.approx(2.0)
    # the working posture of the paper arm: link 1 from the base to the elbow at (0.329, -0.376)
    assert link_height(sc, 0.329347663) == pytest.approx(-0.376204887, abs=1e-6)


def test_envelope_command_writes_the_map(tmp_path):
    out = tmp_path / "env"
    rc = main(["envelope", "paper-intrude", "--speeds", "0.5", "--offsets", "0.3,0.6", "--out", str(out), "-q", "--workers", "1"])
    assert rc == 0
    for name in ("envelope.csv", "envelope.md", "envelope_map.png", "scenario.toml"):
        assert (out / name).is_file()
    rows = list(csv.DictReader(open(out / "envelope.csv", encoding="utf-8")))
    assert [r["offset_m"] for r in rows] == ["0.3", "0.6"]
    by = {r["offset_m"]: r for r in rows}
    # onto link 1 at 0.5 m/s the law avoids; without the obstacle term the arm is hit
    assert by["0.3"]["outcome"] == "avoided" and float(by["0.3"]["min_clearance_mm"]) > 0
    assert by["0.3"]["no_term_outcome"] == "collided"
    for r in rows:
        assert r["outcome"] in ("avoided", "collided", "lost tracking", "diverged")
        assert (r["outcome"] == "collided") == (float(r["min_clearance_mm"]) < 0 and r["status"] == "collided")


def test_envelope_bad_input_is_one_line(capsys, tmp_path):
    assert main(["envelope", "paper-intrude", "--speeds", "0", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "speeds" in err and "Traceback" not in err and not (tmp_path / "x").exists()
