"""Stability maps: the control period against one scenario key (``avsc stability``).

Each cell of the map is one simulation of the base scenario with
``simulation.control_period = T`` and ``KEY = value`` (by default
``criterion.h_scale``, see :mod:`avsc.control.hscale`); it is marked stable when the
run finishes without diverging, together with its RMS tracking error over
the second half.  The loop is logged at about 1 kHz in every cell
(``log_every = max(1, round(1 ms / T))``).

The cells run through :func:`avsc.studies.batch.simulate_many` (:func:`simulate_cells`); each cell is a
pure function of its scenario, and results come back in input order.  Ctrl-C
stops the workers at once and nothing is written.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from .batch import RunOutcome, simulate_many
from ..results.outcomes import FINISHED
from ..scenario import Scenario, ScenarioError, load_scenario
from .._glossary import ARM

DEFAULT_PERIODS = (5e-5, 1e-4, 2e-4, 3.5e-4, 5e-4, 7.5e-4, 1e-3, 1.5e-3, 2e-3)
"""Control periods of the default map [s]: 0.05 ms to 2 ms."""
DEFAULT_KEY = "criterion.h_scale"
DEFAULT_VALUES = ("0.05", "0.1", "0.2", "auto", "0.5", "0.7", "1")
"""Values of ``criterion.h_scale`` in the default map (``1`` is the paper's law)."""

CSV_COLUMNS = (
    "control_period_s",
    "key",
    "requested",
    "value",
    "status",
    "t_end_s",
    "rms_error_second_half_m",
    "max_error_second_half_m",
    "min_clearance_m",
    "collision",
    "torque_variation_per_s",
    "peak_torque",
    "max_kappa_hat",
    "message",
)

ProgressFn = Callable[[int, int, int, dict], None]
"""``progress(done, total, index, metrics)``: called as the run of input ``index`` ends."""


@dataclass(frozen=True)
class Cell:
    """One cell of the map: its coordinates and the scenario that it simulates.

    Attributes
    ----------
    period : float
        Control period [s].
    requested : str
        The value of the row key as requested (``auto`` stays ``auto``).
    scenario : Scenario
        The validated scenario of the cell.
    """

    period: float
    requested: str
    scenario: Scenario


def log_every_for(period: float) -> int:
    """``log_every`` that logs about every millisecond at control period ``period`` [s].

    Parameters
    ----------
    period : float
        Control period [s].
    """
    return max(1, int(round(1e-3 / period)))


@ARM
def resolved_value(sc: Scenario, key: str) -> float:
    """The value of a dotted ``key`` in a validated scenario (``"auto"`` resolved), as a float.

    Parameters
    ----------
    key : str
        A dotted key such as ``criterion.h_scale``.
    """
    node = sc.model_dump(mode="python")
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)]
        else:
            node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ScenarioError(f"--key {key}: must name a number in the scenario; got {node!r}")
    return float(node)


def build_cells(
    spec: str | Path,
    overrides: Sequence[str],
    periods: Sequence[float],
    key: str,
    values: Sequence[str],
    duration: Optional[float] = None,
) -> list[Cell]:
    """Validate every cell's scenario before anything runs (bad input fails here, in one line).

    Parameters
    ----------
    spec : str or Path
        The base scenario (built-in name or TOML file).
    overrides : sequence of str
        ``--set`` items applied to every cell.
    periods : sequence of float
        Control periods [s] (columns of the map).
    key : str
        Dotted scenario key of the rows, e.g. ``criterion.h_scale``.
    values : sequence of str
        Its values, as TOML text (``"auto"`` allowed where the key takes it).
    duration : float, optional
        Simulated time per cell [s] (default: the scenario's).

    Returns
    -------
    list of Cell
        Ordered by value, then period.

    Raises
    ------
    ScenarioError
        For any cell that does not validate, or a key that does not name a number.
    """
    if not periods:
        raise ScenarioError("--periods: needs at least one control period")
    if not values:
        raise ScenarioError("--values: needs at least one value")
    extra = [] if duration is None else [f"simulation.duration={duration!r}"]
    cells = []
    for v in values:
        for T in periods:
            ov = list(overrides) + extra
            ov += [f"simulation.control_period={T!r}", f"simulation.log_every={log_every_for(T)}", f"{key}={v}"]
            sc = load_scenario(spec, ov)
            resolved_value(sc, key)
            cells.append(Cell(float(T), str(v), sc))
    return cells


def cell_metrics(outcome: RunOutcome) -> dict:
    """The metrics of one cell's run, plus ``max_kappa_hat``: the largest adaptive gain over the run.

    Parameters
    ----------
    outcome : RunOutcome
        The outcome of one cell's run.
    """
    met = dict(outcome.metrics)
    met["max_kappa_hat"] = max(met["max_kappa_hat"])
    return met


def simulate_cells(
    scenarios: Sequence[Scenario], *, jobs: int = 1, progress: Optional[ProgressFn] = None, executor=None
) -> list[dict]:
    """Metrics of every scenario (:func:`cell_metrics`), in input order, over ``jobs`` processes.

    The runs go through :func:`avsc.studies.batch.simulate_many`, so a cell is a pure
    function of its scenario whatever the number of processes.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Validated scenarios, each simulated on its own.
    jobs : int
        Worker processes; 1 runs everything in this process.
    progress : callable, optional
        :data:`ProgressFn`, called as each run ends (in completion order).
    executor : dask.distributed.Client, optional
        Passed to :func:`~avsc.batch.simulate_many` (``None``: the process pool of ``jobs``).

    Returns
    -------
    list of dict
        ``cell_metrics`` of ``scenarios[i]`` at position ``i``.

    Raises
    ------
    KeyboardInterrupt
        If a run was interrupted, so that the whole map stops.
    """
    total = len(scenarios)
    done = [0]

    def on_outcome(i: int, out: RunOutcome) -> None:
        if out.status == "interrupted":
            raise KeyboardInterrupt
        done[0] += 1
        if progress is not None:
            progress(done[0], total, i, cell_metrics(out))

    outcomes = simulate_many(scenarios, workers=max(1, jobs), on_outcome=on_outcome, executor=executor)
    return [cell_metrics(o) for o in outcomes]


def stability_rows(cells: Sequence[Cell], metrics: Sequence[dict], key: str) -> list[dict]:
    """One CSV row (:data:`CSV_COLUMNS`) per cell.

    Parameters
    ----------
    cells : sequence of Cell
        The cells of the map.
    metrics : sequence of dict
        The metrics of each cell (:func:`cell_metrics`), in the same order.
    key : str
        The scenario key of the rows (``criterion.h_scale`` by default).
    """
    rows = []
    for c, m in zip(cells, metrics):
        rows.append(
            {
                "control_period_s": c.period,
                "key": key,
                "requested": c.requested,
                "value": resolved_value(c.scenario, key),
                "status": m["status"],
                "t_end_s": m["t_end"],
                "rms_error_second_half_m": m["rms_error_second_half_m"],
                "max_error_second_half_m": m["max_error_second_half_m"],
                "min_clearance_m": m["min_clearance_m"],
                "collision": bool(m["collision"]),
                "torque_variation_per_s": m["torque_variation_per_s"],
                "peak_torque": m["peak_torque"],
                "max_kappa_hat": m["max_kappa_hat"],
                "message": m["message"],
            }
        )
    return rows


def write_csv(path: Path, rows: Sequence[dict]) -> None:
    """Write the map as CSV (floats in their shortest round-trip form).

    Parameters
    ----------
    path : Path
        The file to write (``stability.csv``).
    rows : sequence of dict
        The rows of :func:`stability_rows`.
    """
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})


def read_csv(path: Path) -> list[dict]:
    """Read a map written by :func:`write_csv` (numbers as floats, ``collision`` as bool).

    Parameters
    ----------
    path : Path
        A ``stability.csv``.
    """
    num = {"control_period_s", "value", "t_end_s", "rms_error_second_half_m", "max_error_second_half_m",
           "min_clearance_m", "torque_variation_per_s", "peak_torque", "max_kappa_hat"}
    rows = []
    with open(path, encoding="utf-8", newline="") as fh:
        for r in csv.DictReader(fh):
            r = dict(r)
            for k in num:
                r[k] = float(r[k])
            r["collision"] = r["collision"] == "True"
            rows.append(r)
    return rows


def grid_arrays(rows: Sequence[dict]) -> dict:
    """The map as arrays for :func:`avsc.views.stability_plot.plot_stability_map`.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`stability_rows` or :func:`read_csv`.

    Returns
    -------
    dict
        ``periods`` (P,) [s] and ``values`` (V,) sorted ascending, ``requested``
        (V,) labels, and (V, P) arrays ``rms`` [m], ``stable``, ``collision``,
        ``t_end`` [s].
    """
    periods = sorted({r["control_period_s"] for r in rows})
    values = sorted({r["value"] for r in rows})
    shape = (len(values), len(periods))
    rms = np.full(shape, np.nan)
    stable = np.zeros(shape, bool)
    coll = np.zeros(shape, bool)
    t_end = np.full(shape, np.nan)
    req = [""] * len(values)
    for r in rows:
        i = values.index(r["value"])
        j = periods.index(r["control_period_s"])
        rms[i, j] = r["rms_error_second_half_m"]
        stable[i, j] = r["status"] in FINISHED  # a collided run is stable
        coll[i, j] = r["collision"]
        t_end[i, j] = r["t_end_s"]
        req[i] = r["requested"]
    return {"periods": np.array(periods), "values": np.array(values), "requested": req,
            "rms": rms, "stable": stable, "collision": coll, "t_end": t_end}
