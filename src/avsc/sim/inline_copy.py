"""A linear-time copy of the callee's IR in numba's inliner (the ``inline="always"`` kernels).

To inline a kernel, numba's ``InlineWorker.inline_ir`` deep-copies the callee's IR twice,
block by block, each block with a memo of its own.  Every block refers to the function's
scope, which holds every variable, so each block copies the whole scope again: the copy
costs (blocks x variables), and a kernel that inlines a kernel that inlines a kernel copies
the grown IR at every level.  The planar loop nests its step kernels four deep
(:func:`avsc.sim.loop.run_chunk_ws` -> ``controller_sample_ws`` -> ``sense_ws`` ->
``extended_state_ws``, the last with a few hundred blocks and a few thousand variables):
that copying was about 40 % of a cold ``avsc run paper`` (numba issue 8989 reports the
same cost).

:func:`install` gives that copy one memo for all the blocks of an IR: the inliner's module
sees :class:`_OneMemoPerIR` as its ``copy`` module, whose ``deepcopy`` of a block goes on
with the memo of the previous block of the same IR (same scope, not yet copied) and starts a
new one otherwise.  The copy is the same IR, its blocks sharing one scope as in the original,
and the compiled code is the same (the loop's LLVM IR and machine code are identical with
and without it); it is only made faster.  It is installed when the package is imported
(:mod:`avsc`), for the whole process, and only if the inliner's module uses ``copy`` for
nothing else; otherwise numba is left as it is and compiles as slowly as before.
"""
from __future__ import annotations

import copy
import inspect
import re


_PER_BLOCK = "new_block = copy.deepcopy(the_ir.blocks[block_label])"


class _OneMemoPerIR:
    """The ``copy`` module, with a ``deepcopy`` of IR blocks that shares one memo per IR.

    Consecutive blocks of one IR (the same scope, a block not copied yet) are copied with the
    same memo; a block of another IR, or one already copied (a new copy of the same IR),
    starts a new memo.  Everything else is the ``copy`` module's.
    """

    def __init__(self) -> None:
        self._scope = None
        self._memo: dict = {}

    def deepcopy(self, x, memo=None):
        """``copy.deepcopy(x, memo)``; an IR block without a memo gets its IR's (class docstring).

        Parameters
        ----------
        x : object
            What to copy.
        memo : dict, optional
            As for :func:`copy.deepcopy`.
        """
        from numba.core import ir

        if memo is not None or not isinstance(x, ir.Block):
            return copy.deepcopy(x, memo)
        if x.scope is not self._scope or id(x) in self._memo:
            self._scope = x.scope
            self._memo = {}
        return copy.deepcopy(x, self._memo)

    def __getattr__(self, name):
        return getattr(copy, name)


def install() -> bool:
    """Make numba's inliner copy a callee's IR with one memo for all its blocks; idempotent.

    Returns
    -------
    bool
        Whether numba's inliner now copies that way (False: its module did not look as
        expected, and it was left unchanged).
    """
    from numba.core import inline_closurecall

    if isinstance(inline_closurecall.copy, _OneMemoPerIR):
        return True
    try:
        src = inspect.getsource(inline_closurecall)
    except (OSError, TypeError):
        return False
    uses = re.findall(r"\bcopy\.\w+\(", src)
    if inline_closurecall.copy is not copy or uses != ["copy.deepcopy("] or _PER_BLOCK not in src:
        return False
    inline_closurecall.copy = _OneMemoPerIR()
    return True
