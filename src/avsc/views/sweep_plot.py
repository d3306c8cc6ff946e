"""A sweep's table as a Monte Carlo robustness study: distributions against the paper's bar.

The bar is the acceptance of the paper's headline run (README, "Headline
numbers"): an RMS tracking error over the second half of at most 2 mm, a
minimum clearance above 10 mm, no collision, and a run that finished.

    python -m avsc.views.sweep_plot SWEEP_DIR [--out FILE.png] [--svg]

reads ``SWEEP_DIR/sweep.csv`` and writes ``robustness.png`` (and ``.svg`` with ``--svg``, as
``avsc sweep --svg``; by default into ``SWEEP_DIR``), and prints the fraction of runs that meet the bar.
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
from .._glossary import VIEWS

RMS_BAR_M = 2e-3
"""RMS tracking error over the second half, at most [m]."""
CLEARANCE_BAR_M = 10e-3
"""Minimum obstacle clearance, more than [m]."""


def read_table(path: Path) -> dict[str, np.ndarray]:
    """The columns of a ``sweep.csv``: floats where every cell is a number, else strings.

    Parameters
    ----------
    path : Path
        A ``sweep.csv`` written by ``avsc sweep``.

    Returns
    -------
    dict
        ``column: (runs,) array``: floats where every cell is a number (SI units, as in the
    file), else strings.
    """
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    out: dict[str, np.ndarray] = {}
    for key in (rows[0] if rows else {}):
        cells = [r[key] for r in rows]
        try:
            out[key] = np.array([float(c) for c in cells])
        except ValueError:
            out[key] = np.array(cells)
    return out


@VIEWS
def swept_keys(table: dict[str, np.ndarray]) -> list[str]:
    """The swept keys: the columns between ``run`` and ``status``.

    Returns
    -------
    list of str
    """
    cols = list(table)
    return cols[cols.index("run") + 1 : cols.index("status")]


@VIEWS
def meets_bar(table: dict[str, np.ndarray]) -> np.ndarray:
    """Boolean (runs,): finished, RMS error (2nd half) <= 2 mm, clearance > 10 mm, no collision.

    Returns
    -------
    (runs,) bool array
    """
    rms = table["rms_error_second_half_m"]
    clear = table["min_clearance_m"]
    return ((table["status"] == "ok") & (rms <= RMS_BAR_M) & (clear > CLEARANCE_BAR_M)
            & (table["collision"] == "false"))


def plot_distribution(values: np.ndarray, bar: float, *, ax, label: str, good_below: bool, scale: float = 1e3,
                      log: bool = False):
    """Histogram of ``values`` (finite ones, times ``scale``) with the bar as a vertical line.

    Parameters
    ----------
    values : (runs,) array
        In SI units [m]; NaN (a run that did not finish) is left out.
    bar : float
        The bar [m].
    ax : matplotlib Axes
    label : str
        x-axis label (after scaling).
    good_below : bool
        Whether the good side is below the bar (error) or above it (clearance).
    scale : float
        Factor to the plotted unit (1e3: mm).
    log : bool
        Logarithmic bins and x axis (for values spread over decades).
    """
    v = values[np.isfinite(values)] * scale
    nbins = min(60, max(10, len(v) // 20))
    pos = v[v > 0]
    bins = np.geomspace(pos.min(), pos.max() * 1.0001, nbins + 1) if log and pos.size > 1 else nbins
    ax.hist(v, bins=bins, color="0.55", edgecolor="none")
    if log and pos.size > 1:
        ax.set_xscale("log")
    ax.axvline(bar * scale, color="C3", lw=1.5)
    share = np.mean(v <= bar * scale) if good_below else np.mean(v > bar * scale)
    side = "≤" if good_below else ">"
    ax.set_title(f"{100 * share:.1f} % {side} {bar * scale:g}", fontsize=9)
    ax.set_xlabel(label)
    ax.set_ylabel("runs")
    return ax


@VIEWS
def plot_map(table: dict[str, np.ndarray], x: str, y: str, *, ax):
    """Each run at its (x, y) swept values, coloured by its RMS error (2nd half) [mm]; misses of the bar ringed.

    Parameters
    ----------
    x, y : str
        Two numeric swept keys, for the x and y axes.
    ax : matplotlib Axes
        Where to draw (a colour bar is added beside it).

    Returns
    -------
    matplotlib Axes
        ``ax``.
    """
    ok = meets_bar(table)
    rms = table["rms_error_second_half_m"] * 1e3
    from matplotlib.colors import LogNorm

    sc = ax.scatter(table[x], table[y], c=np.where(np.isfinite(rms), rms, np.nan), s=6, cmap="viridis", norm=LogNorm())
    ax.scatter(table[x][~ok], table[y][~ok], s=18, facecolors="none", edgecolors="C3", lw=0.6, label="misses the bar")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    if (~ok).any():
        ax.legend(fontsize=7, loc="upper left")
    ax.figure.colorbar(sc, ax=ax, label="RMS error, 2nd half [mm]")
    return ax


@VIEWS
def robustness_figure(table: dict[str, np.ndarray], title: str = ""):
    """The figure: RMS error and clearance histograms, and the runs over the first two swept keys.

    Parameters
    ----------
    title : str
        The figure's title ("" for none).

    Returns
    -------
    matplotlib Figure
        Two panels (one swept key or none) or three.
    """
    import matplotlib.pyplot as plt

    keys = [k for k in swept_keys(table) if table[k].dtype.kind == "f"]
    ncol = 3 if len(keys) >= 2 else 2
    fig, axes = plt.subplots(1, ncol, figsize=(4.2 * ncol, 3.4), constrained_layout=True)
    plot_distribution(table["rms_error_second_half_m"], RMS_BAR_M, ax=axes[0], label="RMS error, 2nd half [mm]",
                      good_below=True, log=True)
    plot_distribution(table["min_clearance_m"], CLEARANCE_BAR_M, ax=axes[1], label="min clearance [mm]",
                      good_below=False)
    if ncol == 3:
        plot_map(table, keys[0], keys[1], ax=axes[2])
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``python -m avsc.views.sweep_plot`` command (module docstring).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        0, or 2 when the folder holds no ``sweep.csv``.
    """
    ap = argparse.ArgumentParser(prog="python -m avsc.views.sweep_plot", description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir", help="a folder written by avsc sweep")
    ap.add_argument("--out", help="figure to write, .png; default SWEEP_DIR/robustness.png")
    ap.add_argument("--svg", action="store_true", help="also write the figure as .svg beside the PNG (default: PNG only)")
    args = ap.parse_args(argv)
    path = Path(args.sweep_dir) / "sweep.csv"
    if not path.is_file():
        print(f"avsc: error: {args.sweep_dir}: no sweep.csv", file=sys.stderr)
        return 2
    table = read_table(path)
    ok = meets_bar(table)
    line = (f"{ok.sum()} of {ok.size} runs ({100 * ok.mean():.1f} %) meet the bar: finished, RMS error (2nd half) "
            f"<= {RMS_BAR_M * 1e3:g} mm, clearance > {CLEARANCE_BAR_M * 1e3:g} mm, no collision")
    fig = robustness_figure(table, title=line.split(":")[0])
    out = Path(args.out) if args.out else Path(args.sweep_dir) / "robustness.png"
    fig.savefig(out, dpi=120)
    if args.svg:
        fig.savefig(out.with_suffix(".svg"))
    print(line)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
