"""The envelope of the law: which moving obstacles it avoids, by approach speed and offset.

``avsc envelope SCENE`` replaces the scene's obstacles by one obstacle that
bounces onto the arm as in eq. (49), constrained on ``links`` (default links 1
and 2).  The arm's working posture is the reference configuration ``q_ref``
(:func:`avsc.hscale.reference_configuration`, kinematics only); for an
approach offset ``o`` the obstacle's deepest point is ``depth`` m below the
point of links 1-2 of ``q_ref`` at ``x = o`` (links 1-2 of the paper's
elbow-down posture run down and to the right, so the obstacle comes from
above and reaches through the links)::

    xo(t) = (o, y_link(o) - depth + amplitude (1 - |sin(pi f t)|)),  f = speed / (pi amplitude)

so ``speed`` is the obstacle's peak speed.  A straight-line sweep across the
whole arm is not used: the arm joins the base to the path, so such an
obstacle always meets it, whatever the law.

On a spatial arm the obstacle is a sphere and ``offset`` a fraction of the arm's length, the
sphere bouncing onto that point of the arm (:mod:`avsc.studies.envelope_spatial`).

Each cell (speed, offset) is run through :func:`avsc.studies.batch.simulate_many` with the
scene's criterion, without its obstacle terms (``k_obstacle = 0`` and no clearance dampers,
:data:`NO_TERM`) and, unless
``EnvelopeSpec.baseline`` is empty, with the baseline law (default ``qp-damper``,
:mod:`avsc.control.qp_damper`) in place of the scene's, so that the map shows what a reactive
controller users would pick instead does on the same obstacles (``baseline_*`` columns).
Outcome of a cell, in this order of precedence:

``diverged``
    the run diverged (status ``"diverged"``);
``collided``
    a link had a negative clearance; the no-term run's outcome is given beside
    it (a collision there too says the obstacle is in the way of the motion
    the law would make without avoidance);
``lost tracking``
    ``max |x - x_m|`` after ``track_from`` s exceeds ``lost_m``;
``avoided``
    otherwise.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from .batch import simulate_many
from ..results.outcomes import OUTCOMES
from ..scenario import ScenarioError, load_scenario
from .._glossary import ARM

DEFAULT_SPEEDS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
DEFAULT_OFFSETS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
COLUMNS = (
    "speed_m_s", "offset_m", "outcome", "status", "min_clearance_mm", "max_model_error_mm",
    "rms_model_error_second_half_mm", "rms_error_second_half_mm", "max_joint_speed_rad_s", "t_end_s",
    "no_term_outcome", "no_term_min_clearance_mm",
    "baseline_outcome", "baseline_min_clearance_mm", "baseline_max_model_error_mm",
)
DEFAULT_BASELINE = "qp-damper"
"""The law run beside the scene's on every cell (:mod:`avsc.control.qp_damper`)."""
NO_TERM = ("criterion.k_obstacle=0", "criterion.damper_force=0", "criterion.damper_damping=0")
"""The overrides of the run without the obstacle terms: the barrier and the clearance dampers off."""


@dataclass(frozen=True)
class EnvelopeSpec:
    """The map's axes and the obstacle's motion (module docstring).  Lengths [m], speeds [m/s], times [s].

    Attributes
    ----------
    speeds : tuple of float
        Peak speeds of the obstacle [m/s], > 0 (one row of the map each).
    offsets : tuple of float
        Abscissae ``o`` of the obstacle's approach [m] (one column each).
    links : tuple of int
        The links the obstacle constrains (1-based, as ``obstacles.links``); empty: links 1
        and 2 of a planar arm, every link of a spatial one.
    radius : float
        Obstacle radius [m], > 0.
    amplitude : float
        Amplitude of the bounce of eq. (49) [m], > 0.
    depth : float
        How far below links 1-2 of ``q_ref`` the obstacle's deepest point lies [m].
    duration : float
        Simulated time per cell [s], > 0.
    track_from : float
        Time after which the tracking error is judged [s].
    lost_m : float
        ``max |x - x_m|`` above which tracking is lost [m], > 0.
    log_period : float
        Period of the logged rows [s], > 0 (rounded to a multiple of the control period).
    baseline : str
        A law (``controller.name``) also run on every cell, beside the scene's; "" for none.
    """

    speeds: tuple = DEFAULT_SPEEDS
    offsets: tuple = DEFAULT_OFFSETS
    links: tuple = ()
    radius: float = 0.05
    amplitude: float = 0.2
    depth: float = 0.1
    duration: float = 12.0
    track_from: float = 3.0
    lost_m: float = 0.02
    log_period: float = 0.01
    baseline: str = DEFAULT_BASELINE

    def __post_init__(self):
        for name in ("speeds", "offsets"):
            if not getattr(self, name):
                raise ValueError(f"{name}: needs at least one value")
        if min(self.speeds) <= 0.0:
            raise ValueError(f"speeds: must be > 0 m/s; got {min(self.speeds):g}")
        for name in ("radius", "amplitude", "duration", "lost_m", "log_period"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0; got {getattr(self, name)}")


def link_height(sc, x: float) -> float:
    """``y`` [m] of links 1-2 of the working posture ``q_ref`` at abscissa ``x`` (nearest point if none).

    Parameters
    ----------
    sc : Scenario
        The base scenario (its link lengths, reference centre and ``criterion.k_q``).
    x : float
        Abscissa [m].

    Returns
    -------
    float
        Height of links 1-2 at ``x`` [m], or of their joint nearest to ``x`` when they do not
        span it.
    """
    from ..control.hscale import reference_configuration
    from ..robot.kinematics import link_points

    L = np.asarray(sc.robot.link_lengths, float)
    P = link_points(L, reference_configuration(L, sc.reference.center, sc.criterion.k_q or 1.0))[:3]
    for a, b in zip(P[:-1], P[1:]):
        if min(a[0], b[0]) <= x <= max(a[0], b[0]) and a[0] != b[0]:
            return float(a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]))
    return float(P[np.argmin(np.abs(P[:, 0] - x)), 1])


@ARM
def cell_overrides(spec: EnvelopeSpec, sc, speed: float, offset: float) -> list[str]:
    """The ``--set`` overrides of one cell of base scenario ``sc``.

    Parameters
    ----------
    sc : Scenario
        The base scenario (its arm and control period).
    speed : float
        Peak speed of the obstacle [m/s]; its frequency is ``speed / (pi amplitude)`` [Hz].
    offset : float
        Abscissa of the approach [m].

    Returns
    -------
    list of str
        ``obstacles=[...]``, ``simulation.duration`` and ``simulation.log_every`` items.
    """
    log_every = max(1, int(round(spec.log_period / sc.simulation.control_period)))
    timing = [f"simulation.duration={spec.duration!r}", f"simulation.log_every={log_every}"]
    if sc.robot.spatial:  # spheres onto points along the arm (offset: a fraction of its length)
        from .envelope_spatial import spatial_cell_obstacle

        return [spatial_cell_obstacle(spec, sc, speed, offset)] + timing
    f = speed / (math.pi * spec.amplitude)
    y0 = link_height(sc, offset) - spec.depth
    ob = (
        f"[{{motion='paper', position=[{offset!r},{y0!r}], amplitude={spec.amplitude!r}, frequency={f!r}, "
        f"radius={spec.radius!r}, links=[{','.join(str(li) for li in spec.links or (1, 2))}]}}]"
    )
    return [f"obstacles={ob}"] + timing


def _classify(out, spec: EnvelopeSpec) -> dict:
    met = out.metrics
    res = out.result
    t = res["t"]
    keep = t >= spec.track_from
    axes = ("x", "y", "z") if "z" in res.columns else ("x", "y")
    err = np.sqrt(sum((res[a] - res[f"{a}_m"]) ** 2 for a in axes))[keep]
    err = err[np.isfinite(err)]
    max_err = float(err.max()) if err.size else math.nan
    half = np.sqrt(sum((res[a] - res[f"{a}_m"]) ** 2 for a in axes))[t >= 0.5 * t[-1]]
    half = half[np.isfinite(half)]
    rms_model = float(np.sqrt(np.mean(half ** 2))) if half.size and out.status != "diverged" else math.nan
    n = res.scenario.robot.n
    dq = np.abs(res.data[:, 1 + n : 1 + 2 * n])
    dq = dq[np.isfinite(dq)]
    if out.status == "diverged":
        outcome = "diverged"
    elif met["collision"]:
        outcome = "collided"
    elif not (max_err <= spec.lost_m):
        outcome = "lost tracking"
    else:
        outcome = "avoided"
    rms2 = met.get("rms_error_second_half_m")
    return {
        "outcome": outcome,
        "status": out.status,
        "min_clearance_mm": 1e3 * met["min_clearance_m"],
        "max_model_error_mm": 1e3 * max_err,
        "rms_model_error_second_half_mm": 1e3 * rms_model,
        "rms_error_second_half_mm": math.nan if rms2 is None else 1e3 * rms2,
        "max_joint_speed_rad_s": float(dq.max()) if dq.size else math.nan,
        "t_end_s": met["t_end"],
    }


@ARM
def run_envelope(
    scene: str,
    overrides: Sequence[str] = (),
    spec: EnvelopeSpec = EnvelopeSpec(),
    *,
    workers: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    executor=None,
) -> list[dict]:
    """Run the map; one row (keys :data:`COLUMNS`) per (speed, offset), speeds outermost.

    Parameters
    ----------
    scene : str
        A built-in scenario name or a TOML path.
    overrides : sequence of str
        ``--set`` items applied to the scene before each cell's own.
    progress : callable or None
        ``progress(done, total)`` over the ``2 len(speeds) len(offsets)`` runs (3 with a
        baseline: the cell again with ``controller.name = spec.baseline``).
    executor : dask.distributed.Client, optional
        Run on this Dask cluster (``None``: the process pool).

    Returns
    -------
    list of dict
        One row per cell, keys :data:`COLUMNS` (clearances and errors in mm, speeds in m/s
        and rad/s, times in s).

    Raises
    ------
    avsc.scenario.ScenarioError
        If a cell cannot be loaded (for instance the obstacle overlaps the arm at t = 0).
    """
    base = load_scenario(scene, list(overrides))
    cells, scenarios = [], []
    for v in spec.speeds:
        for o in spec.offsets:
            ov = list(overrides) + cell_overrides(spec, base, v, o)
            cells.append((v, o))
            try:
                scenarios.append(load_scenario(scene, ov))
            except ScenarioError as exc:
                raise ScenarioError(f"envelope cell speed {v:g} m/s, offset {o:g} m: {exc}") from None
            scenarios.append(load_scenario(scene, ov + list(NO_TERM)))
            if spec.baseline:
                scenarios.append(load_scenario(scene, ov + [f"controller.name={spec.baseline!r}"]))
    outs = simulate_many(scenarios, workers=workers, keep=True, progress=progress, executor=executor)
    per = 3 if spec.baseline else 2
    rows = []
    for i, (v, o) in enumerate(cells):
        row = {"speed_m_s": v, "offset_m": o}
        row.update(_classify(outs[per * i], spec))
        free = _classify(outs[per * i + 1], spec)
        row["no_term_outcome"] = free["outcome"]
        row["no_term_min_clearance_mm"] = free["min_clearance_mm"]
        base = _classify(outs[per * i + 2], spec) if spec.baseline else None
        row["baseline_outcome"] = base["outcome"] if base else ""
        row["baseline_min_clearance_mm"] = base["min_clearance_mm"] if base else math.nan
        row["baseline_max_model_error_mm"] = base["max_model_error_mm"] if base else math.nan
        rows.append(row)
    return rows


def outcome_counts(rows: Sequence[dict], key: str = "outcome") -> dict:
    """How many cells had each outcome (:data:`avsc.results.outcomes.OUTCOMES`, in that order).

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`run_envelope`.
    key : str
        ``"outcome"`` (the scene's law) or ``"baseline_outcome"``.

    Returns
    -------
    dict
        Outcome -> number of cells.
    """
    return {oc: sum(r[key] == oc for r in rows) for oc in OUTCOMES}


def write_csv(path: Path, rows: Sequence[dict]) -> None:
    """One line per cell, columns :data:`COLUMNS`.

    Parameters
    ----------
    path : Path
        The CSV file (overwritten).
    rows : sequence of dict
        The rows of :func:`run_envelope`; floats written with 6 significant digits.
    """
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})


@ARM
def report_section(scene: str, spec: EnvelopeSpec, rows: Sequence[dict], period: float,
                   spatial: bool = False) -> str:
    """A markdown section: the counts of each outcome and the fastest obstacle avoided at each offset.

    Parameters
    ----------
    scene : str
        The scene's name, for the heading.
    rows : sequence of dict
        The rows of :func:`run_envelope`.
    period : float
        The control period [s], for the heading.
    spatial : bool
        Whether the arm is spatial (offsets are fractions of its length).

    Returns
    -------
    str
        The markdown text, ending with a newline.
    """
    where = ("down to {d:g} m below links 1-2 of the working posture at x = offset" if not spatial else
             "along the normal of the arm through the point at that fraction of its length (at q0), {d:g} m "
             "beyond it").format(d=spec.depth)
    links = f"links {list(spec.links)}" if spec.links else ("every link" if spatial else "links [1, 2]")
    base = spec.baseline
    lines = [
        f"## Envelope of the law: `{scene}` at T = {period * 1e3:g} ms",
        "",
        f"One obstacle of radius {spec.radius:g} m, constrained on {links}, bouncing (eq. 49, "
        f"amplitude {spec.amplitude:g} m) {where}; speed is its peak speed; {spec.duration:g} s per cell. "
        f"Lost tracking: max |x - x_m| > {spec.lost_m * 1e3:g} mm after {spec.track_from:g} s."
        + (f" The baseline `{base}` runs every cell too." if base else ""),
        "",
        "| outcome | cells | of which the no-term run collides |" + (f" baseline `{base}` |" if base else ""),
        "|---|---|---|" + ("---|" if base else ""),
    ]
    for oc in OUTCOMES:
        sel = [r for r in rows if r["outcome"] == oc]
        tail = f" {sum(r['baseline_outcome'] == oc for r in rows)} |" if base else ""
        lines.append(f"| {oc} | {len(sel)} | {sum(r['no_term_outcome'] == 'collided' for r in sel)} |{tail}")
    avoided = [r["rms_model_error_second_half_mm"] for r in rows if r["outcome"] == "avoided"]
    if avoided:
        lines += ["", f"The avoided cells track the reference model to at most {max(avoided):.2f} mm RMS over "
                      f"the second half (median {float(np.median(avoided)):.2f} mm); "
                      f"{sum(v <= 3.0 for v in avoided)} of {len(avoided)} within 3 mm."]
    lines += ["", "| offset [m] | fastest avoided [m/s] | no-term run collides at |", "|---|---|---|"]
    for o in spec.offsets:
        sel = [r for r in rows if r["offset_m"] == o]
        ok = [r["speed_m_s"] for r in sel if r["outcome"] == "avoided"]
        hit = [f"{r['speed_m_s']:g}" for r in sel if r["no_term_outcome"] == "collided"]
        lines.append(f"| {o:g} | {max(ok):g} | {', '.join(hit) or 'none'} |" if ok else f"| {o:g} | none | {', '.join(hit) or 'none'} |")
    return "\n".join(lines) + "\n"
