"""Every figure the views write reads as saved: no clipped text, no overlapping tick labels, no
legend over a curve, no legend entry for nothing (:mod:`figure_layout`), at the size it is saved.

The cheap tests draw from synthetic tables; the ``slow`` ones run the commands (short runs) and
check every figure they save.
"""
from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from figure_layout import checking_saved_figures, layout_problems, legend_entries_without_artist  # noqa: E402

from avsc.cli import main  # noqa: E402
from avsc.views.envelope_plot import save_envelope_figure  # noqa: E402
from avsc.views.stability_plot import colour_range, plot_stability_map, save_stability_figure  # noqa: E402
from avsc.views import tune_plot  # noqa: E402
from avsc.studies.tune_space import Param  # noqa: E402

OUTCOMES = ("avoided", "collided", "lost tracking", "diverged")


def _clean(found: dict) -> dict:
    return {name: p for name, p in found.items() if p}


# --- the checker itself -------------------------------------------------------------


def test_the_checker_finds_a_clipped_title_and_passes_a_figure_that_fits():
    fig, ax = plt.subplots(figsize=(2.0, 1.6))
    ax.plot([0, 1], [0, 1])
    ax.set_title("a title far too long for a figure two inches wide")
    fig.tight_layout()
    problems = layout_problems(fig)
    assert len(problems) == 1 and "a title far too long" in problems[0] and "clipped" in problems[0]
    ax.set_title("short")
    fig.tight_layout()
    assert layout_problems(fig) == []
    plt.close(fig)


def test_the_checker_finds_overlapping_tick_labels():
    fig, ax = plt.subplots(figsize=(2.0, 2.0))
    ax.set_xticks(np.arange(10), [f"label {i}" for i in range(10)])
    fig.tight_layout()
    assert any("overlap on the x axis" in p for p in layout_problems(fig))
    ax.set_xticks([0, 9], ["0", "9"])
    assert layout_problems(fig) == []
    plt.close(fig)


def test_the_checker_finds_a_legend_over_a_title():
    fig, ax = plt.subplots(figsize=(5, 3), layout="constrained")
    ax.plot([0, 1], [0, 1], label="a curve")
    fig.suptitle("The title of the figure")
    fig.legend(loc="outside upper center")
    assert any("overlap" in p and "The title of the figure" in p for p in layout_problems(fig))
    plt.close(fig)


def test_the_checker_finds_a_legend_over_a_curve_and_an_entry_for_nothing():
    fig, ax = plt.subplots(figsize=(4, 3))
    t = np.linspace(0, 1, 200)
    ax.plot(t, np.ones_like(t), label="flat at the top")
    ax.plot(t, t - 10, label="off the scale")
    ax.set_ylim(0, 1.1)
    ax.legend(loc="upper left")
    assert any("covers" in p and "flat at the top" in p for p in layout_problems(fig))
    assert legend_entries_without_artist(fig) == ["off the scale"]
    plt.close(fig)


# --- maps and tune figures from synthetic tables (the sizes the commands save) -----------


def _envelope_rows(ns: int, no: int) -> list[dict]:
    return [dict(speed_m_s=0.1 * (i + 1), offset_m=0.2 + 0.1 * j, outcome=OUTCOMES[(i + j) % 4],
                 min_clearance_mm=30.0 - 5 * i - j, no_term_outcome="collided" if (i + j) % 2 else "avoided")
            for i in range(ns) for j in range(no)]


@pytest.mark.parametrize("shape", [(2, 2), (3, 3), (6, 8)])
def test_envelope_map_fits_its_labels_on_any_grid(tmp_path, monkeypatch, shape):
    with checking_saved_figures(monkeypatch) as found:
        save_envelope_figure(_envelope_rows(*shape), tmp_path, "paper-intrude, T = 1 ms\noutcome (min clearance [mm])")
    assert "envelope_map.png" in found and _clean(found) == {}


def _grid(n: int, rms_m: np.ndarray) -> dict:
    stable = np.ones((n, n), bool)
    stable[-1, -1] = False
    return dict(periods=np.geomspace(1e-4, 5e-3, n), values=np.linspace(0.36, 2.0, n), rms=rms_m, stable=stable,
                t_end=np.full((n, n), 0.5), collision=np.zeros((n, n), bool),
                requested=["auto"] + [f"{v:g}" for v in np.linspace(0.36, 2.0, n)[1:]])


@pytest.mark.parametrize("n", [2, 3, 6])
def test_stability_map_fits_its_labels_on_any_grid(tmp_path, monkeypatch, n):
    rms = 1e-3 * np.geomspace(1.0, 300.0, n * n).reshape(n, n)
    with checking_saved_figures(monkeypatch) as found:
        save_stability_figure(_grid(n, rms), tmp_path, "criterion.h_scale")
    assert "stability_map.png" in found and _clean(found) == {}


def test_stability_colour_scale_spans_a_decade_so_that_close_errors_look_alike():
    n = 2
    rms = np.array([[61.4e-3, 61.75e-3], [61.5e-3, 61.6e-3]])  # within 0.6 %: the same result
    fig, ax = plt.subplots()
    mesh = plot_stability_map(*[_grid(n, rms)[k] for k in ("periods", "values", "rms", "stable")], ax=ax)[0]
    lo, hi = mesh.norm.vmin, mesh.norm.vmax
    assert hi / lo >= 10.0 and lo < 61.4 and hi > 61.75
    # the two extremes land within a few per cent of each other on the colour scale
    assert abs(float(mesh.norm(61.75)) - float(mesh.norm(61.4))) < 0.01
    plt.close(fig)
    # a wide range is kept as it is
    assert colour_range(np.array([1.0, 300.0])) == (1.0, 300.0)


def _synthetic_tune(space):
    rng = np.random.default_rng(1)
    header = ["trial", "state", "score", "failure"] + [p.key for p in space]
    rows = []
    for t in range(40):
        vals = [math.exp(rng.uniform(math.log(p.lo), math.log(p.hi))) if p.log else rng.uniform(p.lo, p.hi)
                for p in space]
        fail = "collided" if t % 7 == 3 else ""
        rows.append([t, "complete", (1.0 if fail else 0.0) + 1e-3 * rng.uniform(1, 30), fail] + vals)
    return SimpleNamespace(header=header, rows=rows, space=space)


# narrow log ranges (less than a decade) and a wide linear one: the labels that used to overlap
SPACE = [Param("controller.Lambda1", 12.0, 14.0, True),
         Param("controller.alpha", 0.5, 300.0, True),
         Param("controller.w", 1e-5, 1e-1, True),
         Param("controller.beta", 1e-4, 3e-4, False),
         Param("controller.K1_bar", 1000.0, 90000.0, False)]


def test_tune_figures_take_the_result_and_their_labels_fit(tmp_path, monkeypatch):
    from avsc.views.plots import STYLE

    res = _synthetic_tune(SPACE)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4))
        arts = tune_plot.plot_history(res, ax=ax)
        assert arts and all(a.axes is ax for a in arts)
        fig.tight_layout()
        assert layout_problems(fig) == []
        plt.close(fig)
        # the size tune_report.write_figures saves it at
        fig = plt.figure(figsize=(12, 6))
        axes = fig.subplots(2, 3, squeeze=False)
        arts = tune_plot.plot_param_scores(res, axes=axes)
        assert arts
        fig.tight_layout()
        assert layout_problems(fig) == []
        assert not axes[1, 2].get_visible()
        plt.close(fig)


def test_robust_plants_figure_fits():
    from avsc.views.plots import STYLE

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4))  # as tune_report.write_figures saves it
        tune_plot.plot_plants([3.0, 5.0, 40.0, 2.0, 8.0, 3.0, 4.0, 6.0], [1.0, 1.5, 2.0, 1.2, 1.1, 0.9, 1.4, 1.3], ax=ax)
        fig.tight_layout()
        assert layout_problems(fig, legends=False) == []
        plt.close(fig)


def test_a_tune_folder_reads_back_into_what_the_plots_take(tmp_path):
    res = _synthetic_tune(SPACE)
    with open(tmp_path / "trials.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(res.header)
        w.writerows([[repr(v) if isinstance(v, float) else v for v in r] for r in res.rows])
    (tmp_path / "tune.json").write_text(json.dumps({"space": [[p.key, p.lo, p.hi, p.log, p.integer] for p in SPACE]}), encoding="utf-8")
    back = tune_plot.read_tune_folder(tmp_path)
    assert back.header == res.header and back.space == SPACE
    assert back.rows == res.rows
    fig, ax = plt.subplots()
    tune_plot.plot_history(back, ax=ax)
    fig2, ax2 = plt.subplots()
    tune_plot.plot_history(res, ax=ax2)
    for a, b in zip(ax.lines, ax2.lines):
        np.testing.assert_array_equal(a.get_xydata(), b.get_xydata())
    plt.close("all")
    with pytest.raises(FileNotFoundError, match="trials.csv"):
        tune_plot.read_tune_folder(tmp_path / "nothing")


def _spatial_result(duration: float = 2.0):
    """A panda run made up from known curves (no simulation): the eight of the scene in the
    y-z plane, a small decaying error, a sphere bouncing along y, clearances from 90 mm up."""
    from avsc import load_scenario
    from avsc.results.result import Result
    from avsc.robot.load import load_arm
    from avsc.sim.models import spatial_columns

    sc = load_scenario("panda", [f"simulation.duration={duration}"])
    n, cols = 7, spatial_columns(7, 1)
    t = np.arange(0.0, duration + 5e-4, 1e-3)
    data = np.zeros((len(t), len(cols)))

    def put(name, v):
        data[:, cols.index(name)] = v

    put("t", t)
    q_home = load_arm("panda").q_home
    for i in range(n):
        put(f"q{i + 1}", q_home[i] + 0.05 * np.sin(np.pi * t + i))
    w = 2 * np.pi * 0.25
    pd = np.array([0.3069, -0.05, 0.5903]) + np.column_stack([0 * t, 0.05 * np.sin(w * t), 0.025 * np.sin(2 * w * t)])
    for k, a in enumerate("xyz"):
        put(f"{a}_d", pd[:, k])
        put(f"{a}_m", pd[:, k])
        put(a, pd[:, k] + 1e-3 * (k + 1) * np.exp(-t))
    put("orientation_error", 1e-3 * np.exp(-t))
    for g in range(8):
        put(f"kappa_hat{g + 1}", 1.0 + 0.1 * g * t)
    o = np.array([-0.1651, 0.1, 0.6148]) + np.outer(0.2 * (1 - np.abs(np.sin(np.pi * 0.2 * t))), [0, 1, 0])
    for k, a in enumerate("xyz"):
        put(f"obs1_{a}", o[:, k])
    for i in range(n):
        put(f"clearance1_{i + 1}", 0.09 + 0.05 * i + 0.02 * np.cos(t + i))
    return Result(sc, cols, data, t_end=duration)


@pytest.mark.slow
def test_spatial_figures_at_their_saved_sizes(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    from avsc.views import spatial_plots as sp

    res = _spatial_result(4.0)  # one period of the eight
    with checking_saved_figures(monkeypatch) as found:
        paths = sp.save_spatial_figures(res, tmp_path)
    assert [p.stem for p in paths] == list(sp.SPATIAL_FIGURES)
    assert _clean(found) == {}
    # titles everywhere, a y label on every time series
    fig = plt.figure(figsize=(9, 7), layout="constrained")
    sp.plot_projections(res, fig)
    plane = fig.axes[0]
    # drawn in the y-z plane of the eight: 100 mm wide and 50 mm high, not a line
    desired = plane.lines[0].get_xydata()
    np.testing.assert_allclose(np.ptp(desired, axis=0), [100.0, 50.0], rtol=1e-2)
    assert plane.get_xlabel() == "y [mm]" and plane.get_ylabel() == "z [mm]"
    assert all(ax.get_title() for ax in fig.axes)
    assert any(t.get_text() == "centre of sphere 1" for t in fig.legends[0].get_texts())
    plt.close(fig)
    for fn in (sp.plot_errors, sp.plot_joints, sp.plot_clearance, sp.plot_kappa):
        ax = fn(res)
        assert ax.get_title() and ax.get_ylabel(), fn.__name__
        plt.close(ax.figure)


# --- every figure the commands write ---------------------------------------------------


def _run(args: list[str]) -> None:
    assert main(args) == 0, args


@pytest.mark.slow
def test_a_planar_run_folder_and_its_soak_figure(tmp_path, monkeypatch):
    with checking_saved_figures(monkeypatch) as found:
        _run(["run", "paper", "--set", "simulation.duration=2", "--out", str(tmp_path / "run"), "-q", "--no-report"])
        _run(["soak", "paper", "--duration", "4", "--window", "1", "--out", str(tmp_path / "soak"), "-q"])
    assert {"fig07_path.png", "clearance.png", "soak.png"} <= set(found)
    assert _clean(found) == {}


@pytest.mark.slow
def test_planar_clearance_lists_only_what_it_draws_and_compare_draws_mm(tmp_path):
    from avsc import load_scenario, simulate
    from avsc.views.plots import STYLE, plot_clearance

    res = simulate(load_scenario("paper", ["simulation.duration=2"]))
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        plot_clearance(res, ax=ax)
        fig.tight_layout()
        assert legend_entries_without_artist(fig) == []
        plt.close(fig)
        # the comparison's Fig. 13 in mm too, as every other clearance figure
        from avsc.views.plots_compare import plot_clearance_link

        fig, ax = plt.subplots()
        plot_clearance_link([("avs", res)], ax=ax)
        assert ax.get_ylabel().endswith("[mm]")
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), 1e3 * res.clearance(0)[:, 0])
        plt.close(fig)


@pytest.mark.slow
def test_a_spatial_run_folder(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    out = tmp_path / "panda"
    with checking_saved_figures(monkeypatch) as found:
        _run(["run", "panda", "--set", "simulation.duration=2", "--out", str(out), "-q"])
    assert {"spatial_headline.png", "spatial_arm.png", "spatial_path.png", "spatial_errors.png"} <= set(found)
    assert _clean(found) == {}
    html = (out / "report.html").read_text(encoding="utf-8")
    head = html[:html.index("<h2>Metrics</h2>")]
    assert "spatial_headline.png" in head and "spatial_arm.png" in head


@pytest.mark.slow
def test_compare_figures_in_mm(tmp_path, monkeypatch):
    out = tmp_path / "cmp"
    with checking_saved_figures(monkeypatch) as found:
        _run(["compare", "paper", "--controllers", "avs,pd-sign", "--set", "simulation.duration=1", "--out", str(out),
              "-q", "--no-report"])
    assert "fig13_clearance_link1.png" in found and _clean(found) == {}


@pytest.mark.slow
def test_envelope_and_stability_commands_on_small_grids(tmp_path, monkeypatch):
    with checking_saved_figures(monkeypatch) as found:
        _run(["envelope", "paper-intrude", "--speeds", "0.1,0.5", "--offsets", "0.4,0.6", "--duration", "1",
              "--workers", "1", "--out", str(tmp_path / "env"), "-q"])
        _run(["stability", "paper", "--periods-ms", "1,2", "--values", "auto,1", "--duration", "1",
              "--workers", "1", "--out", str(tmp_path / "st"), "-q"])
    assert {"envelope_map.png", "stability_map.png"} <= set(found)
    assert _clean(found) == {}


@pytest.mark.slow
def test_sweep_robustness_figure(tmp_path, monkeypatch):
    from avsc.views import sweep_plot

    t = {"run": [0, 1, 2, 3], "robot.payload_mass": [0.0, 1.0, 2.0, 3.0], "robot.viscous_friction": [0, 0.5, 1, 2],
         "status": ["ok", "ok", "diverged", "ok"], "rms_error_second_half_m": [1e-3, 2e-3, math.nan, 5e-3],
         "min_clearance_m": [0.03, 0.02, 0.01, 0.04], "collision": ["false"] * 4}
    with open(tmp_path / "sweep.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(list(t))
        w.writerows(zip(*t.values()))
    with checking_saved_figures(monkeypatch) as found:
        assert sweep_plot.main([str(tmp_path)]) == 0
    assert "robustness.png" in found and _clean(found) == {}


@pytest.mark.slow
def test_tune_folder_figures(tmp_path, monkeypatch):
    pytest.importorskip("optuna")
    with checking_saved_figures(monkeypatch) as found:
        _run(["tune", "paper", "--trials", "4", "--workers", "1", "--set", "simulation.duration=1",
              "--out", str(tmp_path / "tune"), "-q", "--no-report"])
    assert {"history.png", "params.png", "default_vs_tuned.png"} <= set(found)
    assert _clean(found) == {}
    back = tune_plot.read_tune_folder(tmp_path / "tune")
    assert len(back.rows) == 4 and [p.key for p in back.space]
