"""The spatial plot functions: ``ax=`` / ``fig=`` optional, the data drawn is the run's own."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

pytest.importorskip("mujoco")

import avsc  # noqa: E402
from avsc.views import spatial_plots as sp  # noqa: E402


@pytest.fixture(scope="module")
def res():
    return avsc.simulate(avsc.load_scenario("panda", ["simulation.duration=0.2"]))


def _col(res, name):
    return res.data[:, res.columns.index(name)]


def test_each_plot_draws_on_new_axes_when_none_is_given(res):
    for fn in (sp.plot_errors, sp.plot_joints, sp.plot_clearance, sp.plot_kappa):
        ax = fn(res)
        assert isinstance(ax, matplotlib.axes.Axes) and ax.lines
        plt.close(ax.figure)
    fig = sp.plot_projections(res)
    assert len(fig.axes) == 3  # in the plane, in 3-D, off the plane
    plt.close(fig)


def test_the_curves_are_the_run_s_columns_in_mm(res):
    fig, ax = plt.subplots()
    assert sp.plot_errors(res, ax=ax) is ax
    e = np.sqrt(sum((_col(res, a) - _col(res, f"{a}_d")) ** 2 for a in "xyz"))
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), e * 1e3)
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), _col(res, "orientation_error") * 1e3)
    plt.close(fig)
    fig, ax = plt.subplots()
    sp.plot_kappa(res, ax=ax)
    for g in range(8):
        np.testing.assert_array_equal(ax.lines[g].get_ydata(), _col(res, f"kappa_hat{g + 1}"))
    plt.close(fig)


def test_the_path_plane_is_found_whatever_its_orientation():
    """A circle in a plane tilted about two axes: the basis spans that plane, its normal is the plane's."""
    th = np.linspace(0, 2 * np.pi, 200)
    c, s_ = np.cos(0.4), np.sin(0.4)
    rot = np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]]) @ np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]])
    ellipse = np.column_stack([0.05 * np.cos(th), 0.02 * np.sin(th), np.zeros_like(th)])
    pts = ellipse @ rot.T + [0.3, -0.1, 0.6]
    b = sp.path_plane(pts)
    np.testing.assert_allclose(b @ b.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(abs(b[2] @ rot[:, 2]), 1.0, atol=1e-9)  # the normal
    np.testing.assert_allclose(b[:2] @ rot[:, 2], 0.0, atol=1e-9)  # u and v in the plane
    z_in_plane = np.array([0, 0, 1.0]) - rot[2, 2] * rot[:, 2]
    np.testing.assert_allclose(b[1], z_in_plane / np.linalg.norm(z_in_plane), atol=1e-9)  # upright
    assert np.linalg.det(b) > 0
    # the y-z eight of the panda: in its own plane the drawing has both widths, not a line
    eight = np.column_stack([np.full_like(th, 0.3), 0.05 * np.sin(th), 0.025 * np.sin(2 * th)])
    np.testing.assert_allclose(sp.path_plane(eight), [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-12)
    # half of it (an unfinished run) lies in the same plane, drawn the same way
    np.testing.assert_allclose(sp.path_plane(eight[:100]), [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-12)


def test_compare_overlays_of_a_spatial_arm_show_z_and_the_nearest_link(tmp_path):
    """The spatial set: z beside x and y, and the nearest constrained link's clearance (not the base link's)."""
    from avsc.views.plots_compare import SPATIAL_COMPARE_FIGURES, plot_clearance_nearest, plot_z_time, save_compare_figures

    res = avsc.simulate(avsc.load_scenario("panda", ["simulation.duration=0.5"]))
    runs = [("avs", res)]
    paths = save_compare_figures(runs, tmp_path)
    assert {p.stem for p in paths} == {*SPATIAL_COMPARE_FIGURES, "torques"}
    assert "fig13_clearance_link1" not in {p.stem for p in paths}
    _, ax = plt.subplots()
    line = plot_clearance_nearest(runs, ax=ax)[0]
    links = [c for c in res.columns if c.startswith("clearance1_")]
    np.testing.assert_allclose(line.get_ydata(), 1e3 * np.min(np.column_stack([res[c] for c in links]), axis=1))
    assert np.min(line.get_ydata()) < 1e3 * np.min(res["clearance1_1"])  # the base link is not the nearest
    _, ax = plt.subplots()
    arts = plot_z_time(runs, ax=ax)
    np.testing.assert_array_equal(arts[0].get_ydata(), res["z_d"])
    np.testing.assert_array_equal(arts[1].get_ydata(), res["z"])
    plt.close("all")
