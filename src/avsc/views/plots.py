"""Figures of a run: the paper's Figs. 4-10 (Fig. 14 is Fig. 7 of ``paper-circle``) and
its hidden quantities ``|s|``, ``kappa_hat`` and ``h`` against time.

Every ``plot_*`` function takes ``ax=`` (created if None), returns its artists and never
calls ``show()``.  They read only a :class:`~avsc.results.result.Result`, so a saved run folder
(:func:`avsc.results.result.load_run`) is enough to redraw everything.  The drawings of the arm
itself (Figs. 5, 6, 10) are in :mod:`avsc.views.drawing`.

:data:`RUN_FIGURES` lists every per-run figure under its stable file stem;
:func:`save_run_figures` writes them all as ``STEM.png`` (and ``STEM.svg`` on request).
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 290 lines, which read as one piece.
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from ..control.controllers.avs import GAIN_NAMES  # noqa: E402
from .drawing import (  # noqa: E402
    draw_arm,
    draw_obstacle,
    plot_configurations,
    plot_initial,
    plot_snapshots,
)
from ..results.result import Result  # noqa: E402
from .._glossary import VIEWS

__all__ = [
    "STYLE",
    "RUN_FIGURES",
    "FigureSpec",
    "draw_arm",
    "draw_obstacle",
    "plot_desired_path",
    "plot_initial",
    "plot_snapshots",
    "plot_path",
    "plot_xy_time",
    "plot_joints",
    "plot_configurations",
    "plot_clearance",
    "constrained_pairs",
    "plot_s_norm",
    "plot_kappa_hat",
    "plot_h",
    "save_figure",
    "save_run_figures",
    "save_arm_figures",
]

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


MAX_POINTS = 4000
"""Smooth time series are drawn through at most this many samples (every k-th logged one)."""


def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


def _thin(res: Result) -> slice:
    """Every k-th logged sample, so that a curve has at most :data:`MAX_POINTS` points.

    At the default 1 kHz log a 20 s run is drawn at 200 Hz: nothing visible is lost at the
    figures' 640 px width, and drawing is several times faster.  The chattering ``|s|``
    is drawn at full rate.
    """
    return slice(None, None, max(1, -(-len(res.t) // MAX_POINTS)))


def _against_time(ax: Axes, arts: list, ylabel: str, title: str, **legend) -> list:
    """Time [s] across, ``ylabel`` up, the title and the legend (``loc="best"`` unless given); returns ``arts``."""
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.legend(**{"loc": "best", **legend})
    ax.set_title(title)
    return arts


@VIEWS
def plot_desired_path(res: Result, ax: Optional[Axes] = None) -> list:
    """The desired path ``x_d`` over one period of the reference, with its direction (Fig. 4).

    Drawn from the logged ``x_d, y_d`` over the first ``1/reference.frequency`` seconds
    (the whole log if the run is shorter); the circle marks ``x_d(0)``.
    """
    ax = _ax(ax)
    t = res.t
    period = 1.0 / res.scenario.reference.frequency
    keep = t <= t[0] + period if len(t) else np.zeros(0, bool)
    xd, yd = res["x_d"][keep], res["y_d"][keep]
    arts = ax.plot(xd, yd, "-", color="k", lw=1.4, label="desired $x_d$")
    if len(xd):
        arts += ax.plot(xd[:1], yd[:1], "o", color="C3", ms=6, label=f"$x_d(0)$ = ({xd[0]:.2f}, {yd[0]:.2f}) m")
        for f in (0.05, 0.3, 0.55, 0.8):
            i = int(f * (len(xd) - 1))
            j = min(i + max(1, len(xd) // 100), len(xd) - 1)
            if j > i:
                arts.append(
                    ax.annotate(
                        "", xy=(xd[j], yd[j]), xytext=(xd[i], yd[i]),
                        arrowprops=dict(arrowstyle="-|>", color="k", lw=1.0, mutation_scale=14),
                    )
                )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title(f"Desired path ({res.scenario.reference.path}, period {period:g} s)")
    return arts


@VIEWS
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


@VIEWS
def plot_xy_time(res: Result, ax: Optional[Axes] = None) -> list:
    """End-effector x and y against time with the desired ones (Fig. 8)."""
    ax, k = _ax(ax), _thin(res)
    t = res.t[k]
    arts = []
    arts += ax.plot(t, res["x_d"][k], "-", color="C0", lw=1.0, label="$x_d$")
    arts += ax.plot(t, res["x"][k], "--", color="C0", lw=1.0, label="$x$")
    arts += ax.plot(t, res["y_d"][k], "-", color="C1", lw=1.0, label="$y_d$")
    arts += ax.plot(t, res["y"][k], "--", color="C1", lw=1.0, label="$y$")
    return _against_time(ax, arts, "position [m]", "End-effector coordinates", ncol=2)


@VIEWS
def plot_joints(res: Result, ax: Optional[Axes] = None) -> list:
    """Joint angles against time (Fig. 9)."""
    ax, k = _ax(ax), _thin(res)
    q = res.q[k]
    arts = []
    for i in range(res.n):
        arts += ax.plot(res.t[k], q[:, i], lw=1.0, label=f"$q_{i + 1}$")
    return _against_time(ax, arts, "joint angle [rad]", "Joint displacements")


def constrained_pairs(res: Result) -> list[tuple[int, int]]:
    """The ``(obstacle, link)`` pairs (both 0-based) that the criterion keeps apart.

    These are the links each obstacle lists in ``obstacles.N.links``; the other pairs are
    logged but not constrained.

    Parameters
    ----------
    res : Result
        A run (its scenario's obstacles and the number of joints ``n``).

    Returns
    -------
    list of (int, int)
        ``(obstacle, link)`` pairs, links beyond ``n`` left out.
    """
    return [(j, li - 1) for j, ob in enumerate(res.scenario.obstacles) for li in ob.links if li <= res.n]


@VIEWS
def plot_clearance(res: Result, ax: Optional[Axes] = None) -> list:
    """Clearance of the obstacles from the links against time [mm] (Fig. 13 for link 1).

    The pairs the criterion constrains (:func:`constrained_pairs`) are drawn in colour, on a
    scale chosen so that contact (0) and the criterion's range ``d0`` can be read; their
    smallest clearance is marked.  The unconstrained pairs are drawn thin and grey, clipped
    where they leave that scale.
    """
    ax = _ax(ax)
    arts = []
    k = _thin(res)
    m = len(res.scenario.obstacles)
    d0_mm = 1e3 * res.scenario.criterion.d0
    pairs = constrained_pairs(res) or [(j, i) for j in range(m) for i in range(res.n)]
    if m == 0 or len(res.t) == 0:
        arts.append(ax.text(0.5, 0.5, "no obstacle", transform=ax.transAxes, ha="center"))
        ax.set_title("Obstacle clearance")
        return arts
    clear = {j: 1e3 * res.clearance(j) for j in range(m)}
    grey = []
    for j in range(m):
        for i in range(res.n):
            if (j, i) in pairs:
                continue
            grey += ax.plot(res.t[k], clear[j][k, i], lw=0.6, color="0.7", zorder=1)
    arts += grey
    best = (np.inf, 0.0, "")
    for c, (j, i) in enumerate(pairs):
        lbl = f"link {i + 1}" + (f", obstacle {j + 1}" if m > 1 else "")
        y = clear[j][:, i]
        arts += ax.plot(res.t[k], y[k], lw=1.1, color=f"C{c % 10}", label=lbl, zorder=2)
        finite = np.isfinite(y)
        if finite.any():
            r = int(np.nanargmin(np.where(finite, y, np.nan)))
            if y[r] < best[0]:
                best = (float(y[r]), float(res.t[r]), lbl)
    arts.append(ax.axhline(0.0, color="r", lw=1.0, ls=":", label="contact", zorder=3))
    arts.append(ax.axhline(d0_mm, color="0.3", lw=0.8, ls="--", label="criterion range $d_0$", zorder=3))
    if np.isfinite(best[0]):
        arts += ax.plot([best[1]], [best[0]], "v", color="k", ms=6, zorder=4)
        arts.append(ax.annotate(f"min {best[0]:.1f} mm ({best[2]}, t = {best[1]:.2f} s)", (best[1], best[0]),
                                xytext=(6, -12), textcoords="offset points", fontsize=8))
        top = max(3.0 * d0_mm, 1.5 * best[0])
        bottom = min(-0.25 * d0_mm, best[0] - 0.15 * (top - best[0]))
        ax.set_ylim(bottom, top)
    lo, hi = ax.get_ylim()
    shown = [ln for ln in grey if np.any((ln.get_ydata() >= lo) & (ln.get_ydata() <= hi))]
    if shown:  # a legend entry only for what can be seen
        shown[0].set_label("unconstrained pairs")
    return _against_time(ax, arts, "clearance [mm]", "Obstacle clearance", loc="upper right", ncol=3, fontsize=8)


@VIEWS
def plot_s_norm(res: Result, ax: Optional[Axes] = None) -> list:
    """The norm of the switching vector ``|s|_2`` against time (eq. 10), log scale.

    ``s = Lambda1 eps + eps'`` with ``eps = Xm - X`` in the extended task space; its x and
    y rows are in m/s, its null-space rows in units of ``h`` per second.
    """
    ax = _ax(ax)
    sn = np.linalg.norm(res.s, axis=1)
    arts = ax.plot(res.t, sn, lw=0.8, color="C0", label=r"$\|s\|_2$")
    if np.any(sn > 0):
        ax.set_yscale("log")
    return _against_time(ax, arts, r"$\|s\|_2$ [m/s in x, y]", "Sliding variable (eq. 10)")


def _gain_label(name: str) -> str:
    return r"$\hat\kappa_{" + name[1:] + "}$"


@VIEWS
def plot_kappa_hat(res: Result, ax: Optional[Axes] = None) -> list:
    """The eight adaptive gains ``kappa_hat`` against time (eq. 16).

    Order ``k10, k11, k12, k20, k21, k22, k3, k4``; each gain's unit is that of the
    torque term it scales divided by the matching norm (eq. 15), shown as [-].
    """
    ax, k = _ax(ax), _thin(res)
    kap = res.kappa_hat[k]
    arts = []
    for i, name in enumerate(GAIN_NAMES):
        arts += ax.plot(res.t[k], kap[:, i], lw=1.0, color=f"C{i}", label=_gain_label(name))
    return _against_time(ax, arts, r"$\hat\kappa$ [-]", "Adaptive gains (eq. 16)", ncol=4)


@VIEWS
def plot_h(res: Result, ax: Optional[Axes] = None) -> list:
    """The null-space coordinates ``h = N^T dOmega/dq`` against time (eqs. 1-3), desired 0 (eq. 50).

    ``h`` is in J m^2/rad (``N`` is a product of Jacobian entries): a coordinate to regulate
    to zero, not a physical quantity.
    """
    ax = _ax(ax)
    k = res.n - 2
    arts = []
    if k == 0:
        arts.append(ax.text(0.5, 0.5, "n = 2: no null space, no h", transform=ax.transAxes, ha="center"))
    else:
        sl = _thin(res)
        h = res.h[sl]
        for i in range(k):
            arts += ax.plot(res.t[sl], h[:, i], lw=1.0, color=f"C{i}", label="$h$" if k == 1 else f"$h_{i + 1}$")
        arts.append(ax.axhline(0.0, color="k", lw=0.8, ls="--", label="$h_d = 0$"))
        ax.legend(loc="best")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$h$ [J m$^2$/rad]")
    ax.set_title("Null-space coordinate (eqs. 1-3)")
    return arts


@dataclass(frozen=True)
class FigureSpec:
    """One per-run figure: its plot function, caption and size in inches at :data:`STYLE`'s dpi.

    Attributes
    ----------
    plot : callable
        ``plot(res, ax=...)``, the plot function.
    caption : str
        The caption in the report.
    size : (float, float)
        Figure size [in].
    """

    plot: Callable[..., list]
    caption: str
    size: tuple[float, float] = (6.4, 4.0)

    @property
    def pixels(self) -> tuple[int, int]:
        """(width, height) of the PNG [px]."""
        dpi = STYLE["savefig.dpi"]
        return round(self.size[0] * dpi), round(self.size[1] * dpi)


PLANE = (6.4, 4.8)

RUN_FIGURES: dict[str, FigureSpec] = {
    "fig04_desired_path": FigureSpec(plot_desired_path, "Fig. 4: the desired path", PLANE),
    "fig05_initial": FigureSpec(plot_initial, "Fig. 5: initial configuration of the arm and the obstacle", PLANE),
    "fig06_snapshots": FigureSpec(plot_snapshots, "Fig. 6: snapshots of the arm over the run", PLANE),
    "fig07_path": FigureSpec(plot_path, "Fig. 7: end-effector path against the desired one", PLANE),
    "fig08_xy_time": FigureSpec(plot_xy_time, "Fig. 8: x and y against time"),
    "fig09_joints": FigureSpec(plot_joints, "Fig. 9: joint angles"),
    "fig10_configurations": FigureSpec(
        plot_configurations, "Fig. 10: four configurations with their obstacle positions", PLANE
    ),
    "clearance": FigureSpec(plot_clearance, "Clearance of every obstacle from every link"),
    "s_norm": FigureSpec(plot_s_norm, "Norm of the sliding variable s (eq. 10)"),
    "kappa_hat": FigureSpec(plot_kappa_hat, "Adaptive gains kappa_hat (eq. 16)"),
    "h": FigureSpec(plot_h, "Null-space coordinate h (eqs. 1-3)"),
}
"""Every per-run figure under its stable file stem, in the paper's order."""


def figure_formats(svg: bool) -> tuple[str, ...]:
    """The formats a run figure is written in.

    Parameters
    ----------
    svg : bool
        Add SVG to PNG.

    Returns
    -------
    tuple of str
        ``("png",)``, or ``("png", "svg")`` with ``svg``.
    """
    return ("png", "svg") if svg else ("png",)


def save_figure(fig, folder: Path, stem: str, formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Save ``fig`` as ``folder/stem.png`` (and ``.svg`` if asked; stable names) and close it.

    Each file is written to a temporary name and renamed into place, so an existing
    file is complete.  No date or software URL is embedded, so reruns give equal PNGs.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to save (closed afterwards).
    folder : Path
        The folder to write into.
    stem : str
        File name without extension.
    formats : tuple of str, optional
        The formats to write, one file each (default PNG only; :func:`figure_formats` of a
        command's ``--svg``).
    """
    if fig.get_layout_engine() is None:  # a figure made with its own layout keeps it
        fig.tight_layout()
    paths = []
    meta = {"png": {"Software": None}, "svg": {"Date": None}}
    try:
        for ext in formats:
            p = Path(folder) / f"{stem}.{ext}"
            tmp = p.with_name(f".{p.name}.tmp")
            try:
                fig.savefig(tmp, format=ext, metadata=meta.get(ext))
                os.replace(tmp, p)
            finally:
                tmp.unlink(missing_ok=True)
            paths.append(p)
    finally:
        plt.close(fig)
    return paths


def save_run_figures(res: Result, folder: Path, stems: Optional[list[str]] = None, svg: bool = False) -> list[Path]:
    """Render the per-run figures of :data:`RUN_FIGURES` into ``folder`` (PNG, and SVG on request).

    Parameters
    ----------
    res : Result
        A run, e.g. from :func:`avsc.results.result.load_run`.
    folder : Path
    stems : list of str, optional
        Only these figures (default: all).
    svg : bool
        Also write each figure as ``STEM.svg`` (``avsc run --svg``); the SVGs add about
        60 % to the time of the figures.

    Returns
    -------
    list of Path
        The files written.
    """
    out: list[Path] = []
    with plt.rc_context(STYLE):
        for name, spec in RUN_FIGURES.items():
            if stems is not None and name not in stems:
                continue
            fig, ax = plt.subplots(figsize=spec.size)
            spec.plot(res, ax=ax)
            out += save_figure(fig, folder, name, figure_formats(svg))
    return out


def save_arm_figures(res: Result, folder: Path, svg: bool = False) -> list[Path]:
    """The run figures of the run's arm: :func:`save_run_figures` for a planar arm,
    :func:`avsc.views.spatial_plots.save_spatial_figures` for a spatial one.

    Parameters
    ----------
    res : Result
        A run.
    folder : Path
        The folder to write into.
    svg : bool
        Also write each figure as ``STEM.svg``.
    """
    if res.scenario.robot.spatial:
        from .spatial_plots import save_spatial_figures  # imports this module: not at its top

        return save_spatial_figures(res, folder, svg=svg)
    return save_run_figures(res, folder, svg=svg)


def plot_soak(res: Result, windows: list[dict], axes=None) -> list:
    """A long run at a glance: kappa_hat(t), the tracking error and the chattering per window.

    Parameters
    ----------
    res : Result
        The run (a decimated copy is enough for kappa_hat).
    windows : list of dict
        :meth:`avsc.results.metrics.MetricsAccumulator.windows`.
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
    # outside the axes: inside, the legend covered three of the curves
    ax_k.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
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
    sat = res.final_state.get("saturation") if res.final_state else None
    if sat is not None and sat[1] > 0:          # counted per control period in the loop (sim.saturation)
        ax_c.set_title(f"a motor at its torque limit in {100 * sat[2] / sat[1]:.2f} % of the periods after "
                       f"t = {sat[0]:g} s; largest torque step {sat[3]:.3g} N m", fontsize=9)
    ax_c.set_xlabel("t [s]")
    return arts


@VIEWS
def save_soak_figure(res: Result, windows: list[dict], folder: Path, svg: bool = False) -> list[Path]:
    """Render :func:`plot_soak` into ``folder/soak.png`` (and ``.svg`` with ``svg``).

    Parameters
    ----------
    windows : list of dict
        Per-window metrics (:func:`avsc.results.metrics.window_metrics`).
    folder : Path
        The folder to write ``soak.png`` into.
    svg : bool
        Also write ``soak.svg``.
    """
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.6, 7.5), layout="constrained")
        plot_soak(res, windows, axes)
        return save_figure(fig, folder, "soak", figure_formats(svg))
