"""Run folders of ``avsc robot`` and ``avsc drive``, in the format of ``avsc run``.

Each side logs only what it has: the robot its true state, the torque it
applied and the obstacles; the controller the measurements it received, its
torque and its own state (``x_m``, ``h``, ``s``, ``kappa_hat``).  Columns a side
cannot know are NaN (the robot does not know the controller's reference model,
``h``, ``s`` or ``kappa_hat``).  ``x, y`` and the clearances come from the
kinematics, ``x_d, y_d`` from the scenario's path.  ``deploy.json`` holds the
link's figures (periods, deadline misses, packets).

Both sides log a torque every period, so the saturation figures of ``avsc run``
(``saturated_fraction_after_settle``, ``max_torque_step_after_settle_Nm``) are counted on
the logged torques by the loops' own :func:`avsc.sim.saturation.count_saturation`, and a
run that finished ``"ok"`` with a motor at its limit in more than 1 % of the periods
after the settle time is ``"saturated"``, as in ``avsc run``
(:func:`avsc.results.outcomes.is_saturated`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

from ..sim.models import column_names
from ..sim.saturation import SAT_FIELDS, count_saturation, settle_time
from ..control.reference import desired
from ..robot.kinematics import link_points_into, segment_distance
from .._glossary import DEPLOY


@njit(cache=True)
def _geometry(L, q, opos, orad, xy, clear):
    n = L.shape[0]
    m = orad.shape[0]
    P = np.empty((n + 1, 2))
    for r in range(q.shape[0]):
        link_points_into(L, q[r], P)
        xy[r, 0] = P[n, 0]
        xy[r, 1] = P[n, 1]
        for j in range(m):
            for li in range(n):
                clear[r, j * n + li] = segment_distance(P, li, opos[r, j], orad[j])


def _law_and_effort(data, ix, n, tau, s, kappa, T):
    """The switching vector, the gains (when logged), the energy and the torque variation into ``data``.

    ``ix`` maps a column name to its index; ``tau`` is (r, n) [N m], ``T`` the control
    period [s]: energy ``sum tau^2 T`` and variation ``sum |delta tau|``, both cumulative.
    """
    if s is not None:
        data[:, [ix[f"s{i + 1}"] for i in range(n)]] = s
    if kappa is not None:
        data[:, [ix[f"kappa_hat{g + 1}"] for g in range(8)]] = kappa
    data[:, ix["energy"]] = np.cumsum(np.sum(tau * tau, axis=1)) * T
    r = len(tau)
    tv = np.zeros(r)
    if r > 1:
        tv[1:] = np.sum(np.abs(np.diff(tau, axis=0)), axis=1)
    data[:, ix["torque_variation"]] = np.cumsum(tv)


@njit(cache=True)
def _count_log(acc, t, tau, limit):
    for k in range(t.shape[0]):
        count_saturation(acc, 0, t[k], tau[k], tau[k - 1] if k > 0 else tau[k], 0, limit, k == 0)


@DEPLOY
def saturation_counts(sc, t, tau, limit) -> np.ndarray:
    """The saturation accumulators of :mod:`avsc.sim.saturation` over a log of one torque per period.

    Each row is one control period (a drive's rows: one per state answered), counted by the
    loops' :func:`~avsc.sim.saturation.count_saturation`; the torque change of a row is from the
    row before it.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        The scenario run (its ``simulation.duration`` gives the settle time).
    t : (r,) float array
        The periods' times [s].
    tau : (r, n) float array
        The torque of each period [N m].
    limit : (n,) float array
        The torque limits the side applies [N m] (inf: none).

    Returns
    -------
    (4,) float array
        ``[settle time [s], periods after it, of them periods at a limit, largest torque step [N m]]``,
        for :func:`avsc.results.metrics.saturation_summary`.
    """
    acc = np.zeros(SAT_FIELDS)
    acc[0] = settle_time(sc.simulation.duration)
    tau = np.ascontiguousarray(tau, dtype=float)
    limit = np.ascontiguousarray(np.broadcast_to(np.asarray(limit, float), (tau.shape[1],)))
    _count_log(acc, np.ascontiguousarray(t, dtype=float), tau, limit)
    return acc


@DEPLOY
def build_rows(sc, t, q, dq, tau, opos, *, xm=None, h=None, s=None, kappa=None) -> tuple[list[str], np.ndarray]:
    """``trajectory.csv`` rows ``(columns, data)`` from logged arrays (r rows; NaN where not given).

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        The scenario run (kinematics, obstacles' radii, path, control period).
    q, dq : (r, n) float arrays
        Joint angles [rad] and rates [rad/s].
    opos : (r, 2m) float array
        Obstacle centres ``[x1, y1, x2, y2, ...]`` [m].
    xm : (r, 2) float array, optional
        Reference-model position ``x_m, y_m`` [m] (eq. 8).
    h : (r, n - 2) float array, optional
        Null-space coordinates ``h`` (eq. 3).

    Returns
    -------
    columns : list of str
        The columns of ``avsc run`` (:func:`avsc.sim.models.column_names`).
    data : (r, len(columns)) float array
        The rows, with ``x, y``, ``x_d, y_d``, clearances [m], energy and torque
        variation computed here.
    """
    from ..sim.models import build_models

    md = build_models(sc)
    n, m, r = md.n, md.m, len(t)
    cols = column_names(n, m)
    data = np.full((r, len(cols)), np.nan)
    ix = {c: i for i, c in enumerate(cols)}
    data[:, 0] = t
    data[:, 1:1 + n] = q
    data[:, 1 + n:1 + 2 * n] = dq
    data[:, 1 + 2 * n:1 + 3 * n] = tau
    xy = np.empty((r, 2))
    clear = np.empty((r, m * n))
    _geometry(md.L, np.ascontiguousarray(q), np.ascontiguousarray(opos.reshape(r, m, 2)), md.obs_rad, xy, clear)
    data[:, ix["x"]], data[:, ix["y"]] = xy[:, 0], xy[:, 1]
    if r:
        Xd, _, _ = desired(md.path, t, n)
        data[:, ix["x_d"]], data[:, ix["y_d"]] = Xd[:, 0], Xd[:, 1]
    if xm is not None:
        data[:, ix["x_m"]], data[:, ix["y_m"]] = xm[:, 0], xm[:, 1]
    hcols = [c for c in cols if c == "h" or (c.startswith("h") and c[1:].isdigit())]
    if h is not None:
        data[:, [ix[c] for c in hcols]] = h
    for j in range(m):
        data[:, ix[f"obs{j + 1}_x"]] = opos[:, 2 * j]
        data[:, ix[f"obs{j + 1}_y"]] = opos[:, 2 * j + 1]
    c0 = ix["clearance1_1"] if m else None
    if m:
        data[:, c0:c0 + m * n] = clear
    _law_and_effort(data, ix, n, tau, s, kappa, md.T)
    return cols, data


@DEPLOY
def spatial_geometry(sc):
    """The arm's geometry and the reference orientation of a spatial scenario: ``(kin, R_ref)``.

    Returns
    -------
    kin : avsc.robot.spatial.SpatialKin
        The arm's geometry (no masses).
    R_ref : (3, 3) float array
        The end effector's orientation at ``robot.q0`` (the constant desired one, as in ``avsc run``).
    """
    from ..robot.load import load_arm
    from ..robot.spatial_step import start_orientation

    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    return arm.kin, start_orientation(arm.kin, rb.q0)


@DEPLOY
def build_spatial_rows(sc, kin, R_ref, t, q, dq, tau, opos, *, xm=None, h=None, s=None,
                       kappa=None) -> tuple[list[str], np.ndarray]:
    """``trajectory.csv`` rows of a spatial arm (:func:`avsc.sim.models.spatial_columns`; NaN where not given).

    Position, orientation error and clearances come from the arm's geometry, the
    desired position from the scenario's path.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        The spatial scenario run (obstacles' radii and links, criterion, path, period).
    kin : avsc.robot.spatial.SpatialKin
        The arm's geometry (frames, axes, capsules).
    R_ref : (3, 3) float array
        The reference orientation (the start one) of the orientation error.
    q, dq : (r, n) float arrays
        Joint angles [rad] and rates [rad/s].
    opos : (r, 3m) float array
        Sphere centres ``[x1, y1, z1, x2, ...]`` [m].
    xm : (r, 3) float array, optional
        Reference-model position ``x_m, y_m, z_m`` [m] (eq. 8).
    h : (r,) float array, optional
        The null-space coordinate ``h`` (eq. 3).

    Returns
    -------
    columns : list of str
        The columns of ``avsc run`` on a spatial arm.
    data : (r, len(columns)) float array
        The rows.
    """
    from ..control.spatial_criterion import criterion_into, new_criterion_work
    from ..control.reference import desired_into, pack_path
    from ..robot.spatial_step import new_work, pose_kinematics_into
    from ..sim.models import criterion_row, spatial_columns

    n, m, r = np.asarray(q).shape[1], len(sc.obstacles), len(t)
    cols = spatial_columns(n, m)
    ix = {c: i for i, c in enumerate(cols)}
    data = np.full((r, len(cols)), np.nan)
    data[:, 0], data[:, 1:1 + n], data[:, 1 + n:1 + 2 * n], data[:, 1 + 2 * n:1 + 3 * n] = t, q, dq, tau
    sw = new_work(kin)
    c = kin.cap_link.shape[0]
    cw = new_criterion_work(n, m, c)
    q_c, q_w = np.zeros(n), np.zeros(n)  # the clearances do not depend on the posture term
    orad = np.array([ob.radius for ob in sc.obstacles], float)
    omask = np.array([[1.0 if kin.cap_link[li] + 1 in ob.links else 0.0 for li in range(c)]
                      for ob in sc.obstacles]).reshape(m, c)
    crit = criterion_row(sc.criterion)
    path = pack_path(sc.reference)
    Xd, dXd, ddXd = np.zeros(n), np.zeros(n), np.zeros(n)
    o3 = np.ascontiguousarray(np.asarray(opos, float).reshape(r, m, 3))
    c0 = ix["clearance1_1"] if m else 0
    for k in range(r):
        qk, dqk = np.ascontiguousarray(q[k], dtype=float), np.ascontiguousarray(dq[k], dtype=float)
        pose_kinematics_into(kin, qk, dqk, R_ref, sw)
        desired_into(path, float(t[k]), Xd, dXd, ddXd)
        row = data[k]
        row[ix["x"]:ix["x"] + 3] = sw.x[:3]
        row[ix["x_d"]:ix["x_d"] + 3] = Xd[:3]
        row[ix["rx"]:ix["rx"] + 3] = sw.x[3:6]
        row[ix["orientation_error"]] = math.sqrt(float(np.sum(sw.x[3:6] ** 2)))
        if m:
            criterion_into(kin, sw, qk, o3[k], orad, omask, crit, q_c, q_w, cw)
            for jo in range(m):
                row[ix[f"obs{jo + 1}_x"]:ix[f"obs{jo + 1}_x"] + 3] = o3[k, jo]
                row[c0 + jo * n:c0 + (jo + 1) * n] = np.inf
                for li in range(c):
                    link = kin.cap_link[li]
                    if link >= 0:
                        row[c0 + jo * n + link] = min(row[c0 + jo * n + link], cw.clear[jo, li])
    if xm is not None:
        data[:, ix["x_m"]:ix["x_m"] + 3] = xm
    if h is not None:
        data[:, ix["h"]] = np.asarray(h).reshape(r)
    _law_and_effort(data, ix, n, tau, s, kappa, sc.simulation.control_period)
    return cols, data


@DEPLOY
def write_run(out: Path, sc, cols, data, *, status: str, message: str, t_end: float, deploy: dict,
              torque_limit, figures: bool = True, report: bool = True) -> tuple[Path, dict]:
    """Write a run folder atomically (``scenario.toml``, ``trajectory.csv``, ``metrics.json``, ``deploy.json``...).

    The run's final status is that of ``avsc run``: ``status``, ``"collided"`` if a logged
    clearance is negative, else ``"saturated"`` (:func:`saturation_counts`) if it finished ``"ok"``
    with a motor at its limit too often; ``deploy.json`` and ``metrics.json`` say it.

    Parameters
    ----------
    out : Path
        The run folder; nothing is left there if writing fails.
    sc : avsc.scenario.Scenario
        The scenario run (written as ``scenario.toml``).
    cols : list of str
        The columns of ``data`` (:func:`build_rows`).
    data : (r, len(cols)) float array
        The rows of ``trajectory.csv``.
    status : str
        Run status (``"ok"``, ``"safe-stop"``, ``"diverged"``...).
    message : str
        One-line explanation of a status other than ``"ok"``.
    t_end : float
        Time [s] the run reached.
    deploy : dict
        The link's figures, written as ``deploy.json`` (its ``status`` the run's final one) and
        under ``deploy`` in ``metrics.json``.
    torque_limit : (n,) float array
        The torque limits the side applies [N m] (inf: none), for the saturation figures.
    figures : bool, default True
        Write the run's figures (if there are at least two rows).

    Returns
    -------
    folder : Path
        The folder written.
    metrics : dict
        Its ``metrics.json`` (``status``, ``message``, the saturation figures, ...).
    """
    from ..results.metrics import MetricsAccumulator, json_safe
    from ..results.outcomes import is_saturated, saturation_message
    from ..results.result import Result, RunWriter, write_json

    with RunWriter(Path(out), cols) as writer:
        (writer.path / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
        writer.write_rows(data)
        acc = MetricsAccumulator(sc, cols)
        if len(data):
            acc.update(data)
        taus = [i for i, c in enumerate(cols) if c.startswith("tau") and c[3:].isdigit()]
        sat = saturation_counts(sc, data[:, 0], data[:, taus], torque_limit)
        met = acc.metrics(status, message, t_end, sat)
        if is_saturated(met["status"], met):
            met["status"], met["message"] = "saturated", saturation_message(met)
        status, message = met["status"], met["message"]
        deploy = {**deploy, "status": status}
        met["deploy"] = deploy
        write_json(writer.path / "metrics.json", json_safe(met))
        write_json(writer.path / "deploy.json", json_safe(deploy))
        if figures and len(data) > 1:
            from ..views.plots import save_arm_figures  # the figures avsc run draws for the arm

            save_arm_figures(Result(scenario=sc, columns=cols, data=data, status=status, message=message,
                                    t_end=t_end), writer.path)
        if report:
            from ..views.report import write_report

            write_report(writer.path, render_missing=False)
        return writer.commit(), met


def percentiles(values, qs=(50, 99, 99.9)) -> dict:
    """``{"p50": ..., "p99": ..., "p99.9": ..., "max": ...}`` of ``values`` (NaN when empty).

    Parameters
    ----------
    values : array_like
        The samples (any unit; the result has the same).
    qs : sequence of float, default (50, 99, 99.9)
        Percentiles in [0, 100].

    Returns
    -------
    dict
        ``"p{q:g}"`` for each ``q`` in ``qs``, and ``"max"``.
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {f"p{q:g}": math.nan for q in qs} | {"max": math.nan}
    out = {f"p{q:g}": float(np.percentile(v, q)) for q in qs}
    out["max"] = float(v.max())
    return out
