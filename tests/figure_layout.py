"""Checks that a matplotlib figure reads as saved: no text cut by the figure's edge, no tick
labels (or other texts) on top of each other, no legend over the curves, no legend entry for
nothing.

:func:`layout_problems` lists what is wrong with one figure (empty: nothing);
:func:`checking_saved_figures` applies it to every figure saved while it is active, so that
the figures a command writes are checked at the size they are written.
"""
from __future__ import annotations

import contextlib
from typing import Iterator

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.text import Text  # noqa: E402

TOLERANCE_PX = 0.5
"""A text may reach this far past the figure's edge [px] (antialiasing)."""


OVERLAP_PX2 = 4.0
"""Two texts may share this much area [px^2] (touching extents)."""


def _overlap_area(a, b) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _parents(fig: Figure) -> dict[int, object]:
    """``id(child): parent`` of every artist below ``fig``."""
    out: dict[int, object] = {}
    stack = [fig]
    while stack:
        a = stack.pop()
        for c in a.get_children():
            if id(c) not in out:
                out[id(c)] = a
                stack.append(c)
    return out


def _shown(artist, parents: dict[int, object]) -> bool:
    """The artist and every artist holding it are visible."""
    a = artist
    while a is not None:
        if not a.get_visible():
            return False
        a = parents.get(id(a))
    return True


def _axes_of(fig: Figure) -> list:
    return list(fig.get_axes())


def _axis_objects(ax) -> list:
    names = ("xaxis", "yaxis", "zaxis")
    return [getattr(ax, n) for n in names if hasattr(ax, n)]


def _drawn_tick_labels(axis) -> list[Text]:
    """The tick labels ``axis`` draws (those inside its view interval, visible, non-empty)."""
    out = []
    for tick in axis._update_ticks():
        for lab in (tick.label1, tick.label2):
            if tick.get_visible() and lab.get_visible() and lab.get_text().strip():
                out.append(lab)
    return out


def _name(t: Text) -> str:
    return repr(t.get_text()[:40])


def layout_problems(fig: Figure, *, legends: bool = True) -> list[str]:
    """What makes ``fig`` hard to read, drawn at its current size: one line per problem.

    * a visible, non-empty text (titles, labels, tick labels, legend entries, annotations, cell
      values) whose window extent leaves the figure's bbox;
    * two such texts, tick labels aside, that overlap (a legend over a title);
    * two drawn tick labels of one axis (major and minor together) that overlap;
    * with ``legends``, a legend drawn inside its axes over a point of one of its curves.

    Parameters
    ----------
    fig : Figure
        The figure, at the size it is saved at.
    legends : bool
        Also check that no legend covers a curve.

    Returns
    -------
    list of str
        The problems found (empty: none).
    """
    fig.canvas.draw()  # the final limits (aspect, layout), which decide the ticks drawn
    ticks_drawn: dict[int, list[Text]] = {}
    all_tick_labels: set[int] = set()
    for ax in _axes_of(fig):
        for axis in _axis_objects(ax):
            if ax.get_visible() and axis.get_visible():
                ticks_drawn[id(axis)] = _drawn_tick_labels(axis)
            for tick in axis.majorTicks + axis.minorTicks:
                all_tick_labels.update((id(tick.label1), id(tick.label2)))
    fig.canvas.draw()  # again: a 3-D axis places its tick labels while drawing
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    problems = []
    drawn = {id(t) for labs in ticks_drawn.values() for t in labs}
    parents = _parents(fig)
    placed = []  # (text, extent) of the texts that are not tick labels
    for t in fig.findobj(Text):
        if not t.get_text().strip() or not _shown(t, parents):
            continue
        if id(t) in all_tick_labels and id(t) not in drawn:
            continue
        e = t.get_window_extent(renderer)
        if id(t) not in all_tick_labels:
            for u, f in placed:
                if _overlap_area(e, f) > OVERLAP_PX2:
                    problems.append(f"texts {_name(t)} and {_name(u)} overlap")
            placed.append((t, e))
        if (e.x0 < box.x0 - TOLERANCE_PX or e.y0 < box.y0 - TOLERANCE_PX
                or e.x1 > box.x1 + TOLERANCE_PX or e.y1 > box.y1 + TOLERANCE_PX):
            problems.append(f"text {_name(t)} is clipped: its extent {np.round(e.extents, 1).tolist()} "
                            f"leaves the figure's {np.round(box.extents, 1).tolist()}")
    for ax in _axes_of(fig):
        for axis in _axis_objects(ax):
            labs = ticks_drawn.get(id(axis), [])
            ext = [lab.get_window_extent(renderer) for lab in labs]
            for i in range(len(labs)):
                for j in range(i + 1, len(labs)):
                    if ext[i].overlaps(ext[j]) and ext[i].width > 0 and ext[j].width > 0:
                        problems.append(f"tick labels {_name(labs[i])} and {_name(labs[j])} overlap "
                                        f"on the {axis.axis_name} axis of {ax.get_title()!r}")
    if legends:
        for ax in _axes_of(fig):
            leg = ax.get_legend()
            if leg is None or not leg.get_visible():
                continue
            lb = leg.get_window_extent(renderer)
            if not ax.bbox.overlaps(lb):
                continue
            for line in ax.get_lines():
                if not line.get_visible():
                    continue
                xy = line.get_xydata()
                if xy is None or len(xy) == 0:
                    continue
                pts = line.get_transform().transform(np.asarray(xy, float))
                pts = pts[np.all(np.isfinite(pts), axis=1)]
                inside_axes = ((pts[:, 0] >= ax.bbox.x0) & (pts[:, 0] <= ax.bbox.x1)
                               & (pts[:, 1] >= ax.bbox.y0) & (pts[:, 1] <= ax.bbox.y1))
                under = (inside_axes & (pts[:, 0] > lb.x0) & (pts[:, 0] < lb.x1)
                         & (pts[:, 1] > lb.y0) & (pts[:, 1] < lb.y1))
                if under.any() and _is_curve(line):
                    problems.append(f"the legend of {ax.get_title()!r} covers {int(under.sum())} points of "
                                    f"the curve {line.get_label()!r}")
                    break
    return problems


def _is_curve(line: Line2D) -> bool:
    """A data curve, not a reference line spanning the axes (``axhline``, ``axvline``)."""
    in_data = line.get_transform().contains_branch_seperately(line.axes.transData)
    return len(line.get_xydata()) > 2 and all(in_data)


def legend_entries_without_artist(fig: Figure) -> list[str]:
    """Legend entries whose curve draws nothing visible (no finite point inside the axes).

    Parameters
    ----------
    fig : Figure

    Returns
    -------
    list of str
        The labels of such entries.
    """
    out = []
    for ax in _axes_of(fig):
        leg = ax.get_legend()
        if leg is None:
            continue
        labels = [t.get_text() for t in leg.get_texts()]
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        for lab in labels:
            ln = lines.get(lab)
            if ln is None:
                continue
            xy = np.asarray(ln.get_xydata(), float)
            if xy.size == 0:
                continue
            (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
            ok = (np.isfinite(xy).all(axis=1) & (xy[:, 0] >= x0) & (xy[:, 0] <= x1)
                  & (xy[:, 1] >= y0) & (xy[:, 1] <= y1))
            if not ok.any():
                out.append(lab)
    return out


@contextlib.contextmanager
def checking_saved_figures(monkeypatch) -> Iterator[dict[str, list[str]]]:
    """Check every figure saved inside the block: ``{file name: problems}`` of each one.

    :meth:`Figure.savefig` is wrapped so that each figure is checked once, at its size when
    first saved, before it is written.

    Parameters
    ----------
    monkeypatch : pytest.MonkeyPatch
    """
    found: dict[str, list[str]] = {}
    seen: set[int] = set()
    original = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        if id(self) not in seen:
            seen.add(id(self))
            name = str(getattr(fname, "name", fname)).split("/")[-1].lstrip(".").replace(".tmp", "")
            found[name] = layout_problems(self)
        return original(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    yield found


__all__ = ["layout_problems", "legend_entries_without_artist", "checking_saved_figures"]
