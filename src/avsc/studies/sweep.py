"""Parameter sweeps: a grid or a random sample over any ``--set`` keys, and their result table.

A sweep is a list of *points*; each point is a list of ``key=value``
overrides (the syntax of ``--set``) applied on top of a base scenario.

* ``--grid KEY=V1,V2,...`` (repeatable) takes the Cartesian product of the
  listed values; values are TOML values (``1e-3``, ``'avs-53'``, ``[0.5, 0.5]``;
  commas inside brackets or quotes do not split).
* ``--sample N`` with ``--range KEY=LO:HI`` (repeatable) draws N points, each
  key uniformly in ``[LO, HI]``; ``KEY=LO:HI:log`` draws log-uniformly
  (LO, HI > 0); keys whose value is an integer (``simulation.plant_substeps``,
  ``faults.seed``) draw integers in ``[LO, HI]``.  The draws are a pure
  function of ``--seed`` (numpy's PCG64).
* Both together: every grid point is crossed with the same N sampled points.

The table has one row per run: ``run``, the swept keys, ``status``, the scalar
metrics (:func:`avsc.results.metrics.compute_metrics`, ``final_kappa_hat`` spread
over eight columns), the simulation wall time and ``message``.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 210 lines, which read as one piece.
from __future__ import annotations

import csv
import io
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..scenario import ScenarioError, parse_value
from .._glossary import ARM

METRIC_COLUMNS = [
    "rms_error_m",
    "max_error_m",
    "rms_error_second_half_m",
    "max_error_second_half_m",
    "min_clearance_m",
    "collision",
    "control_energy",
    "torque_variation_per_s",
    "peak_torque",
    *[f"final_kappa_hat{g + 1}" for g in range(8)],
    "t_end",
    "all_finite",
]


class SweepError(ValueError):
    """A malformed sweep specification; the message is one line naming the key."""


@dataclass(frozen=True)
class Axis:
    """One swept key: either explicit grid ``values`` or a sampling range.

    Attributes
    ----------
    key : str
        The dotted scenario key.
    values : tuple of str
        The grid's value texts (empty for a range).
    lo : float
        Lower end of a range.
    hi : float
        Upper end of a range.
    log : bool
        Draw log-uniformly.
    integer : bool
        Draw integers (an integer key).
    """

    key: str
    values: tuple = ()
    lo: float = math.nan
    hi: float = math.nan
    log: bool = False
    integer: bool = False


def split_top_level(text: str) -> list[str]:
    """Split ``text`` on commas outside brackets, braces and quotes.

    Parameters
    ----------
    text : str
        A comma-separated list of TOML values.
    """
    parts, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            cur.append(ch)
            if ch == quote:
                quote = ""
            continue
        if ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    parts.append("".join(cur).strip())
    return parts


def _key_and_rest(item: str, flag: str) -> tuple[str, str]:
    if "=" not in item:
        raise SweepError(f"{flag} {item!r}: expected KEY=...")
    key, _, rest = item.partition("=")
    key = key.strip()
    if not key:
        raise SweepError(f"{flag} {item!r}: empty key")
    return key, rest.strip()


def parse_grid(item: str) -> Axis:
    """``KEY=V1,V2,...`` -> an :class:`Axis` with the raw value texts.

    Parameters
    ----------
    item : str
        The argument of one ``--grid``.
    """
    key, rest = _key_and_rest(item, "--grid")
    values = tuple(split_top_level(rest))
    if not rest or any(v == "" for v in values):
        raise SweepError(f"--grid {key}: needs comma-separated values, e.g. {key}=1,2,3; got {rest!r}")
    return Axis(key, values=values)


def parse_range(item: str) -> Axis:
    """``KEY=LO:HI`` or ``KEY=LO:HI:log`` -> an :class:`Axis`.

    Parameters
    ----------
    item : str
        The argument of one ``--range``.
    """
    key, rest = _key_and_rest(item, "--range")
    parts = rest.split(":")
    log = len(parts) == 3 and parts[2].strip() == "log"
    if len(parts) not in (2, 3) or (len(parts) == 3 and not log):
        raise SweepError(f"--range {key}: expected LO:HI or LO:HI:log; got {rest!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SweepError(f"--range {key}: LO and HI must be numbers; got {rest!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise SweepError(f"--range {key}: needs finite LO <= HI; got {rest!r}")
    if log and lo <= 0.0:
        raise SweepError(f"--range {key}: a log range needs LO > 0; got {rest!r}")
    return Axis(key, lo=lo, hi=hi, log=log)


def _value_at(data: Any, key: str) -> Any:
    """The value at a ``--set`` key path in a scenario dictionary, or None."""
    node = data
    for part in key.split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None
    return node


def sample_points(axes: Sequence[Axis], n: int, seed: int) -> list[dict[str, str]]:
    """``n`` random points over the range axes (value texts keyed by key), a pure function of ``seed``.

    Parameters
    ----------
    axes : sequence of Axis
        The range axes (:func:`parse_range`).
    n : int
        Number of points.
    seed : int
        Seed of the draws.
    """
    rng = np.random.default_rng(seed)
    u = rng.random((n, len(axes)))
    points = []
    for row in u:
        point = {}
        for a, x in zip(axes, row):
            if a.integer:
                v: Any = int(math.floor(a.lo + x * (a.hi - a.lo + 1)))
                v = min(v, int(a.hi))
            elif a.log:
                v = float(math.exp(math.log(a.lo) + x * (math.log(a.hi) - math.log(a.lo))))
            else:
                v = float(a.lo + x * (a.hi - a.lo))
            point[a.key] = repr(v)
        points.append(point)
    return points


def build_points(
    grid: Sequence[str], ranges: Sequence[str], sample: int | None, seed: int, base: dict | None = None
) -> tuple[list[str], list[dict[str, str]]]:
    """Sweep points from the command-line items: ``(swept keys, [{key: value text}, ...])``.

    ``base`` (the base scenario as a dictionary) tells which range keys are integers.

    Parameters
    ----------
    grid : sequence of str
        The ``--grid`` items.
    ranges : sequence of str
        The ``--range`` items.
    sample : int or None
        The ``--sample`` count (None: no sampling).
    seed : int
        The ``--seed`` of the draws.
    base : dict, optional
        The base scenario as a dict, to tell integer keys from float ones.
    """
    gaxes = [parse_grid(g) for g in grid]
    raxes = []
    for r in ranges:
        a = parse_range(r)
        v = _value_at(base, a.key) if base is not None else None
        if isinstance(v, int) and not isinstance(v, bool):
            if a.log:
                raise SweepError(f"--range {a.key}: an integer key takes LO:HI, not a log range")
            a = Axis(a.key, lo=math.ceil(a.lo), hi=math.floor(a.hi), integer=True)
            if a.lo > a.hi:
                raise SweepError(f"--range {a.key}: no integer in the range")
        raxes.append(a)
    if raxes and sample is None:
        raise SweepError(f"--range {raxes[0].key}: needs --sample N")
    if sample is not None and not raxes:
        raise SweepError("--sample: needs at least one --range KEY=LO:HI")
    if sample is not None and sample < 1:
        raise SweepError(f"--sample: must be >= 1; got {sample}")
    if not gaxes and not raxes:
        raise SweepError("nothing to sweep: give --grid KEY=V1,V2,... or --sample N --range KEY=LO:HI")
    keys = [a.key for a in gaxes] + [a.key for a in raxes]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise SweepError(f"{sorted(dup)[0]}: swept twice")
    grid_points = [dict(zip([a.key for a in gaxes], combo)) for combo in itertools.product(*(a.values for a in gaxes))]
    samples = sample_points(raxes, sample, seed) if raxes else [{}]
    points = [{**g, **s} for g in grid_points for s in samples]
    return keys, points


def overrides_of(point: dict[str, str]) -> list[str]:
    """The ``--set`` items of one point.

    Parameters
    ----------
    point : dict of str to str
        One sweep point: key -> value text.
    """
    return [f"{k}={v}" for k, v in point.items()]


# --- the table -----------------------------------------------------------------------


def table_header(keys: Sequence[str]) -> list[str]:
    """Columns of the result table.

    Parameters
    ----------
    keys : sequence of str
        The swept keys (the columns after ``run``).

    Returns
    -------
    list of str
        ``run``, the keys, ``status``, :data:`METRIC_COLUMNS`, ``wall_time_s``, ``message``.
    """
    return ["run", *keys, "status", *METRIC_COLUMNS, "wall_time_s", "message"]


@ARM
def table_row(i: int, keys: Sequence[str], point: dict[str, str], out) -> list[Any]:
    """Row ``i`` of the result table, for run ``i`` at ``point`` with outcome ``out``.

    Parameters
    ----------
    i : int
        Index of the run (its ``run`` column).
    point : dict
        ``key: value`` text of the run's sweep point (parsed into numbers for the row).
    out : RunOutcome
        The run's outcome; ``final_kappa_hat`` is spread over eight columns (NaN-padded).

    Returns
    -------
    list
        The row, in the order of :func:`table_header`.
    """
    m = out.metrics
    kap = list(m["final_kappa_hat"]) + [math.nan] * (8 - len(m["final_kappa_hat"]))
    vals = {**m, **{f"final_kappa_hat{g + 1}": kap[g] for g in range(8)}}
    return [i, *(parse_value(point[k], k) for k in keys), out.status, *(vals[c] for c in METRIC_COLUMNS),
            out.wall_time, out.message]


def table_rows(keys: Sequence[str], points: Sequence[dict[str, str]], outcomes) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of the result table (one row per run).

    Parameters
    ----------
    keys : sequence of str
        The swept keys (the columns after ``run``).
    points : sequence of dict
        The sweep points, in run order.
    outcomes : sequence of RunOutcome
        The outcome of each point's run, in the same order.
    """
    return table_header(keys), [table_row(i, keys, pt, out) for i, (pt, out) in enumerate(zip(points, outcomes))]


class TableWriter:
    """Writes ``sweep.csv`` row by row, in input order, as the runs finish.

    A run that finishes before those ahead of it waits here as its row only
    (never its trajectory); :meth:`close` writes the rows still waiting, in
    input order, when a sweep stops early (Ctrl-C), so every finished run is kept.
    The text is exactly :func:`to_csv` of the same rows.

    Parameters
    ----------
    path : Path
        The CSV file, created (overwritten) with its header at once.
    keys : sequence of str
        The swept keys.
    points : sequence of dict
        The sweep points, in run order (``key: value`` text).
    """

    def __init__(self, path: Path, keys: Sequence[str], points: Sequence[dict[str, str]]):
        self.keys, self.points = list(keys), points
        self.header = table_header(keys)
        self.rows: list[list[Any]] = []
        self._pending: dict[int, list[Any]] = {}
        self._next = 0
        self._fh = open(path, "w", encoding="utf-8", newline="")
        self._csv = csv.writer(self._fh, lineterminator="\n")
        self._csv.writerow(self.header)

    def add(self, i: int, outcome) -> None:
        """Take the outcome of run ``i``; write every row that is now next in order."""
        self._pending[i] = table_row(i, self.keys, self.points[i], outcome)
        while self._next in self._pending:
            self._write(self._pending.pop(self._next))
            self._next += 1
        self._fh.flush()

    def _write(self, row: list[Any]) -> None:
        self._csv.writerow([_csv_cell(v) for v in row])
        self.rows.append(row)

    def close(self) -> None:
        """Write the rows still waiting (in input order) and close the file."""
        for i in sorted(self._pending):
            self._write(self._pending.pop(i))
        self._fh.close()


def _csv_cell(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_csv_cell(x) for x in v) + "]"
    return str(v)


def _md_cell(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_md_cell(x) for x in v) + "]"
    return str(v).replace("|", "\\|")


@ARM
def to_csv(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """``sweep.csv``: the header and one line per run."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([_csv_cell(v) for v in r])
    return buf.getvalue()


@ARM
def to_markdown(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """``sweep.md``: the same table as :func:`to_csv`, in Markdown."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_md_cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def check_points(base: str, fixed: Sequence[str], points: Sequence[dict[str, str]]):
    """Load and validate every point's scenario (raises :class:`~avsc.scenario.ScenarioError` naming the key).

    Parameters
    ----------
    base : str
        The base scenario: a built-in name or a TOML path.
    fixed : sequence of str
        The ``--set`` items applied to every point.
    points : sequence of dict
        The sweep points.
    """
    from ..scenario import load_scenario

    scenarios = []
    for pt in points:
        try:
            scenarios.append(load_scenario(base, [*fixed, *overrides_of(pt)]))
        except ScenarioError as exc:
            where = ", ".join(f"{k}={v}" for k, v in pt.items())
            raise ScenarioError(f"{exc} (sweep point {where})") from None
    return scenarios
