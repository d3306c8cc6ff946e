"""The stability-map figure of ``avsc stability``.

It draws from plain arrays (:func:`avsc.studies.stability.grid_arrays` of a saved
``stability.csv``), so a copied map folder is enough to redraw it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

MIN_SPAN = 10.0
"""Smallest ratio of the colour scale's ends: the scale spans at least one decade of RMS error,
so that cells within a few per cent of each other get nearly the same colour (their values are
written in the cells)."""


def _fmt_value(v: float, requested: str) -> str:
    s = f"{v:.3g}"
    return f"{s} (auto)" if requested == "auto" else s


def colour_range(rms_mm: np.ndarray) -> tuple[float, float]:
    """The ends [mm] of the log colour scale: the finite values' range, widened about its
    geometric middle to at least :data:`MIN_SPAN`.

    Parameters
    ----------
    rms_mm : array
        RMS errors [mm]; non-finite entries (diverged cells) are ignored.

    Returns
    -------
    (float, float)
        ``lo < hi``, with ``hi / lo >= MIN_SPAN``.
    """
    v = np.asarray(rms_mm, float)
    v = v[np.isfinite(v) & (v > 0)]
    lo, hi = (float(v.min()), float(v.max())) if v.size else (1.0, 10.0)
    if hi / lo < MIN_SPAN:
        mid, half = np.sqrt(lo * hi), np.sqrt(MIN_SPAN)
        lo, hi = mid / half, mid * half
    return lo, hi


def plot_stability_map(
    periods: np.ndarray,
    values: np.ndarray,
    rms: np.ndarray,
    stable: np.ndarray,
    *,
    t_end: Optional[np.ndarray] = None,
    collision: Optional[np.ndarray] = None,
    requested: Optional[Sequence[str]] = None,
    key: str = "criterion.h_scale",
    ax: Optional[Axes] = None,
) -> list:
    """Heat map of the RMS error (second half) over control period x ``key``; diverged cells crossed.

    Each cell shows its RMS error [mm]; the log colour scale spans at least a decade
    (:func:`colour_range`), so that colour differences mean a real difference in error.

    Parameters
    ----------
    periods : (P,) array
        Control periods [s], ascending (columns).
    values : (V,) array
        Values of ``key``, ascending (rows).
    rms : (V, P) array
        RMS tracking error over the second half [m].
    stable : (V, P) bool array
        Whether the run finished without diverging.
    t_end : (V, P) array, optional
        Time reached [s] (written in diverged cells).
    collision : (V, P) bool array, optional
        Cells whose run hit an obstacle (marked "!").
    requested : sequence of str, optional
        The values as given (``"auto"`` is labelled).
    key : str
        Name of the row variable.
    ax : Axes, optional

    Returns
    -------
    list
        The mesh, the colour bar and the cell texts.
    """
    if ax is None:
        _, ax = plt.subplots()
    V, P = rms.shape
    shown = np.where(stable, rms * 1e3, np.nan)
    lo, hi = colour_range(shown)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    mesh = ax.pcolormesh(
        np.arange(P + 1) - 0.5, np.arange(V + 1) - 0.5, np.ma.masked_invalid(shown),
        cmap=cmap, norm=LogNorm(lo, hi), edgecolors="w", linewidth=0.8,
    )
    cbar = ax.figure.colorbar(mesh, ax=ax, pad=0.02)
    cbar.set_label("RMS error, second half [mm]")
    cbar.ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    cbar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    cbar.ax.yaxis.set_minor_formatter(NullFormatter())
    arts: list = [mesh, cbar]
    for i in range(V):
        for j in range(P):
            if stable[i, j]:
                txt = f"{shown[i, j]:.3g}"
                if collision is not None and collision[i, j]:
                    txt += "!"
                r, gr, b, _ = cmap(mesh.norm(shown[i, j]))
                color = "k" if 0.299 * r + 0.587 * gr + 0.114 * b > 0.5 else "w"  # legible on the cell
            else:
                txt = "×" if t_end is None else f"×\n{t_end[i, j]:.3g} s"
                color = "C3"
            arts.append(ax.text(j, i, txt, ha="center", va="center", fontsize=7, color=color))
    req = list(requested) if requested is not None else [""] * V
    ax.set_xticks(np.arange(P), [f"{T * 1e3:.3g}" for T in periods])
    ax.set_yticks(np.arange(V), [_fmt_value(v, r) for v, r in zip(values, req)])
    ax.set_xlabel("control period [ms]")
    ax.set_ylabel(key)
    ax.grid(False)
    ax.set_title("Stability map\nRMS error, 2nd half [mm]; × diverged (at t)", fontsize=9)
    return arts


def stability_figsize(n_periods: int, n_values: int) -> tuple[float, float]:
    """Size [in] of the stability map of ``n_values`` x ``n_periods`` cells.

    Cells about 0.75 x 0.42 in; never smaller than the title, the labels and the colour bar need.

    Parameters
    ----------
    n_periods, n_values : int
        Columns and rows of the map.

    Returns
    -------
    (float, float)
        Width and height [in].
    """
    return max(4.8, 2.6 + 0.75 * n_periods), max(3.2, 1.6 + 0.42 * n_values)


def save_stability_figure(g: dict, folder: Path, key: str, svg: bool = False) -> list[Path]:
    """Draw :func:`plot_stability_map` at :func:`stability_figsize` into ``folder/stability_map.png`` (and ``.svg``).

    Parameters
    ----------
    g : dict
        :func:`avsc.studies.stability.grid_arrays` of the map's rows.
    folder : Path
        The map's folder.
    key : str
        Name of the row variable.
    svg : bool
        Also write ``stability_map.svg`` (``avsc stability --svg``).

    Returns
    -------
    list of Path
        The files written.
    """
    from .plots import STYLE, figure_formats, save_figure

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=stability_figsize(len(g["periods"]), len(g["values"])), layout="constrained")
        plot_stability_map(g["periods"], g["values"], g["rms"], g["stable"], t_end=g["t_end"],
                           collision=g["collision"], requested=g["requested"], key=key, ax=ax)
        return save_figure(fig, folder, "stability_map", figure_formats(svg))
