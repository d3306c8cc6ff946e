"""Borrowed (reference-count-free) views of arrays, for the hot loop.

Every numba array carries a pointer to its reference count, and a compiled
function increments and decrements it (an atomic operation, behind a
non-inlined call) for every array argument or local it binds, unless the
compiler can prove the pair redundant, which it cannot across several loops.
In the closed loop that bookkeeping costs more than the arithmetic of the
3-link arm.

:func:`borrowed` returns the same arrays (same data, shape and strides) with
the reference-count pointer set to null, which turns the bookkeeping into a
null test.  The views do not keep their data alive: make them only of a
function's *arguments*, which the caller keeps alive for the whole call, and
never return them or store them anywhere that outlives the call.
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def _strip(context, builder, ty, val):
    if isinstance(ty, types.Array):
        ary = context.make_array(ty)(context, builder, value=val)
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        ary.parent = cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()
    if isinstance(ty, types.BaseTuple):
        out = ir.Constant(val.type, ir.Undefined)
        for i, sub in enumerate(ty.types):
            out = builder.insert_value(out, _strip(context, builder, sub, builder.extract_value(val, i)), i)
        return out
    return val


@intrinsic
def borrowed(typingctx, x):
    """``x`` (an array, or a possibly nested (named) tuple holding arrays) with borrowed arrays.

    See the module docstring for when this is safe.
    """

    def codegen(context, builder, sig, args):
        return _strip(context, builder, sig.args[0], args[0])

    return x(x), codegen
