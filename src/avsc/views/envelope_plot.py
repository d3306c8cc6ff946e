"""The envelope map: outcome of every (speed, offset) cell (:mod:`avsc.studies.envelope`)."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.colors import ListedColormap

from ..results.outcomes import OUTCOMES

COLORS = ("#4caf50", "#e53935", "#ffb300", "#424242")  # avoided, collided, lost tracking, diverged


def plot_envelope(rows: Sequence[dict], *, ax, title: str = "", prefix: str = "", legend: bool = True,
                  xlabel: str = "approach offset [m]\n(the obstacle crosses (offset, 0))") -> None:
    """Heat map of outcomes, speeds [m/s] on y against offsets [m] on x.

    Each cell shows the minimum clearance [mm]; a cross marks cells whose
    no-term run (``k_obstacle = 0``) collides.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`avsc.studies.envelope.run_envelope` (``speed_m_s``, ``offset_m``,
        ``outcome``, ``min_clearance_mm``, ``no_term_outcome``).
    ax : matplotlib Axes
        Where to draw (the legend goes to its right).
    title : str
        The axes' title ("" for none).
    prefix : str
        ``""``: the scene's law; ``"baseline_"``: the baseline's outcome and clearance.
    legend : bool
        Draw the legend.
    xlabel : str
        The x label.
    """
    speeds = sorted({r["speed_m_s"] for r in rows})
    offsets = sorted({r["offset_m"] for r in rows})
    grid = np.full((len(speeds), len(offsets)), np.nan)
    for r in rows:
        i, j = speeds.index(r["speed_m_s"]), offsets.index(r["offset_m"])
        grid[i, j] = OUTCOMES.index(r[prefix + "outcome"])
        ax.text(j, i, f"{r[prefix + 'min_clearance_mm']:.0f}", ha="center", va="center", fontsize=7, color="w")
        if r["no_term_outcome"] == "collided":
            ax.plot(j + 0.33, i + 0.3, "x", color="k", ms=4)
    ax.imshow(grid, cmap=ListedColormap(COLORS), vmin=-0.5, vmax=len(OUTCOMES) - 0.5, origin="lower", aspect="auto")
    ax.set_xticks(range(len(offsets)), [f"{o:g}" for o in offsets])
    ax.set_yticks(range(len(speeds)), [f"{s:g}" for s in speeds])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("obstacle speed [m/s]")
    ax.grid(False)
    if legend:
        for k, (oc, c) in enumerate(zip(OUTCOMES, COLORS)):
            ax.plot([], [], "s", color=c, label=oc)
        ax.plot([], [], "x", color="k", label="no-term run collides")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if title:
        ax.set_title(title, fontsize=9)


def envelope_figsize(n_speeds: int, n_offsets: int) -> tuple[float, float]:
    """Size [in] of the envelope map of ``n_speeds`` x ``n_offsets`` cells.

    Cells about 0.6 x 0.4 in, the legend beside them; never smaller than what the title, the
    axis labels and the legend need (a 2 x 2 grid reads as well as an 8 x 6 one).

    Parameters
    ----------
    n_speeds, n_offsets : int
        Rows and columns of the map.

    Returns
    -------
    (float, float)
        Width and height [in].
    """
    return max(6.0, 3.4 + 0.6 * n_offsets), max(3.4, 1.9 + 0.4 * n_speeds)


def counts_line(rows: Sequence[dict], prefix: str = "") -> str:
    """``"avoided 13 · collided 30 · diverged 5"``: the outcomes' counts, those that occur.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`avsc.studies.envelope.run_envelope`.
    prefix : str
        ``""`` (the scene's law) or ``"baseline_"``.
    """
    counts = {oc: sum(r[prefix + "outcome"] == oc for r in rows) for oc in OUTCOMES}
    return " · ".join(f"{oc} {k}" for oc, k in counts.items() if k or oc == "avoided")


def save_envelope_figure(rows: Sequence[dict], folder: Path, title: str = "", *, law: str = "the law",
                         baseline: str = "",
                         xlabel: str = "approach offset [m]\n(the obstacle crosses (offset, 0))",
                         svg: bool = False) -> list[Path]:
    """Draw :func:`plot_envelope` at :func:`envelope_figsize` into ``folder/envelope_map.png`` (and ``.svg``).

    With a ``baseline``, its map is drawn beside the law's, each titled with its counts of
    outcomes.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`avsc.studies.envelope.run_envelope`.
    folder : Path
        The envelope folder.
    title : str
        The figure's title.
    law : str
        The scene's law, for its panel's title.
    baseline : str
        The baseline's name ("" when the rows have none).
    xlabel : str
        The x label.
    svg : bool
        Also write ``envelope_map.svg`` (``avsc envelope --svg``).

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib.pyplot as plt

    from .plots import STYLE, figure_formats, save_figure

    n_s = len({r["speed_m_s"] for r in rows})
    n_o = len({r["offset_m"] for r in rows})
    w, h = envelope_figsize(n_s, n_o)
    with plt.rc_context(STYLE):
        if not baseline:
            fig, ax = plt.subplots(figsize=(w, h), layout="constrained")
            plot_envelope(rows, ax=ax, title=f"{title}\n{law}: {counts_line(rows)}", xlabel=xlabel)
        else:
            fig, (a1, a2) = plt.subplots(1, 2, figsize=(2 * w - 1.8, h + 0.3), layout="constrained", sharey=True)
            plot_envelope(rows, ax=a1, title=f"{law}\n{counts_line(rows)}", legend=False, xlabel=xlabel)
            plot_envelope(rows, ax=a2, title=f"baseline {baseline}\n{counts_line(rows, 'baseline_')}",
                          prefix="baseline_", xlabel=xlabel)
            a2.set_ylabel("")
            fig.suptitle(title, fontsize=9)
        return save_figure(fig, folder, "envelope_map", figure_formats(svg))
