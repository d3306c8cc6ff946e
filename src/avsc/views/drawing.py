"""Drawings of the planar arm: links, obstacles, and the figures built from them.

* :func:`plot_initial` - the initial configuration with the obstacles (Fig. 5);
* :func:`plot_snapshots` - stroboscopic snapshots of the arm over the run (Fig. 6);
* :func:`plot_configurations` - four configurations with their obstacle positions (Fig. 10).

Every ``plot_*`` function takes ``ax=`` (created if None), returns its artists and never
calls ``show()``.  They read only a :class:`~avsc.results.result.Result`, so a saved run folder is
enough to redraw them.  The same drawing primitives are used by :mod:`avsc.views.animate`.
"""
from __future__ import annotations

from typing import Optional, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from ..results.result import Result
from ..robot.kinematics import link_points
from .._glossary import VIEWS

ARM_COLOR = "C0"
OBSTACLE_COLOR = "C3"
DESIRED_COLOR = "k"


def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


def _plane(ax: Axes, title: str) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)


@VIEWS
def draw_arm(
    ax: Axes,
    L: np.ndarray,
    q: np.ndarray,
    *,
    color: str = ARM_COLOR,
    alpha: float = 1.0,
    lw: float = 2.0,
    label: Optional[str] = None,
) -> list:
    """Draw one configuration of the arm: links as segments, joints as dots.

    Parameters
    ----------
    ax : Axes
    q : (n,) array
        Joint angles [rad] (relative, see :mod:`avsc.robot.kinematics`).
    color : str, optional
        Matplotlib colour of the links and joints.
    alpha : float, optional
        Opacity.
    lw : float, optional
        Line width of the links [pt].
    label : str, optional
        Legend label.

    Returns
    -------
    list of Line2D
    """
    P = link_points(L, q)
    return ax.plot(P[:, 0], P[:, 1], "-o", color=color, alpha=alpha, lw=lw, ms=3, label=label)


def draw_base(ax: Axes) -> list:
    """Mark the fixed base at the origin.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    """
    return ax.plot([0.0], [0.0], marker="^", color="0.3", ms=8, ls="none", zorder=3)


def draw_obstacle(
    ax: Axes,
    center: np.ndarray,
    radius: float,
    *,
    color: str = OBSTACLE_COLOR,
    alpha: float = 0.4,
    fill: bool = True,
    label: Optional[str] = None,
) -> list:
    """Draw an obstacle as a disc of its true radius [m] centred at ``center`` (2,) [m].

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    center : (2,) array
        Centre [m].
    radius : float
        Radius [m].
    color : str, optional
        Matplotlib colour.
    alpha : float, optional
        Opacity of the fill.
    fill : bool, optional
        Fill the disc (else only its outline).
    label : str, optional
        Legend label.
    """
    patch = plt.Circle(
        (float(center[0]), float(center[1])), radius, color=color, alpha=alpha, fill=fill, lw=1.2, label=label
    )
    ax.add_patch(patch)
    return [patch]


@VIEWS
def draw_desired(ax: Axes, res: Result, **kw) -> list:
    """The desired path ``x_d`` over the run (thin black line).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on.
    **kw
        Passed to :meth:`matplotlib.axes.Axes.plot`.
    """
    kw.setdefault("lw", 0.8)
    kw.setdefault("label", "desired path")
    return ax.plot(res["x_d"], res["y_d"], "-", color=DESIRED_COLOR, **kw)


@VIEWS
def plot_initial(res: Result, ax: Optional[Axes] = None) -> list:
    """The initial configuration of the arm and the obstacles at t = 0 (Fig. 5).

    The desired path is drawn for reference; obstacles are discs of their true radius.
    """
    ax = _ax(ax)
    L = np.asarray(res.scenario.robot.link_lengths)
    arts = draw_base(ax)
    arts += draw_desired(ax, res, alpha=0.5)
    if len(res.t):
        arts += draw_arm(ax, L, res.q[0], label=f"arm at t = {res.t[0]:g} s")
        for j, ob in enumerate(res.scenario.obstacles):
            arts += draw_obstacle(ax, res.obstacle(j)[0], ob.radius, label="obstacle" if j == 0 else None)
    _plane(ax, "Initial configuration")
    ax.legend(loc="best")
    return arts


@VIEWS
def plot_snapshots(res: Result, ax: Optional[Axes] = None, count: int = 12, cmap: str = "viridis") -> list:
    """Stroboscopic snapshots of the arm and obstacles over the run (Fig. 6).

    ``count`` configurations evenly spaced in time.  Each pose and its obstacles share one
    colour of ``cmap``, which runs with time (colour bar), so that a pose can be paired with
    the obstacle position of the same instant.

    Parameters
    ----------
    count : int, optional
        Number of snapshots.
    cmap : str, optional
        The matplotlib colour map that runs with time.
    """
    ax = _ax(ax)
    L = np.asarray(res.scenario.robot.link_lengths)
    idx = np.linspace(0, len(res.t) - 1, count).astype(int) if len(res.t) else []
    arts = draw_base(ax)
    q = res.q
    t_end = float(res.t[-1]) if len(res.t) else 1.0
    norm = plt.Normalize(float(res.t[0]) if len(res.t) else 0.0, t_end if t_end > 0 else 1.0)
    colours = plt.get_cmap(cmap)
    for i in idx:
        col = colours(norm(res.t[i]))
        for j, ob in enumerate(res.scenario.obstacles):
            arts += draw_obstacle(ax, res.obstacle(j)[i], ob.radius, color=col, alpha=0.25)
        arts += draw_arm(ax, L, q[i], color=col, alpha=0.9, lw=1.2)
    arts += draw_desired(ax, res)
    arts += ax.plot(res["x"], res["y"], "--", color="0.4", lw=0.6, alpha=0.6, label="end effector")
    _plane(ax, f"Snapshots of the arm ({len(idx)} instants)")
    if len(idx):
        sm = plt.cm.ScalarMappable(norm=norm, cmap=colours)
        ax.figure.colorbar(sm, ax=ax, label="t [s]", shrink=0.8)  # its own axes: not among ax's artists
    ax.legend(loc="best")
    return arts


@VIEWS
def configuration_times(res: Result, count: int = 4) -> np.ndarray:
    """Instants [s] shown in Fig. 10.

    The paper does not say which instants it shows.  We take the sample of smallest
    clearance in the second half of the run (the obstacle closest to the arm) and the
    following ones a quarter of the desired path's period ``1/reference.frequency`` apart,
    so that one period of the task is covered; instants past the end are moved back by one
    period.  Without obstacles, or when the run is too short for distinct instants, they are
    evenly spread over the run.

    Parameters
    ----------
    count : int, optional
        Number of instants.

    Returns
    -------
    (count,) float array
        Sorted logged times [s].
    """
    t = res.t
    if len(t) == 0:
        return np.zeros(0)
    period = 1.0 / res.scenario.reference.frequency
    m = len(res.scenario.obstacles)
    late = t >= t[-1] / 2.0
    even = np.linspace(t[0], t[-1], count)
    times = even
    if m:
        clear = np.min(np.stack([res.clearance(j) for j in range(m)]), axis=(0, 2))
        i0 = np.flatnonzero(late)[np.argmin(clear[late])]
        times = t[i0] + period * np.arange(count) / count
        times = np.where(times > t[-1], times - period, times)
        if np.any(times < t[0]):
            times = even
    idx = np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)
    return np.sort(t[idx])


@VIEWS
def plot_configurations(res: Result, ax: Optional[Axes] = None, times: Optional[Sequence[float]] = None) -> list:
    """Four configurations of the arm with their obstacle positions (Fig. 10).

    Each configuration and the obstacles at the same instant share one colour; the
    obstacles are drawn as outlined discs of their true radius.

    Parameters
    ----------
    times : sequence of float, optional
        Instants [s]; default :func:`configuration_times`.
    """
    ax = _ax(ax)
    L = np.asarray(res.scenario.robot.link_lengths)
    t = res.t
    times = configuration_times(res) if times is None else np.asarray(times, dtype=float)
    arts = draw_base(ax)
    arts += draw_desired(ax, res, alpha=0.5)
    colors = ["C0", "C1", "C2", "C4", "C5", "C6", "C8", "C9"]
    for k, tk in enumerate(times):
        i = int(np.clip(np.searchsorted(t, tk), 0, len(t) - 1))
        c = colors[k % len(colors)]
        arts += draw_arm(ax, L, res.q[i], color=c, lw=1.6, label=f"t = {t[i]:.2f} s")
        for j, ob in enumerate(res.scenario.obstacles):
            arts += draw_obstacle(ax, res.obstacle(j)[i], ob.radius, color=c, alpha=0.9, fill=False)
    _plane(ax, "Configurations and obstacle positions")
    ax.legend(loc="best")
    return arts
