"""Diagnosis of the h-axis along a run: row sizes of ``Je``, extended inertia, ``h`` and ``s``.

An offline tool (it reads the *plant's* mass matrix, which the controller
never sees): for every logged sample of a run it recomputes, from the logged
joint state and obstacle positions,

* ``|Je_r|``, the Euclidean norm of every row ``r`` of ``Je`` (eqs. 1-3);
* the mobility ``(Je M^-1 Je^T)_rr`` of every axis and the extended inertia
  ``1 / (Je M^-1 Je^T)_rr`` [kg, or its h-analogue] with ``M`` the plant's
  joint inertia;
* the criterion's curvature along the self-motion, ``N^T H N / |N|^2``.

The law applies the same scalar gains to every axis of ``X``, so the axis
with the largest mobility has the fastest loop and leaves the sampled loop's
stable region first (:mod:`avsc.hscale`).
"""
from __future__ import annotations

import numpy as np

from ..control.criterion import extended_state, omega
from ..sim.models import build_models, link_table
from ..control.obstacles import obstacle_state
from ..results.result import Result
from ..robot.kinematics import null_space
from ..robot.rigid_body import mass_matrix


def h_axis_trace(res: Result, every: int = 1) -> dict:
    """Per-sample diagnostics of a run (see the module docstring).

    Parameters
    ----------
    res : Result
        A run (any status); its rows with finite joint states are used.
    every : int
        Use every ``every``-th logged row.

    Returns
    -------
    dict
        ``t`` (s,), ``row_norm`` (s, n), ``mobility`` (s, n), ``inertia`` (s, n),
        ``h`` (s, n-2), ``s`` (s, n), ``clearance`` (s,) the smallest constrained
        clearance [m], ``curvature`` (s,) ``N^T H N / |N|^2`` [J/rad^2].
    """
    sc = res.scenario
    md = build_models(sc)
    n, m = md.n, md.m
    dyn = link_table(sc.robot, payload=sc.robot.payload_mass)
    cols = res.columns
    qi = [cols.index(f"q{i + 1}") for i in range(n)]
    dqi = [cols.index(f"dq{i + 1}") for i in range(n)]
    si = [cols.index(f"s{i + 1}") for i in range(n)]
    hi = [cols.index("h")] if n == 3 else [cols.index(f"h{a + 1}") for a in range(n - 2)]
    rows = res.data[::every]
    rows = rows[np.all(np.isfinite(rows[:, qi + dqi]), axis=1)]
    out = {k: [] for k in ("t", "row_norm", "mobility", "inertia", "h", "s", "clearance", "curvature")}
    opos = np.zeros((m, 2))
    ovel = np.zeros((m, 2))
    for row in rows:
        t = row[0]
        q = row[qi]
        dq = row[dqi]
        for j in range(m):
            obstacle_state(md.obs_rows[j], t, opos[j], ovel[j])
        _, _, Je, clear = extended_state(md.L, q, dq, opos, ovel, md.obs_rad, md.obs_mask, md.crit)
        A = Je @ np.linalg.solve(mass_matrix(dyn, q), Je.T)
        mob = np.diag(A).copy()
        _, _, H, _ = omega(md.L, q, opos, md.obs_rad, md.obs_mask, md.crit)
        N = null_space(md.L, q)
        curv = float(np.trace(N.T @ H @ N) / max(np.sum(N * N), 1e-300))
        out["t"].append(t)
        out["row_norm"].append(np.linalg.norm(Je, axis=1))
        out["mobility"].append(mob)
        out["inertia"].append(1.0 / np.maximum(mob, 1e-300))
        out["h"].append(row[hi])
        out["s"].append(row[si])
        cm = np.where(md.obs_mask != 0.0, clear, np.inf)
        out["clearance"].append(float(np.min(cm)) if m else np.inf)
        out["curvature"].append(curv)
    return {k: np.asarray(v) for k, v in out.items()}


def plot_h_axis(trace: dict, *, axes, label: str = "") -> None:
    """Draw :func:`h_axis_trace` on four axes: row norms, mobilities, h and s, clearance/curvature.

    Parameters
    ----------
    trace : dict
        What :func:`h_axis_trace` returns: ``t`` (N,) [s]; ``row_norm``, ``mobility`` (N, n);
        ``h`` (N, n - 2); ``s`` (N, n); ``clearance`` (N,) [m]; ``curvature`` (N,) [J/rad^2].
    axes : sequence of 4 matplotlib Axes
        Row norms of ``Je``; mobilities ``(Je M^-1 Je^T)_rr``; ``h`` and ``s``; clearance [mm]
        (with the curvature ``N^T H N / |N|^2`` on a twin axis).
    label : str
        Title of the first axes ("" for none).
    """
    t = trace["t"]
    n = trace["row_norm"].shape[1]
    names = ["x", "y"] + (["h"] if n == 3 else [f"h{a + 1}" for a in range(n - 2)])
    a0, a1, a2, a3 = axes
    for r in range(n):
        a0.semilogy(t, trace["row_norm"][:, r], label=f"|Je row {names[r]}|")
        a1.semilogy(t, trace["mobility"][:, r], label=f"mobility {names[r]} (1/inertia)")
    a0.set_ylabel("row norm of Je")
    a1.set_ylabel("(Je M^-1 Je^T)_rr")
    for a in range(n - 2):
        a2.plot(t, trace["h"][:, a], label=names[2 + a])
    for i in range(n):
        a2.plot(t, trace["s"][:, i], lw=0.8, label=f"s{i + 1}")
    a2.set_ylabel("h and s")
    a2.set_yscale("symlog", linthresh=1e-2)
    a3.plot(t, 1e3 * trace["clearance"], "k", label="clearance [mm]")
    a3.set_ylabel("clearance [mm]")
    a3b = a3.twinx()
    a3b.semilogy(t, np.maximum(trace["curvature"], 1e-6), "r", label="N^T H N/|N|^2")
    a3b.set_ylabel("curvature along N [J/rad^2]", color="r")
    a3.set_xlabel("t [s]")
    for ax in (a0, a1, a2):
        ax.legend(fontsize=7, loc="upper left")
    if label:
        a0.set_title(label, fontsize=9)
