"""Figures of a spatial arm's run: the path in three projections and in 3-D, the errors,
the joints against their limits, the clearance per link and kappa_hat.

Every plot function takes the :class:`~avsc.results.result.Result` and ``ax=`` (or
``fig=`` for the projections; a new figure when omitted), returns it, and never calls ``show()``; :func:`save_spatial_figures`
writes them all as ``STEM.png`` (and ``STEM.svg`` on request; the report shows every PNG of a run).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .plots import _ax

MM = 1e3
PLOT_ROWS = 4000
"""Samples drawn per figure at most (every k-th logged sample)."""


def _col(res, name):
    return res.data[:, res.columns.index(name)]


def plot_projections(res, fig=None):
    """The end-effector path against the desired one in the x-y, x-z and y-z planes, and in 3-D [mm].

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    fig : matplotlib.figure.Figure, optional
        The figure to draw on: four subplots (2 x 2) are added to it.  A new 8 x 7 in figure
        when omitted.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8, 7))
    p = np.column_stack([_col(res, a) for a in "xyz"]) * MM
    pd = np.column_stack([_col(res, f"{a}_d") for a in "xyz"]) * MM
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        ax = fig.add_subplot(2, 2, k + 1)
        ax.plot(pd[:, i], pd[:, j], "--", color="0.4", lw=1, label="desired")
        ax.plot(p[:, i], p[:, j], color="C0", lw=1, label="end effector")
        ax.set_xlabel(f"{'xyz'[i]} [mm]")
        ax.set_ylabel(f"{'xyz'[j]} [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        if k == 0:
            ax.legend(fontsize=7)
    ax = fig.add_subplot(2, 2, 4, projection="3d")
    ax.plot(pd[:, 0], pd[:, 1], pd[:, 2], "--", color="0.4", lw=1)
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="C0", lw=1)
    m = len(res.scenario.obstacles)
    for j in range(m):
        o = np.column_stack([_col(res, f"obs{j + 1}_{a}") for a in "xyz"]) * MM
        ax.plot(o[:, 0], o[:, 1], o[:, 2], color="C3", lw=1, label=f"sphere {j + 1} centre")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    fig.tight_layout()
    return fig


def plot_errors(res, ax=None):
    """Position error [mm] and orientation error [mrad] against time.

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    ax : matplotlib.axes.Axes, optional
        The axes to draw on; new axes in a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _ax(ax)
    t = _col(res, "t")
    e = np.sqrt(sum((_col(res, a) - _col(res, f"{a}_d")) ** 2 for a in "xyz"))
    ax.plot(t, e * MM, color="C0", lw=1, label="|p - p_d| [mm]")
    ax.plot(t, _col(res, "orientation_error") * MM, color="C1", lw=1, label="|r| [mrad]")
    ax.set_xlabel("t [s]")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    return ax


def plot_joints(res, ax=None, q_min=None, q_max=None):
    """Joint angles [rad] against time, with the limits as dotted lines of the same colour.

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    ax : matplotlib.axes.Axes, optional
        The axes to draw on; new axes in a new figure when omitted.
    q_min, q_max : (n,) float arrays, optional
        Joint limits [rad]; a non-finite entry is not drawn.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _ax(ax)
    t = _col(res, "t")
    for i in range(res.scenario.robot.n):
        ax.plot(t, _col(res, f"q{i + 1}"), color=f"C{i}", lw=1, label=f"q{i + 1}")
        if q_min is not None and np.isfinite(q_min[i]):
            ax.axhline(q_min[i], color=f"C{i}", ls=":", lw=0.8)
            ax.axhline(q_max[i], color=f"C{i}", ls=":", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q [rad]")
    ax.legend(fontsize=6, ncol=4, loc="upper right")
    return ax


def plot_clearance(res, ax=None):
    """Clearance of every link from every sphere [mm], with 0 and d0 marked.

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    ax : matplotlib.axes.Axes, optional
        The axes to draw on; new axes in a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _ax(ax)
    t = _col(res, "t")
    n, m = res.scenario.robot.n, len(res.scenario.obstacles)
    for j in range(m):
        for i in range(n):
            c = _col(res, f"clearance{j + 1}_{i + 1}")
            if np.all(np.isfinite(c)):
                ax.plot(t, c * MM, lw=1, label=f"sphere {j + 1}, link {i + 1}")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(res.scenario.criterion.d0 * MM, color="0.5", ls="--", lw=0.8, label="d0")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("clearance [mm]")
    ax.legend(fontsize=6, ncol=2)
    return ax


def plot_kappa(res, ax=None):
    """The adaptive gains kappa_hat (eq. 16) against time.

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    ax : matplotlib.axes.Axes, optional
        The axes to draw on; new axes in a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _ax(ax)
    t = _col(res, "t")
    names = ("k10", "k11", "k12", "k20", "k21", "k22", "k3", "k4")
    for g in range(8):
        ax.plot(t, _col(res, f"kappa_hat{g + 1}"), lw=1, label=names[g])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("kappa_hat")
    ax.legend(fontsize=6, ncol=4)
    return ax


def save_spatial_figures(res, folder: Path, svg: bool = False) -> list[Path]:
    """Write the spatial figures of ``res`` into ``folder``; returns the PNG paths.

    Each figure is written as PNG (and SVG with ``svg``): ``spatial_path``, ``spatial_errors``,
    ``spatial_joints``, ``spatial_clearance`` and ``spatial_kappa_hat``.

    Parameters
    ----------
    res : Result
        A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
    folder : Path
        An existing folder (the run folder).
    svg : bool
        Also write ``STEM.svg`` of each.

    Returns
    -------
    list of Path
        The PNG files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..robot.load import load_arm

    stride = -(-len(res.data) // PLOT_ROWS)  # ceil: the figures look the same, drawn in a fraction of the time
    if stride > 1:
        res = dataclasses.replace(res, data=res.data[::stride])
    rb = res.scenario.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    out = []
    fig = plt.figure(figsize=(8, 7))
    plot_projections(res, fig)
    figs = [("spatial_path", fig)]
    for stem, fn, kw in (("spatial_errors", plot_errors, {}),
                         ("spatial_joints", plot_joints, {"q_min": arm.q_min, "q_max": arm.q_max}),
                         ("spatial_clearance", plot_clearance, {}), ("spatial_kappa_hat", plot_kappa, {})):
        f, ax = plt.subplots(figsize=(7, 3.5))
        fn(res, ax=ax, **kw)
        f.tight_layout()
        figs.append((stem, f))
    for stem, f in figs:
        for ext in ("png", "svg") if svg else ("png",):
            f.savefig(Path(folder) / f"{stem}.{ext}", dpi=110)
        plt.close(f)
        out.append(Path(folder) / f"{stem}.png")
    return out
