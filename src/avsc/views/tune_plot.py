"""Figures of a tuning study: the best score against trials, each gain against the score, default vs tuned.

Every function takes the study's result (what :func:`avsc.tune` returns, or what
:func:`read_tune_folder` reads back from the folder of ``avsc tune``) and ``ax=`` (or
``axes=``), returns the artists and never calls ``show()``.  Scores are in metres
(:mod:`avsc.studies.tune_space`) and drawn in millimetres on a log scale.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter  # noqa: E402

from ..studies.tune_space import Param  # noqa: E402


@dataclass(frozen=True)
class TuneTrials:
    """The part of a tuning study that its figures draw, as read back from its folder.

    Attributes
    ----------
    header : list of str
        The columns of ``trials.csv`` (:func:`avsc.studies.tune.trials_table`).
    rows : list of list
        One row per trial: numbers as floats (the trial number as int), the rest as strings.
    space : list of Param
        The searched keys, from ``tune.json`` (:class:`avsc.studies.tune_space.Param`).
    """

    header: list
    rows: list
    space: list


def _cell(v: str):
    try:
        return float(v)
    except ValueError:
        return v


def read_tune_folder(folder: str | Path) -> TuneTrials:
    """The trials table and the search space of a folder written by ``avsc tune``.

    Parameters
    ----------
    folder : str or Path
        The tuning folder (its ``trials.csv`` and ``tune.json``).

    Returns
    -------
    TuneTrials
        What the plot functions of this module take, like the :class:`~avsc.studies.tune.TuneResult`
        of :func:`avsc.tune`.

    Raises
    ------
    FileNotFoundError
        If ``trials.csv`` or ``tune.json`` is missing.
    """
    folder = Path(folder)
    for name in ("trials.csv", "tune.json"):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder}: no {name} (not a folder written by avsc tune)")
    with open(folder / "trials.csv", encoding="utf-8", newline="") as fh:
        table = list(csv.reader(fh))
    header = table[0] if table else []
    rows = [[_cell(c) for c in r] for r in table[1:]]
    it = header.index("trial") if "trial" in header else None
    for r in rows:
        if it is not None:
            r[it] = int(r[it])
    space = [Param(k, float(lo), float(hi), bool(lg), bool(i))
             for k, lo, hi, lg, i in json.loads((folder / "tune.json").read_text(encoding="utf-8"))["space"]]
    return TuneTrials(header, rows, space)


def _ax(ax: Optional[Axes]) -> Axes:
    if ax is None:
        _, ax = plt.subplots()
    return ax


def _columns(result) -> dict[str, np.ndarray]:
    return {h: np.array([r[i] for r in result.rows], dtype=object) for i, h in enumerate(result.header)}


def _finished(result):
    """(trial numbers, scores [m], failed mask, kept mask) of the trials that have a score."""
    c = _columns(result)
    if not len(result.rows):
        e = np.zeros(0)
        return e, e, e.astype(bool), e.astype(bool)
    keep = np.array([s == "complete" for s in c["state"]], bool)
    num = c["trial"][keep].astype(float)
    score = c["score"][keep].astype(float)
    failed = np.array([bool(f) and f == f for f in c["failure"][keep]], bool)  # NaN: no failure
    return num, score, failed, keep


def _few_ticks(axis, log: bool) -> None:
    """At most about four labelled ticks, plainly formatted, so that a narrow panel's labels
    never overlap (a log axis spanning less than a decade gets evenly spaced ones)."""
    lo, hi = sorted(axis.get_view_interval())
    if log and lo > 0 and hi / lo >= 10:
        axis.set_major_locator(LogLocator(numticks=5))
    else:
        axis.set_major_locator(MaxNLocator(nbins=4))
    if log:
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
        axis.set_minor_formatter(NullFormatter())


def plot_history(result, ax: Optional[Axes] = None) -> list:
    """Each trial's score and the best so far, against the trial number.

    Parameters
    ----------
    result : TuneResult or TuneTrials
        The study: what :func:`avsc.tune` returns or :func:`read_tune_folder` reads (its
        ``header`` and ``rows``, the trials table; scores in metres, drawn in millimetres).
    ax : matplotlib Axes, optional
        Where to draw (None: a new figure).

    Returns
    -------
    list
        The artists drawn.
    """
    ax = _ax(ax)
    num, score, failed, _ = _finished(result)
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


def plot_param_scores(result, axes=None) -> list:
    """Each searched gain against the score (one panel per gain; the best trial ringed).

    Parameters
    ----------
    result : TuneResult or TuneTrials
        The study: what :func:`avsc.tune` returns or :func:`read_tune_folder` reads. Its trials
        table (``header``, ``rows``; scores in metres, drawn in millimetres): only complete
        trials are drawn, failed ones as crosses. Its ``space``: the searched keys, one panel
        each; a ``log`` key gets a log x axis.
    axes : array of matplotlib Axes, optional
        At least ``len(space)`` axes (the extra ones are hidden); None: a new figure of up to
        three columns.

    Returns
    -------
    list
        The artists drawn.
    """
    space = list(result.space)
    k = len(space)
    if axes is None:
        cols = min(3, k)
        _, axes = plt.subplots(math.ceil(k / cols), cols, figsize=(4 * cols, 3 * math.ceil(k / cols)), squeeze=False)
    axes = np.ravel(axes)
    c = _columns(result)
    _, score, failed, keep = _finished(result)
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
        _few_ticks(ax.xaxis, p.log)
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
