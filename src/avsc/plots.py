"""Figures of a run.  Every function takes ``ax=`` (created if None), returns its artists
and never calls ``show()``.  They read only a :class:`~avsc.result.Result`, so a saved
run folder is enough to redraw everything.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from .result import Result  # noqa: E402
from .robot.kinematics import link_points  # noqa: E402

STYLE = {
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.fontsize": 9,
    "savefig.dpi": 100,
}


def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


def plot_path(res: Result, ax: Optional[Axes] = None) -> list:
    """Task-space path of the end effector against the desired one (Fig. 7)."""
    ax = _ax(ax)
    a = ax.plot(res["x_d"], res["y_d"], "-", color="k", lw=1.2, label="desired $x_d$")
    b = ax.plot(res["x"], res["y"], "--", color="C0", lw=1.0, label="end effector $x$")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title("Task-space tracking")
    return a + b


def plot_xy_time(res: Result, ax: Optional[Axes] = None) -> list:
    """End-effector x and y against time with the desired ones (Fig. 8)."""
    ax = _ax(ax)
    t = res.t
    arts = []
    arts += ax.plot(t, res["x_d"], "-", color="C0", lw=1.0, label="$x_d$")
    arts += ax.plot(t, res["x"], "--", color="C0", lw=1.0, label="$x$")
    arts += ax.plot(t, res["y_d"], "-", color="C1", lw=1.0, label="$y_d$")
    arts += ax.plot(t, res["y"], "--", color="C1", lw=1.0, label="$y$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position [m]")
    ax.legend(loc="best", ncol=2)
    ax.set_title("End-effector coordinates")
    return arts


def plot_joints(res: Result, ax: Optional[Axes] = None) -> list:
    """Joint angles against time (Fig. 9)."""
    ax = _ax(ax)
    q = res.q
    arts = []
    for i in range(res.n):
        arts += ax.plot(res.t, q[:, i], lw=1.0, label=f"$q_{i + 1}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.legend(loc="best")
    ax.set_title("Joint displacements")
    return arts


def plot_clearance(res: Result, ax: Optional[Axes] = None) -> list:
    """Clearance of every obstacle from every link against time (Fig. 13 for link 1)."""
    ax = _ax(ax)
    arts = []
    for j in range(len(res.scenario.obstacles)):
        c = res.clearance(j)
        for i in range(res.n):
            lbl = f"link {i + 1}" + (f", obstacle {j + 1}" if len(res.scenario.obstacles) > 1 else "")
            arts += ax.plot(res.t, c[:, i], lw=1.0, label=lbl)
    arts.append(ax.axhline(0.0, color="r", lw=0.8, ls=":"))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("clearance [m]")
    ax.legend(loc="best")
    ax.set_title("Obstacle clearance")
    return arts


def draw_arm(ax: Axes, L: np.ndarray, q: np.ndarray, *, color="C0", alpha=1.0, lw=2.0) -> list:
    """Draw one configuration of the arm (links and joints)."""
    P = link_points(L, q)
    return ax.plot(P[:, 0], P[:, 1], "-o", color=color, alpha=alpha, lw=lw, ms=3)


def draw_obstacle(ax: Axes, center: np.ndarray, radius: float, *, color="C3", alpha=0.4) -> list:
    """Draw an obstacle as a disc of its true radius."""
    patch = plt.Circle((center[0], center[1]), radius, color=color, alpha=alpha)
    ax.add_patch(patch)
    return [patch]


def plot_snapshots(res: Result, ax: Optional[Axes] = None, count: int = 12) -> list:
    """Stroboscopic snapshots of the arm and obstacles over the run (Fig. 6)."""
    ax = _ax(ax)
    L = np.asarray(res.scenario.robot.link_lengths)
    idx = np.linspace(0, len(res.t) - 1, count).astype(int) if len(res.t) else []
    arts = []
    q = res.q
    for k, i in enumerate(idx):
        a = 0.25 + 0.75 * k / max(1, len(idx) - 1)
        arts += draw_arm(ax, L, q[i], alpha=a, lw=1.2)
        for j, ob in enumerate(res.scenario.obstacles):
            arts += draw_obstacle(ax, res.obstacle(j)[i], ob.radius, alpha=0.15)
    arts += ax.plot(res["x_d"], res["y_d"], "k-", lw=0.8, label="desired path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Snapshots of the arm")
    ax.legend(loc="best")
    return arts


RUN_FIGURES = {
    "fig07_path": plot_path,
    "fig08_xy_time": plot_xy_time,
    "fig09_joints": plot_joints,
    "clearance": plot_clearance,
    "fig06_snapshots": plot_snapshots,
}


def save_figure(fig, folder: Path, stem: str, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Save ``fig`` as ``folder/stem.png`` and ``.svg`` (stable names) and close it."""
    fig.tight_layout()
    paths = []
    for ext in formats:
        p = Path(folder) / f"{stem}.{ext}"
        fig.savefig(p)
        paths.append(p)
    plt.close(fig)
    return paths


def save_run_figures(res: Result, folder: Path) -> list[Path]:
    """Render every per-run figure into ``folder`` (PNG and SVG); return the paths."""
    out: list[Path] = []
    with plt.rc_context(STYLE):
        for name, fn in RUN_FIGURES.items():
            fig, ax = plt.subplots()
            fn(res, ax=ax)
            out += save_figure(fig, folder, name)
    return out


def plot_soak(res: Result, windows: list[dict], axes=None) -> list:
    """A long run at a glance: kappa_hat(t), the tracking error and the chattering per window.

    Parameters
    ----------
    res : Result
        The run (a decimated copy is enough for kappa_hat).
    windows : list of dict
        :meth:`avsc.metrics.MetricsAccumulator.windows`.
    axes : sequence of 3 Axes, optional
        Created (stacked, shared time axis) if None.
    """
    if axes is None:
        _, axes = plt.subplots(3, 1, sharex=True, figsize=(6.4, 7.5))
    ax_k, ax_e, ax_c = axes
    arts = []
    kap = res.kappa_hat
    names = ("k10", "k11", "k12", "k20", "k21", "k22", "k3", "k4")
    for g in range(8):
        arts += ax_k.plot(res.t, kap[:, g], lw=1.0, label=rf"$\hat\kappa_{{{names[g][1:]}}}$")
    ax_k.set_ylabel(r"$\hat\kappa$")
    ax_k.legend(loc="upper left", ncol=4, fontsize=7)
    ax_k.set_title("Adaptive gains, tracking error and chattering")
    mid = np.array([0.5 * (w["t_start"] + w["t_end"]) for w in windows])
    rms = np.array([w["rms_error_m"] for w in windows]) * 1e3
    mx = np.array([w["max_error_m"] for w in windows]) * 1e3
    arts += ax_e.plot(mid, rms, "o-", ms=3, lw=1.0, label="RMS per window")
    arts += ax_e.plot(mid, mx, "s--", ms=3, lw=0.8, label="max per window")
    ax_e.set_yscale("log")
    ax_e.set_ylabel(r"$|x - x_d|$ [mm]")
    ax_e.legend(loc="best")
    tv = np.array([w["torque_variation_per_s"] for w in windows])
    arts += ax_c.plot(mid, tv, "o-", ms=3, lw=1.0, color="C3")
    ax_c.set_ylabel(r"$\sum|\Delta\tau|$ per s [N m/s]")
    ax_c.set_xlabel("t [s]")
    return arts


def save_soak_figure(res: Result, windows: list[dict], folder: Path) -> list[Path]:
    """Render :func:`plot_soak` into ``folder/soak.png`` and ``.svg``."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(6.4, 7.5))
        plot_soak(res, windows, axes)
        return save_figure(fig, folder, "soak")
