"""The result of a run and its folder on disk.

A run folder holds:

* ``scenario.toml`` - the fully resolved scenario; ``avsc run DIR/scenario.toml``
  reproduces the run bit for bit;
* ``trajectory.csv`` - one row per logged sample (header: :func:`avsc.sim.models.column_names`),
  floats written in their shortest round-trip form;
* ``metrics.json`` - :func:`avsc.results.metrics.compute_metrics` plus ``status`` and ``message``;
* figures (``*.png``, ``*.svg``);
* for ``avsc soak``: ``windows.csv`` (the metrics of every window, see
  :meth:`avsc.results.metrics.MetricsAccumulator.windows`) and ``soak.png``.

Folders are written to a temporary sibling and renamed into place at the
end, so a folder that exists is complete: either a finished run, or a run
stopped by Ctrl-C whose ``metrics.json`` says ``"status": "interrupted"`` and
whose ``trajectory.csv`` holds every sample up to that point, in whole rows.
An existing folder is replaced only if it is an earlier output of avsc.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 210 lines, which read as one piece.
from __future__ import annotations

import json
import os
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from ..scenario import Scenario, load_scenario


@dataclass
class Result:
    """Logged samples of one run, with the scenario that produced them.

    Attributes
    ----------
    scenario : Scenario
    columns : list of str
        Column names of ``data``.
    data : (rows, ncol) float array
    status : str
        ``"ok"``, ``"collided"`` (finished, but a link entered an obstacle), ``"diverged"`` or
        ``"interrupted"`` (:data:`avsc.results.outcomes.STATUSES`).
    message : str
        Why the run stopped early or collided, if it did.
    t_end : float
        Simulated time reached [s].
    wall_time : float
        Wall-clock time of the simulation [s] (0 for a loaded run).
    final_state : dict
        Loop state at the end (``q``, ``dq``, ``xm``, ``kappa``, ...).
    stride : int
        ``data`` holds every ``stride``-th logged sample (1: all of them; more
        for the decimated copy a long streamed run keeps for its figures).
    """

    scenario: Scenario
    columns: list[str]
    data: np.ndarray
    status: str = "ok"
    message: str = ""
    t_end: float = 0.0
    wall_time: float = 0.0
    final_state: dict = field(default_factory=dict)
    stride: int = 1

    def __getitem__(self, name: str) -> np.ndarray:
        """One column by name, shape (rows,)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {', '.join(self.columns)}") from None

    def block(self, *names: str) -> np.ndarray:
        """Several columns stacked, shape (rows, len(names))."""
        idx = [self.columns.index(nm) for nm in names]
        return self.data[:, idx]

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.scenario.robot.n

    @property
    def t(self) -> np.ndarray:
        """Sample times (rows,) [s]."""
        return self["t"]

    @property
    def q(self) -> np.ndarray:
        """Joint angles (rows, n) [rad]."""
        return self.block(*(f"q{i + 1}" for i in range(self.n)))

    @property
    def dq(self) -> np.ndarray:
        """Joint rates (rows, n) [rad/s]."""
        return self.block(*(f"dq{i + 1}" for i in range(self.n)))

    @property
    def tau(self) -> np.ndarray:
        """Applied joint torques (rows, n) [N m]."""
        return self.block(*(f"tau{i + 1}" for i in range(self.n)))

    def _axes(self, prefix: str = "", suffix: str = "") -> np.ndarray:
        """The Cartesian columns ``x``, ``y`` and (spatial arms) ``z``, with a prefix or suffix."""
        names = [f"{prefix}{a}{suffix}" for a in ("x", "y", "z")]
        return self.block(*(nm for nm in names if nm in self.columns))

    @property
    def x(self) -> np.ndarray:
        """End-effector position (rows, 2) [m], (rows, 3) on a spatial arm."""
        return self._axes()

    @property
    def x_d(self) -> np.ndarray:
        """Desired end-effector position (rows, 2) [m], (rows, 3) on a spatial arm."""
        return self._axes(suffix="_d")

    @property
    def x_m(self) -> np.ndarray:
        """Reference-model end-effector position (rows, 2) [m], (rows, 3) on a spatial arm."""
        return self._axes(suffix="_m")

    @property
    def h(self) -> np.ndarray:
        """Null-space coordinates (rows, k), ``k = n - m`` of them (``m`` the task's dimension)."""
        if "h" in self.columns:
            return self.block("h")
        return self.block(*(c for c in self.columns if c[:1] == "h" and c[1:].isdigit()))

    @property
    def s(self) -> np.ndarray:
        """Switching vector (rows, n)."""
        return self.block(*(f"s{i + 1}" for i in range(self.n)))

    @property
    def kappa_hat(self) -> np.ndarray:
        """Adaptive gains (rows, 8)."""
        return self.block(*(f"kappa_hat{i + 1}" for i in range(8)))

    def obstacle(self, j: int) -> np.ndarray:
        """Centre of obstacle ``j`` (0-based), (rows, 2) [m], (rows, 3) on a spatial arm."""
        return self._axes(prefix=f"obs{j + 1}_")

    def clearance(self, j: int) -> np.ndarray:
        """Clearance of obstacle ``j`` (0-based) from every link, (rows, n) [m]."""
        return self.block(*(f"clearance{j + 1}_{i + 1}" for i in range(self.n)))


# --- writing ------------------------------------------------------------------


def format_rows(rows: np.ndarray) -> str:
    """CSV text of float rows, each value in its shortest round-trip form (exactly ``repr``).

    Parameters
    ----------
    rows : (rows, ncol) float array
        The values to write.
    """
    from .floatfmt import format_rows as _compiled  # compiled; imported only by writers

    return _compiled(rows)


class OutputError(Exception):
    """An output folder that cannot be written (printed as one line by the CLI)."""


OUTPUT_MARKERS = ("scenario.toml", "metrics.json", "comparison.csv", "stability.csv")
"""Files that mark a folder as an avsc output (a run, compare or stability folder), which a
new output may replace."""


def _is_avsc_output(folder: Path) -> bool:
    """Whether ``folder`` is empty or an earlier avsc output (holds one of :data:`OUTPUT_MARKERS`).

    A folder of run folders (``runs/``) is not: replacing it would delete every run in it.
    """
    try:
        empty = not any(folder.iterdir())
    except OSError:
        return False
    return empty or any((folder / mk).is_file() for mk in OUTPUT_MARKERS)


def check_replaceable(out: Path) -> None:
    """Raise :class:`OutputError` unless ``out`` is free or an earlier avsc output.

    Called before any work, so that a mistaken ``--out ~`` costs nothing and deletes nothing.

    Parameters
    ----------
    out : Path
        The output folder a command is about to write.
    """
    out = Path(out)
    if out.name in ("", ".", ".."):
        raise OutputError(f"{out}: not a folder name an output can be written to")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise OutputError(f"{out}: exists and is not a folder; refusing to replace it")
    if out.is_dir() and not _is_avsc_output(out):
        raise OutputError(
            f"{out}: exists and is not an avsc output folder (no {', '.join(OUTPUT_MARKERS)}); "
            "refusing to replace it"
        )


@contextmanager
def sigint_deferred() -> Iterator[list]:
    """Hold a Ctrl-C until the block is done; yields a list that is non-empty if one came."""
    got: list = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        yield got
    finally:
        signal.signal(signal.SIGINT, previous)


def replace_folder(tmp: Path, out: Path) -> Path:
    """Rename the finished folder ``tmp`` to ``out``, replacing an older ``out`` (same parent).

    A Ctrl-C during the renames is held until they are done, then raised as
    ``KeyboardInterrupt("... committed complete ...")``: the folder at ``out`` is complete.

    Parameters
    ----------
    tmp : Path
        The finished temporary folder, a sibling of ``out``.
    out : Path
        The final folder.
    """
    tmp, out = Path(tmp), Path(out)
    check_replaceable(out)
    with sigint_deferred() as interrupted:
        if out.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, trash / "old")
            os.replace(tmp, out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, out)
    if interrupted:
        raise KeyboardInterrupt(f"{out} was committed complete before the interrupt")
    return out


def staging_folder(out: Path) -> Path:
    """A new, empty temporary sibling of ``out`` to fill before :func:`replace_folder`.

    It gets the permissions of an ordinary new folder (``mkdtemp`` alone would
    leave it private to its owner once renamed into place).

    Parameters
    ----------
    out : Path
        The final folder; the temporary one is made next to it.

    Raises
    ------
    OutputError
        If ``out`` may not be replaced (:func:`check_replaceable`) or the folder cannot be made.
    """
    out = Path(out)
    check_replaceable(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    return tmp


@contextmanager
def atomic_folder(out: Path) -> Iterator[Path]:
    """Fill a temporary sibling of ``out`` inside the block, then rename it into place.

    On any exception (``KeyboardInterrupt`` included) the temporary folder is
    removed and ``out`` is left as it was.

    Parameters
    ----------
    out : Path
        The final folder.
    """
    tmp = staging_folder(out)
    try:
        yield tmp
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


class RunWriter:
    """Writes a run folder atomically: a temporary sibling renamed into place by :meth:`commit`.

    Use as a context manager; on an exception (including ``KeyboardInterrupt``)
    the temporary folder is removed and nothing appears at ``out``.

    Parameters
    ----------
    out : Path
        The run folder to write.
    columns : list of str
        The header of ``trajectory.csv`` (:func:`avsc.sim.models.column_names`).

    Raises
    ------
    OutputError
        If ``out`` exists and is not an earlier avsc output (a file, or a
        folder holding other things): it is never replaced.
    """

    def __init__(self, out: Path, columns: list[str]):
        self.out = Path(out)
        self.tmp = staging_folder(self.out)
        self._csv = open(self.tmp / "trajectory.csv", "w", encoding="utf-8", newline="\n")
        self._csv.write(",".join(columns) + "\n")
        self.rows = 0

    def write_rows(self, rows: np.ndarray) -> None:
        """Append logged rows to ``trajectory.csv``."""
        self._csv.write(format_rows(rows))
        self.rows += rows.shape[0]

    @property
    def path(self) -> Path:
        """The temporary folder being written."""
        return self.tmp

    def commit(self) -> Path:
        """Close the files and move the folder into place (:func:`replace_folder`)."""
        self._csv.close()
        return replace_folder(self.tmp, self.out)

    def abort(self) -> None:
        """Remove the temporary folder."""
        if not self._csv.closed:
            self._csv.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()


class RowDecimator:
    """Keeps every ``stride``-th row of a stream (and its last row), in bounded memory.

    Parameters
    ----------
    expected_rows : int
        Rows the stream will have at most.
    max_rows : int
        Rows kept at most (plus the last one): ``stride = ceil(expected_rows / max_rows)``.
    """

    def __init__(self, expected_rows: int, max_rows: int):
        self.stride = max(1, -(-int(expected_rows) // max(1, int(max_rows))))
        self._kept: list[np.ndarray] = []
        self._seen = 0
        self._last: np.ndarray | None = None

    def update(self, rows: np.ndarray) -> None:
        """Take the next rows of the stream ``(r, ncol)``."""
        if rows.shape[0] == 0:
            return
        first = (-self._seen) % self.stride  # index in this chunk of the next kept row
        self._kept.append(rows[first :: self.stride].copy())
        self._seen += rows.shape[0]
        self._last = rows[-1:].copy()

    def data(self, ncol: int) -> np.ndarray:
        """The kept rows ``(rows, ncol)``, ending with the last row of the stream."""
        kept = [k for k in self._kept if k.shape[0]]
        if self._last is not None and (self._seen - 1) % self.stride != 0:
            kept.append(self._last)
        return np.concatenate(kept) if kept else np.zeros((0, ncol))


def write_windows(path: Path, windows: list[dict], columns: list[str]) -> None:
    """Write per-window metrics (:meth:`avsc.results.metrics.MetricsAccumulator.windows`) as CSV.

    Parameters
    ----------
    path : Path
        The CSV file to write (``windows.csv``).
    windows : list of dict
        One dict per window, keyed by column.
    columns : list of str
        The columns to write, in order.
    """
    lines = [",".join(columns)]
    lines += [",".join(repr(float(w[c])) for c in columns) for w in windows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_json(path: Path, obj: dict) -> None:
    """Write ``obj`` as indented JSON with a trailing newline.

    Parameters
    ----------
    path : Path
        The file to write.
    obj : dict
        A JSON-ready dict (:func:`avsc.results.metrics.json_safe`).
    """
    path.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n", encoding="utf-8")


# --- reading ------------------------------------------------------------------


def load_run(folder: str | Path) -> Result:
    """Load a run folder written by ``avsc run`` (no simulation is re-run).

    Parameters
    ----------
    folder : str or Path
        A run folder (holding ``scenario.toml`` and ``trajectory.csv``).

    Raises
    ------
    FileNotFoundError
        If the folder lacks ``scenario.toml`` or ``trajectory.csv``.
    """
    folder = Path(folder)
    for name in ("scenario.toml", "trajectory.csv"):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder}: not a run folder (no {name})")
    sc = load_scenario(folder / "scenario.toml")
    with open(folder / "trajectory.csv", encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
        data = np.loadtxt(fh, delimiter=",", ndmin=2) if fh.readable() else np.zeros((0, len(header)))
    if data.size == 0:
        data = np.zeros((0, len(header)))
    status, message = "ok", ""
    mpath = folder / "metrics.json"
    if mpath.is_file():
        met = json.loads(mpath.read_text(encoding="utf-8"))
        status = met.get("status", "ok")
        message = met.get("message", "")
    t_end = float(data[-1, 0]) + sc.simulation.control_period * sc.simulation.log_every if len(data) else 0.0
    return Result(scenario=sc, columns=header, data=data, status=status, message=message, t_end=t_end)


def find_runs(folder: str | Path) -> list[Path]:
    """Run folders directly inside ``folder`` (for compare folders), sorted by name.

    Parameters
    ----------
    folder : str or Path
        A compare folder.
    """
    folder = Path(folder)
    return sorted(p for p in folder.iterdir() if p.is_dir() and (p / "trajectory.csv").is_file())

