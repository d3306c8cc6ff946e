"""``simulate_many()``: many scenarios over all cores.

Each run is a pure function of its scenario (noise and drop-outs are
counter-based, :func:`avsc.sim.loop.hash_uniform`), so the outcomes do not depend
on the number of workers or on which worker ran what; they are returned in
the order of the input.

Workers are forked processes where the platform allows it (Linux): they
inherit the compiled kernels, which the parent loads once before forking, so
a worker starts in milliseconds.  Elsewhere they are spawned and load the
kernels from the on-disk cache.  With ``executor=`` a ``dask.distributed.Client``
the same runs go to a Dask cluster instead (:mod:`avsc.studies.executors`).

A run that raises is an outcome with status ``"error"`` and the exception's
message (and NaN metrics), never a lost batch.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

from ..results.metrics import compute_metrics
from ..results.result import Result
from ..scenario import Scenario
from ..sim.simulate import simulate
from .._glossary import ARM

BatchProgress = Callable[[int, int], None]


@dataclass
class RunOutcome:
    """What :func:`simulate_many` returns for one scenario.

    Attributes
    ----------
    scenario : Scenario
    metrics : dict
        :func:`avsc.results.metrics.compute_metrics` of the run.
    status : str
        ``"ok"``, ``"collided"``, ``"diverged"``, ``"interrupted"`` or ``"error"`` (the run raised);
        the same word as ``metrics["status"]``.
    message : str
    wall_time : float
        Simulation wall time in the worker [s].
    result : Result or None
        The full result, when ``keep=True``.
    """

    scenario: Scenario
    metrics: dict
    status: str
    message: str
    wall_time: float
    result: Optional[Result] = None


def _run_one(sc: Scenario, keep: bool) -> RunOutcome:
    """One run: a pure function of ``sc`` (the task of every executor)."""
    try:
        res = simulate(sc, keep=True)
        met = compute_metrics(res)
    except Exception as exc:  # a row saying why, never a lost batch
        return error_outcome(sc, f"{type(exc).__name__}: {exc}".splitlines()[0])
    return RunOutcome(sc, met, res.status, res.message, res.wall_time, res if keep else None)


def error_outcome(sc: Scenario, message: str) -> RunOutcome:
    """The outcome of a run that raised: status ``"error"``, ``message``, NaN metrics of the usual keys.

    Parameters
    ----------
    sc : Scenario
        The scenario that was run.
    message : str
        Why the run raised (one line).

    Returns
    -------
    RunOutcome
        Status ``"error"``, wall time 0 s, no result.
    """
    from ..results.metrics import MetricsAccumulator
    from ..sim.models import column_names

    met = MetricsAccumulator(sc, column_names(sc.robot.n, len(sc.obstacles))).metrics("error", message, 0.0)
    nan = float("nan")
    met.update(min_clearance_m=nan, min_clearance_per_link_m=[nan] * sc.robot.n, control_energy=nan,
               torque_variation_per_s=nan, peak_torque=nan, all_finite=False)
    return RunOutcome(sc, met, "error", message, 0.0)


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _context():
    if sys.platform.startswith("linux"):
        return mp.get_context("fork")
    return mp.get_context("spawn")


@ARM
def simulate_many(
    scenarios: Sequence[Scenario],
    *,
    workers: Optional[int] = None,
    keep: bool = False,
    progress: Optional[BatchProgress] = None,
    on_outcome: Optional[Callable[[int, RunOutcome], None]] = None,
    executor=None,
) -> list[RunOutcome]:
    """Simulate every scenario, spread over ``workers`` processes or a Dask cluster.

    Parameters
    ----------
    workers : int, optional
        Number of processes (default: all cores, :func:`default_workers`);
        1 runs everything in this process.  Ignored with a Dask ``executor``
        (the cluster has its own workers).
    keep : bool
        Return each run's full :class:`~avsc.results.result.Result` (its logged
        rows travel back from the worker: about 5.6 MB for a paper run).
    progress : callable, optional
        ``progress(done, total)`` after each finished run.
    on_outcome : callable, optional
        ``on_outcome(i, outcome)`` as run ``i`` finishes (in completion order),
        before ``progress``.  An exception in it stops the batch (the pool's
        workers are terminated, a cluster's pending tasks cancelled).
    executor : dask.distributed.Client, optional
        Run on this Dask cluster (:func:`avsc.studies.executors.open_executor`); ``None``
        (default) is the process pool.  The outcomes are the same either way.

    Returns
    -------
    list of RunOutcome
        In the order of ``scenarios``.

    Raises
    ------
    ValueError
        If ``workers`` is below 1.
    """
    scenarios = list(scenarios)
    total = len(scenarios)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers: must be >= 1; got {workers}")
    if total == 0:
        return []
    outcomes: list[Optional[RunOutcome]] = [None] * total
    if executor is not None:
        from .executors import is_dask_client, run_on_client

        if not is_dask_client(executor):
            raise TypeError(f"executor: expected None or a dask.distributed.Client; got {type(executor).__name__}")
        done = [0]

        def on_done(i: int, out: RunOutcome) -> None:
            outcomes[i] = out
            done[0] += 1
            if on_outcome is not None:
                on_outcome(i, out)
            if progress is not None:
                progress(done[0], total)

        run_on_client(executor, scenarios, keep, _run_one, error_outcome, on_done)
        return outcomes  # type: ignore[return-value]
    if workers == 1 or total == 1:
        for i, sc in enumerate(scenarios):
            outcomes[i] = _run_one(sc, keep)
            if on_outcome is not None:
                on_outcome(i, outcomes[i])
            if progress is not None:
                progress(i + 1, total)
        return outcomes  # type: ignore[return-value]
    ctx = _context()
    if ctx.get_start_method() == "fork":
        _warm_up(scenarios[0])
    done = 0
    # the context manager terminates the workers on an exception (KeyboardInterrupt included)
    with ctx.Pool(min(workers, total), initializer=_ignore_sigint) as pool:
        for i, out in pool.imap_unordered(_run_indexed, [(i, sc, keep) for i, sc in enumerate(scenarios)]):
            outcomes[i] = out
            done += 1
            if on_outcome is not None:
                on_outcome(i, out)
            if progress is not None:
                progress(done, total)
    return outcomes  # type: ignore[return-value]


def _run_indexed(job: tuple[int, Scenario, bool]) -> tuple[int, RunOutcome]:
    i, sc, keep = job
    return i, _run_one(sc, keep)


def _ignore_sigint() -> None:
    # Ctrl-C goes to the parent, which stops the pool; workers must not print tracebacks.
    # The pool stops its workers with SIGTERM when it closes: a forked worker must die of it
    # quietly, not run a handler it inherited from the parent (the CLI turns SIGTERM into
    # KeyboardInterrupt, whose traceback a worker would print after a successful study).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _warm_up(sc: Scenario) -> None:
    """Load the compiled kernels in this process, so that forked workers inherit them."""
    one_step = sc.simulation.model_copy(update={"duration": sc.simulation.control_period})
    simulate(sc.model_copy(update={"simulation": one_step}))
