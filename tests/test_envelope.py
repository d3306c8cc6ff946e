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
    rc = main(["envelope", "paper-intrude", "--speeds", "0.5", "--offsets", "0.3,0.6", "--out", str(out), "-q", "--workers", "1",
               "--baseline", "none"])  # the baseline beside the law: test_envelope_runs_the_baseline_beside_the_law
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


def test_spatial_cells_bounce_a_sphere_through_a_point_of_the_arm():
    from avsc.robot.load import load_arm
    from avsc.robot.spatial_step import new_work, pose_kinematics_into, start_orientation
    from avsc.studies.envelope_spatial import approach_point

    sc = load_scenario("panda")
    arm = load_arm("panda")
    q0 = np.asarray(sc.robot.q0, float)
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q0, np.zeros_like(q0), start_orientation(arm.kin, q0), sw)
    moving = [l for l in range(arm.kin.cap_link.shape[0]) if arm.kin.cap_link[l] >= 0]
    for o in (0.2, 0.5, 0.9):
        p, d = approach_point(sc, o)
        assert np.linalg.norm(d) == pytest.approx(1.0)
        # the point is on one capsule's axis, and d is normal to that axis
        on = []
        for l in moving:
            a, b = sw.cap_A[l], sw.cap_B[l]
            u = b - a
            t = np.clip((p - a) @ u / (u @ u), 0.0, 1.0)
            if np.linalg.norm(a + t * u - p) < 1e-9:
                on.append(abs(d @ u) / np.linalg.norm(u))
        assert on and min(on) < 1e-9
    spec = EnvelopeSpec(speeds=(0.5,), offsets=(0.5,))
    cell = load_scenario("panda", cell_overrides(spec, sc, 0.5, 0.5))
    ob = cell.obstacles[0]
    p, d = approach_point(sc, 0.5)
    # deepest point depth beyond the arm's axis along -d, peak speed amplitude pi f
    np.testing.assert_allclose(ob.position, p - spec.depth * d, atol=1e-12)
    assert ob.amplitude * np.pi * ob.frequency == pytest.approx(0.5)
    assert ob.links == list(range(1, 8))
    with pytest.raises(ValueError, match="fractions"):
        approach_point(sc, 1.5)


@pytest.mark.slow
def test_envelope_runs_the_baseline_beside_the_law(tmp_path, capsys):
    out = tmp_path / "env"
    rc = main(["envelope", "paper-intrude-1khz", "--speeds", "0.5", "--offsets", "0.3,0.8", "--duration", "4",
               "--out", str(out), "--workers", "1"])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "envelope.csv", encoding="utf-8")))
    printed = capsys.readouterr().out
    for who, key in (("avs", "outcome"), ("qp-damper", "baseline_outcome")):
        counts = {oc: sum(r[key] == oc for r in rows) for oc in ("avoided", "collided", "lost tracking", "diverged")}
        assert f"{who}: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + " of 2 cells" in printed
    assert "baseline `qp-damper`" in (out / "envelope.md").read_text()
    assert (out / "envelope_map.png").is_file()


def test_an_unknown_baseline_is_one_line(capsys, tmp_path):
    assert main(["envelope", "paper-intrude", "--baseline", "nope", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "--baseline" in err and "Traceback" not in err and not (tmp_path / "x").exists()
