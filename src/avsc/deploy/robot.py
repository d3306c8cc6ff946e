"""``avsc robot``: the scenario's plant in real time, driven by torques over UDP.

The plant is the scenario's: the planar arm of ``avsc run`` (RK4, ``plant_substeps``
per period) or, for a spatial arm (``robot.model = "panda"``...), its MuJoCo model
(``mj_step``, ``plant_substeps`` per period) with the arm firmware's gravity
compensation (``plant.gravity_compensation``, MuJoCo's ``gravcomp`` on the arm's own
bodies, never on an unknown payload), as :mod:`avsc.sim.spatial_loop` runs it.

Per control period ``k`` (wall clock ``start + k T``; the plant's time is ``k T``):

1. the true state ``q, dq`` at ``k T`` and the obstacles' states (2-D circles or
   3-D spheres) are sent in a STATE packet (:mod:`avsc.deploy.protocol`);
2. the robot waits at most ``window T`` for the session controller's TORQUE
   answering period ``k`` (datagrams that arrived while this process itself was
   off the core are read first: they are on time for the plant, whose time did
   not move meanwhile);
3. the torque applied over ``[k T, (k + 1) T)`` is that answer, clipped to the
   torque limits; without it (``hold = "filtered"``, the default) the low-pass
   filtered torque of the on-time answers (first order, time constant
   ``hold_filter``), the torque the arm needs on average without the feedback of
   one sample; an answer arriving after its period is *late* (counted, dropped).
   ``hold = "last"`` holds the newest torque received instead, a late one too;
4. the watchdog: after ``watchdog`` consecutive periods without a valid torque
   the robot makes a *safe stop*: zero torque plus joint damping
   ``tau = -D dq`` for ``stop_time`` seconds, then the run ends, reported as
   ``"safe-stop"``.

Why the filtered torque (``docs/studies/deploy.md``): the last torque of a
1 kHz law is a high-gain correction computed for a state the arm has left;
held for several periods it is the feedback of a loop sampled several times
slower than designed, and bursts of a few late periods made ``paper-1khz``
diverge (replayed offline with the same late periods: it diverges with the
last torque held, not with the filtered one).

The plant's time is the period count, not the wall clock: when this process
itself is late by more than a period it re-anchors its clock (counted as a
deadline miss) instead of racing to catch up; the simulated arm waits for it.

Only the controller that opened the session (the first HELLO carrying the
token, its source address) may send torques; every other datagram is counted
and dropped.
"""
from __future__ import annotations

import ipaddress
import math
import os
import secrets
import socket
import sys
import time
from pathlib import Path

import numpy as np

from . import protocol as P
from .runlog import percentiles, write_run
from ..results.outcomes import saturation_line
from .._glossary import DEPLOY

GAPS_KEPT = 1000
"""Runs of periods without an on-time torque listed in ``deploy.json`` (the first ones)."""
HOLDS = ("filtered", "last")
"""What the robot applies in a period whose torque is late (module docstring)."""


class DeployError(Exception):
    """A user error (address, token file, no controller): one line."""


def is_loopback(host: str) -> bool:
    """Whether every address ``host`` resolves to is a loopback address.

    Parameters
    ----------
    host : str
        A host name or IPv4 address.

    Returns
    -------
    bool
        True if every IPv4 address of ``host`` is a loopback address.

    Raises
    ------
    DeployError
        If ``host`` does not resolve.
    """
    try:
        infos = socket.getaddrinfo(host, None, family=socket.AF_INET, type=socket.SOCK_DGRAM)
    except socket.gaierror as exc:
        raise DeployError(f"--listen {host}: cannot resolve ({exc.strerror})") from None
    return all(ipaddress.ip_address(info[4][0]).is_loopback for info in infos)


def write_token(path) -> bytes:
    """A fresh session token, written to ``path`` as hex with owner-only permissions (0600).

    Parameters
    ----------
    path : str or path
        The token file, replaced atomically if it exists.

    Returns
    -------
    bytes
        The token (:data:`avsc.deploy.protocol.TOKEN_BYTES` random bytes).

    Raises
    ------
    DeployError
        If ``path`` is not a file or cannot be written.
    """
    tok = secrets.token_bytes(P.TOKEN_BYTES)
    path = Path(path)
    if path.exists() and not path.is_file():
        raise DeployError(f"--token-file {path}: exists and is not a file")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(tok.hex() + "\n")
        os.chmod(tmp, 0o600)
        os.replace(tmp, path)
    except OSError as exc:
        raise DeployError(f"--token-file {path}: {exc.strerror}") from None
    return tok


def _wait_until(t_target: float) -> None:
    """Sleep, then spin the last 0.3 ms, until ``perf_counter() >= t_target``."""
    while True:
        left = t_target - time.perf_counter()
        if left <= 0.0:
            return
        if left > 3e-4:
            time.sleep(left - 2.5e-4)


@DEPLOY
def run_robot(sc, host: str, port: int, *, token_file, out, allow_remote: bool = False, watchdog: int = 20,
              window: float = 0.8, hold: str = "filtered", hold_filter: float = 0.01, connect_timeout: float = 120.0,
              stop_time: float = 0.5, damping: float = 5.0, stale_after: int = 5, realtime: int | None = None,
              figures: bool = True, report: bool = True, quiet: bool = False) -> dict:
    """Serve the plant of ``sc`` at ``host:port`` and write the robot's run folder ``out``.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        The validated scenario: its plant (planar, or a spatial arm in MuJoCo), obstacles and duration.
    host : str
        The address to listen on; a loopback address unless ``allow_remote``.
    port : int
        The UDP port to listen on.
    token_file : str or path
        Where to write the session token (:func:`write_token`).
    allow_remote : bool, default False
        Allow a non-loopback ``host`` (the protocol is neither authenticated nor encrypted).
    watchdog : int, default 20
        Safe stop after this many consecutive periods without a valid torque (at least 1).
    window : float, default 0.8
        Wait at most ``window T`` for the torque answering a period (fraction of the
        control period ``T``).
    hold : {"filtered", "last"}, default "filtered"
        What is applied in a period without its torque: the low-pass filtered on-time
        torque, or the newest torque received (module docstring).
    hold_filter : float, default 0.01
        Time constant [s] of the first-order filter of ``hold = "filtered"``.
    connect_timeout : float, default 120
        Wait at most this long [s] for a controller to open the session.
    stop_time : float, default 0.5
        Duration [s] of the safe stop.
    damping : float, default 5
        Joint damping ``D`` [N m s/rad] of the safe stop, ``tau = -D dq``.
    stale_after : int, default 5
        A torque answering a period more than this many periods back is stale (dropped).

    Returns
    -------
    dict
        The figures of ``deploy.json`` (with ``status``, that of ``metrics.json``: ``"ok"``,
        ``"collided"``, ``"saturated"``, ``"safe-stop"`` or ``"diverged"``; periods, deadline misses,
        period and jitter percentiles [ms]).

    Raises
    ------
    DeployError
        On a non-loopback ``host`` without ``allow_remote``, ``watchdog < 1``, an unknown
        ``hold``, ``hold_filter <= 0``, an address that cannot be bound, or no controller
        within ``connect_timeout``.
    """
    if not allow_remote and not is_loopback(host):
        raise DeployError(f"--listen {host}: not a loopback address; pass --allow-remote to listen on it "
                          "(the protocol is neither authenticated nor encrypted)")
    if watchdog < 1:
        raise DeployError(f"--watchdog: must be at least 1 period; got {watchdog}")
    if hold not in HOLDS:
        raise DeployError(f"--hold: must be one of {', '.join(HOLDS)}; got {hold!r}")
    if not (hold_filter > 0.0 and math.isfinite(hold_filter)):
        raise DeployError(f"--hold-filter-ms: must be a positive number of milliseconds; got {hold_filter * 1e3:g}")
    from .plants import plant_for

    plant = plant_for(sc)
    token = write_token(token_file)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise DeployError(f"--listen {host}:{port}: {exc.strerror}") from None
    try:
        return _serve(sc, plant, sock, token, out=out, watchdog=watchdog, window=window, hold=hold,
                      hold_filter=hold_filter, connect_timeout=connect_timeout, stop_time=stop_time, damping=damping,
                      stale_after=stale_after, realtime=realtime, figures=figures, report=report, quiet=quiet)
    finally:
        sock.close()


def _serve(sc, plant, sock, token, *, out, watchdog, window, hold, hold_filter, connect_timeout, stop_time, damping,
           stale_after, realtime, figures, report, quiet) -> dict:
    n, m, dim, T = plant.n, plant.m, plant.dim, plant.T
    plant.warm()  # compile (or load) every kernel of the loop before serving
    sched_class = "normal scheduling" if realtime is None else P.set_realtime(realtime)
    host, port = sock.getsockname()[:2]
    print(f"avsc robot: listening on {host}:{port}", flush=True)
    cnt = P.Counters(extra={"hello": 0, "not_torque": 0, "late": 0})
    P.collector_off()  # before the session: a collection takes milliseconds
    # 1. a session: the first HELLO with the token
    sock.settimeout(0.1)
    session = None
    t_give_up = time.perf_counter() + connect_timeout
    while session is None:
        if time.perf_counter() > t_give_up:
            raise DeployError(f"no controller opened a session within {connect_timeout:g} s")
        try:
            data, addr = sock.recvfrom(65536)
        except socket.timeout:
            continue
        pk = P.parse(data, n, m, token, cnt, dim)
        if pk is not None and pk.kind == P.HELLO:
            session = addr
            cnt.extra["hello"] += 1
    if not quiet:
        print(f"avsc robot: session opened by {session[0]}:{session[1]}", flush=True)
    # 2. the real-time loop
    q, dq = plant.q, plant.dq
    K = plant.n_steps
    K_stop = int(round(stop_time / T))
    rows_max = K + K_stop + 1
    log_q, log_dq = np.empty((rows_max, n)), np.empty((rows_max, n))
    log_tau, log_o = np.empty((rows_max, n)), np.empty((rows_max, dim * m))
    starts = np.empty(rows_max)
    rtt = []
    opos, ovel = np.empty((m, dim)), np.empty((m, dim))
    body = np.empty(2 * n + 2 * dim * m)
    tau_cmd = np.zeros(n)  # the newest torque received (hold = "last")
    tau_lp = np.zeros(n)   # the low-pass filtered on-time torque (hold = "filtered")
    a_lp = 1.0 - math.exp(-T / hold_filter)
    filtered = hold == "filtered"
    tau = np.zeros(n)
    lim = plant.torque_limit
    last_seq = -1
    last_valid = 0
    late = 0
    gaps = []  # [first period, length] of each run of periods without an on-time torque
    misses = 0
    reanchored = 0
    status, message = "ok", ""
    k_stop = None
    start = time.perf_counter() + 0.01
    k = 0
    while k < rows_max - 1:
        sched = start + k * T
        _wait_until(sched)
        t0 = time.perf_counter()
        if t0 > sched + T:  # more than a period late: re-anchor the clock rather than race to catch up
            start += t0 - sched
            sched = t0
            reanchored += 1
        starts[k] = t0
        t = k * T
        plant.obstacles(t, opos, ovel)
        stopping = k_stop is not None
        body[:n], body[n:2 * n] = q, dq
        body[2 * n:2 * n + dim * m], body[2 * n + dim * m:] = opos.ravel(), ovel.ravel()
        sock.sendto(P.pack(P.STATE, n, m, k, t, token, body, P.SAFE_STOP if stopping else P.RUNNING, dim), session)
        # wait for the answer to period k (or anything until the window closes)
        got = False
        deadline = sched + window * T
        while not got:
            left = deadline - time.perf_counter()
            try:
                if left > 0.0:
                    sock.settimeout(left)
                else:  # the window has closed: only what has already arrived
                    sock.setblocking(False)
                data, addr = sock.recvfrom(65536)
            except (socket.timeout, BlockingIOError):
                break
            except OSError:  # e.g. ICMP port unreachable after the controller died
                continue
            pk = P.parse(data, n, m, token, cnt, dim)
            if pk is None:
                continue
            if addr != session:
                cnt.foreign += 1
                continue
            if pk.kind != P.TORQUE:
                cnt.extra["not_torque"] += 1
                continue
            if pk.seq == last_seq:
                cnt.duplicate += 1
            elif pk.seq < last_seq or pk.seq > k:
                cnt.out_of_order += 1
            elif pk.seq < k - stale_after:
                cnt.stale += 1
                last_seq = pk.seq
            elif pk.seq < k:  # late: held from now on if hold = "last", else dropped
                cnt.extra["late"] += 1
                last_seq = pk.seq
                if not filtered:
                    tau_cmd[:] = pk.body
            else:
                cnt.accepted += 1
                last_seq = pk.seq
                tau_cmd[:] = pk.body
                got = True
                rtt.append(time.perf_counter() - t0)
        if got:
            last_valid = k
        elif not stopping:
            late += 1
            if gaps and gaps[-1][0] + gaps[-1][1] == k:
                gaps[-1][1] += 1
            elif len(gaps) < GAPS_KEPT:
                gaps.append([k, 1])
        if not stopping and k - last_valid >= watchdog:
            k_stop = k
            stopping = True
            status = "safe-stop"
            message = (f"watchdog: no valid torque for {watchdog} periods ({watchdog * T * 1e3:g} ms) at "
                       f"t = {t:.4f} s; safe stop (zero torque, damping {damping:g} N m s/rad)")
            print(f"avsc robot: {message}", file=sys.stderr, flush=True)
        if stopping:
            tau[:] = -damping * dq
        elif got or not filtered:
            np.clip(tau_cmd, -lim, lim, out=tau)
            if got:
                tau_lp += a_lp * (tau - tau_lp)
        else:
            tau[:] = tau_lp
        log_q[k], log_dq[k], log_tau[k], log_o[k] = q, dq, tau, opos.ravel()
        plant.advance(tau, opos)
        k += 1
        if time.perf_counter() > sched + T:
            misses += 1
        if not (np.isfinite(q).all() and np.isfinite(dq).all()) or np.abs(dq).max() > plant.max_speed:
            status, message = "diverged", f"diverged at t = {k * T:.4f} s"
            break
        if k_stop is None and k >= K:
            break
        if k_stop is not None and k >= k_stop + K_stop:
            break
    P.collector_on()
    end_status = P.SAFE_STOP if status == "safe-stop" else P.FINISHED
    sock.setblocking(True)
    for _ in range(3):
        sock.sendto(P.pack(P.END, n, m, k, k * T, token, None, end_status, dim), session)
    periods = np.diff(starts[:k]) * 1e3
    deploy = {
        "side": "robot",
        "status": status,
        "periods": k,
        "control_period_ms": T * 1e3,
        "deadline_misses": misses,
        "clock_reanchored": reanchored,
        "period_ms": percentiles(periods),
        "jitter_ms": percentiles(np.abs(periods - T * 1e3)),
        "torque_round_trip_ms": percentiles(np.array(rtt) * 1e3),
        "periods_without_torque": late,
        "longest_run_without_torque": max((g[1] for g in gaps), default=0),
        "runs_without_torque": gaps,
        "hold": hold if not filtered else f"filtered ({hold_filter * 1e3:g} ms)",
        "watchdog_periods": watchdog,
        "safe_stop_at_s": None if k_stop is None else k_stop * T,
        "packets": cnt.as_dict(),
        "session": f"{session[0]}:{session[1]}",
        "scheduling": sched_class,
    }
    cols, data = plant.rows(np.arange(k) * T, log_q[:k], log_dq[:k], log_tau[:k], log_o[:k])
    folder, met = write_run(Path(out), sc, cols, data, status=status, message=message, t_end=k * T, deploy=deploy,
                            torque_limit=lim, figures=figures, report=report)
    deploy["status"] = status = met["status"]
    if status not in ("ok", "safe-stop") and met["message"]:  # why it is not ok (a safe stop was said as it began)
        print(f"avsc robot: {status}: {met['message']}", file=sys.stderr, flush=True)
    if not quiet:
        print(f"avsc robot: {saturation_line(met)}", flush=True)
        print(f"avsc robot: {status}; {k} periods, {misses} deadline misses, {late} without a torque, "
              f"period p50/p99 {deploy['period_ms']['p50']:.3f}/{deploy['period_ms']['p99']:.3f} ms; wrote {folder}",
              flush=True)
    return deploy
