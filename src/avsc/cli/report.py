"""``avsc report``: ``report.html`` of a run or compare folder, from the saved files."""
from __future__ import annotations

import argparse
from pathlib import Path

from .exits import EXIT_OK, CliError
from .._glossary import COMMAND


@COMMAND
def cmd_report(args: argparse.Namespace) -> int:
    """``avsc report``."""
    from ..views.report import write_report

    from .folders import shown

    folder = shown(args.dir)
    if not folder.is_dir():
        raise CliError(f"DIR {args.dir}: no such folder")
    path = write_report(folder)
    if not args.quiet:
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return EXIT_OK
