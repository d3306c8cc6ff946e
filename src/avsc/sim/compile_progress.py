"""What the first run on a cold cache compiles, how far it is, and how long it took when measured.

A loop's entry kernel (:func:`avsc.sim.loop.run_chunk` and its MuJoCo and spatial
variants) is compiled by numba at its first call, together with every kernel it calls:
tens of seconds to minutes of CPU, once (:mod:`avsc.sim.jitcache` keeps the result on
disk).  :func:`compile_progress` listens to numba's compile events meanwhile and writes
one line per group of kernels (a module of the package) as numba reaches it, with a
counter against :func:`kernels_reached`, the kernels the entry can call.

The figures announced before the compile are :data:`COMPILE_CPU_S`, in one place so
that they are easy to update when the compile changes.
"""
from __future__ import annotations

import sys
import time
import types
from contextlib import contextmanager
from typing import Callable, Iterator, Optional

COMPILE_CPU_S = {"builtin": 150, "mujoco": 150, "spatial": 110}
"""User + system CPU seconds of a cold first ``avsc run`` [s], by loop.

Measured with ``/usr/bin/time -v`` on a fresh copy of the sources with an empty
``NUMBA_CACHE_DIR``, on a 2-core x86-64 machine shared with other jobs (see
:data:`COMPILE_CONDITIONS`): ``builtin`` is ``avsc run paper`` (figures and report
included, a few seconds of them), ``spatial`` is ``avsc run panda``; ``mujoco``
(``--set plant.engine=mujoco``) compiles nearly the same kernels as ``builtin``.
The wall time equals the CPU time on an idle core and grows with the machine's load.
"""

COMPILE_CONDITIONS = "measured as CPU time on a 2-core x86-64 machine; longer in wall time under load"
"""How :data:`COMPILE_CPU_S` was measured, in the words of the notice."""


def loop_kind(scenario) -> str:
    """The loop that simulates ``scenario``: ``"spatial"``, ``"mujoco"`` or ``"builtin"``.

    Parameters
    ----------
    scenario : Scenario
        Its ``robot.spatial`` and ``plant.engine`` decide.

    Returns
    -------
    str
    """
    if scenario.robot.spatial:
        return "spatial"
    return "mujoco" if scenario.plant.engine == "mujoco" else "builtin"


def compile_notice_text(kind: str) -> str:
    """The line said before a cold compile of the loop ``kind`` (:func:`loop_kind`)."""
    what = {"builtin": "the loop", "mujoco": "the MuJoCo loop", "spatial": "the spatial loop"}[kind]
    return (f"compiling {what} once (empty cache): about {COMPILE_CPU_S[kind]} s of CPU "
            f"({COMPILE_CONDITIONS}); later runs load it from the cache")


def _names(code: types.CodeType) -> set[str]:
    out = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _names(c)
    return out


def kernels_reached(entry) -> list:
    """The compiled kernels that ``entry`` can call, itself included, found from their sources.

    A kernel's callees are the numba dispatchers among the global names (and the
    attributes of the modules) that its code uses, and its closure's cells; the
    walk follows them to the end.  It reads code objects only: nothing is compiled.

    Parameters
    ----------
    entry : numba Dispatcher
        The entry kernel (``run_chunk``...).

    Returns
    -------
    list of numba Dispatcher
        In the order found, ``entry`` first.
    """
    from numba.core.dispatcher import Dispatcher

    seen: dict[int, object] = {}
    stack = [entry]
    while stack:
        d = stack.pop()
        if id(d) in seen:
            continue
        seen[id(d)] = d
        f = d.py_func
        used = _names(f.__code__)
        found = [f.__globals__[n] for n in used if n in f.__globals__]
        found += [getattr(m, n) for m in list(found) if isinstance(m, types.ModuleType) for n in used
                  if hasattr(m, n)]
        found += [c.cell_contents for c in (f.__closure__ or ())]
        stack.extend(c for c in found if isinstance(c, Dispatcher))
    return list(seen.values())


def _group(dispatcher) -> str:
    return getattr(dispatcher.py_func, "__module__", None) or "?"


@contextmanager
def compile_progress(entry, write: Optional[Callable[[str], None]] = None) -> Iterator[dict]:
    """Report numba's compiles inside the block: one line per group of kernels, with a counter.

    A line is written when numba starts compiling the first kernel of a module,
    ``compiling avsc.robot.kinematics (kernels done: 12 of about 68)``, and one at the
    end, ``compiled 70 kernels in 152 s of CPU``, only if anything was compiled: a warm
    cache writes nothing.  The count of kernels is :func:`kernels_reached` of ``entry``;
    a kernel compiled for two signatures counts twice, so "about".

    Parameters
    ----------
    entry : numba Dispatcher
        The kernel whose first call the block makes.
    write : callable, optional
        ``write(line)``; default: ``avsc: line`` on stderr, flushed.

    Yields
    ------
    dict
        ``{"compiled": int, "groups": list of str, "cpu_s": float}``, filled as the block runs.
    """
    from numba.core import event

    if write is None:
        def write(line: str) -> None:
            print(f"avsc: {line}", file=sys.stderr, flush=True)

    state = {"compiled": 0, "groups": [], "cpu_s": 0.0}
    total = len(kernels_reached(entry))
    t0 = [None]

    class _Listener(event.Listener):
        def on_start(self, ev):
            if t0[0] is None:
                t0[0] = time.process_time()
            group = _group(ev.data["dispatcher"])
            if group not in state["groups"]:
                state["groups"].append(group)
                write(f"compiling {group} (kernels done: {state['compiled']} of about {total})")

        def on_end(self, ev):
            state["compiled"] += 1

    listener = _Listener()
    event.register("numba:compile", listener)
    try:
        yield state
    finally:
        event.unregister("numba:compile", listener)
        if t0[0] is not None:
            state["cpu_s"] = time.process_time() - t0[0]
            write(f"compiled {state['compiled']} kernels in {state['cpu_s']:.0f} s of CPU; "
                  "later runs load them from the cache")
