"""The progress bar of sweep and tune: nothing when quiet or off a terminal, the asked columns otherwise."""
from __future__ import annotations

import io
import sys
from contextlib import nullcontext

from avsc.cli.progress import progress_bar


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_quiet_or_not_a_terminal_shows_nothing(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert isinstance(progress_bar(True, "sweep"), nullcontext)
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(progress_bar(False, "sweep"), nullcontext)


def test_a_terminal_gets_the_title_the_count_and_the_texts(monkeypatch):
    from rich.progress import MofNCompleteColumn, Progress, TextColumn

    monkeypatch.setattr(sys, "stderr", _Tty())
    bar = progress_bar(False, "tune", "best {task.fields[best]}", count=True)
    assert isinstance(bar, Progress) and not bar.live.auto_refresh
    texts = [c.text_format for c in bar.columns if isinstance(c, TextColumn)]
    assert texts == ["[bold]tune[/bold]", "best {task.fields[best]}"]
    assert sum(isinstance(c, MofNCompleteColumn) for c in bar.columns) == 1
    assert not any(isinstance(c, MofNCompleteColumn) for c in progress_bar(False, "sweep", "runs").columns)
