"""The envelope map: outcome of every (speed, offset) cell (:mod:`avsc.studies.envelope`)."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.colors import ListedColormap

from ..results.outcomes import OUTCOMES

COLORS = ("#4caf50", "#e53935", "#ffb300", "#424242")  # avoided, collided, lost tracking, diverged


def plot_envelope(rows: Sequence[dict], *, ax, title: str = "") -> None:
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
    """
    speeds = sorted({r["speed_m_s"] for r in rows})
    offsets = sorted({r["offset_m"] for r in rows})
    grid = np.full((len(speeds), len(offsets)), np.nan)
    for r in rows:
        i, j = speeds.index(r["speed_m_s"]), offsets.index(r["offset_m"])
        grid[i, j] = OUTCOMES.index(r["outcome"])
        ax.text(j, i, f"{r['min_clearance_mm']:.0f}", ha="center", va="center", fontsize=7, color="w")
        if r["no_term_outcome"] == "collided":
            ax.plot(j + 0.33, i + 0.3, "x", color="k", ms=4)
    ax.imshow(grid, cmap=ListedColormap(COLORS), vmin=-0.5, vmax=len(OUTCOMES) - 0.5, origin="lower", aspect="auto")
    ax.set_xticks(range(len(offsets)), [f"{o:g}" for o in offsets])
    ax.set_yticks(range(len(speeds)), [f"{s:g}" for s in speeds])
    ax.set_xlabel("approach offset [m] (crossing point (offset, 0))")
    ax.set_ylabel("obstacle speed [m/s]")
    for k, (oc, c) in enumerate(zip(OUTCOMES, COLORS)):
        ax.plot([], [], "s", color=c, label=oc)
    ax.plot([], [], "x", color="k", label="no-term run collides")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if title:
        ax.set_title(title, fontsize=9)
