"""The progress bar of the commands that run many simulations (``avsc sweep``, ``avsc tune``)."""
from __future__ import annotations

import sys
from contextlib import nullcontext


def progress_bar(quiet: bool, title: str, *texts: str, count: bool = False):
    """A rich bar on stderr, refreshed only by updates; a no-op when quiet or not a terminal.

    There is no refresh thread, so that the workers are forked from a single-threaded
    process.

    Parameters
    ----------
    quiet : bool
        Show nothing.
    title : str
        The bold word in front of the bar.
    *texts : str
        Columns after the bar (rich ``TextColumn`` formats, e.g. ``"best {task.fields[best]}"``).
    count : bool
        A ``done/total`` column before ``texts``.

    Returns
    -------
    context manager
        A ``rich.progress.Progress``, or a ``nullcontext(None)``.
    """
    if quiet or not sys.stderr.isatty():
        return nullcontext(None)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(
        TextColumn(f"[bold]{title}[/bold]"),
        BarColumn(),
        *([MofNCompleteColumn()] if count else []),
        *(TextColumn(t) for t in texts),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        transient=True,
        auto_refresh=False,
        console=Console(stderr=True),
    )
