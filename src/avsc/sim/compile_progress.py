"""What the first run on a cold cache compiles, and how far it is: one line per group of kernels.

A loop's entry kernel (:func:`avsc.sim.loop.run_chunk` and its MuJoCo and spatial
variants) is compiled by numba at its first call, together with every kernel it calls:
tens of seconds to minutes of CPU, once (:mod:`avsc.sim.jitcache` keeps the result on
disk).  :func:`compile_progress` listens to numba's compile events meanwhile and writes
one line per group of kernels (a module of the package) as numba reaches it, with a
counter against :func:`kernels_reached`, the kernels the entry can call.

The figures announced before the compile are
:data:`avsc.sim.simulate.COMPILE_CPU_S`, in one place so that they are easy to update
when the compile changes.
"""
from __future__ import annotations

import sys
import time
import types
from contextlib import contextmanager
from typing import Callable, Iterator, Optional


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
    ``compiling avsc.robot.kinematics (12 of 68 kernels done)``, and one at the end,
    ``compiled 66 kernels in 152 s of CPU``, only if anything was compiled: a warm
    cache writes nothing.  The kernels counted are :func:`kernels_reached` of ``entry``
    (a kernel on a branch that numba prunes is never compiled, so the end may stop
    short of the total) and any other kernel of its package compiled in the block (the
    total grows by those); numba's own helpers compiled on the way are not.

    Parameters
    ----------
    entry : numba Dispatcher
        The kernel whose first call the block makes.
    write : callable, optional
        ``write(line)``; default: ``avsc: line`` on stderr, flushed.

    Yields
    ------
    dict
        ``{"compiled": int, "groups": list of str, "cpu_s": float}``, filled as the block runs:
        the kernels of ``entry`` compiled, their modules in the order reached, the CPU time.
    """
    from numba.core import event

    if write is None:
        def write(line: str) -> None:
            print(f"avsc: {line}", file=sys.stderr, flush=True)

    state = {"compiled": 0, "groups": [], "cpu_s": 0.0}
    reached = {id(d) for d in kernels_reached(entry)}
    package = _group(entry).split(".")[0]
    done: set[int] = set()
    t0 = [None]

    def ours(d) -> bool:
        # numba also compiles its own helpers (numba.np...) on the way: neither said nor counted;
        # kernels of the package that the entry does not call (set-up code) are, as they come
        if id(d) not in reached and _group(d).split(".")[0] == package:
            reached.add(id(d))
        return id(d) in reached

    class _Listener(event.Listener):
        def on_start(self, ev):
            d = ev.data["dispatcher"]
            if not ours(d):
                return
            if t0[0] is None:
                t0[0] = time.process_time()
            group = _group(d)
            if group not in state["groups"]:
                state["groups"].append(group)
                write(f"compiling {group} ({len(done)} of {len(reached)} kernels done)")

        def on_end(self, ev):
            d = ev.data["dispatcher"]
            if ours(d):
                done.add(id(d))
                state["compiled"] = len(done)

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
