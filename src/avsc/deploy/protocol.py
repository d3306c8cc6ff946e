"""The UDP packet format between ``avsc robot`` and ``avsc drive`` (version 2).

Every packet is one UDP datagram, little-endian, a 44-byte header then a body
of float64 values::

    offset size field
    0      4    magic   b"AVSC"
    4      1    version 1
    5      1    kind    1 STATE (robot -> controller), 2 TORQUE (controller -> robot),
                        3 HELLO (controller -> robot), 4 END (robot -> controller)
    6      1    n       joints
    7      1    m       obstacles
    8      1    status  STATE/END: 0 running, 1 safe stop (watchdog), 2 finished
    9      1    dim     obstacle coordinates: 2 (planar arms) or 3 (spatial arms)
    10     2    (zero)
    12     8    seq     uint64: STATE: the period k; TORQUE: the period k it answers
    20     8    t       float64 [s]: STATE: the time k T of the state; TORQUE: echoed
    28     16   token   the session token (``--token-file``)

    STATE  body: q (n) [rad], dq (n) [rad/s], obs_pos (m x dim) [m], obs_vel (m x dim) [m/s]
    TORQUE body: tau (n) [N m]
    HELLO, END: no body

A receiver drops, and counts, every datagram that is not exactly one of these:
wrong length, magic, version, kind, ``n``, ``m`` or ``dim`` (*malformed*), a wrong
token or, at the robot, a sender other than the one that opened the session
(*foreign*), non-finite values (*malformed*), a ``seq`` already seen
(*duplicate*) or older than the newest seen (*out of order*), and at the
robot a torque answering a period more than a few periods back (*stale*; one
answering a recent earlier period is *late*: counted, and dropped, or held if
newer than the torque held under ``avsc robot --hold last``).

Version 2 added ``dim`` (version 1 had a zero there and planar obstacles
only); a receiver refuses any other version as malformed.

This is not an authenticated or encrypted protocol (see README, "Deploying
the controller"): the token travels in clear text.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

import numpy as np
from .._glossary import DEPLOY

MAGIC = b"AVSC"
VERSION = 2
STATE, TORQUE, HELLO, END = 1, 2, 3, 4
RUNNING, SAFE_STOP, FINISHED = 0, 1, 2
TOKEN_BYTES = 16
HEADER = struct.Struct("<4sBBBBBB2xQd16s")
assert HEADER.size == 44


@DEPLOY
def body_size(kind: int, n: int, m: int, dim: int = 2) -> int:
    """Number of float64 values in the body of a packet of ``kind``.

    Parameters
    ----------
    n, m : int
        Joints and obstacles.

    Returns
    -------
    int
        ``2n + 2 dim m`` for a STATE, ``n`` for a TORQUE, 0 otherwise.
    """
    if kind == STATE:
        return 2 * n + 2 * dim * m
    if kind == TORQUE:
        return n
    return 0


@DEPLOY
def pack(kind: int, n: int, m: int, seq: int, t: float, token: bytes, body=None, status: int = RUNNING,
         dim: int = 2) -> bytes:
    """One datagram (see the module docstring).

    Parameters
    ----------
    n, m : int
        Joints and obstacles (0-255).
    seq : int
        STATE: the period ``k``; TORQUE: the period it answers.
    t : float
        STATE: the state's time ``k T`` [s]; TORQUE: echoed.
    token : bytes
        The session token (:data:`TOKEN_BYTES` bytes).
    body : array_like, optional
        The :func:`body_size` float values (STATE: ``q`` [rad], ``dq`` [rad/s], obstacle
        centres (m, dim) [m], velocities (m, dim) [m/s]; TORQUE: ``tau`` (n,) [N m]).
    status : int, default RUNNING
        ``RUNNING``, ``SAFE_STOP`` or ``FINISHED``.

    Returns
    -------
    bytes
        The datagram.
    """
    head = HEADER.pack(MAGIC, VERSION, kind, n, m, status, dim, seq, t, token)
    if body is None:
        return head
    return head + np.ascontiguousarray(body, dtype="<f8").tobytes()


@dataclass
class Packet:
    """A received datagram that passed every check of :func:`parse`.

    Attributes
    ----------
    kind : int
        ``STATE``, ``TORQUE``, ``HELLO`` or ``END``.
    status : int
        ``RUNNING``, ``SAFE_STOP`` or ``FINISHED``.
    seq : int
        STATE: the period ``k``; TORQUE: the period it answers.
    t : float
        Time [s] (STATE: ``k T``; TORQUE: echoed).
    body : (body_size,) float array
        The body's values, read-only (a view of the datagram).
    """

    kind: int
    status: int
    seq: int
    t: float
    body: np.ndarray


@dataclass
class Counters:
    """Datagrams received and why the dropped ones were dropped.

    Attributes
    ----------
    accepted : int
        Datagrams accepted.
    malformed : int
        Dropped: wrong length, magic, version, kind, ``n``, ``m`` or non-finite values.
    foreign : int
        Dropped: a wrong token or a sender other than the session's.
    duplicate : int
        Dropped: a ``seq`` already seen.
    out_of_order : int
        Dropped: a ``seq`` older than the newest seen.
    stale : int
        Dropped: a state superseded by a newer one, or a torque answering a period too
        far back.
    extra : dict
        A side's own counters (e.g. ``lost``, ``late``), merged by :meth:`as_dict`.
    """

    accepted: int = 0
    malformed: int = 0
    foreign: int = 0
    duplicate: int = 0
    out_of_order: int = 0
    stale: int = 0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("accepted", "malformed", "foreign", "duplicate", "out_of_order", "stale")}
        d.update(self.extra)
        return d


def parse(data: bytes, n: int, m: int, token: bytes, counters: Counters, dim: int = 2) -> Packet | None:
    """The packet in ``data``, or None (counted in ``counters``) if it is malformed or foreign.

    Parameters
    ----------
    data : bytes
        One datagram.
    n, m : int
        The session's joints and obstacles.
    token : bytes
        The session token.
    counters : Counters
        Incremented (``malformed`` or ``foreign``) when the datagram is dropped.
    dim : int, default 2
        The session's obstacle coordinates (2 planar, 3 spatial).

    Returns
    -------
    Packet or None
        The packet; None if dropped.
    """
    if len(data) < HEADER.size:
        counters.malformed += 1
        return None
    try:
        magic, version, kind, pn, pm, status, pdim, seq, t, tok = HEADER.unpack_from(data)
    except struct.error:  # pragma: no cover (length checked above)
        counters.malformed += 1
        return None
    if (magic != MAGIC or version != VERSION or kind not in (STATE, TORQUE, HELLO, END) or pn != n or pm != m
            or pdim != dim):
        counters.malformed += 1
        return None
    size = body_size(kind, n, m, dim)
    if len(data) != HEADER.size + 8 * size:
        counters.malformed += 1
        return None
    if tok != token:
        counters.foreign += 1
        return None
    body = np.frombuffer(data, dtype="<f8", count=size, offset=HEADER.size)
    if not (np.isfinite(t) and np.isfinite(body).all()):
        counters.malformed += 1
        return None
    return Packet(kind, status, seq, t, body)


def parse_address(text: str, *, scheme: str | None = None) -> tuple[str, int]:
    """``HOST:PORT`` (or ``udp://HOST:PORT`` when ``scheme`` is given) -> ``(host, port)``; ValueError in one line.

    Parameters
    ----------
    text : str
        The address; an IPv6 host may be bracketed (``[::1]:47017``).
    scheme : str, optional
        The required scheme prefix (``"udp"``), or None for none.

    Returns
    -------
    host : str
        The host, brackets removed.
    port : int
        The port, in 0-65535.

    Raises
    ------
    ValueError
        With a one-line message naming ``text`` if it is not of that form.
    """
    what = text
    if scheme is not None:
        prefix = f"{scheme}://"
        if not text.startswith(prefix):
            raise ValueError(f"{what!r}: expected {prefix}HOST:PORT")
        text = text[len(prefix):]
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise ValueError(f"{what!r}: expected HOST:PORT")
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"{what!r}: the port must be an integer in 0-65535") from None
    if not 0 <= p <= 65535:
        raise ValueError(f"{what!r}: the port must be an integer in 0-65535")
    return host.strip("[]"), p


def read_token(path) -> bytes:
    """The session token written by ``avsc robot --token-file`` (hex text); ValueError in one line.

    Parameters
    ----------
    path : str or path
        The token file.

    Returns
    -------
    bytes
        The token (:data:`TOKEN_BYTES` bytes).

    Raises
    ------
    ValueError
        If the file cannot be read or does not hold ``2 * TOKEN_BYTES`` hex digits.
    """
    try:
        text = open(path, encoding="ascii").read().strip()
        tok = bytes.fromhex(text)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"--token-file {path}: cannot read a session token ({exc.__class__.__name__})") from None
    if len(tok) != TOKEN_BYTES:
        raise ValueError(f"--token-file {path}: expected {2 * TOKEN_BYTES} hex digits, got {len(text)}")
    return tok


def set_realtime(priority: int) -> str:
    """Ask for the ``SCHED_FIFO`` scheduling class at ``priority`` (1-99); returns what was obtained, in words.

    Real-time arms' control loops run so (libfranka requires it by default); without
    the privilege (root or ``CAP_SYS_NICE``) the process stays in the normal class.

    Parameters
    ----------
    priority : int
        The ``SCHED_FIFO`` priority, 1-99.

    Returns
    -------
    str
        ``"SCHED_FIFO priority P"`` if granted, else ``"normal scheduling (...refused...)"``.
    """
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, PermissionError, OSError) as exc:
        return f"normal scheduling (SCHED_FIFO {priority} refused: {exc.__class__.__name__})"
    return f"SCHED_FIFO priority {priority}"


def collector_off() -> None:
    """No cyclic garbage collection from now on (until :func:`collector_on`); ``gc.freeze`` first.

    A full collection of the objects a numba process holds takes milliseconds,
    several control periods, and a controller silent for a few periods can
    destabilise the fast loops of a scene.  The real-time loops create no
    reference cycles, so nothing accumulates meanwhile.
    """
    import gc

    gc.collect()
    gc.freeze()
    gc.disable()


def collector_on() -> None:
    """Undo :func:`collector_off`."""
    import gc

    gc.unfreeze()
    gc.enable()
