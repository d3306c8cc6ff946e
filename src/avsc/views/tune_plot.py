"""Figures of a tuning study: the best score against trials, each gain against the score, default vs tuned.

Every function takes ``ax=`` (or ``axes=``), returns the artists and never calls ``show()``.
Scores are in metres (:mod:`avsc.studies.tune_space`) and drawn in millimetres on a log scale.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402



def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


def _columns(header: Sequence[str], rows: Sequence[Sequence]) -> dict[str, np.ndarray]:
    return {h: np.array([r[i] for r in rows], dtype=object) for i, h in enumerate(header)}


def _finished(header, rows):
    """(trial numbers, scores [m], failed mask) of the trials that have a score."""
    c = _columns(header, rows)
    keep = np.array([s == "complete" for s in c["state"]], bool)
    num = c["trial"][keep].astype(float)
    score = c["score"][keep].astype(float)
    failed = np.array([bool(f) for f in c["failure"][keep]], bool)
    return num, score, failed, keep


def plot_history(header: Sequence[str], rows: Sequence[Sequence], ax: Optional[Axes] = None) -> list:
    """Each trial's score and the best so far, against the trial number.

    Parameters
    ----------
    header, rows
        The trials table (:func:`avsc.studies.tune.trials_table`); scores in metres, drawn
        in millimetres.
    ax : matplotlib Axes, optional
        Where to draw (None: a new figure).

    Returns
    -------
    list
        The artists drawn.
    """
    ax = _ax(ax)
    num, score, failed, _ = _finished(header, rows)
    arts = []
    mm = score * 1e3
    arts += ax.semilogy(num[~failed], mm[~failed], ".", color="C0", ms=4, alpha=0.6, label="trial")
    if failed.any():
        arts += ax.semilogy(num[failed], mm[failed], "x", color="C3", ms=4, alpha=0.6, label="failed (penalised)")
    if len(mm):
        order = np.argsort(num)
        best = np.minimum.accumulate(mm[order])
        arts += ax.step(num[order], best, where="post", color="k", lw=1.4, label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel("score [mm]")
    ax.set_title("Best score against trials")
    ax.legend(fontsize=8, frameon=False)
    return arts


def plot_param_scores(header: Sequence[str], rows: Sequence[Sequence], space: Sequence, axes=None) -> list:
    """Each searched gain against the score (one panel per gain; the best trial ringed).

    Parameters
    ----------
    header, rows
        The trials table (:func:`avsc.studies.tune.trials_table`); scores in metres, drawn in
        millimetres. Only complete trials are drawn; failed ones as crosses.
    space : sequence of Param
        The searched keys (:class:`avsc.studies.tune_space.Param`), one panel each; a ``log``
        key gets a log x axis.
    axes : array of matplotlib Axes, optional
        At least ``len(space)`` axes (the extra ones are hidden); None: a new figure of up to
        three columns.

    Returns
    -------
    list
        The artists drawn.
    """
    k = len(space)
    if axes is None:
        cols = min(3, k)
        _, axes = plt.subplots(math.ceil(k / cols), cols, figsize=(4 * cols, 3 * math.ceil(k / cols)), squeeze=False)
    axes = np.ravel(axes)
    c = _columns(header, rows)
    _, score, failed, keep = _finished(header, rows)
    mm = score * 1e3
    ib = int(np.argmin(mm)) if len(mm) else -1
    arts = []
    for ax, p in zip(axes, space):
        x = c[p.key][keep].astype(float)
        arts += ax.plot(x[~failed], mm[~failed], ".", color="C0", ms=4, alpha=0.6)
        if failed.any():
            arts += ax.plot(x[failed], mm[failed], "x", color="C3", ms=4, alpha=0.5)
        if ib >= 0:
            arts += ax.plot([x[ib]], [mm[ib]], "o", mfc="none", mec="k", ms=9)
        ax.set_yscale("log")
        if p.log:
            ax.set_xscale("log")
        ax.set_xlabel(p.key.split(".", 1)[-1])
        ax.set_ylabel("score [mm]")
    for ax in axes[k:]:
        ax.set_visible(False)
    return arts


def plot_plants(default_mm: Sequence[float], tuned_mm: Sequence[float], ax: Optional[Axes] = None,
                *, ylabel: str = "RMS error, 2nd half [mm]") -> list:
    """Default against tuned gains on each robust plant (bars), with each one's worst case as a line.

    Parameters
    ----------
    default_mm, tuned_mm : sequence of float
        The default and tuned gains' value on each robust plant, in the unit of ``ylabel``
        (by default the RMS error over the second half [mm]).
    ax : matplotlib Axes, optional
        Where to draw (None: a new figure).
    ylabel : str
        Label of the y axis (log scale).

    Returns
    -------
    list
        The artists drawn.
    """
    ax = _ax(ax)
    k = len(default_mm)
    x = np.arange(k)
    arts = [ax.bar(x - 0.2, default_mm, 0.4, color="C1", label="default gains"),
            ax.bar(x + 0.2, tuned_mm, 0.4, color="C0", label="tuned gains")]
    arts.append(ax.axhline(max(default_mm), color="C1", ls="--", lw=1))
    arts.append(ax.axhline(max(tuned_mm), color="C0", ls="--", lw=1))
    ax.set_yscale("log")
    ax.set_xticks(x, [str(i + 1) for i in x])
    ax.set_xlabel("perturbed plant")
    ax.set_ylabel(ylabel)
    ax.set_title("Robust plants (dashed: worst case)")
    ax.legend(fontsize=8, frameon=False)
    return arts
