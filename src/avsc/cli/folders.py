"""Where a command writes when no ``--out`` is given, so that no result is lost silently.

The rule, the same for every command:

* ``--out DIR`` names the folder: an earlier avsc output there is replaced (anything else
  is refused, see :func:`avsc.results.result.check_replaceable`).
* Without ``--out`` the folder is named after the scenario, plus the command's suffix
  (``runs/NAME``, ``runs/NAME-soak``, ``runs/NAME-compare``, ``runs/NAME-sweep``,
  ``runs/NAME-stability``, ...):

  - a built-in scenario gives ``runs/NAME``;
  - a scenario file gives its own file name, ``runs/my_arm`` for ``my_arm.toml``;
  - the ``scenario.toml`` of a run folder gives a folder beside that run, named after it
    (re-running ``runs/p/scenario.toml`` writes ``runs/p-2``).

  If that folder already exists, the first free ``NAME-2``, ``NAME-3``, ... is written
  instead and a line says so: an earlier result is never replaced unless named with ``--out``.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

from ..scenario import builtin_names

RESOLVED_NAME = "scenario.toml"


def base_folder(spec: str, suffix: str = "") -> Path:
    """The default folder of scenario ``spec`` (a built-in name or a path), before numbering.

    Parameters
    ----------
    spec : str
        The scenario as given on the command line: a built-in name, a TOML path, or the
        ``scenario.toml`` of a run folder (whose folder name is then reused).
    suffix : str
        Appended to the folder's name (``"-tune"``, ...).

    Returns
    -------
    Path
        ``runs/<name><suffix>``, or ``<run folder><suffix>`` beside a run folder.
    """
    path = Path(spec)
    if spec in builtin_names() and not path.exists():
        return Path("runs") / f"{spec}{suffix}"
    if path.name == RESOLVED_NAME and path.parent.name not in ("", ".", ".."):
        run = path.resolve().parent
        return run.parent / f"{run.name}{suffix}"
    return Path("runs") / f"{path.stem}{suffix}"


def _taken(folder: Path) -> bool:
    try:
        return folder.exists() and (not folder.is_dir() or any(folder.iterdir()))
    except OSError:
        return True


def output_folder(out: Optional[str], spec: str, suffix: str = "", *, quiet: bool = False) -> Path:
    """The folder a command writes: ``out`` if given, else a free default (see the module docstring).

    Parameters
    ----------
    out : str or None
        The ``--out`` argument.
    spec : str
        The scenario argument (built-in name or path).
    suffix : str
        The command's suffix (``"-soak"``, ``"-compare"``, ...; ``""`` for ``run``).
    quiet : bool
        Do not print the line that names a numbered folder.
    """
    if out:
        return Path(out)
    base = base_folder(spec, suffix)
    if not _taken(base):
        return base
    k = 2
    while _taken(base.with_name(f"{base.name}-{k}")):
        k += 1
    chosen = base.with_name(f"{base.name}-{k}")
    announce_folder(out, chosen, spec, suffix, quiet=quiet)
    return chosen


def announce_folder(out: Optional[str], chosen: Path, spec: str, suffix: str = "", *, quiet: bool = False) -> None:
    """Say on stderr that ``chosen`` is a numbered folder beside an earlier result (if it is).

    The commands that may fail before writing anything (``--cluster``: no scheduler answers)
    pick their folder with ``output_folder(..., quiet=True)`` and call this once the
    cluster is there, so that a command that writes nothing never says it is writing.

    Parameters
    ----------
    out : str or None
        The ``--out`` argument (given: nothing to say).
    chosen : Path
        What :func:`output_folder` returned.
    spec, suffix : str
        As given to :func:`output_folder`.
    quiet : bool
        Say nothing.
    """
    base = base_folder(spec, suffix)
    if out or quiet or chosen == base:
        return
    print(
        f"avsc: {base} holds an earlier result, kept; writing {chosen} "
        f"(name a folder with --out to replace it)",
        file=sys.stderr,
    )
