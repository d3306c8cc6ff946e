"""Figures of a spatial arm's run: the headline (path and clearance), the path in the plane of
the desired one and in 3-D, a picture of the arm, the errors, the joints against their limits,
the clearance per link and kappa_hat.

Every plot function takes the :class:`~avsc.results.result.Result` and ``ax=`` (or ``fig=``
for the figures of several panels; a new figure when omitted), returns it, and never calls
``show()``; :func:`save_spatial_figures` writes them all as ``STEM.png`` (and ``STEM.svg`` on request;
the report shows every PNG of a run, the headline and the arm first).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from .plots import _ax
from .._glossary import SPATIAL_PLOTS

MM = 1e3
PLOT_ROWS = 4000
"""Samples drawn per figure at most (every k-th logged sample)."""


SPATIAL_FIGURES = SPATIAL_PLOTS.but(returns="""
matplotlib.figure.Figure
    The figure drawn on.
""")
"""The plots of several panels: they draw on a figure, ``fig=``, and return it."""


def _figure(fig, size):
    """``fig``, or a new figure of ``size`` (width, height) [in] with the constrained layout."""
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=size, layout="constrained")
    return fig


def _col(res, name):
    return res.data[:, res.columns.index(name)]


def _legend_outside(ax, **kw) -> None:
    """The legend to the right of the axes, where it covers no curve."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, **kw)


def _labelled(ax, ylabel: str, title: str, **legend):
    """Time [s] across, ``ylabel`` up, the title and the legend outside; returns ``ax``."""
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    _legend_outside(ax, **legend)
    return ax


def path_plane(points: np.ndarray) -> np.ndarray:
    """An orthonormal basis whose first two rows span the plane of ``points`` (the third: its normal).

    The plane is the least-squares one (the normal is the direction of least spread of the
    centred points), so any orientation of the path works.  In the plane, ``v`` is the world's
    z projected onto it (its y for a horizontal plane) and ``u = v x normal``, pointing along
    its largest world component: a vertical plane is seen upright, and a path in the y-z plane
    is drawn with y to the right and z up.

    Parameters
    ----------
    points : (N, 3) array
        Points of a path [any length unit].

    Returns
    -------
    (3, 3) ndarray
        Rows ``u``, ``v`` and ``u x v`` (the normal), right-handed.
    """
    pts = np.asarray(points, float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 3:
        return np.eye(3)
    normal = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][-1]
    up = np.array([0.0, 0.0, 1.0]) - normal[2] * normal
    if np.linalg.norm(up) < 0.5:  # a nearly horizontal plane: y is "up" in the drawing
        up = np.array([0.0, 1.0, 0.0]) - normal[1] * normal
    v = up / np.linalg.norm(up)
    u = np.cross(v, normal)
    u /= np.linalg.norm(u)
    if u[np.argmax(np.abs(u))] < 0:
        u = -u
    return np.array([u, v, np.cross(u, v)])


def _axis_name(e: np.ndarray) -> str:
    """``"y"`` for a world axis, else the direction's components."""
    k = int(np.argmax(np.abs(e)))
    if abs(e[k]) > 0.999:
        return "xyz"[k] if e[k] > 0 else f"-{'xyz'[k]}"
    return "(" + ", ".join(f"{c:.2f}" for c in e) + ")"


def _plane_axes(ax, res, basis=None):
    """The end-effector path against the desired one in the plane of the desired path [mm]."""
    p = np.column_stack([_col(res, a) for a in "xyz"]) * MM
    pd = np.column_stack([_col(res, f"{a}_d") for a in "xyz"]) * MM
    basis = path_plane(pd) if basis is None else basis
    u, v = basis[0], basis[1]
    ax.plot(pd @ u, pd @ v, "--", color="0.4", lw=1, label="desired")
    ax.plot(p @ u, p @ v, color="C0", lw=1, label="end effector")
    ax.plot((p @ u)[:1], (p @ v)[:1], "o", color="C0", ms=4, label="start")
    nu, nv = _axis_name(u), _axis_name(v)
    ax.set_xlabel(f"{nu} [mm]" if len(nu) <= 2 else f"along {nu} [mm]")
    ax.set_ylabel(f"{nv} [mm]" if len(nv) <= 2 else f"along {nv} [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    return basis


def _plane_title(basis) -> str:
    n = _axis_name(basis[2])
    return f"In the plane of the desired path (normal {n})"


@SPATIAL_FIGURES
def plot_projections(res, fig=None):
    """The end-effector path: in the plane of the desired path, its distance from that plane, and in 3-D [mm].

    The plane is found from the desired path (:func:`path_plane`), so the drawing never
    collapses to a line whatever the path's orientation.

    Parameters
    ----------
    fig : matplotlib.figure.Figure, optional
        The figure to draw on: three panels are added to it.  A new 9 x 7 in figure (constrained
        layout) when omitted.

    """
    fig = _figure(fig, (9, 7))
    gs = fig.add_gridspec(2, 2, height_ratios=(3, 1.3))
    ax = fig.add_subplot(gs[0, 0])
    basis = _plane_axes(ax, res)
    ax.set_title(_plane_title(basis), fontsize=9)
    p = np.column_stack([_col(res, a) for a in "xyz"]) * MM
    pd = np.column_stack([_col(res, f"{a}_d") for a in "xyz"]) * MM
    ax3 = fig.add_subplot(gs[0, 1], projection="3d")
    ax3.plot(pd[:, 0], pd[:, 1], pd[:, 2], "--", color="0.4", lw=1)
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], color="C0", lw=1)
    extra = []
    for j in range(len(res.scenario.obstacles)):
        o = np.column_stack([_col(res, f"obs{j + 1}_{a}") for a in "xyz"]) * MM
        extra += ax3.plot(o[:, 0], o[:, 1], o[:, 2], color=f"C{3 + j}", lw=1, label=f"centre of sphere {j + 1}")
    _axes3d(ax3)
    ax3.set_title("In 3-D, with the spheres' paths", fontsize=9)
    h, lab = ax.get_legend_handles_labels()
    fig.legend(h + extra, lab + [e.get_label() for e in extra], loc="outside upper center", ncol=3 + len(extra),
               fontsize=8, frameon=False)
    axn = fig.add_subplot(gs[1, :])
    t = _col(res, "t")
    c0 = float(np.nanmean(pd @ basis[2]))
    axn.plot(t, pd @ basis[2] - c0, "--", color="0.4", lw=1, label="desired")
    axn.plot(t, p @ basis[2] - c0, color="C0", lw=1, label="end effector")
    axn.set_xlabel("t [s]")
    axn.set_ylabel("off the plane [mm]")
    axn.set_title("Distance from the plane of the desired path", fontsize=9)
    _legend_outside(axn, fontsize=7)
    return fig


def _axes3d(ax) -> None:
    """Labels in mm, equal scales, and room for the labels inside the axes' box."""
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.set_aspect("equal")
    ax.set_box_aspect(None, zoom=0.8)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))


VIEWS = (("side (x-z)", 0, 2), ("front (y-z)", 1, 2), ("top (x-y)", 0, 1))
"""The three orthographic views of :func:`plot_arm`: title and the world axes drawn across and up."""


@SPATIAL_FIGURES
def plot_arm(res, kin, fig=None, times=None):
    """A picture of the arm from the side, the front and the top, at a few instants [mm].

    The capsules' axes (thick lines) and joints (dots) are placed with the arm's kinematics
    (:func:`avsc.robot.spatial.capsule_points`) at the logged joint angles, so no renderer is
    needed; each sphere is drawn at its true radius, in the colour of its instant.

    Parameters
    ----------
    kin : SpatialKin
        The arm's geometry (``load_arm(...).kin``).
    fig : matplotlib.figure.Figure, optional
        The figure to draw on (three panels are added); a new 12 x 4.6 in one when omitted.
    times : sequence of float, optional
        The instants [s] (the nearest logged sample is drawn); default the start, the closest
        approach of any sphere to any link, and the end.

    """
    from matplotlib.patches import Circle

    from ..robot.spatial import capsule_points, frames

    fig = _figure(fig, (12, 4.6))
    t = _col(res, "t")
    n, m = res.scenario.robot.n, len(res.scenario.obstacles)
    near = _closest(res)
    if times is None:
        times = [t[0]] + ([t[near[1]]] if near is not None else []) + [t[-1]]
    rows = sorted({int(np.argmin(np.abs(t - ti))) for ti in times})
    q = np.column_stack([_col(res, f"q{i + 1}") for i in range(n)])
    pd = np.column_stack([_col(res, f"{a}_d") for a in "xyz"]) * MM
    axes = fig.subplots(1, len(VIEWS))
    for ax, (title, a, b) in zip(axes, VIEWS):
        for c, r in enumerate(rows):
            col = f"C{c % 10}"
            A, B = capsule_points(kin, q[r])
            for pa, pb in zip(A * MM, B * MM):
                ax.plot([pa[a], pb[a]], [pa[b], pb[b]], color=col, lw=3.5, alpha=0.8, solid_capstyle="round")
            pj = frames(kin, q[r])[1] * MM
            note = " (closest approach)" if near is not None and r == near[1] else ""
            ax.plot(pj[:, a], pj[:, b], "o", color=col, ms=3, label=f"t = {t[r]:.2f} s{note}")
            for j in range(m):
                o = np.array([_col(res, f"obs{j + 1}_{k}")[r] for k in "xyz"]) * MM
                ax.add_patch(Circle((o[a], o[b]), res.scenario.obstacles[j].radius * MM, fill=False, color=col, lw=1))
        ax.plot(pd[:, a], pd[:, b], "--", color="0.3", lw=0.8, label="desired path")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[a]} [mm]")
        ax.set_ylabel(f"{'xyz'[b]} [mm]")
        ax.set_title(title, fontsize=9)
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=len(lab), fontsize=8, frameon=False)
    fig.suptitle("The arm (its capsules' axes)" + (" and the spheres (circles)" if m else ""), fontsize=10)
    return fig


def _closest(res):
    """(clearance [m], row) of the smallest finite clearance of any sphere from any link, or None."""
    n, m = res.scenario.robot.n, len(res.scenario.obstacles)
    cols = [_col(res, f"clearance{j + 1}_{i + 1}") for j in range(m) for i in range(n)]
    if not cols:
        return None
    c = np.nanmin(np.column_stack(cols), axis=1) if len(cols) > 1 else cols[0]
    if not np.isfinite(c).any():
        return None
    r = int(np.nanargmin(c))
    return float(c[r]), r


@SPATIAL_FIGURES
def plot_headline(res, fig=None):
    """The run at a glance: the path in the plane of the desired one, and the smallest clearance against time.

    Parameters
    ----------
    fig : matplotlib.figure.Figure, optional
        The figure to draw on (two panels are added); a new 10 x 4.2 in one when omitted.

    """
    fig = _figure(fig, (10, 4.2))
    a, b = fig.subplots(1, 2, width_ratios=(1, 1.25))
    basis = _plane_axes(a, res)
    a.set_title(_plane_title(basis), fontsize=9)
    a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    t = _col(res, "t")
    n, m = res.scenario.robot.n, len(res.scenario.obstacles)
    near = _closest(res)
    if near is not None:
        cols = [_col(res, f"clearance{j + 1}_{i + 1}") for j in range(m) for i in range(n)]
        c = np.nanmin(np.column_stack(cols), axis=1) * MM
        b.plot(t, c, color="C0", lw=1, label="smallest, any link")
        b.plot([t[near[1]]], [near[0] * MM], "v", color="k", ms=6, label=f"min {near[0] * MM:.1f} mm at {t[near[1]]:.2f} s")
        b.axhline(res.scenario.criterion.d0 * MM, color="0.5", ls="--", lw=0.8, label="$d_0$")
        b.axhline(0.0, color="r", ls=":", lw=1.0, label="contact")
    else:
        b.text(0.5, 0.5, "no obstacle", transform=b.transAxes, ha="center")
    b.set_xlabel("t [s]")
    b.set_ylabel("clearance [mm]")
    b.set_title("Clearance of the arm from the spheres", fontsize=9)
    _legend_outside(b, fontsize=7)
    return fig


@SPATIAL_PLOTS
def plot_errors(res, ax=None):
    """Position error [mm] and orientation error [mrad] against time, on a log scale of at most
    four decades below the largest value.
    """
    ax, t = _ax(ax), _col(res, "t")
    e = np.sqrt(sum((_col(res, a) - _col(res, f"{a}_d")) ** 2 for a in "xyz"))
    ax.plot(t, e * MM, color="C0", lw=1, label="|p - p_d| [mm]")
    ax.plot(t, _col(res, "orientation_error") * MM, color="C1", lw=1, label="|r| [mrad]")
    ax.set_yscale("log")
    v = np.concatenate([ln.get_ydata() for ln in ax.lines])
    v = v[np.isfinite(v) & (v > 0)]
    if v.size and v.min() < 1e-4 * v.max():  # the orientation error starts at exactly 0: four decades are enough
        ax.set_ylim(1e-4 * v.max(), None)
    return _labelled(ax, "error [mm] or [mrad]", "Position and orientation errors against the desired pose", fontsize=7)


@SPATIAL_PLOTS
def plot_joints(res, ax=None, q_min=None, q_max=None):
    """Joint angles [rad] against time, with the limits as dotted lines of the same colour.

    Parameters
    ----------
    q_min, q_max : (n,) float arrays, optional
        Joint limits [rad]; a non-finite entry is not drawn.
    """
    ax, t = _ax(ax), _col(res, "t")
    for i in range(res.scenario.robot.n):
        ax.plot(t, _col(res, f"q{i + 1}"), color=f"C{i}", lw=1, label=f"q{i + 1}")
        if q_min is not None and np.isfinite(q_min[i]):
            ax.axhline(q_min[i], color=f"C{i}", ls=":", lw=0.8)
            ax.axhline(q_max[i], color=f"C{i}", ls=":", lw=0.8)
    return _labelled(ax, "q [rad]", "Joint angles (dotted: their limits)", fontsize=7)


@SPATIAL_PLOTS
def plot_clearance(res, ax=None):
    """Clearance of every link from every sphere [mm], with 0 and d0 marked."""
    ax, t = _ax(ax), _col(res, "t")
    n, m = res.scenario.robot.n, len(res.scenario.obstacles)
    for j in range(m):
        for i in range(n):
            c = _col(res, f"clearance{j + 1}_{i + 1}")
            if np.all(np.isfinite(c)):
                ax.plot(t, c * MM, lw=1, label=f"sphere {j + 1}, link {i + 1}" if m > 1 else f"link {i + 1}")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(res.scenario.criterion.d0 * MM, color="0.5", ls="--", lw=0.8, label="d0")
    return _labelled(ax, "clearance [mm]", "Clearance of every link from every sphere", fontsize=6,
                     ncol=2 if n * m > 12 else 1)


@SPATIAL_PLOTS
def plot_kappa(res, ax=None):
    """The adaptive gains kappa_hat (eq. 16) against time."""
    ax, t = _ax(ax), _col(res, "t")
    names = ("k10", "k11", "k12", "k20", "k21", "k22", "k3", "k4")
    for g in range(8):
        ax.plot(t, _col(res, f"kappa_hat{g + 1}"), lw=1, label=names[g])
    return _labelled(ax, "kappa_hat [-]", "Adaptive gains kappa_hat (eq. 16)", fontsize=7)


SPATIAL_FIGURES = ("spatial_headline", "spatial_arm", "spatial_path", "spatial_errors", "spatial_joints",
                   "spatial_clearance", "spatial_kappa_hat")
"""The stems of a spatial run's figures, in the report's order."""


@SPATIAL_PLOTS
def save_spatial_figures(res, folder: Path, stems=None, svg: bool = False) -> list[Path]:
    """Write the spatial figures of ``res`` into ``folder``; returns the PNG paths.

    Each figure of :data:`SPATIAL_FIGURES` is written as PNG (and SVG with ``svg``; :func:`plot_headline`,
    :func:`plot_arm`, :func:`plot_projections`, then the time series), each file complete or
    absent (:func:`avsc.views.plots.save_figure`).

    Parameters
    ----------
    folder : Path
        An existing folder (the run folder).
    stems : sequence of str, optional
        Only these figures (default: all).
    svg : bool
        Also write ``STEM.svg`` of each.

    Returns
    -------
    list of Path
        The PNG files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..robot.load import load_arm
    from .plots import STYLE, figure_formats, save_figure

    stride = -(-len(res.data) // PLOT_ROWS)  # ceil: the figures look the same, drawn in a fraction of the time
    if stride > 1:
        res = dataclasses.replace(res, data=res.data[::stride])
    rb = res.scenario.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    series = {"spatial_errors": (plot_errors, {}),
              "spatial_joints": (plot_joints, {"q_min": arm.q_min, "q_max": arm.q_max}),
              "spatial_clearance": (plot_clearance, {}), "spatial_kappa_hat": (plot_kappa, {})}
    out = []
    with plt.rc_context({**STYLE, "savefig.dpi": 110}):
        for stem in SPATIAL_FIGURES:
            if stems is not None and stem not in stems:
                continue
            if stem == "spatial_headline":
                f = plot_headline(res, plt.figure(figsize=(10, 4.2), layout="constrained"))
            elif stem == "spatial_arm":
                f = plot_arm(res, arm.kin, plt.figure(figsize=(12, 4.6), layout="constrained"))
            elif stem == "spatial_path":
                f = plot_projections(res, plt.figure(figsize=(9, 7), layout="constrained"))
            else:
                fn, kw = series[stem]
                f, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
                fn(res, ax=ax, **kw)
            out.append(save_figure(f, folder, stem, figure_formats(svg))[0])
    return out
