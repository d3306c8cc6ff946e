"""Compiled CSV formatting of floats in Python's ``repr`` form (shortest round trip).

``trajectory.csv`` holds every float in its shortest round-trip form, exactly
as Python's ``repr`` writes it.  Formatting 20,000 rows x 35 columns with
``repr`` costs about 0.4 s, more than the simulation itself, so it is done
here in compiled code with the Ryu algorithm (U. Adams, "Ryu: fast
float-to-string conversion", PLDI 2018), which yields the same digits as
Python (the shortest digit string that reads back as the same double and,
among those, the nearest to it), followed by Python's layout rules:
positional notation for decimal exponents ``-4 < decpt <= 16``, else
``d.ddde+XX`` with at least two exponent digits; ``inf``, ``-inf``,
``nan``, ``-0.0``.

The tests compare :func:`format_rows` with ``repr`` on random bit patterns,
edge cases and a whole trajectory.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_POW5_INV_BITCOUNT = 125
_POW5_BITCOUNT = 125
_POW5_INV_TABLE_SIZE = 342
_POW5_TABLE_SIZE = 326
_MASK64 = (1 << 64) - 1


def _tables() -> tuple[np.ndarray, np.ndarray]:
    """Ryu's 128-bit tables of 5^-q (rounded up) and 5^i, as (size, 2) uint64 ``[low, high]``."""
    inv = np.zeros((_POW5_INV_TABLE_SIZE, 2), dtype=np.uint64)
    for q in range(_POW5_INV_TABLE_SIZE):
        p = 5**q
        j = p.bit_length() - 1 + _POW5_INV_BITCOUNT
        v = (1 << j) // p + 1
        inv[q] = (v & _MASK64, v >> 64)
    pos = np.zeros((_POW5_TABLE_SIZE, 2), dtype=np.uint64)
    for i in range(_POW5_TABLE_SIZE):
        p = 5**i
        shift = p.bit_length() - _POW5_BITCOUNT
        v = p >> shift if shift >= 0 else p << -shift
        pos[i] = (v & _MASK64, v >> 64)
    return inv, pos


POW5_INV_SPLIT, POW5_SPLIT = _tables()

_U32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
_U0 = np.uint64(0)
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U4 = np.uint64(4)
_U5 = np.uint64(5)
_U10 = np.uint64(10)
_U100 = np.uint64(100)
_U64 = np.uint64(64)


@njit(cache=True)
def _umul128(a, b):
    """Full 64 x 64 -> 128-bit product ``(low, high)`` of two uint64."""
    a_lo = a & _U32
    a_hi = a >> _S32
    b_lo = b & _U32
    b_hi = b >> _S32
    b00 = a_lo * b_lo
    b01 = a_lo * b_hi
    b10 = a_hi * b_lo
    b11 = a_hi * b_hi
    mid1 = b10 + (b00 >> _S32)
    mid2 = b01 + (mid1 & _U32)
    hi = b11 + (mid1 >> _S32) + (mid2 >> _S32)
    lo = (mid2 << _S32) | (b00 & _U32)
    return lo, hi


@njit(cache=True)
def _mul_shift(m, lo, hi, j):
    """``(m * [lo, hi]) >> j`` for 64 < j < 128 (Ryu's mulShift64)."""
    _, high0 = _umul128(m, lo)
    low1, high1 = _umul128(m, hi)
    s = high0 + low1
    if s < high0:
        high1 += _U1
    dist = np.uint64(j - 64)
    return (high1 << (_U64 - dist)) | (s >> dist)


@njit(cache=True)
def _pow5_factor(v):
    count = 0
    while v % _U5 == _U0:
        v = v // _U5
        count += 1
    return count


@njit(cache=True)
def _pow5bits(e):
    return ((e * 1217359) >> 19) + 1


@njit(cache=True)
def shortest_digits(bits):
    """Shortest round-trip decimal of a finite, non-zero double given by its IEEE ``bits`` (uint64).

    Returns ``(digits, e10)``: ``|x|`` reads back from ``digits * 10**e10``.

    Parameters
    ----------
    bits : uint64
        The IEEE 754 bits of the double.
    """
    ieee_m = bits & np.uint64((1 << 52) - 1)
    ieee_e = int((bits >> np.uint64(52)) & np.uint64(0x7FF))
    if ieee_e == 0:
        e2 = 1 - 1023 - 52 - 2
        m2 = ieee_m
    else:
        e2 = ieee_e - 1023 - 52 - 2
        m2 = (_U1 << np.uint64(52)) | ieee_m
    accept_bounds = (m2 & _U1) == _U0
    mv = _U4 * m2
    mm_shift = _U1 if (ieee_m != _U0 or ieee_e <= 1) else _U0
    vm_trailing = False
    vr_trailing = False
    if e2 >= 0:
        q = (e2 * 78913) >> 18
        if e2 > 3:
            q -= 1
        e10 = q
        k = _POW5_INV_BITCOUNT + _pow5bits(q) - 1
        i = -e2 + q + k
        lo = POW5_INV_SPLIT[q, 0]
        hi = POW5_INV_SPLIT[q, 1]
        vr = _mul_shift(_U4 * m2, lo, hi, i)
        vp = _mul_shift(_U4 * m2 + _U2, lo, hi, i)
        vm = _mul_shift(_U4 * m2 - _U1 - mm_shift, lo, hi, i)
        if q <= 21:
            if mv % _U5 == _U0:
                vr_trailing = _pow5_factor(mv) >= q
            elif accept_bounds:
                vm_trailing = _pow5_factor(mv - _U1 - mm_shift) >= q
            elif _pow5_factor(mv + _U2) >= q:
                vp -= _U1
    else:
        q = (-e2 * 732923) >> 20
        if -e2 > 1:
            q -= 1
        e10 = q + e2
        i = -e2 - q
        k = _pow5bits(i) - _POW5_BITCOUNT
        j = q - k
        lo = POW5_SPLIT[i, 0]
        hi = POW5_SPLIT[i, 1]
        vr = _mul_shift(_U4 * m2, lo, hi, j)
        vp = _mul_shift(_U4 * m2 + _U2, lo, hi, j)
        vm = _mul_shift(_U4 * m2 - _U1 - mm_shift, lo, hi, j)
        if q <= 1:
            vr_trailing = True
            if accept_bounds:
                vm_trailing = mm_shift == _U1
            else:
                vp -= _U1
        elif q < 63:
            vr_trailing = (mv & ((_U1 << np.uint64(q)) - _U1)) == _U0
    removed = 0
    last = _U0
    if vm_trailing or vr_trailing:
        while vp // _U10 > vm // _U10:
            vm_trailing = vm_trailing and vm % _U10 == _U0
            vr_trailing = vr_trailing and last == _U0
            last = vr % _U10
            vr = vr // _U10
            vp = vp // _U10
            vm = vm // _U10
            removed += 1
        if vm_trailing:
            while vm % _U10 == _U0:
                vr_trailing = vr_trailing and last == _U0
                last = vr % _U10
                vr = vr // _U10
                vp = vp // _U10
                vm = vm // _U10
                removed += 1
        if vr_trailing and last == _U5 and vr % _U2 == _U0:
            last = np.uint64(4)  # round half to even
        up = (vr == vm and (not accept_bounds or not vm_trailing)) or last >= _U5
        out = vr + (_U1 if up else _U0)
    else:
        round_up = False
        if vp // _U100 > vm // _U100:
            r100 = vr % _U100
            round_up = r100 >= np.uint64(50)
            vr = vr // _U100
            vp = vp // _U100
            vm = vm // _U100
            removed += 2
        while vp // _U10 > vm // _U10:
            r10 = vr % _U10
            round_up = r10 >= _U5
            vr = vr // _U10
            vp = vp // _U10
            vm = vm // _U10
            removed += 1
        out = vr + (_U1 if (vr == vm or round_up) else _U0)
    return out, e10 + removed


@njit(cache=True)
def _put3(buf, pos, a, b, c):
    buf[pos] = a
    buf[pos + 1] = b
    buf[pos + 2] = c
    return pos + 3


@njit(cache=True)
def format_into(x, bits, buf, pos, tmp):
    """Write ``repr(x)`` as ASCII into ``buf`` (uint8) at ``pos``; return the new position.

    ``bits`` is ``x``'s IEEE bit pattern (uint64); ``tmp`` is (20,) uint8 scratch.
    At most 24 bytes are written.

    Parameters
    ----------
    x : float
        The value.
    bits : uint64
        Its IEEE 754 bits.
    buf : uint8 array
        Output buffer.
    pos : int
        Where to write in ``buf``.
    tmp : uint8 array
        Scratch for the digits.
    """
    if x != x:
        return _put3(buf, pos, 110, 97, 110)  # nan
    if bits >> np.uint64(63) == _U1:
        buf[pos] = 45  # '-'
        pos += 1
        x = -x
        bits = bits & np.uint64(0x7FFFFFFFFFFFFFFF)
    if x == np.inf:
        return _put3(buf, pos, 105, 110, 102)  # inf
    if x == 0.0:
        return _put3(buf, pos, 48, 46, 48)  # 0.0
    digits, e10 = shortest_digits(bits)
    nd = 0
    while digits > _U0:
        tmp[nd] = 48 + np.uint8(digits % _U10)
        digits = digits // _U10
        nd += 1
    # tmp holds the digits in reverse; x = 0.d1 d2 ... x 10**decpt
    decpt = e10 + nd
    if -4 < decpt <= 16:
        if decpt <= 0:
            buf[pos] = 48
            buf[pos + 1] = 46
            pos += 2
            for _ in range(-decpt):
                buf[pos] = 48
                pos += 1
            for i in range(nd - 1, -1, -1):
                buf[pos] = tmp[i]
                pos += 1
        elif decpt >= nd:
            for i in range(nd - 1, -1, -1):
                buf[pos] = tmp[i]
                pos += 1
            for _ in range(decpt - nd):
                buf[pos] = 48
                pos += 1
            buf[pos] = 46
            buf[pos + 1] = 48
            pos += 2
        else:
            for i in range(nd - 1, -1, -1):
                if nd - 1 - i == decpt:
                    buf[pos] = 46  # '.'
                    pos += 1
                buf[pos] = tmp[i]
                pos += 1
        return pos
    buf[pos] = tmp[nd - 1]
    pos += 1
    if nd > 1:
        buf[pos] = 46
        pos += 1
        for i in range(nd - 2, -1, -1):
            buf[pos] = tmp[i]
            pos += 1
    exp = decpt - 1
    buf[pos] = 101  # 'e'
    buf[pos + 1] = 45 if exp < 0 else 43
    pos += 2
    exp = abs(exp)
    if exp >= 100:
        buf[pos] = 48 + exp // 100
        pos += 1
    buf[pos] = 48 + (exp // 10) % 10
    buf[pos + 1] = 48 + exp % 10
    return pos + 2


@njit(cache=True)
def format_rows_bytes(rows):
    """CSV bytes (uint8 array) of a (r, c) float array: ``repr`` of each value, ``,`` between, ``\n`` after each row.

    Parameters
    ----------
    rows : (r, c) float array
        The values.
    """
    r, c = rows.shape
    bits = rows.view(np.uint64)
    buf = np.empty(r * c * 25 + r, dtype=np.uint8)
    tmp = np.empty(20, dtype=np.uint8)
    pos = 0
    for i in range(r):
        for j in range(c):
            if j > 0:
                buf[pos] = 44  # ','
                pos += 1
            pos = format_into(rows[i, j], bits[i, j], buf, pos, tmp)
        buf[pos] = 10
        pos += 1
    return buf[:pos]


def format_rows(rows: np.ndarray) -> str:
    """CSV text of float rows (r, c), each value exactly as ``repr`` writes it.

    Parameters
    ----------
    rows : (r, c) float array
        The values.
    """
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    if rows.ndim != 2:
        raise ValueError(f"rows: expected a 2-D array, got shape {rows.shape}")
    if rows.size == 0:
        return "\n" * rows.shape[0]
    return format_rows_bytes(rows).tobytes().decode("ascii")
