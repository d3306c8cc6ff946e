"""``avsc stability``: the map folder, its cells against direct runs, bad input, and the figure."""
from __future__ import annotations

import numpy as np
import pytest

import avsc
from avsc.studies import stability as st
from avsc.cli import main
from avsc.views.stability_plot import plot_stability_map
from helpers import assert_refused

SHORT = ["--periods-ms", "0.1,1", "--values", "1,auto", "--duration", "1", "-q"]


@pytest.fixture(scope="module")
def short_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("maps") / "m"
    assert main(["stability", "paper", "--out", str(out), "--workers", "1", *SHORT]) == 0
    return out


def test_map_folder_is_complete(short_map):
    names = sorted(p.name for p in short_map.iterdir())
    assert names == ["scenario.toml", "stability.csv", "stability_map.png"]  # the SVG only with --svg
    assert not [p for p in short_map.parent.iterdir() if p.name.startswith(".")]  # no temporary left
    assert short_map.joinpath("stability_map.png").stat().st_size > 5000


def test_cells_are_the_direct_runs_in_input_order(short_map):
    rows = st.read_csv(short_map / "stability.csv")
    assert [(r["requested"], r["control_period_s"]) for r in rows] == [
        ("1", 1e-4), ("1", 1e-3), ("auto", 1e-4), ("auto", 1e-3)]
    auto = avsc.load_scenario("paper", ["criterion.h_scale=auto"]).criterion.h_scale
    assert rows[2]["value"] == rows[3]["value"] == auto
    for r in rows:
        sc = avsc.load_scenario("paper", [
            "simulation.duration=1", f"simulation.control_period={r['control_period_s']!r}",
            f"simulation.log_every={st.log_every_for(r['control_period_s'])}",
            f"criterion.h_scale={r['requested']}"])
        m = avsc.compute_metrics(avsc.simulate(sc))
        assert r["status"] == m["status"] and r["t_end_s"] == m["t_end"]
        assert r["rms_error_second_half_m"] == m["rms_error_second_half_m"]
        assert r["min_clearance_m"] == m["min_clearance_m"] and r["message"] == m["message"]
    # the paper's law diverges at 1 ms within 0.6 s; the auto scale holds
    assert rows[1]["status"] == "diverged" and rows[1]["t_end_s"] < 0.6
    assert [rows[i]["status"] for i in (0, 2, 3)] == ["ok"] * 3


@pytest.mark.slow
def test_pool_and_in_process_runs_agree():
    cells = st.build_cells("paper", [], [5e-4, 2e-3], "criterion.h_scale", ["0.2", "1"], duration=0.4)
    scs = [c.scenario for c in cells]
    seen = []
    one = st.simulate_cells(scs, jobs=1, progress=lambda d, t, i, m: seen.append((d, t, i)))
    two = st.simulate_cells(scs, jobs=2)
    assert seen == [(1, 4, 0), (2, 4, 1), (3, 4, 2), (4, 4, 3)]
    assert [m["rms_error_m"] for m in one] == [m["rms_error_m"] for m in two]
    assert [m["t_end"] for m in one] == [m["t_end"] for m in two]


def test_other_key_and_csv_round_trip(tmp_path):
    out = tmp_path / "bl"
    args = ["stability", "paper-1khz", "--out", str(out), "--key", "controller.boundary_layer",
            "--values", "0,0.05", "--periods-ms", "1", "--duration", "0.3", "--workers", "1", "-q", "--no-figures"]
    assert main(args) == 0
    rows = st.read_csv(out / "stability.csv")
    assert [r["value"] for r in rows] == [0.0, 0.05]
    assert {r["key"] for r in rows} == {"controller.boundary_layer"}
    st.write_csv(tmp_path / "again.csv", rows)
    assert (tmp_path / "again.csv").read_text() == (out / "stability.csv").read_text()
    # the folder is replaced as a whole on a second run
    assert main(args[:7] + ["0.05"] + args[8:]) == 0
    assert len(st.read_csv(out / "stability.csv")) == 1


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--periods-ms", "abc"], "--periods-ms"),
        (["--periods-ms", "-1"], "--periods-ms"),
        (["--values", "0"], "criterion.h_scale"),
        (["--periods-ms", "200"], "simulation.control_period"),
        (["--key", "robot.link_lengths", "--values", "0.5"], "robot.link_lengths"),
        (["--key", "controller.boundary_layer"], "--values"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_bad_input_fails_in_one_line_and_writes_nothing(tmp_path, capsys, extra, fragment):
    assert_refused(["stability", "paper", "--out", str(tmp_path / "m"), "--duration", "0.1", "-q", *extra],
                   fragment, capsys, tmp_path)


def test_grid_arrays_and_figure():
    rows = [
        {"control_period_s": T, "value": v, "requested": req, "rms_error_second_half_m": 1e-3 * (1 + i + j),
         "status": "ok" if (i, j) != (1, 1) else "diverged", "collision": (i, j) == (0, 1), "t_end_s": 0.5}
        for i, (v, req) in enumerate([(0.36, "auto"), (1.0, "1")]) for j, T in enumerate([1e-4, 1e-3])
    ]
    g = st.grid_arrays(rows)
    np.testing.assert_array_equal(g["periods"], [1e-4, 1e-3])
    np.testing.assert_array_equal(g["stable"], [[True, True], [True, False]])
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    arts = plot_stability_map(g["periods"], g["values"], g["rms"], g["stable"], t_end=g["t_end"],
                              collision=g["collision"], requested=g["requested"], ax=ax)
    texts = [a.get_text() for a in arts if hasattr(a, "get_text")]
    assert texts == ["1", "2!", "2", "×\n0.5 s"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.36 (auto)", "1"]
    plt.close(fig)
