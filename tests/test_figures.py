"""Per-run figures (Figs. 4-10, |s|, kappa_hat, h), rendered headless from saved run folders."""
from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
from PIL import Image  # noqa: E402

from avsc.views import plots  # noqa: E402
from avsc.views.drawing import configuration_times, plot_configurations, plot_initial  # noqa: E402
from avsc.results.result import load_run  # noqa: E402
from avsc.scenario import builtin_names, load_scenario  # noqa: E402
from output_runs import SHORT, cli_run, copy_run  # noqa: E402

# Stable names and pixel sizes: 6.4 x 4.8 in (task-space drawings) or 6.4 x 4.0 in (time series) at 100 dpi.
EXPECTED = {
    "fig04_desired_path": (640, 480),
    "fig05_initial": (640, 480),
    "fig06_snapshots": (640, 480),
    "fig07_path": (640, 480),
    "fig08_xy_time": (640, 400),
    "fig09_joints": (640, 400),
    "fig10_configurations": (640, 480),
    "clearance": (640, 400),
    "s_norm": (640, 400),
    "kappa_hat": (640, 400),
    "h": (640, 400),
}


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    return cli_run(tmp_path_factory, "paper", "--set", SHORT)


@pytest.fixture(scope="module")
def paper_run_svg(tmp_path_factory):
    return cli_run(tmp_path_factory, "paper", "--set", SHORT, "--svg", name="paper-svg")


@pytest.fixture(scope="module")
def paper_res(paper_run):
    return load_run(paper_run)


def test_registry_is_every_expected_figure():
    assert list(plots.RUN_FIGURES) == list(EXPECTED)


def test_svg_only_on_request(paper_run, paper_run_svg):
    assert sorted(p.name for p in paper_run.glob("*.svg")) == []
    assert sorted(p.stem for p in paper_run_svg.glob("*.svg")) == sorted(EXPECTED)
    assert sorted(p.name for p in paper_run.glob("*.png")) == sorted(p.name for p in paper_run_svg.glob("*.png"))


@pytest.mark.parametrize("stem", list(EXPECTED))
def test_run_folder_holds_png_and_svg(paper_run_svg, stem):
    png = paper_run_svg / f"{stem}.png"
    svg = paper_run_svg / f"{stem}.svg"
    assert png.stat().st_size > 5000, f"{png.name} is (nearly) empty"
    with Image.open(png) as im:
        assert im.format == "PNG"
        assert im.size == EXPECTED[stem]
        # Not blank: a real drawing has many distinct colours.
        assert len(im.convert("RGB").getcolors(maxcolors=1 << 20)) > 20
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    w_in, h_in = (v / 100 for v in EXPECTED[stem])
    assert root.attrib["width"] == f"{w_in * 72:g}pt" and root.attrib["height"] == f"{h_in * 72:g}pt"


def test_no_temporary_files_left(paper_run):
    assert not [p.name for p in paper_run.iterdir() if p.name.startswith(".")]
    assert not [p.name for p in paper_run.parent.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("stem", list(EXPECTED))
def test_plot_functions_take_ax_and_return_its_artists(paper_res, stem):
    with plt.rc_context(plots.STYLE):
        fig, ax = plt.subplots()
        before = plt.get_fignums()
        arts = plots.RUN_FIGURES[stem].plot(paper_res, ax=ax)
        assert plt.get_fignums() == before, "the plot function opened a figure of its own"
        assert isinstance(arts, list) and arts
        assert all(a.axes is ax for a in arts)
        assert ax.get_xlabel().endswith("]") and ax.get_ylabel().endswith("]"), "axes need SI units"
        if len(ax.get_lines()) > 1:
            assert ax.get_legend() is not None, "overlaid curves need a legend"
        plt.close(fig)


def test_initial_configuration_is_the_stretched_arm_and_the_obstacle(paper_res):
    # q0 = 0: the joints at x = 0, 0.5, 1.0, 1.5 m on y = 0 (Fig. 5); eq. (49) at t = 0:
    # the obstacle at (0.1, 0.2) m, a disc of radius 0.05 m.
    fig, ax = plt.subplots()
    arts = plot_initial(paper_res, ax=ax)
    arm = [a for a in arts if isinstance(a, Line2D) and a.get_label().startswith("arm")][0]
    np.testing.assert_allclose(arm.get_xydata(), [[0, 0], [0.5, 0], [1.0, 0], [1.5, 0]], atol=1e-12)
    (disc,) = [a for a in arts if isinstance(a, Circle)]
    assert disc.radius == 0.05
    np.testing.assert_allclose(disc.center, (0.1, 0.2), atol=1e-12)
    plt.close(fig)


def test_configurations_match_the_logged_end_effector_and_obstacle(paper_res):
    fig, ax = plt.subplots()
    times = configuration_times(paper_res)
    arts = plot_configurations(paper_res, ax=ax)
    arms = [a for a in arts if isinstance(a, Line2D) and a.get_label().startswith("t = ")]
    discs = [a for a in arts if isinstance(a, Circle)]
    assert len(arms) == len(discs) == 4
    t = paper_res.t
    for tk, arm, disc in zip(times, arms, discs):
        i = int(np.argmin(np.abs(t - tk)))
        np.testing.assert_allclose(arm.get_xydata()[-1], paper_res.x[i], atol=1e-9)
        np.testing.assert_allclose(disc.center, paper_res.obstacle(0)[i], atol=1e-12)
        assert disc.radius == 0.05
    plt.close(fig)


def test_configuration_times_start_at_closest_approach_and_cover_one_period(paper_res):
    t = paper_res.t
    times = configuration_times(paper_res)
    late = t >= t[-1] / 2
    t_min = t[late][np.argmin(paper_res.clearance(0)[late, 0])]
    assert t_min in times
    # The eight has a period of 2 s: the four instants are a quarter period apart (mod 2 s).
    assert len(set(np.round(times, 6))) == 4
    steps = np.mod(np.diff(times) + 1e-6, 0.5)
    assert np.all(steps < 2e-6)


def test_desired_path_is_one_period_from_the_analytic_start(paper_res):
    # x_d = 1 + 0.1 sin(2 pi t), y_d = 0.1 cos(pi t): x_d(0) = (1, 0.1); the 2 s period is
    # the whole 2 s run, logged at 1 kHz: t = 0, 0.001, ..., 1.999 s.
    fig, ax = plt.subplots()
    line = plots.plot_desired_path(paper_res, ax=ax)[0]
    xy = line.get_xydata()
    assert len(xy) == 2000
    np.testing.assert_allclose(xy[0], (1.0, 0.1), atol=1e-12)
    tt = paper_res.t[:2000]
    np.testing.assert_allclose(xy[:, 0], 1 + 0.1 * np.sin(2 * np.pi * tt), atol=1e-12)
    np.testing.assert_allclose(xy[:, 1], 0.1 * np.cos(np.pi * tt), atol=1e-12)
    plt.close(fig)


def test_hidden_quantities_plot_the_logged_values(paper_res):
    fig, axs = plt.subplots(1, 3)
    (s_line,) = plots.plot_s_norm(paper_res, ax=axs[0])
    np.testing.assert_allclose(s_line.get_ydata(), np.linalg.norm(paper_res.s, axis=1))
    k_lines = plots.plot_kappa_hat(paper_res, ax=axs[1])
    assert len(k_lines) == 8
    k = plots._thin(paper_res)
    np.testing.assert_allclose(k_lines[7].get_ydata(), paper_res["kappa_hat8"][k])
    h_line = plots.plot_h(paper_res, ax=axs[2])[0]
    np.testing.assert_allclose(h_line.get_ydata(), paper_res["h"][k])
    plt.close(fig)


def test_paper_circle_scenario_is_the_paper_with_a_circle():
    assert "paper-circle" in builtin_names()
    c = load_scenario("paper-circle")
    p = load_scenario("paper")
    assert c.reference.path == "circle"
    assert c.reference.center == [1.0, 0.0]
    assert c.reference.amplitude == [0.1, 0.1]
    assert c.reference.frequency == 0.5  # period 2 s
    dc, dp = c.model_dump(), p.model_dump()
    for key in ("name", "description", "reference"):
        dc.pop(key), dp.pop(key)
    assert dc == dp


def test_paper_circle_run_follows_a_circle_of_radius_0p1(tmp_path_factory):
    folder = cli_run(tmp_path_factory, "paper-circle", "--set", SHORT, "--no-figures", "--no-report")
    res = load_run(folder)
    r = np.hypot(res["x_d"] - 1.0, res["y_d"])
    np.testing.assert_allclose(r, 0.1, atol=1e-12)
    t = res.t
    np.testing.assert_allclose(res["x_d"], 1 + 0.1 * np.cos(np.pi * t), atol=1e-12)  # period 2 s
    np.testing.assert_allclose(res["y_d"], 0.1 * np.sin(np.pi * t), atol=1e-12)


@pytest.mark.parametrize(
    "module", ["plots", "drawing", "animate", "animate_mujoco", "plots_compare", "stability_plot", "report"]
)
def test_output_modules_never_import_simulate(module):
    import importlib

    src = importlib.import_module(f"avsc.views.{module}").__file__
    tree = ast.parse(open(src, encoding="utf-8").read())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names.add((node.module or "").lstrip("."))
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    bad = {n for n in names if n.split(".")[-1] in ("simulate", "loop", "plant")}
    assert not bad, f"avsc.views.{module} imports {bad}"


def test_report_on_a_copied_folder_redraws_the_same_figures_without_simulating(paper_run, tmp_path):
    copy = copy_run(paper_run, tmp_path / "copied")
    for p in list(copy.glob("*.png")) + list(copy.glob("*.svg")) + [copy / "report.html"]:
        p.unlink()
    # In a fresh process, any simulation step raises: the report must come from the files alone.
    code = (
        "import sys, avsc.sim.simulate, avsc.sim.loop\n"
        "def boom(*a, **k): raise AssertionError('a simulation was run')\n"
        "avsc.sim.simulate.simulate = avsc.sim.simulate.run_chunk_ws = boom\n"
        "avsc.sim.loop.run_chunk_ws = avsc.sim.loop.run_chunk = boom\n"
        "from avsc.cli import main\n"
        "sys.exit(main(['report', sys.argv[1], '-q']))\n"
    )
    subprocess.run([sys.executable, "-c", code, str(copy)], check=True)
    for stem, size in EXPECTED.items():
        with Image.open(copy / f"{stem}.png") as a, Image.open(paper_run / f"{stem}.png") as b:
            assert a.size == size
            assert np.array_equal(np.asarray(a), np.asarray(b)), f"{stem} differs from the one of avsc run"
    assert (copy / "report.html").stat().st_size > 0


def test_no_figures_and_no_report(tmp_path):
    from avsc.cli import main

    out = tmp_path / "bare"
    assert main(["run", "paper", "--out", str(out), "-q", "--set", "simulation.duration=0.2", "--no-figures", "--no-report"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml", "trajectory.csv"]
    shutil.rmtree(out)
