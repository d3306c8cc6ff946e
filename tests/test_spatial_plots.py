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
    assert len(fig.axes) == 4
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
