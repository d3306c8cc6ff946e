"""Where :func:`avsc.studies.batch.simulate_many` runs: this machine's process pool, or a Dask cluster.

Every study of many runs (sweep, compare, stability, tuning, envelopes) calls
``simulate_many(scenarios, executor=...)`` and nothing else; ``executor`` is
``None`` (the process pool of :mod:`avsc.studies.batch`) or a
``dask.distributed.Client``.  A study only passes the executor through.

:func:`open_executor` turns the command line's ``--cluster`` into that
argument:

* ``None`` -> ``None`` (the process pool);
* ``local:N`` -> a ``LocalCluster`` of N single-threaded worker processes on
  this machine, started here and stopped at the end of the block;
* anything else -> the address of a running scheduler (``tcp://host:8786``).

On a cluster, each run is one task: a pure function of its scenario, which
returns the run's metrics and status (not its trajectory, unless the study
asks for it with ``keep=True``).  Tasks are submitted in input order and their
outcomes handed over as they finish.  A worker that dies takes its tasks with
it; the scheduler runs them again on the other workers, and since a run is a
pure function of its scenario the outcome is the same.  A task that fails on
the Dask side (a worker killed too often, a result that cannot be sent back)
becomes an outcome with status ``"error"`` and the message.  On any exception
in the client (Ctrl-C included) the pending tasks are cancelled.

Warm workers: before the first task, one worker runs a one-step simulation of
the first scenario (compiling the kernels, or loading them from Numba's
on-disk cache), then every worker does, through a worker plugin that also
warms workers that join later.  When all workers share one cache folder
(``NUMBA_CACHE_DIR``), only the first compiles; the others load its machine
code.  (This module never says the compiler's name in lower case: every module
that does is part of the compiled-code cache stamp, :mod:`avsc.jitcache`.)
"""
from __future__ import annotations

import logging
import weakref
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, Callable, Iterator, Optional, Sequence
from .._glossary import ARM

if TYPE_CHECKING:  # pragma: no cover
    from .batch import RunOutcome
    from ..scenario import Scenario

INSTALL_HINT = "pip install 'avsc[cluster]'"
CONNECT_TIMEOUT_S = 10.0
"""How long :func:`open_executor` waits for a scheduler to answer [s]."""


class ClusterError(Exception):
    """A ``--cluster`` that cannot be used; the message is one line naming it."""


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ClusterError(f"--cluster: needs Dask distributed, which is not installed: {INSTALL_HINT}") from None
    return distributed


def is_dask_client(executor: Any) -> bool:
    """Whether ``executor`` is a ``dask.distributed.Client`` (without importing Dask).

    Parameters
    ----------
    executor : object
        Anything given as an executor (None, a ``concurrent.futures`` executor, a client).

    Returns
    -------
    bool
    """
    return type(executor).__module__.startswith("distributed") and hasattr(executor, "submit")


def parse_cluster(spec: str) -> tuple[str, Optional[int]]:
    """``("local", N)`` for ``local:N``, else ``(address, None)``.

    Parameters
    ----------
    spec : str
        The ``--cluster`` value: ``local:N`` (a local cluster of ``N`` workers) or a
        scheduler address (``tcp://host:8786``).

    Returns
    -------
    address : str
        ``"local"`` or the address as given (stripped).
    workers : int or None
        ``N`` for ``local:N``, else None.

    Raises
    ------
    ClusterError
        For ``local:`` without a whole number >= 1, or an empty address.
    """
    spec = spec.strip()
    if spec.startswith("local"):
        _, sep, n = spec.partition(":")
        if spec != "local" and not sep:
            return spec, None  # a host name that starts with "local"
        try:
            workers = int(n)
        except ValueError:
            workers = 0
        if workers < 1:
            raise ClusterError(f"--cluster {spec}: local:N needs a whole number of workers N >= 1")
        return "local", workers
    if not spec:
        raise ClusterError("--cluster: needs a scheduler address (tcp://host:8786) or local:N")
    return spec, None


@contextmanager
def open_executor(spec: Optional[str], *, timeout: Optional[float] = None) -> Iterator[Any]:
    """The executor for ``--cluster spec``: ``None``, or a connected ``Client`` closed after the block.

    Parameters
    ----------
    spec : str or None
        ``None`` (the process pool), ``local:N`` or a scheduler address.
    timeout : float, optional
        Seconds to wait for the scheduler [s] (default :data:`CONNECT_TIMEOUT_S`).

    Raises
    ------
    ClusterError
        Dask missing, a malformed spec, no scheduler answering at the address, or
        a scheduler without a worker after ``timeout`` (one line naming it);
        raised before the block runs.
    """
    if spec is None:
        yield None
        return
    where, workers = parse_cluster(spec)
    distributed = _distributed()
    if workers is not None:
        try:
            cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                host="127.0.0.1", silence_logs=logging.ERROR,
            )
        except Exception as exc:
            raise ClusterError(f"--cluster {spec}: the local cluster did not start ({_first_line(exc)})") from None
        try:
            with distributed.Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    timeout = CONNECT_TIMEOUT_S if timeout is None else timeout
    try:
        client = distributed.Client(where, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"--cluster {where}: no scheduler answers there ({_first_line(exc)})") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise ClusterError(f"--cluster {where}: the scheduler has no workers ({_first_line(exc)})") from None
    try:
        yield client
    finally:
        client.close()


def _first_line(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


# --- running on a client --------------------------------------------------------------------


_warmed: "weakref.WeakKeyDictionary[Any, bool]" = weakref.WeakKeyDictionary()


def _warm_plugin(sc: "Scenario"):
    """A worker plugin that loads the compiled kernels once per worker (also on workers that join later)."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class WarmKernels(WorkerPlugin):
        name = "avsc-warm-kernels"

        def __init__(self, scenario):
            self.scenario = scenario

        def setup(self, worker):
            from .batch import _warm_up

            _warm_up(self.scenario)

    return WarmKernels(sc)


def warm_workers(client: Any, sc: "Scenario") -> None:
    """Load the kernels on every worker of ``client``, once per client.

    One worker goes first, so that with a shared Numba cache the others load
    its machine code instead of compiling it too.

    Parameters
    ----------
    client : dask.distributed.Client
        The client; a client already warmed is left alone.
    sc : Scenario
        A scenario of the batch, whose kernels the workers compile or load.
    """
    if _warmed.get(client):
        return
    from .batch import _warm_up

    workers = sorted(client.nthreads())
    if workers:
        client.submit(_warm_up, sc, workers=workers[:1], pure=False).result()
    client.register_plugin(_warm_plugin(sc))
    _warmed[client] = True


@ARM
def run_on_client(
    client: Any,
    scenarios: Sequence["Scenario"],
    keep: bool,
    task: Callable[["Scenario", bool], "RunOutcome"],
    failed: Callable[["Scenario", str], "RunOutcome"],
    on_done: Callable[[int, "RunOutcome"], None],
) -> None:
    """Run ``task(scenarios[i], keep)`` on the cluster; ``on_done(i, outcome)`` as each finishes.

    Parameters
    ----------
    client : dask.distributed.Client
    keep : bool
        Passed to ``task`` (whether the full result travels back).
    task : callable
        The pure function of one scenario run on a worker.
    failed : callable
        ``failed(scenario, message)`` builds the outcome of a task that Dask could not run.
    on_done : callable
        Called in this thread, in completion order; an exception in it (or a
        Ctrl-C) cancels every task not yet finished and propagates.
    """
    distributed = _distributed()
    warm_workers(client, scenarios[0])
    futures = client.map(task, list(scenarios), [keep] * len(scenarios), pure=False,
                         key=[f"avsc-run-{_token()}-{i}" for i in range(len(scenarios))])
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in distributed.as_completed(futures):
            i = index[fut.key]
            if fut.status in ("error", "cancelled"):
                exc = fut.exception() if fut.status == "error" else None
                out = failed(scenarios[i], f"{type(exc).__name__}: {exc}".splitlines()[0] if exc else "cancelled")
            else:
                # "finished", or "lost"/"pending" again: a worker that held the result died after
                # as_completed saw it finish, and the scheduler computes it again; wait for that
                try:
                    out = fut.result()
                except Exception as exc:  # noqa: BLE001 - the task or Dask failed: an error row
                    out = failed(scenarios[i], f"{type(exc).__name__}: {exc}".splitlines()[0])
                else:
                    out.scenario = scenarios[i]  # the client's own object, not a copy from the worker
            fut.release()
            on_done(i, out)
    except BaseException:
        client.cancel(futures)
        raise


def _token() -> str:
    import uuid

    return uuid.uuid4().hex[:12]
