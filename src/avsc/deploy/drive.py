"""``avsc drive``: :class:`avsc.Controller` against a robot, with nothing but its packets.

This module never imports the plant: it reads STATE packets
(:mod:`avsc.deploy.protocol`), calls :meth:`avsc.Controller.step` on them and
answers each with a TORQUE packet.  The first state resets the controller (at
the state's time).  When several states are waiting, only the newest is used
(the older ones are counted as *stale*); the rest of a gap in ``seq`` counts
the states *lost*.  The run ends on the robot's END packet, or after ``idle_timeout``
seconds without a packet.

Fault injection (tests, studies): ``drop_rate`` withholds a torque packet with
that probability, ``delay_rate`` sends one ``delay`` seconds late instead;
both are drawn from a generator seeded with ``seed``.
"""
from __future__ import annotations

import socket
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np

from .controller import Controller
from . import protocol as P
from .runlog import build_rows, build_spatial_rows, percentiles, spatial_geometry, write_run
from ..results.outcomes import saturation_line
from .._glossary import DEPLOY


@DEPLOY
def run_drive(sc, host: str, port: int, *, token_file, out, drop_rate: float = 0.0, delay_rate: float = 0.0,
              delay: float = 0.0, seed: int = 0, stalls=(), connect_timeout: float = 120.0, idle_timeout: float = 2.0,
              realtime: int | None = None, figures: bool = True, report: bool = True, quiet: bool = False) -> dict:
    """Drive the robot at ``host:port`` with the law of ``sc``; write the controller's run folder ``out``.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        The validated scenario: the controller's side of it (law, kinematics, obstacles'
        radii, reference); its plant is never used.
    host : str
        The robot's address.
    port : int
        The robot's UDP port.
    token_file : str or path
        The session token written by ``avsc robot`` (:func:`avsc.deploy.protocol.read_token`).
    drop_rate : float, default 0
        Fault injection: probability in [0, 1] of withholding a torque packet.
    delay_rate : float, default 0
        Fault injection: probability in [0, 1] of sending a torque packet ``delay`` late.
    delay : float, default 0
        The injected delay [s].
    seed : int, default 0
        Seed of the fault injection's generator.
    stalls : sequence of (float, float), default ()
        Fault injection: ``(at, duration)`` [s] pairs; on the first state of time ``>= at``
        the controller sleeps ``duration`` before it reads anything more (a process taken
        off the core, deterministically).
    connect_timeout : float, default 120
        Wait at most this long [s] for the robot's first state.
    idle_timeout : float, default 2
        End the run after this long [s] without a packet from the robot.

    Returns
    -------
    dict
        The figures of ``deploy.json``: ``status`` (that of ``metrics.json``: ``"ok"``, ``"collided"``,
        ``"saturated"``, ``"safe-stop"``, ``"link-lost"`` (no packet from the robot for
        ``idle_timeout``) or ``"interrupted"`` (Ctrl-C)), steps,
        step compute-time percentiles [us], packet counters, scheduling obtained.

    Raises
    ------
    ValueError
        On an unreadable token, a rate outside [0, 1], a ``connect_timeout`` that is not > 0 or
        no state within ``connect_timeout`` (one line each).
    """
    if not 0.0 < connect_timeout < float("inf"):
        raise ValueError(f"--connect-timeout: must be > 0 s and finite; got {connect_timeout:g}")
    token = P.read_token(token_file)
    for name, v in (("drop rate", drop_rate), ("delay rate", delay_rate)):
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name}: must be in [0, 1]; got {v}")
    ctl = Controller.from_scenario(sc)
    n, m, T, dim = ctl.n, ctl.m, ctl.T, ctl.dim
    q0 = np.array(sc.robot.q0, dtype=float)
    ctl.reset(q0, np.zeros(n), 0.0)  # compile (or load) the step before the session opens
    ctl.step(0.0, q0, np.zeros(n), np.full((m, dim), 1e3), np.zeros((m, dim)))
    sched = "normal scheduling" if realtime is None else P.set_realtime(realtime)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1" if host.startswith("127.") or host == "localhost" else "", 0))
    robot = (host, port)
    rng = np.random.default_rng(seed)
    cnt = P.Counters(extra={"lost": 0, "injected_drop": 0, "injected_delay": 0, "step_refused": 0, "injected_stall": 0})
    stalls = sorted((float(a), float(d)) for a, d in stalls)
    stall_i = 0
    rows_max = sc.simulation.n_steps + int(round(5.0 / T)) + 1
    log_t, log_q, log_dq = np.empty(rows_max), np.empty((rows_max, n)), np.empty((rows_max, n))
    log_tau, log_o = np.empty((rows_max, n)), np.empty((rows_max, dim * m))
    task = 3 if dim == 3 else 2  # the position's coordinates; X = [x; h] (planar) or [p; r; h] (spatial)
    x_h = 6 if dim == 3 else 2
    log_xm, log_h = np.empty((rows_max, task)), np.empty((rows_max, n - x_h))
    log_s, log_k = np.empty((rows_max, n)), np.empty((rows_max, 8))
    compute = []
    q, dq = np.empty(n), np.empty(n)  # writable float64 copies of the packet's values
    opos, ovel = np.empty((m, dim)), np.empty((m, dim))
    pending: deque = deque()  # (due time, datagram) of delayed torques
    r = 0
    last_seq = -1
    superseded = 0  # newer states that replaced older waiting ones since the last state used
    status, message = "ok", ""
    P.collector_off()  # before the session: a collection takes longer than the watchdog allows
    try:
        # open the session
        if not quiet:
            print(f"avsc drive: waiting up to {connect_timeout:g} s for the robot at udp://{host}:{port} "
                  f"(`avsc robot`; --connect-timeout)", file=sys.stderr, flush=True)
        sock.settimeout(0.1)
        t_give_up = time.perf_counter() + connect_timeout
        first = None
        while first is None:
            if time.perf_counter() > t_give_up:
                raise ValueError(f"--robot udp://{host}:{port}: no robot answered within {connect_timeout:g} s "
                                 f"(--connect-timeout); is `avsc robot` running there with this token?")
            sock.sendto(P.pack(P.HELLO, n, m, 0, 0.0, token, dim=dim), robot)
            try:
                data, addr = sock.recvfrom(65536)
            except (socket.timeout, ConnectionRefusedError):
                continue
            if addr[1] != port:
                cnt.foreign += 1
                continue
            pk = P.parse(data, n, m, token, cnt, dim)
            if pk is not None and pk.kind == P.STATE:
                first = pk
        sock.settimeout(idle_timeout)
        pk = first
        reset = False
        while True:
            if pk is None:
                pk = _receive(sock, pending, idle_timeout, robot)
                if pk is None:
                    status, message = "link-lost", f"no packet from the robot for {idle_timeout:g} s"
                    break
                data, addr = pk
                if addr[1] != port:
                    cnt.foreign += 1
                    pk = None
                    continue
                pk = P.parse(data, n, m, token, cnt, dim)
                if pk is None:
                    continue
                # the newest waiting state only
                sock.setblocking(False)
                try:
                    while True:
                        data2, addr2 = sock.recvfrom(65536)
                        pk2 = P.parse(data2, n, m, token, cnt, dim) if addr2[1] == port else None
                        if pk2 is not None:
                            if pk.kind == P.STATE:
                                cnt.stale += 1
                                superseded += 1
                            pk = pk2
                except (BlockingIOError, OSError):
                    pass
                finally:
                    sock.settimeout(idle_timeout)
            if pk.kind == P.END:
                if pk.status == P.SAFE_STOP:
                    status, message = "safe-stop", "the robot made a safe stop (watchdog)"
                break
            if pk.kind != P.STATE:
                cnt.malformed += 1
                pk = None
                continue
            if stall_i < len(stalls) and pk.t >= stalls[stall_i][0]:
                time.sleep(stalls[stall_i][1])  # the newest waiting state is read after the stall
                cnt.extra["injected_stall"] += 1
                cnt.stale += 1  # superseded by the states that arrived meanwhile
                superseded += 1
                stall_i += 1
                pk = None
                continue
            if pk.seq == last_seq:
                cnt.duplicate += 1
                pk = None
                continue
            if pk.seq < last_seq:
                cnt.out_of_order += 1
                pk = None
                continue
            if last_seq >= 0 and pk.seq > last_seq + 1:
                cnt.extra["lost"] += max(0, pk.seq - last_seq - 1 - superseded)
            superseded = 0
            last_seq = pk.seq
            cnt.accepted += 1
            b = pk.body
            q[:], dq[:] = b[:n], b[n:2 * n]
            opos.ravel()[:] = b[2 * n:2 * n + dim * m]
            ovel.ravel()[:] = b[2 * n + dim * m:]
            c0 = time.perf_counter()
            try:
                if not reset:
                    ctl.reset(q, dq, pk.t, opos, ovel)
                    reset = True
                tau = ctl.step(pk.t, q, dq, opos, ovel)
            except ValueError:
                cnt.extra["step_refused"] += 1
                ctl.reset(q, dq, pk.t, opos, ovel)
                tau = ctl.step(pk.t, q, dq, opos, ovel)
            compute.append(time.perf_counter() - c0)
            dgram = P.pack(P.TORQUE, n, m, pk.seq, pk.t, token, tau, dim=dim)
            u = rng.random()
            if u < drop_rate:
                cnt.extra["injected_drop"] += 1
            elif u < drop_rate + delay_rate:
                cnt.extra["injected_delay"] += 1
                pending.append((time.perf_counter() + delay, dgram))
            else:
                sock.sendto(dgram, robot)
            if r < rows_max:
                log_t[r], log_q[r], log_dq[r], log_tau[r], log_o[r] = pk.t, q, dq, tau, b[2 * n:2 * n + dim * m]
                log_xm[r], log_h[r], log_s[r], log_k[r] = ctl.xm[:task], ctl.X[x_h:], ctl.s, ctl.kappa_hat
                r += 1
            pk = None
    finally:
        P.collector_on()
        sock.close()
    deploy = {
        "side": "controller",
        "status": status,
        "steps": r,
        "control_period_ms": T * 1e3,
        "step_compute_us": percentiles(np.array(compute) * 1e6),
        "held_nonfinite": ctl.held_count,
        "packets": cnt.as_dict(),
        "robot": f"{host}:{port}",
        "scheduling": sched,
    }
    if dim == 3:
        kin, R_ref = spatial_geometry(sc)
        cols, data = build_spatial_rows(sc, kin, R_ref, log_t[:r], log_q[:r], log_dq[:r], log_tau[:r], log_o[:r],
                                        xm=log_xm[:r], h=log_h[:r, 0], s=log_s[:r], kappa=log_k[:r])
    else:
        cols, data = build_rows(sc, log_t[:r], log_q[:r], log_dq[:r], log_tau[:r], log_o[:r], xm=log_xm[:r],
                                h=log_h[:r], s=log_s[:r], kappa=log_k[:r])
    t_end = (log_t[r - 1] + T) if r else 0.0
    folder, met = write_run(Path(out), sc, cols, data, status=status, message=message, t_end=t_end, deploy=deploy,
                            torque_limit=ctl.torque_limit, figures=figures, report=report)
    deploy["status"] = status = met["status"]
    if status != "ok" and met["message"]:  # why it is not ok, as avsc run says it
        print(f"avsc drive: {status}: {met['message']}", file=sys.stderr, flush=True)
    if not quiet:
        print(f"avsc drive: {saturation_line(met)}", flush=True)
        print(f"avsc drive: {status}; {r} steps, {cnt.extra['lost']} states lost, step p50/p99 "
              f"{deploy['step_compute_us']['p50']:.1f}/{deploy['step_compute_us']['p99']:.1f} us; wrote {folder}",
              flush=True)
    return deploy


def _receive(sock, pending: deque, idle_timeout: float, robot):
    """The next datagram ``(data, addr)``, sending delayed torques when due; None after ``idle_timeout``."""
    t_idle = time.perf_counter() + idle_timeout
    while True:
        now = time.perf_counter()
        while pending and pending[0][0] <= now:
            sock.sendto(pending.popleft()[1], robot)
        wait = t_idle - now
        if pending:
            wait = min(wait, pending[0][0] - now)
        if wait <= 0.0 and not pending:
            return None
        sock.settimeout(max(wait, 1e-4))
        try:
            return sock.recvfrom(65536)
        except socket.timeout:
            if time.perf_counter() >= t_idle:
                return None
        except ConnectionRefusedError:
            continue
