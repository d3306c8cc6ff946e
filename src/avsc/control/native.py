"""Calling C functions by address from compiled (numba) code.

These intrinsics let a compiled loop call a C library function whose address
is known only at run time (passed in as an integer), so the loop can be cached
on disk: no address is baked into the compiled code.  The plants
(:mod:`avsc.sim.engines`) step MuJoCo with them; the controller side calls
``mj_forward`` on OSC's own *estimated* model (:mod:`avsc.control.spatial_step`).
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_VOIDPTR = ir.IntType(8).as_pointer()


@intrinsic
def call_void_pp(typingctx, fn, a, b):
    """Call the C function ``void fn(void *a, void *b)``; all three are integer addresses."""
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_VOIDPTR, _VOIDPTR])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VOIDPTR), builder.inttoptr(args[2], _VOIDPTR)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def address_to_voidptr(typingctx, address):
    """An integer address as a ``void *`` (for :func:`numba.carray`)."""
    sig = types.voidptr(types.intp)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], _VOIDPTR)

    return sig, codegen


@intrinsic
def voidptr_to_address(typingctx, ptr):
    """A ``void *`` as an integer address."""
    sig = types.intp(types.voidptr)

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.intp))

    return sig, codegen


def mj_function_address(name: str = "mj_step") -> int:
    """The address of MuJoCo's C function ``name`` in the library the ``mujoco`` bindings loaded.

    Parameters
    ----------
    name : str
        A function of MuJoCo's C API (``mj_step``, ``mj_forward``, ...).

    Returns
    -------
    int
        Its address, for :func:`call_void_pp`.
    """
    import ctypes
    from pathlib import Path

    import mujoco

    lib = ctypes.CDLL(str(sorted(Path(mujoco.__file__).parent.glob("libmujoco.so*"))[0]))
    return ctypes.cast(getattr(lib, name), ctypes.c_void_p).value
