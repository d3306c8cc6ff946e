"""Scratch allocators: plain Python from Python, the same NamedTuple type from compiled code."""
import numpy as np
from numba import njit, typeof

from avsc.control.qp_damper import new_damper_work
from avsc.sim.loop import loop_workspace


@njit(cache=False)
def _compiled_loop_workspace(n, m):
    return loop_workspace(n, m)


@njit(cache=False)
def _compiled_damper_work(n, nd):
    return new_damper_work(n, nd)


def _shapes(tup):
    out = []
    for v in tup:
        out.extend(_shapes(v) if isinstance(v, tuple) else [(v.shape, v.dtype)])
    return out


def test_python_and_compiled_allocators_agree():
    for py, nb, args in ((loop_workspace, _compiled_loop_workspace, (3, 2)),
                         (new_damper_work, _compiled_damper_work, (7, 4))):
        a, b = py(*args), nb(*args)
        assert type(a) is type(b)
        assert typeof(a) == typeof(b)          # one compiled kernel serves both
        assert _shapes(a) == _shapes(b)
        assert all(isinstance(v, np.ndarray) for v in a if not isinstance(v, tuple))


def test_python_call_compiles_nothing():
    loop_workspace(3, 1)
    assert not hasattr(loop_workspace, "signatures")   # a plain function, not a dispatcher
