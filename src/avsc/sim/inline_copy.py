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

:func:`install` gives numba's method one memo per copy, for all the blocks: the copy is
the same IR, its blocks sharing one scope as in the original, and the compiled code is the
same (the loop's LLVM IR and machine code are identical with and without it); it is only
made faster.  It is applied when the package is imported (:mod:`avsc`), for the whole
process, and only if numba's source has the lines it replaces; otherwise numba is left as
it is and compiles as slowly as before.
"""
from __future__ import annotations

import inspect
import textwrap

_PER_BLOCK = "new_block = copy.deepcopy(the_ir.blocks[block_label])"
_SHARED = "new_block = copy.deepcopy(the_ir.blocks[block_label], memo)"
_START = "kernel_copy.blocks = {}"
_FLAG = "_one_memo_per_copy"


def install() -> bool:
    """Make numba's inliner copy a callee's IR with one memo for all its blocks; idempotent.

    Returns
    -------
    bool
        Whether numba's inliner now copies that way (False: numba's source was not the
        expected one, and it was left unchanged).
    """
    from numba.core import inline_closurecall

    worker = inline_closurecall.InlineWorker
    if getattr(worker.inline_ir, _FLAG, False):
        return True
    try:
        src = textwrap.dedent(inspect.getsource(worker.inline_ir))
    except (OSError, TypeError):
        return False
    lines = [line for line in src.splitlines() if line.strip() == _START]
    if src.count(_PER_BLOCK) != 1 or len(lines) != 1:
        return False
    indent = lines[0][: len(lines[0]) - len(lines[0].lstrip())]
    src = src.replace(_PER_BLOCK, _SHARED).replace(lines[0], f"{lines[0]}\n{indent}memo = {{}}")
    made: dict = {}
    exec(compile(src, inline_closurecall.__file__, "exec"), vars(inline_closurecall), made)  # noqa: S102
    new = made["inline_ir"]
    new.__qualname__ = worker.inline_ir.__qualname__
    new.__doc__ = worker.inline_ir.__doc__
    setattr(new, _FLAG, True)
    worker.inline_ir = new
    return True
