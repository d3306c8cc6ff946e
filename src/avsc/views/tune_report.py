"""The figures and ``report.html`` of a tuning folder (:mod:`avsc.studies.tune_output`)."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from .plots import STYLE, save_figure
from .plots_compare import plot_tracking_error
from .page import _esc, _figure, _fmt, _page, _table, _write_atomic
from .tune_plot import plot_history, plot_param_scores, plot_plants
from .._glossary import VIEWS


def write_figures(folder: Path, result, ev: dict) -> dict[str, Path]:
    """``history.png``, ``params.png``, ``default_vs_tuned.png`` and, with robust plants, ``plants.png``.

    ``result`` is the study's :class:`~avsc.studies.tune.TuneResult` (read only: a view never
    imports the study); ``ev`` the evaluation of the default and tuned gains.

    Parameters
    ----------
    folder : Path
        The tuning folder the PNG files are written into.
    result : TuneResult
        The finished study (trials table, space).
    ev : dict
        What :func:`avsc.studies.tune_output.evaluate` returned (the nominal runs with their
        results, and the robust plants' rows).

    Returns
    -------
    dict
        ``stem: path`` of every figure written.
    """
    figs = {}
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4))
        plot_history(result, ax=ax)
        figs["history"] = save_figure(fig, folder, "history", ("png",))[0]

        fig = plt.figure(figsize=(12, 3 * -(-len(result.space) // 3)))
        axes = fig.subplots(-(-len(result.space) // 3), min(3, len(result.space)), squeeze=False)
        plot_param_scores(result, axes=axes)
        figs["params"] = save_figure(fig, folder, "params", ("png",))[0]

        fig, ax = plt.subplots(figsize=(8, 4))
        runs = [("default gains", ev["default"].result), ("tuned gains", ev["tuned"].result)]
        plot_tracking_error(runs, ax=ax)
        figs["default_vs_tuned"] = save_figure(fig, folder, "default_vs_tuned", ("png",))[0]

        if ev["plants"]:
            fig, ax = plt.subplots(figsize=(6.4, 4))
            plot_plants([p["default_rms_2nd_half_m"] * 1e3 for p in ev["plants"]],
                        [p["tuned_rms_2nd_half_m"] * 1e3 for p in ev["plants"]], ax=ax)
            figs["plants"] = save_figure(fig, folder, "plants", ("png",))[0]
    return figs


def _mm(v) -> str:
    return "n/a" if v is None else f"{_fmt(float(v) * 1e3)} mm"


@VIEWS
def write_figures_and_report(folder: Path, result, ev: dict, info: dict, tuned_text: str, *,
                             figures: bool = True, report: bool = True) -> Path | None:
    """Draw the figures (``figures``) and write ``report.html`` (``report``) into ``folder``.

    Returns the report's path, or None when ``report`` is False.  A report without figures
    shows the tables only.

    Parameters
    ----------
    folder : Path
        The tuning folder.
    result : TuneResult
        The finished study.
    ev : dict
        What :func:`avsc.studies.tune_output.evaluate` returned.
    info : dict
        The contents of ``tune.json`` (trial counts, wall time [s], objective, nominal
        metrics of the default and tuned gains, ...).
    tuned_text : str
        The text of ``tuned.toml``, shown in the report.
    figures : bool
        Draw the figures (:func:`write_figures`).
    """
    figs = write_figures(folder, result, ev) if figures else {}
    if not report:
        return None

    def fig(stem: str, caption: str) -> str:
        return _figure(figs[stem], caption) if stem in figs else ""

    d, t = info["default_nominal"], info["tuned_nominal"]
    rows = [
        ["RMS error, 2nd half", _mm(d["rms_error_second_half_m"]), _mm(t["rms_error_second_half_m"])],
        ["max error, 2nd half", _mm(d["max_error_second_half_m"]), _mm(t["max_error_second_half_m"])],
        ["min clearance", _mm(d["min_clearance_m"]), _mm(t["min_clearance_m"])],
        ["collision", _fmt(d["collision"]), _fmt(t["collision"])],
        ["chattering (torque variation)", f"{_fmt(d['torque_variation_per_s'])} N m/s",
         f"{_fmt(t['torque_variation_per_s'])} N m/s"],
        ["peak torque", f"{_fmt(d['peak_torque'])} N m", f"{_fmt(t['peak_torque'])} N m"],
        ["status", d["status"], t["status"]],
    ]
    w = info["objective"] or {}
    body = [
        f"<h1>Gain tuning: {_esc(result.base.name)}</h1>",
        f"<p>Study <code>{_esc(result.study_name)}</code>: {info['trials_in_study']} trials "
        f"({info['new_trials']} in this call, {info['wall_time_s']:.1f} s wall). Best: trial {result.best_trial}, "
        f"score {_mm(result.best_value)}. <code>avsc run tuned.toml</code> reproduces it "
        f"{'bit for bit' if info['tuned_toml_reproduces_best_trial'] else '<b>NOT</b> exactly'}.</p>",
        f"<p>Score = RMS error over the second half + {_fmt(w.get('chatter'))} m s/(N m) x chattering + "
        f"{_fmt(w.get('peak'))} m/(N m) x peak torque; a failed run (collision, divergence, torque limit) "
        f"scores {_fmt(w.get('penalty'))} m + its RMS error (at most 1 m).</p>",
        "<h2>Default gains beside the tuned ones (nominal plant)</h2>",
        _table(rows, ["", "default gains", "tuned gains"]),
        fig("default_vs_tuned", "Tracking error, default and tuned gains"),
    ]
    if ev["plants"]:
        pw = info["plants_worst"]
        body += [
            f"<h2>{len(ev['plants'])} perturbed plants</h2>",
            f"<p>Worst RMS error over the second half: default {_mm(pw['default_rms_2nd_half_m'])}, "
            f"tuned {_mm(pw['tuned_rms_2nd_half_m'])}; worst score: default {_mm(pw['default_score_m'])}, "
            f"tuned {_mm(pw['tuned_score_m'])}.</p>",
            _table([[p["plant"], _mm(p["default_rms_2nd_half_m"]), _mm(p["tuned_rms_2nd_half_m"]),
                     _fmt(p["default_collision"]), _fmt(p["tuned_collision"])] for p in ev["plants"]],
                   ["plant", "default RMS 2nd half", "tuned RMS 2nd half", "default collision", "tuned collision"]),
            fig("plants", "Default and tuned gains on every plant"),
        ]
    body += [
        "<h2>The study</h2>",
        fig("history", "Each trial's score and the best so far"),
        fig("params", "Each gain against the score (ringed: the best trial; x: failed trials)"),
        "<h2>tuned.toml</h2>",
        f"<pre>{_esc(tuned_text)}</pre>",
        f"<p>CPU: {_esc(info['cpu'])}</p>",
    ]
    return _write_atomic(Path(folder) / "report.html", _page(f"avsc tune {result.base.name}", body))
