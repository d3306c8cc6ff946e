"""Contact is seen at every control period, not only at the logged rows (sim.contact)."""
from __future__ import annotations

import numpy as np

from avsc import compute_metrics, load_scenario, simulate

# A small obstacle crosses link 1 of the paper's arm (stretched along +x at t = 0) at x = 0.3 m,
# moving up at 5 m/s from y = -0.25 m: it is on the link's line at t = 0.05 s and overlaps the link
# for about 2 r / v = 8 ms, between the log rows at t = 0 and 0.1 s.  The obstacle term is off, so
# nothing tries to avoid it.
CROSSING = [
    "obstacles=[{motion='linear', position=[0.3, -0.25], velocity=[0.0, 5.0], radius=0.02, links=[1]}]",
    "criterion.k_obstacle=0",
    "simulation.duration=0.2",
    "simulation.log_every=1000",
]


def test_a_contact_shorter_than_the_log_interval_is_caught():
    sc = load_scenario("paper", CROSSING)
    assert sc.simulation.control_period * sc.simulation.log_every == 0.1
    res = simulate(sc)
    clear = res.data[:, [i for i, c in enumerate(res.columns) if c.startswith("clearance")]]
    assert np.all(clear > 0.0)                 # the log rows alone see no contact
    assert res.status == "collided"
    assert "mm deep" in res.message
    met = compute_metrics(res)
    assert met["collision"] and met["status"] == "collided"
    assert 0.04 < met["first_contact_time_s"] < 0.06
    assert met["first_contact_link"] == 1
    assert 0.0 < met["first_contact_depth_m"] <= 0.02 + 1e-9   # at most the obstacle's radius
    assert met["max_penetration_m"] == met["first_contact_depth_m"]
    assert met["min_clearance_m"] == -met["max_penetration_m"]
    assert 0.0 < met["contact_periods_s"] < 0.02
    assert met["collided_links"] == [1]


def test_no_contact_leaves_the_record_empty():
    sc = load_scenario("paper", CROSSING[1:3] + [
        "obstacles=[{motion='static', position=[0.3, -0.25], radius=0.02, links=[1]}]"])
    met = compute_metrics(simulate(sc))
    assert met["first_contact_time_s"] is None and met["max_penetration_m"] == 0.0
    assert not met["collision"]


def test_the_terminal_and_the_report_say_the_first_contact(tmp_path, capsys):
    from avsc.cli import main

    out = tmp_path / "graze"
    rc = main(["run", "paper", "--out", str(out), "--no-figures", *sum((["--set", s] for s in CROSSING), [])])
    assert rc == 3                                # collided
    printed = capsys.readouterr().out
    assert "collision: first at t = 0.0" in printed and "mm deep (link 1)" in printed
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "first_contact_time_s" in html and "first_contact_depth" in html
