"""Where a command writes when no ``--out`` is given, so that no result is lost silently.

The rule, the same for every command:

* ``--out DIR`` names the folder: an earlier avsc output there is replaced (anything else
  is refused, see :func:`avsc.results.result.check_replaceable`).
* Without ``--out`` the folder is named after the run: NAME is the scenario's ``name`` (after
  ``--set``), plus the command's suffix (``runs/NAME``, ``runs/NAME-soak``,
  ``runs/NAME-compare``, ``runs/NAME-sweep``, ``runs/NAME-stability``, ``runs/NAME-envelope``,
  ``runs/NAME-tune``, ``runs/NAME-robot``, ``runs/NAME-drive``):

  - a built-in scenario is named after itself: ``runs/paper``;
  - a scenario file is named by its ``name`` key, or after the file when it has none
    (``runs/my_arm`` for ``my_arm.toml``; ``runs/x-tuned`` for the ``tuned.toml`` that
    ``avsc tune`` wrote for scene ``x``);
  - the one exception: the ``scenario.toml`` of a run folder re-runs beside that run, named
    after its folder (re-running ``runs/p/scenario.toml`` writes ``runs/p-2``), since that
    folder already is the run's name.

  If that folder already exists, the first free ``NAME-2``, ``NAME-3``, ... is written
  instead and a line says so: an earlier result is never replaced unless named with ``--out``.

Every path a command prints is shown as :func:`shown` gives it: relative to the working
folder when below it, else as given.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

from ..scenario import builtin_names
from .._glossary import CLI

RESOLVED_NAME = "scenario.toml"


def shown(path) -> Path:
    """``path`` as commands print it: relative to the working folder when below it, else as given.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Path
        The same folder or file (the working folder does not change while a command runs).
    """
    p = Path(path)
    if not p.is_absolute():
        return p
    for cwd in {Path.cwd(), Path.cwd().resolve()}:
        try:
            rel = p.relative_to(cwd)
        except ValueError:
            continue
        return rel
    return p


def base_folder(spec: str, suffix: str = "", name: Optional[str] = None) -> Path:
    """The default folder of scenario ``spec`` (a built-in name or a path), before numbering.

    Parameters
    ----------
    spec : str
        The scenario as given on the command line: a built-in name, a TOML path, or the
        ``scenario.toml`` of a run folder (whose folder name is then reused).
    suffix : str
        Appended to the folder's name (``"-tune"``, ...).
    name : str, optional
        The loaded scenario's ``name`` (after ``--set``): the folder is named after it.  None:
        the built-in name, or the file's name without ``.toml``.

    Returns
    -------
    Path
        ``runs/<name><suffix>``, or ``<run folder><suffix>`` beside a run folder, as
        :func:`shown` prints it.
    """
    path = Path(spec)
    builtin = spec in builtin_names() and not path.exists()
    if not builtin and path.name == RESOLVED_NAME and path.parent.name not in ("", ".", ".."):
        run = path.parent
        return shown(run.parent / f"{run.name}{suffix}")
    if name is None:
        name = spec if builtin else path.stem
    return Path("runs") / f"{name}{suffix}"


def _taken(folder: Path) -> bool:
    try:
        return folder.exists() and (not folder.is_dir() or any(folder.iterdir()))
    except OSError:
        return True


def output_folder(out: Optional[str], spec: str, suffix: str = "", *, name: Optional[str] = None,
                  quiet: bool = False) -> Path:
    """The folder a command writes: ``out`` if given, else a free default (see the module docstring).

    Parameters
    ----------
    out : str or None
        The ``--out`` argument.
    spec : str
        The scenario argument (built-in name or path).
    suffix : str
        The command's suffix (``"-soak"``, ``"-compare"``, ...; ``""`` for ``run``).
    name : str, optional
        The loaded scenario's ``name`` (see :func:`base_folder`).
    quiet : bool
        Do not print the line that names a numbered folder.

    Returns
    -------
    Path
        The folder, as :func:`shown` prints it.
    """
    if out:
        return shown(out)
    base = base_folder(spec, suffix, name)
    if not _taken(base):
        return base
    k = 2
    while _taken(base.with_name(f"{base.name}-{k}")):
        k += 1
    chosen = base.with_name(f"{base.name}-{k}")
    announce_folder(out, chosen, spec, suffix, name=name, quiet=quiet)
    return chosen


@CLI
def announce_folder(out: Optional[str], chosen: Path, spec: str, suffix: str = "", *, name: Optional[str] = None,
                    quiet: bool = False) -> None:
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
    name : str, optional
        The loaded scenario's ``name``, as given to :func:`output_folder`.
    """
    base = base_folder(spec, suffix, name)
    if out or quiet or chosen == base:
        return
    print(
        f"avsc: {base} holds an earlier result, kept; writing {chosen} "
        f"(name a folder with --out to replace it)",
        file=sys.stderr,
    )
