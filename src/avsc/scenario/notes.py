"""Notes that validating a scenario has for the person running it (a default it applied, say).

A note is one line of text, said once, before the run.  Validation records notes only while a
:func:`collecting` block is open (:func:`avsc.scenario.load.validate` opens one) and hands them,
once the scenario is valid, to the sink of the innermost :func:`notes_to` block (the command
line's: stderr); without a sink they are dropped, so that the library and the tests stay quiet.
"""
from __future__ import annotations

from contextlib import contextmanager
from contextvars import ContextVar
from typing import Callable, Iterator, Optional

_PENDING: ContextVar[Optional[list]] = ContextVar("avsc_scenario_notes_pending", default=None)
_SINK: ContextVar[Optional[Callable[[str], None]]] = ContextVar("avsc_scenario_notes_sink", default=None)


def note(text: str) -> None:
    """Record one note (one line) of the scenario being validated; nothing outside :func:`collecting`.

    Parameters
    ----------
    text : str
        The note, naming the key it is about.
    """
    pending = _PENDING.get()
    if pending is not None:
        pending.append(" ".join(str(text).split()))


@contextmanager
def collecting() -> Iterator[list]:
    """Collect the notes recorded inside the block; the list is what the block yields."""
    pending: list = []
    token = _PENDING.set(pending)
    try:
        yield pending
    finally:
        _PENDING.reset(token)


def emit(pending: list) -> None:
    """Hand the notes ``pending`` to the current sink (see :func:`notes_to`), if any.

    Parameters
    ----------
    pending : list of str
        Notes collected by :func:`collecting`.
    """
    sink = _SINK.get()
    if sink is not None:
        for text in pending:
            sink(text)


@contextmanager
def notes_to(sink: Callable[[str], None]) -> Iterator[None]:
    """Inside the block, the notes of every scenario validated go to ``sink``.

    Parameters
    ----------
    sink : callable
        ``sink(text)``, called once per note of each valid scenario.
    """
    token = _SINK.set(sink)
    try:
        yield
    finally:
        _SINK.reset(token)
