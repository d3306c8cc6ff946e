"""``report.html``: one self-contained page for a run folder or a compare folder.

Everything is embedded (images as ``data:`` URIs, the style inline), so the page needs no
network and no other file; it can be mailed or archived alone.

* A **run folder** (``avsc run``) gives: the status, the metrics table of ``metrics.json``,
  every figure of :data:`avsc.views.plots.RUN_FIGURES` (rendered from the saved run if missing),
  any other ``*.png`` in the folder, the animation ``animation.gif`` when present
  (``avsc animate``), and the resolved scenario's parameters from ``scenario.toml``.
* A **compare folder** (``avsc compare``: ``comparison.csv``, overlay figures at the top
  level, one run folder per controller) gives: the comparison table, every overlay figure
  present, the parameters that differ between the runs, the common scenario, and one
  section per run with its headline metrics, its Fig. 7 and a link to its own report.

Like :mod:`avsc.views.plots` this module reads saved files only (never :mod:`avsc.sim.simulate`).
"""
# The run page and the compare page share one style and one set of tables (views/page.py);
# the figures themselves are drawn in plots.py.
from __future__ import annotations

import csv
import json
import math
import re
import sys
from pathlib import Path
from typing import Any, Iterable

from .page import _data_uri, _esc, _exact, _figure, _fmt, _page, _table, _write_atomic

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPORT_NAME = "report.html"

COMPARE_FIGURES = {
    "fig11_x_time": "Fig. 11: x against time, every controller",
    "fig12_y_time": "Fig. 12: y against time, every controller",
    "fig13_clearance_link1": "Fig. 13: clearance between the obstacle and link 1",
    "z_time": "z against time, every controller",
    "clearance_nearest": "Clearance of the nearest link from the obstacles, every controller",
    "tracking_error": "Tracking error against time, every controller",
    "torques": "Joint torques, every controller",
}
"""Overlay figures of a compare folder, in the order shown."""

_SKIP_PNG = {"animation_frame"}

_UNITS = {
    "control_energy": "N² m² s",
    "torque_variation_per_s": "N m/s",
    "peak_torque": "N m",
    "t_end": "s",
}

def _metric_value(key: str, v: Any) -> str:
    """A metric with its unit; lengths ``*_m`` are shown in mm."""
    if key.endswith("_m") and not isinstance(v, bool):
        if isinstance(v, list):
            return "[" + ", ".join(_fmt(None if x is None else x * 1e3) for x in v) + "] mm"
        if isinstance(v, (int, float)):
            return f"{_fmt(float(v) * 1e3)} mm"
    unit = _UNITS.get(key)
    return _fmt(v) + (f" {unit}" if unit else "")


def _metric_label(key: str) -> str:
    """A metric's name as shown: lengths ``*_m`` are shown in mm, so the ``_m`` goes."""
    return key[:-2] if key.endswith("_m") else key


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}


def _read_scenario(folder: Path) -> dict:
    p = folder / "scenario.toml"
    return tomllib.loads(p.read_text(encoding="utf-8")) if p.is_file() else {}


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    """``{"robot.q0": [...], "obstacles.0.radius": 0.05, ...}``."""
    out: dict[str, Any] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
    elif isinstance(d, list) and d and all(isinstance(x, dict) for x in d):
        for i, v in enumerate(d):
            out.update(_flatten(v, f"{prefix}{i}."))
    else:
        out[prefix[:-1]] = d
    return out


def _status_text(met: dict) -> str:
    """The status and its message as plain text (for a table cell)."""
    st = met.get("status", "unknown")
    return st + (f" ({met['message']})" if met.get("message") else "")


def _status(met: dict) -> str:
    st = met.get("status", "unknown")
    cls = "ok" if st == "ok" else "bad"
    msg = f" ({_esc(met['message'])})" if met.get("message") else ""
    return f'<span class="{cls}">{_esc(st)}</span>{msg}'


# --- sections -----------------------------------------------------------------------


_UNIT = re.compile(r"\[([^\]]*[A-Za-z\u00b0][^\]]*)\]")


def scenario_units() -> dict[str, str]:
    """``"section.key"`` -> unit, read from the first ``[...]`` of each field's docstring in the
    scenario schema (``"name"`` for top-level keys); keys without a unit are absent."""
    from ..scenario import Scenario

    out: dict[str, str] = {}

    def walk(model, prefix: str) -> None:
        for key, field in model.model_fields.items():
            sub = field.annotation
            args = getattr(sub, "__args__", ())
            inner = args[0] if args and isinstance(args[0], type) else sub
            if isinstance(inner, type) and hasattr(inner, "model_fields"):
                walk(inner, f"{prefix}{key}.")
                continue
            m = _UNIT.search(field.description or "")
            if m and m.group(1).strip() not in ("-", ""):
                out[f"{prefix}{key}"] = m.group(1).strip()

    walk(Scenario, "")
    return out


def _scenario_section(sc: dict, title: str = "Scenario parameters", toml_text: str = "") -> list[str]:
    """The resolved scenario: one table per section (key, value, unit), and the TOML text folded."""
    out = [f"<h2>{_esc(title)}</h2>"]
    if not sc:
        return out + ["<p>No <code>scenario.toml</code>.</p>"]
    units = scenario_units()

    def rows(prefix: str, items: dict):
        return ((k, _exact(v), units.get(prefix + k, "")) for k, v in items.items())

    top = {k: v for k, v in sc.items() if not isinstance(v, (dict, list))}
    if top:
        out.append(_table(rows("", top), ("key", "value", "unit")))
    out.append('<div class="params">')
    for sec, val in sc.items():
        if isinstance(val, dict):
            out.append(f"<div><h3>[{_esc(sec)}]</h3>" + _table(rows(f"{sec}.", val), ("key", "value", "unit")) + "</div>")
        elif isinstance(val, list) and all(isinstance(x, dict) for x in val):
            for i, item in enumerate(val):
                out.append(
                    f"<div><h3>[[{_esc(sec)}]] {i}</h3>"
                    + _table(rows(f"{sec}.", item), ("key", "value", "unit"))
                    + "</div>"
                )
    out.append("</div>")
    if toml_text:
        out.append(
            "<details><summary><code>scenario.toml</code> (re-run it with <code>avsc run</code>)</summary>"
            f"<pre>{_esc(toml_text)}</pre></details>"
        )
    return out


def _metrics_section(met: dict) -> list[str]:
    out = ["<h2>Metrics</h2>"]
    if not met:
        return out + ["<p>No <code>metrics.json</code>.</p>"]
    rows = []
    for k, v in met.items():
        if k in ("status", "message"):
            continue
        if isinstance(v, dict):  # the faults summary: one row per entry
            rows += [(f"{k}.{_metric_label(kk)}", _metric_value(kk, vv)) for kk, vv in v.items()]
        else:
            rows.append((_metric_label(k), _metric_value(k, v)))
    return out + [_table(rows, ("metric", "value"))]


HEADLINE = ("rms_error_second_half_m", "max_error_second_half_m", "min_clearance_m", "collision",
            "first_contact_time_s", "first_contact_depth_m", "saturated_fraction_after_settle")
"""The metrics shown first, above the figures and the full table."""


def _headline_section(folder: Path, met: dict) -> list[str]:
    """Status, the error over the second half, the clearance and Fig. 7, before anything else."""
    rows = [("status", _status_text(met))]
    rows += [(_metric_label(k), _metric_value(k, met[k])) for k in HEADLINE if k in met]
    out = ['<div class="headline">' + _table(rows, ("headline", "value")) + "</div>"]
    for stem, cap, w in _HEADLINE_FIGURES:
        if (folder / f"{stem}.png").is_file():
            out.append(_figure(folder / f"{stem}.png", cap, width=w))
    return out


_HEADLINE_FIGURES = (
    ("fig07_path", "Fig. 7: the end-effector path against the desired one", 560),
    ("spatial_headline", "The end-effector path in the plane of the desired one, and the arm's clearance", 760),
    ("spatial_arm", "The arm at the start, at its closest approach to a sphere and at the end", 520),
)
"""Figures shown with the headline (planar runs: Fig. 7; spatial runs: the headline and the arm)."""


def _run_figures(folder: Path, sc: dict) -> list[str]:
    from .plots import RUN_FIGURES

    circle = sc.get("reference", {}).get("path") == "circle"
    out = ["<h2>Figures</h2>"]
    shown = {stem for stem, _, _ in _HEADLINE_FIGURES if (folder / f"{stem}.png").is_file()}  # in the headline
    for stem, spec in RUN_FIGURES.items():
        if stem in shown:
            continue
        p = folder / f"{stem}.png"
        if p.is_file():
            cap = spec.caption
            if stem == "fig07_path" and circle:
                cap += " (the paper's Fig. 14: a second trajectory)"
            out.append(_figure(p, cap))
            shown.add(stem)
    for p in sorted(folder.glob("*.png")):
        if p.stem not in shown and p.stem not in _SKIP_PNG:
            out.append(_figure(p, p.stem.replace("_", " ")))
            shown.add(p.stem)
    if not shown:
        out.append("<p>No figures (the run was written with <code>--no-figures</code>).</p>")
    return out


VIDEO_EMBED_LIMIT = 12_000_000
"""Largest video [bytes] embedded in the page; a larger one is linked (it sits next to the page)."""


def _animation_section(folder: Path) -> list[str]:
    """The 2-D animation (``avsc animate``) and the 3-D MuJoCo view (``--engine mujoco``), embedded."""
    out = []
    gif = folder / "animation.gif"
    if gif.is_file():
        out += [
            f'<figure><img src="{_data_uri(gif, "image/gif")}" alt="animation of the arm">'
            "<figcaption>The arm, the obstacle (a disc of its true radius), the desired path and the "
            "traced path; plays in real time. <code>animation.gif</code></figcaption></figure>",
        ]
        if (folder / "animation.mp4").is_file():
            out.append('<p>The same as video: <a href="animation.mp4"><code>animation.mp4</code></a> (next to this page).</p>')
    cap3d = "The 3-D view rendered by MuJoCo: the arm's capsules, the obstacles and the path."
    mp4, gif3d = folder / "animation_mujoco.mp4", folder / "animation_mujoco.gif"
    if mp4.is_file():
        if mp4.stat().st_size <= VIDEO_EMBED_LIMIT:
            out.append(
                f'<figure><video controls loop muted src="{_data_uri(mp4, "video/mp4")}" width="640"></video>'
                f"<figcaption>{cap3d} <code>{mp4.name}</code></figcaption></figure>"
            )
        else:
            out.append(f'<p>{cap3d} <a href="{mp4.name}"><code>{mp4.name}</code></a> (next to this page; '
                       f"{mp4.stat().st_size / 1e6:.1f} MB, too large to embed).</p>")
    elif gif3d.is_file():
        out.append(
            f'<figure><img src="{_data_uri(gif3d, "image/gif")}" alt="3-D view of the arm">'
            f"<figcaption>{cap3d} <code>{gif3d.name}</code></figcaption></figure>"
        )
    return (["<h2>Animation</h2>"] + out) if out else []


# --- pages --------------------------------------------------------------------------


def is_run_folder(folder: Path) -> bool:
    """A folder written by ``avsc run``.

    Parameters
    ----------
    folder : Path
        A folder.
    """
    return (Path(folder) / "trajectory.csv").is_file() and (Path(folder) / "scenario.toml").is_file()


def is_compare_folder(folder: Path) -> bool:
    """A folder written by ``avsc compare`` (``comparison.csv`` or run folders inside).

    Parameters
    ----------
    folder : Path
        A folder.
    """
    folder = Path(folder)
    if (folder / "comparison.csv").is_file():
        return True
    return folder.is_dir() and any(is_run_folder(p) for p in folder.iterdir() if p.is_dir())


def _ensure_run_figures(folder: Path) -> None:
    """Render the figures of :data:`~avsc.views.plots.RUN_FIGURES` that the folder lacks (from the saved run)."""
    from .plots import RUN_FIGURES, save_run_figures
    from ..results.result import load_run

    if _read_scenario(folder).get("robot", {}).get("model", "planar") != "planar":
        from .spatial_plots import SPATIAL_FIGURES, save_spatial_figures  # a spatial arm's run has its own

        lack = [s for s in SPATIAL_FIGURES if not (folder / f"{s}.png").is_file()]
        if lack:
            res = load_run(folder)
            if res.scenario.robot.spatial and len(res.t) > 1:
                save_spatial_figures(res, folder, stems=lack)
        return
    missing = [s for s in RUN_FIGURES if not (folder / f"{s}.png").is_file()]
    if missing:
        res = load_run(folder)
        if len(res.t) > 1:
            save_run_figures(res, folder, stems=missing)


def run_report_html(folder: Path) -> str:
    """The report page of a run folder (see the module docstring).

    Parameters
    ----------
    folder : Path
        A run folder.
    """
    folder = Path(folder)
    sc = _read_scenario(folder)
    met = _read_json(folder / "metrics.json")
    name = sc.get("name", folder.name)
    ctrl = sc.get("controller", {}).get("name", "")
    body = [
        f"<h1>avsc run: {_esc(name)}</h1>",
        f"<p>{_esc(sc.get('description', ''))}</p>",
        f"<p>Controller <code>{_esc(ctrl)}</code> · status {_status(met)} · "
        f"simulated {_fmt(met.get('t_end'))} s of {_fmt(sc.get('simulation', {}).get('duration'))} s.</p>",
    ]
    body += _headline_section(folder, met)
    body += _metrics_section(met)
    body += _run_figures(folder, sc)
    body += _animation_section(folder)
    toml_path = folder / "scenario.toml"
    body += _scenario_section(sc, toml_text=toml_path.read_text(encoding="utf-8") if toml_path.is_file() else "")
    body.append("<p><small>Written by <code>avsc</code> from the saved run folder.</small></p>")
    return _page(f"avsc run: {name}", body)


def _comparison_table(folder: Path) -> list[str]:
    out = ["<h2>Comparison</h2>"]
    csv_path = folder / "comparison.csv"
    md_path = folder / "comparison.md"
    if csv_path.is_file():
        with open(csv_path, encoding="utf-8", newline="") as fh:
            rows = list(csv.reader(fh))
        if rows:
            # lengths in mm, as in comparison.md and the run pages
            mm = [h.endswith("_m") for h in rows[0]]
            header = [f"{_metric_label(h)} [mm]" if is_mm else h for h, is_mm in zip(rows[0], mm)]
            body = [[_fmt_cell(c, 1e3 if is_mm else 1.0) for c, is_mm in zip(r, mm)] for r in rows[1:]]
            out.append(_table(body, header))
    elif md_path.is_file():
        out.append(f"<pre>{_esc(md_path.read_text(encoding='utf-8'))}</pre>")
    else:
        out.append("<p>No <code>comparison.csv</code>.</p>")
    return out


def _fmt_cell(c: str, scale: float = 1.0) -> str:
    try:
        v = float(c)
    except ValueError:
        return c
    return _fmt(v * scale) if math.isfinite(v) and not c.strip().isdigit() else c


def compare_report_html(folder: Path, title: str | None = None) -> str:
    """The report page of a compare folder (see the module docstring).

    Each run's own ``report.html`` is written first if it is missing, so that the links work.
    ``title`` names the study in the heading (default: the folder's name); a study written
    into a temporary folder passes the name of its final folder.

    Parameters
    ----------
    folder : Path
        A compare folder.
    title : str, optional
        The study's name in the title and heading.
    """
    folder = Path(folder)
    title = folder.name if title is None else title
    runs = sorted(p for p in folder.iterdir() if p.is_dir() and is_run_folder(p))
    body = [f"<h1>avsc compare: {_esc(title)}</h1>"]
    scs = {p.name: _read_scenario(p) for p in runs}
    if runs:
        first = scs[runs[0].name]
        body.append(f"<p>{_esc(first.get('description', ''))}</p>")
        body.append(f"<p>{len(runs)} runs: " + ", ".join(f"<code>{_esc(p.name)}</code>" for p in runs) + ".</p>")
    body += _comparison_table(folder)
    figs = []
    for stem, cap in COMPARE_FIGURES.items():
        p = folder / f"{stem}.png"
        if p.is_file():
            figs.append(_figure(p, cap))
    for p in sorted(folder.glob("*.png")):
        if p.stem not in COMPARE_FIGURES and p.stem not in _SKIP_PNG:
            figs.append(_figure(p, p.stem.replace("_", " ")))
    body += ["<h2>Overlay figures</h2>"] + (figs or ["<p>No overlay figures.</p>"])
    if runs:
        flat = {k: _flatten(v) for k, v in scs.items()}
        keys = sorted(set().union(*flat.values()))
        differ = [k for k in keys if len({json.dumps(f.get(k), sort_keys=True) for f in flat.values()}) > 1]
        body.append("<h2>Parameters that differ between the runs</h2>")
        if differ:
            body.append(_table([[k] + [_fmt(flat[r.name].get(k)) for r in runs] for k in differ],
                               ["key"] + [r.name for r in runs]))
        else:
            body.append("<p>None.</p>")
        body.append("<h2>Runs</h2>")
        for p in runs:
            met = _read_json(p / "metrics.json")
            if not (p / REPORT_NAME).is_file():
                write_report(p, render_missing=False)
            body.append(f'<h3 id="run-{_esc(p.name)}">{_esc(p.name)}</h3>')
            body.append(
                f"<p>Controller <code>{_esc(scs[p.name].get('controller', {}).get('name', ''))}</code> · "
                f"status {_status(met)} · RMS error (second half) "
                f"{_metric_value('rms_error_second_half_m', met.get('rms_error_second_half_m'))} · "
                f"min clearance {_metric_value('min_clearance_m', met.get('min_clearance_m'))} · "
                f"collision {_fmt(met.get('collision'))} · "
                f'<a href="{_esc(p.name)}/{REPORT_NAME}">full report</a></p>'
            )
            f7 = p / "fig07_path.png"
            if f7.is_file():
                body.append(_figure(f7, f"{p.name}: end-effector path", width=420))
        body += _scenario_section(scs[runs[0].name], f"Scenario parameters (run {runs[0].name})")
    body.append("<p><small>Written by <code>avsc</code> from the saved compare folder.</small></p>")
    return _page(f"avsc compare: {title}", body)


def write_report(folder: str | Path, *, render_missing: bool = True, title: str | None = None) -> Path:
    """Write ``folder/report.html`` for a run folder or a compare folder.

    Parameters
    ----------
    folder : str or Path
        A run folder (``avsc run``) or a compare folder (``avsc compare``).
    render_missing : bool
        For a run folder, first render any per-run figure it lacks, from the saved run
        (no simulation).
    title : str, optional
        The name a compare report shows in its title and heading (default: the folder's
        name). A study that writes into a temporary folder passes its final folder's name.

    Returns
    -------
    Path
        The report, written to a temporary name and renamed into place.

    Raises
    ------
    FileNotFoundError
        If ``folder`` is neither kind of folder.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder")
    if is_run_folder(folder):
        if render_missing:
            _ensure_run_figures(folder)
        text = run_report_html(folder)
    elif is_compare_folder(folder):
        text = compare_report_html(folder, title)
    else:
        raise FileNotFoundError(
            f"{folder}: neither a run folder (no trajectory.csv and scenario.toml) "
            "nor a compare folder (no comparison.csv, no run folders inside)"
        )
    return _write_atomic(folder / REPORT_NAME, text)
