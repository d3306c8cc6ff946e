"""The stability-map figure of ``avsc stability``.

It draws from plain arrays (:func:`avsc.studies.stability.grid_arrays` of a saved
``stability.csv``), so a copied map folder is enough to redraw it.
"""
from __future__ import annotations

from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402


def _fmt_value(v: float, requested: str) -> str:
    s = f"{v:.3g}"
    return f"{s} (auto)" if requested == "auto" else s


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
    finite = shown[np.isfinite(shown)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (1.0, 10.0)
    if hi <= lo:
        hi = lo * 1.01
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    mesh = ax.pcolormesh(
        np.arange(P + 1) - 0.5, np.arange(V + 1) - 0.5, np.ma.masked_invalid(shown),
        cmap=cmap, norm=LogNorm(lo, hi), edgecolors="w", linewidth=0.8,
    )
    cbar = ax.figure.colorbar(mesh, ax=ax, pad=0.02)
    cbar.set_label("RMS error, second half [mm]")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    cbar.ax.yaxis.set_major_formatter(plain)
    cbar.ax.yaxis.set_minor_formatter(plain)
    arts: list = [mesh, cbar]
    mid = np.sqrt(lo * hi)
    for i in range(V):
        for j in range(P):
            if stable[i, j]:
                txt = f"{shown[i, j]:.2g}"
                if collision is not None and collision[i, j]:
                    txt += "!"
                color = "w" if shown[i, j] < mid else "k"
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
    ax.set_title("Stability map: RMS error (mm); × diverged (at t)")
    return arts
