"""The robustness view of a sweep table: the paper's bar, and the figure."""
from __future__ import annotations

import numpy as np

from avsc.views import sweep_plot as sp


def _table():
    return {
        "run": np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
        "robot.payload_mass": np.array([0.0, 1.0, 2.0, 3.0, 0.5, 1.5]),
        "robot.viscous_friction": np.array([0.0, 0.5, 1.0, 1.5, 2.0, 0.1]),
        "status": np.array(["ok", "ok", "ok", "diverged", "ok", "error"]),
        # 2 mm exactly meets the bar; 10 mm clearance exactly does not
        "rms_error_second_half_m": np.array([1e-3, 2e-3, 2.5e-3, np.nan, 1e-3, np.nan]),
        "min_clearance_m": np.array([0.03, 0.03, 0.03, 0.03, 0.010, np.nan]),
        "collision": np.array(["false", "false", "false", "false", "false", "false"]),
    }


def test_the_bar_is_the_papers_acceptance():
    t = _table()
    assert sp.swept_keys(t) == ["robot.payload_mass", "robot.viscous_friction"]
    np.testing.assert_array_equal(sp.meets_bar(t), [True, True, False, False, False, False])
    t["collision"][0] = "true"
    assert not sp.meets_bar(t)[0]


def test_the_figure_and_the_command(tmp_path, capsys):
    import csv

    t = _table()
    with open(tmp_path / "sweep.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(t))
        for i in range(6):
            w.writerow([repr(float(t[k][i])) if t[k].dtype.kind == "f" else t[k][i] for k in t])
    back = sp.read_table(tmp_path / "sweep.csv")
    np.testing.assert_array_equal(sp.meets_bar(back), sp.meets_bar(t))
    assert sp.main([str(tmp_path)]) == 0
    assert "2 of 6 runs (33.3 %) meet the bar" in capsys.readouterr().out
    assert (tmp_path / "robustness.png").stat().st_size > 5000 and not (tmp_path / "robustness.svg").exists()
    assert sp.main([str(tmp_path), "--svg"]) == 0  # the SVG only when asked, as `avsc sweep --svg`
    assert (tmp_path / "robustness.svg").is_file()
