"""Flat buffers that carry a compiled controller's arrays, and their layout (planar and spatial arms).

numba unboxes every array argument on every call from Python, so the deployed controller
(:mod:`avsc.control.deployed`, :mod:`avsc.control.spatial_deployed`) keeps its model, state and
scratch arrays back to back in two preallocated buffers: ``fb`` (float64) and ``ib`` (int64).

A *layout* lists the arrays in order as ``(name, shape, kind)``, with kind ``"f"`` (float64,
in ``fb``) or ``"i"`` (int64, in ``ib``); an arm derives it from the arrays themselves
(:func:`leaves` of its workspaces).  :func:`pack` allocates the buffers: ``ib`` starts with a
table, entry ``k`` of the layout at ``ib[1 + 4 k: 5 + 4 k] = [start, d0, d1, d2]`` (its start in
``fb`` for a float array, in ``ib`` for an int one, and its shape padded with 1).  The compiled
step reads its views through that table (:func:`f1`, :func:`f2`, :func:`f3`, :func:`i1`), Python
through :func:`views`; each arm carves them into its own named tuples, which numba types one
by one, and :func:`check` compares that carve with the layout.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .._paramdoc import Glossary


def leaves(prefix: str, tup) -> list[tuple[str, tuple, str]]:
    """``(name, shape, kind)`` of every array of a (nested) NamedTuple, in field order.

    Parameters
    ----------
    prefix : str
        Put before every name (``"ws."``); a nested tuple's field ``f`` adds ``"f."``.
    tup : NamedTuple
        Of arrays or of such NamedTuples.

    Returns
    -------
    list of (str, tuple, str)
        Name, shape and kind (``"i"`` for an integer array, ``"f"`` otherwise).
    """
    out = []
    for f in tup._fields:
        a = getattr(tup, f)
        if isinstance(a, tuple):
            out += leaves(f"{prefix}{f}.", a)
        else:
            out.append((prefix + f, tuple(a.shape), "i" if a.dtype.kind == "i" else "f"))
    return out


def pack(layout) -> tuple[np.ndarray, np.ndarray]:
    """The zeroed float buffer and the int buffer (its table filled) of a layout.

    Parameters
    ----------
    layout : list of (str, tuple, str)
        ``(name, shape, kind)`` of the ``k`` arrays, shapes of at most three dimensions.

    Returns
    -------
    fb : float64 array
        The float arrays, back to back.
    ib : int64 array
        ``[k, table (4 k), int arrays...]``, the int arrays zeroed.
    """
    k = len(layout)
    head = 1 + 4 * k
    table = np.zeros((k, 4), np.int64)
    fo, io = 0, head
    for i, (_, shape, kind) in enumerate(layout):
        size = int(np.prod(shape))
        table[i, 0] = fo if kind == "f" else io
        table[i, 1:1 + len(shape)] = shape
        table[i, 1 + len(shape):] = 1
        if kind == "f":
            fo += size
        else:
            io += size
    ib = np.zeros(io, np.int64)
    ib[0] = k
    ib[1:head] = table.ravel()
    return np.zeros(fo), ib


def views(fb: np.ndarray, ib: np.ndarray, layout) -> dict:
    """Numpy views of the buffers, by name (the same memory the compiled step reads and writes).

    Parameters
    ----------
    fb, ib : arrays
        The float64 and int64 buffers (:func:`pack`).
    layout : list of (str, tuple, str)
        Their layout.

    Returns
    -------
    dict
        Name -> view of its shape.
    """
    out = {}
    for i, (name, shape, kind) in enumerate(layout):
        o = int(ib[1 + 4 * i])
        size = int(np.prod(shape))
        out[name] = (fb if kind == "f" else ib)[o:o + size].reshape(shape)
    return out


def flat(tup):
    """The arrays of a (nested) tuple, depth first in field order (anything else is skipped).

    Parameters
    ----------
    tup : tuple
        Of arrays, other values and such tuples.

    Yields
    ------
    ndarray
        Each array, in order.
    """
    for v in tup:
        if isinstance(v, tuple):
            yield from flat(v)
        elif isinstance(v, np.ndarray):
            yield v


def check(fb: np.ndarray, ib: np.ndarray, layout, carved, what: str) -> None:
    """Raise if a carved view is not where the layout put it, with its shape.

    Guards an arm's carve (written field by field) against a workspace that changed.

    Parameters
    ----------
    fb, ib : arrays
        The buffers (:func:`pack`).
    layout : list of (str, tuple, str)
        Their layout, ``k`` entries.
    carved : list
        The ``k`` views the compiled carve gives, in the layout's order; ``None`` for an entry
        the step reads as scalars (not a view).
    what : str
        The buffers' owner, for the message.

    Raises
    ------
    RuntimeError
        If the number of carved views differs from the layout's, or a view has another shape
        or start than its layout entry.
    """
    if len(carved) != len(layout):
        raise RuntimeError(f"{what}: {len(carved)} carved arrays for {len(layout)} in the layout")
    for i, ((name, shape, kind), a) in enumerate(zip(layout, carved)):
        if a is None:
            continue
        base = (fb if kind == "f" else ib).__array_interface__["data"][0]
        o = int(ib[1 + 4 * i])
        if tuple(a.shape) != tuple(shape) or (a.size and a.__array_interface__["data"][0] != base + 8 * o):
            raise RuntimeError(f"{what}: {name} carved as {a.shape}, laid out as {shape}")


_TABLE = Glossary("""
fb : float64 array
    The float buffer (:func:`pack`).
ib : int64 array
    The int buffer, its table first (:func:`pack`).
k : int
    The entry's index in the layout.
""")
"""The arguments of the compiled readers of a layout entry."""


@njit(cache=True, inline="always")
@_TABLE
def f1(fb, ib, k):
    """The (d0,) float array of layout entry ``k``, a view of ``fb``."""
    o = ib[1 + 4 * k]
    return fb[o:o + ib[2 + 4 * k]]


@njit(cache=True, inline="always")
@_TABLE
def f2(fb, ib, k):
    """The (d0, d1) float array of layout entry ``k``, a view of ``fb``."""
    o, d0, d1 = ib[1 + 4 * k], ib[2 + 4 * k], ib[3 + 4 * k]
    return fb[o:o + d0 * d1].reshape((d0, d1))


@njit(cache=True, inline="always")
@_TABLE
def f3(fb, ib, k):
    """The (d0, d1, d2) float array of layout entry ``k``, a view of ``fb``."""
    o, d0, d1, d2 = ib[1 + 4 * k], ib[2 + 4 * k], ib[3 + 4 * k], ib[4 + 4 * k]
    return fb[o:o + d0 * d1 * d2].reshape((d0, d1, d2))


@njit(cache=True, inline="always")
@_TABLE
def i1(ib, k):
    """The (d0,) int array of layout entry ``k``, a view of ``ib``."""
    o = ib[1 + 4 * k]
    return ib[o:o + ib[2 + 4 * k]]
