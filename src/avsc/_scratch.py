"""Allocators of scratch arrays that cost no compile when called from Python.

The compiled kernels take their scratch arrays as arguments (``*_ws`` functions, which
allocate nothing) and each has an allocator that builds the :class:`typing.NamedTuple` of
arrays it needs (``loop_workspace``, ``controller_workspace``...).  Compiled with
``numba.njit``, each allocator would cost 0.3-2 s of numba's compile on a cold first run
(typing a NamedTuple's construction is slow), although from Python it is a handful of
``np.empty`` calls.

:func:`scratch` keeps one definition for both callers: called from Python, the allocator runs
as the plain function it is (numpy arrays, no compile); called from compiled code, numba
compiles the same source as an overload, on first use there only.  Both build the same
NamedTuple type, so the kernels that receive it compile once for either.
"""
from __future__ import annotations

import functools

from numba.extending import overload


def scratch(fn):
    """Register ``fn`` as its own overload in compiled code and return it unchanged.

    Parameters
    ----------
    fn : callable
        An allocator written in numba's subset of Python (``np.empty``, ``np.zeros``,
        NamedTuple constructors, calls to other allocators decorated here).

    Returns
    -------
    callable
        ``fn`` itself: a plain Python function from Python.
    """

    @functools.wraps(fn)
    def typer(*args):
        return fn

    overload(fn, jit_options={"cache": True})(typer)
    return fn
