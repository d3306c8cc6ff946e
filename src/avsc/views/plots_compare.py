"""Overlay figures of a comparison: several runs of one scenario, one curve per law.

Every function takes a list of ``(label, Result)`` pairs and ``ax=`` (created
if None), returns its artists and never calls ``show()``.  They read saved
results only, so a compare folder is enough to redraw them.
:func:`save_compare_figures` writes them with the stable stems of
:data:`COMPARE_FIGURES` (``fig11_x_time``, ``fig12_y_time``,
``fig13_clearance_link1``, ``tracking_error``, ``tracking_error_model``, ``torques``); a spatial
arm's set (:data:`SPATIAL_COMPARE_FIGURES`) adds ``z_time`` and shows ``clearance_nearest``
instead of link 1's clearance.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

from .plots import STYLE, figure_formats, save_figure  # first: selects the non-interactive backend

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from ..results.metrics import tracking_error  # noqa: E402
from ..results.outcomes import FINISHED  # noqa: E402
from ..results.result import Result  # noqa: E402
from .._glossary import VIEWS

Runs = Sequence[tuple[str, Result]]


def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#000000", "#E69F00", "#56B4E9", "#999999")
"""Okabe-Ito colours: told apart in print and by colour-blind readers (no two near-equal reds)."""
DASHES = ("-", "--", "-.", ":")


def _style(k: int) -> dict:
    """Colour and line style of the ``k``-th law: neighbours differ in both, so overlapping
    curves stay distinguishable."""
    return {"color": PALETTE[k % len(PALETTE)], "ls": DASHES[k % len(DASHES)]}


def _label(label: str, res: Result) -> str:
    return label if res.status == "ok" else f"{label} ({res.status})"


def _focus(ax: Axes, runs: Runs, values: Sequence[np.ndarray], floor: Optional[float] = None) -> None:
    """Fit the vertical range to the runs that finished (``ok`` or ``collided``), so that a diverging law does
    not set the scale and flatten the others; its curve is clipped, and the axes say so."""
    ok = [np.asarray(v)[np.isfinite(v)] for (_, res), v in zip(runs, values) if res.status in FINISHED]
    ok = [v for v in ok if v.size]
    if not ok or len(ok) == len(runs):
        return
    lo = min(float(v.min()) for v in ok)
    hi = max(float(v.max()) for v in ok)
    if floor is not None:
        lo = min(lo, floor)
    pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1e-3) * 0.1
    ax.set_ylim(lo - pad, hi + pad)
    ax.text(0.01, 0.99, "runs that did not finish are clipped", transform=ax.transAxes,
            ha="left", va="top", fontsize=7, color="0.35")


def _legend(ax: Axes) -> None:
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)


def _against_time(ax: Axes, arts: list, ylabel: str, title: str) -> list:
    """Time [s] across, ``ylabel`` up, the title and the legend; returns ``arts``."""
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    _legend(ax)
    return arts


def _desired(runs: Runs, ax: Axes, column: str, sym: str) -> list:
    """The desired coordinate, from the longest run (all runs share the scenario's path)."""
    if not runs:
        return []
    _, ref = max(runs, key=lambda lr: len(lr[1].t))
    return ax.plot(ref.t, ref[column], "-", color="k", lw=1.6, alpha=0.6, label=f"desired ${sym}$", zorder=1)


def _plot_coordinate(runs: Runs, ax: Optional[Axes], coord: str) -> list:
    """End-effector coordinate ``coord`` ("x" or "y") against time for every law, with the desired one."""
    ax = _ax(ax)
    arts = _desired(runs, ax, f"{coord}_d", f"{coord}_d")
    for k, (label, res) in enumerate(runs):
        arts += ax.plot(res.t, res[coord], lw=0.9, label=_label(label, res), **_style(k))
    _focus(ax, runs, [res[coord] for _, res in runs])
    return _against_time(ax, arts, f"{coord} [m]", f"End-effector {coord}")


@VIEWS
def plot_x_time(runs: Runs, ax: Optional[Axes] = None) -> list:
    """End-effector x against time for every law, with the desired x_d (the paper's Fig. 11)."""
    return _plot_coordinate(runs, ax, "x")


@VIEWS
def plot_y_time(runs: Runs, ax: Optional[Axes] = None) -> list:
    """End-effector y against time for every law, with the desired y_d (the paper's Fig. 12)."""
    return _plot_coordinate(runs, ax, "y")


@VIEWS
def plot_z_time(runs: Runs, ax: Optional[Axes] = None) -> list:
    """End-effector z against time for every law, with the desired z_d (spatial arms)."""
    return _plot_coordinate(runs, ax, "z")


def _plot_clearance(ax: Axes, runs: Runs, pick, ylabel: str, title: str) -> list:
    """Clearance [mm] against time for every law with obstacles, ``pick(res, j)`` (rows,) [m] the clearance
    from obstacle ``j`` (the nearest obstacle kept at every sample), and the contact line."""
    arts, shown, curves = [], [], []
    for k, (label, res) in enumerate(runs):
        m = len(res.scenario.obstacles)
        if m == 0 or len(res.t) == 0:
            continue
        c = 1e3 * np.min(np.stack([pick(res, j) for j in range(m)]), axis=0)
        arts += ax.plot(res.t, c, lw=1.0, label=_label(label, res), **_style(k))
        shown.append((label, res))
        curves.append(c)
    _focus(ax, shown, curves, floor=0.0)
    arts.append(ax.axhline(0.0, color="r", lw=0.8, ls=":"))
    return _against_time(ax, arts, ylabel, title)


@VIEWS
def plot_clearance_nearest(runs: Runs, ax: Optional[Axes] = None) -> list:
    """Clearance [mm] of the nearest constrained link from the nearest obstacle, for every law.

    The spatial arms' counterpart of :func:`plot_clearance_link`: at every sample the smallest
    clearance over the links each obstacle constrains (``obstacles.links``).  Negative values are
    collisions; the red dotted line is contact.
    """
    ax = _ax(ax)

    def nearest(res: Result, j: int) -> np.ndarray:
        links = res.scenario.obstacles[j].links or range(1, res.n + 1)
        return np.min(res.clearance(j)[:, [li - 1 for li in links]], axis=1)

    return _plot_clearance(ax, runs, nearest, "clearance, nearest link [mm]",
                           "Distance between the obstacles and the nearest link")


@VIEWS
def plot_clearance_link(runs: Runs, ax: Optional[Axes] = None, *, link: int = 1) -> list:
    """Clearance [mm] between the obstacles and link ``link`` (1-based) for every law (the paper's Fig. 13).

    Drawn in millimetres, as every other clearance figure.  With several obstacles the nearest one is shown at every sample.  Negative
    values are collisions; the red dotted line is contact.

    Parameters
    ----------
    link : int, optional
        The link (1-based).
    """
    ax = _ax(ax)
    return _plot_clearance(ax, runs, lambda res, j: res.clearance(j)[:, link - 1],
                           f"clearance of link {link} [mm]", f"Distance between the obstacle and link {link}")


@VIEWS
def plot_tracking_error(runs: Runs, ax: Optional[Axes] = None) -> list:
    """Task-space error ``|x - x_d|`` against time for every law, on a log scale."""
    ax = _ax(ax)
    arts = []
    for k, (label, res) in enumerate(runs):
        err = tracking_error(res)
        arts += ax.semilogy(res.t, np.maximum(err, 1e-9), lw=0.9, label=_label(label, res), **_style(k))
    return _against_time(ax, arts, r"$\|x - x_d\|$ [m]", "Tracking error")


@VIEWS
def plot_model_error(runs: Runs, ax: Optional[Axes] = None) -> list:
    """Error against the reference model ``|x - x_m|`` for every law, on a log scale.

    This is what the laws regulate; ``|x - x_d|`` adds the reference model's own
    transient from the robot's initial position.
    """
    ax = _ax(ax)
    arts = []
    for k, (label, res) in enumerate(runs):
        err = np.linalg.norm(res.x - res.x_m, axis=1)
        arts += ax.semilogy(res.t, np.maximum(err, 1e-9), lw=0.9, label=_label(label, res), **_style(k))
    return _against_time(ax, arts, r"$\|x - x_m\|$ [m]", "Error against the reference model")


@VIEWS
def plot_torque(runs: Runs, ax: Optional[Axes] = None, *, joint: int = 1, robust: bool = True) -> list:
    """Torque of joint ``joint`` (1-based) against time for every law.

    With ``robust`` the vertical range is 1.5 times the 99th percentile of
    ``|tau|`` over all runs, so that a few chattering spikes do not flatten the
    other curves (the peaks are in ``comparison.csv``, ``peak_torque``).

    Parameters
    ----------
    joint : int, optional
        The joint (1-based).
    robust : bool, optional
        Limit the vertical range to 1.5 times the 99th percentile of abs(tau), so that
        peaks do not hide the rest.
    """
    ax = _ax(ax)
    arts = []
    every = []
    for k, (label, res) in enumerate(runs):
        tau = res[f"tau{joint}"]
        every.append(np.abs(tau[np.isfinite(tau)]))
        arts += ax.plot(res.t, tau, lw=0.6, alpha=0.8, label=_label(label, res), **_style(k))
    allv = np.concatenate(every) if every else np.zeros(0)
    if robust and allv.size:
        lim = 1.5 * float(np.percentile(allv, 99.0))
        if lim > 0.0:
            ax.set_ylim(-lim, lim)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(rf"$\tau_{joint}$ [N m]")
    return arts


@VIEWS
def plot_torques(runs: Runs, ax: Optional[Sequence[Axes]] = None) -> list:
    """Every joint's torque for every law: one axes per joint (``ax``: a sequence of n axes).

    Parameters
    ----------
    ax : sequence of matplotlib.axes.Axes, optional
        One axes per joint; None makes a new figure.
    """
    n = runs[0][1].n if runs else 1
    if ax is None:
        _, axs = plt.subplots(n, 1, sharex=True, figsize=(6.4, 2.0 * n + 0.6))
        ax = list(np.atleast_1d(axs))
    arts = []
    for i, a in enumerate(ax):
        arts += plot_torque(runs, a, joint=i + 1)
        if i < len(ax) - 1:
            a.set_xlabel("")
    ax[0].set_title("Joint torques")
    _legend(ax[len(ax) // 2])
    return arts


COMPARE_FIGURES = {
    "fig11_x_time": plot_x_time,
    "fig12_y_time": plot_y_time,
    "fig13_clearance_link1": plot_clearance_link,
    "tracking_error": plot_tracking_error,
    "tracking_error_model": plot_model_error,
}
"""Stems of the single-axes overlay figures of a planar arm; ``torques`` (one axes per joint) is
added by :func:`save_compare_figures`."""

SPATIAL_COMPARE_FIGURES = {
    "fig11_x_time": plot_x_time,
    "fig12_y_time": plot_y_time,
    "z_time": plot_z_time,
    "clearance_nearest": plot_clearance_nearest,
    "tracking_error": plot_tracking_error,
    "tracking_error_model": plot_model_error,
}
"""The same for a spatial arm: z beside x and y, and the nearest link's clearance instead of link 1's
(the base link of a spatial arm, which nothing reaches)."""


@VIEWS
def save_compare_figures(runs: Runs, folder: Path, svg: bool = False) -> list[Path]:
    """Render every overlay figure into ``folder`` (PNG, and SVG with ``svg``; stable stems); return the paths.

    Parameters
    ----------
    folder : Path
        The compare folder to write into.
    svg : bool
        Also write ``STEM.svg`` of each (``avsc compare --svg``).
    """
    out: list[Path] = []
    formats = figure_formats(svg)
    with plt.rc_context(STYLE):
        spatial = bool(runs) and runs[0][1].scenario.robot.spatial
        for stem, fn in (SPATIAL_COMPARE_FIGURES if spatial else COMPARE_FIGURES).items():
            fig, ax = plt.subplots(figsize=(8.6, 4.2))
            fn(runs, ax=ax)
            out += save_figure(fig, folder, stem, formats)
        n = runs[0][1].n if runs else 1
        fig, axs = plt.subplots(n, 1, sharex=True, figsize=(8.6, 2.0 * n + 0.6))
        plot_torques(runs, ax=list(np.atleast_1d(axs)))
        out += save_figure(fig, folder, "torques", formats)
    return out
