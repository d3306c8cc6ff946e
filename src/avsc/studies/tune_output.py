"""The folder of ``avsc tune``, written atomically (:func:`avsc.results.result.atomic_folder`).

=================  ===========================================================================
file               what it holds
=================  ===========================================================================
``tuned.toml``     a scenario that ``extends`` the input and sets only the best gains (and the
                   ``--set`` keys); ``avsc run tuned.toml`` reproduces the best trial bit for bit
``scenario.toml``  the same, fully resolved
``trials.csv``     one row per trial: number, state, score, failure, gains, metrics
``study.journal``  a copy of the Optuna journal (``JournalFileBackend``) at the end
``tune.json``      the request, the best trial, the default against the tuned gains, the CPU
``plants.csv``     with ``--robust``: each plant, and the default and tuned gains on it
``*.png``          ``history``, ``params``, ``default_vs_tuned`` and (robust) ``plants``
``report.html``    all of it on one page
=================  ===========================================================================
"""
from __future__ import annotations

import copy
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any, Optional, Sequence

from .batch import default_workers, simulate_many
from ..results.result import atomic_folder
from ..scenario import load_scenario
from .sweep import to_csv
from .tune import SUMMARY_KEYS, TuneResult, _candidate
from .tune_space import run_score
from .._glossary import ARM


def tuned_toml(result: TuneResult, extends: Optional[str] = None, fixed: Optional[Sequence[str]] = None) -> str:
    """A scenario that ``extends`` the input and sets only the best gains (and the fixed ``--set`` keys).

    Every touched field is written whole from the best scenario (an indexed key such as
    ``controller.alpha.3`` writes the whole ``alpha``; ``obstacles.*`` the whole list).

    Parameters
    ----------
    result : TuneResult
        The finished study (the base and best scenarios, the space, the best trial, the fixed
        items and the input as given).
    extends : str, optional
        What the written scenario extends (a built-in name or a path).  Default: the scenario
        as given to :func:`avsc.tune` (``result.source``), when it was a name or a path.
    fixed : sequence of str, optional
        The ``--set`` items (``KEY=VALUE``) the study kept fixed; their keys are written too.
        Default: the study's own (``result.fixed``).

    Returns
    -------
    str
        The TOML text of ``tuned.toml``.

    Raises
    ------
    ValueError
        With no ``extends`` for a study of a :class:`~avsc.scenario.Scenario` object, which has
        no name or path to extend.
    """
    import tomli_w

    if extends is None:
        extends = result.source
        if extends is None:
            raise ValueError("extends: the study was given a Scenario, not a name or a path; "
                             "name what tuned.toml extends (a built-in name or a scenario file)")
    fixed = result.fixed if fixed is None else fixed

    best = result.best.model_dump(mode="python")
    data: dict[str, Any] = {"extends": extends}
    name = f"{result.base.name}-tuned"
    data["name"] = name if len(name) <= 100 else result.base.name
    data["description"] = (f"{result.base.name} with the gains of trial {result.best_trial} of study "
                           f"{result.study_name} (score {result.best_value:.6g} m)")
    keys = [p.key for p in result.space] + [item.partition("=")[0].strip() for item in fixed]
    for key in keys:
        parts = key.split(".")
        if parts[0] == "obstacles" or len(parts) == 1:
            data[parts[0]] = copy.deepcopy(best[parts[0]])
            continue
        data.setdefault(parts[0], {})[parts[1]] = copy.deepcopy(best[parts[0]][parts[1]])
    head = "# written by avsc tune: the input scenario with the best gains found; `avsc run` this file\n"
    return head + tomli_w.dumps(data)


def _same_run(a, b) -> bool:
    """Equal scenarios up to the name and description (which no run depends on)."""
    strip = {"name": "x", "description": ""}
    return a.model_copy(update=strip) == b.model_copy(update=strip)


def cpu_note() -> dict:
    """The machine's CPU situation during the study (cores usable, load averages)."""
    try:
        load = list(os.getloadavg())
    except OSError:  # pragma: no cover
        load = []
    return {"cores": default_workers(), "cpu_count": os.cpu_count(), "load_average_1_5_15min": load}


@ARM
def evaluate(result: TuneResult, tuned, workers: Optional[int], executor=None) -> dict:
    """Run the default and the tuned gains on the nominal plant (kept for figures) and on every robust plant.

    Parameters
    ----------
    result : TuneResult
        The finished study (base scenario, robust plants, weights).
    tuned : Scenario
        The scenario of ``tuned.toml``.

    Returns
    -------
    dict
        ``{"default": RunOutcome, "tuned": RunOutcome, "plants": [...]}``: the nominal runs
        (with their results) and, per robust plant, its ``--set`` items, both scores [m], both
        RMS errors over the second half [m] and both collision flags.
    """
    base, raw = result.base, result.base.model_dump(mode="python")
    tuned_raw = tuned.model_dump(mode="python")
    scs = []
    for items in result.plants:
        scs += [_candidate(raw, items, base.name), _candidate(tuned_raw, items, base.name)]
    workers = workers or default_workers()
    nominal = simulate_many([base, tuned], workers=min(workers, 2), keep=True, executor=executor)
    outs = simulate_many(scs, workers=min(workers, len(scs)), keep=False, executor=executor) if scs else []
    limited = bool(base.robot.torque_limits)
    ev = {"default": nominal[0], "tuned": nominal[1], "plants": []}
    for k in range(len(result.plants)):
        d, t = outs[2 * k], outs[2 * k + 1]
        ev["plants"].append({
            "plant": k + 1,
            "items": result.plants[k],
            "default_score": run_score(d.metrics, result.weights, limited)[0],
            "tuned_score": run_score(t.metrics, result.weights, limited)[0],
            "default_rms_2nd_half_m": d.metrics["rms_error_second_half_m"],
            "tuned_rms_2nd_half_m": t.metrics["rms_error_second_half_m"],
            "default_collision": d.metrics["collision"],
            "tuned_collision": t.metrics["collision"],
        })
    return ev


def reproduces(result: TuneResult, ev: dict) -> bool:
    """Whether the runs of ``tuned.toml`` give the best trial's stored numbers exactly.

    Parameters
    ----------
    result : TuneResult
        The finished study, with the best trial's stored row and plant scores.
    ev : dict
        What :func:`evaluate` returned.

    Returns
    -------
    bool
        With robust plants: the tuned plant scores equal the stored ones; otherwise every
        finite summary metric of the nominal tuned run equals the stored one (bit for bit).
    """
    row = next(r for r in result.rows if r[0] == result.best_trial)
    if result.plants:
        return [p["tuned_score"] for p in ev["plants"]] == list(result.best_plant_scores)
    stored = dict(zip(result.header, row))
    met = ev["tuned"].metrics
    return all(stored[k] == met[k] for k in SUMMARY_KEYS if not (isinstance(met[k], float) and math.isnan(met[k])))


def _summary(met: dict) -> dict:
    return {k: met[k] for k in SUMMARY_KEYS}


@ARM
def write_tune_folder(out: Path, result: TuneResult, *, extends: Optional[str], fixed: Optional[Sequence[str]] = None,
                      figures: bool = True, report: bool = True, workers: Optional[int] = None,
                      request: Optional[dict] = None, executor=None) -> dict:
    """Write the tuning folder ``out`` (module docstring); returns the contents of ``tune.json``.

    Parameters
    ----------
    out : Path
    result : TuneResult
    extends : str or None
        What ``tuned.toml`` extends, as given by the user (a built-in name or a path);
        None writes the base scenario as ``base.toml`` and extends that.
    fixed : sequence of str, optional
        The ``--set`` items (default: the study's own, ``result.fixed``).
    figures : bool
        Draw the study's figures (PNG).
    executor : dask.distributed.Client, optional
        Run the evaluation runs on this cluster (``None``: the process pool).
    workers : int, optional
    request : dict, optional
        The command line, stored in ``tune.json``.

    Raises
    ------
    RuntimeError
        If ``tuned.toml`` does not load back to the best trial's scenario (a bug, never expected).
    """
    out = Path(out)
    with atomic_folder(out) as tmp:
        if extends is None:
            (tmp / "base.toml").write_text(result.base.to_toml(), encoding="utf-8")
            ext = "base.toml"
        elif Path(extends).suffix == ".toml" or os.sep in extends or Path(extends).exists():
            ext = os.path.relpath(Path(extends).resolve(), out.resolve())
        else:
            ext = extends
        text = tuned_toml(result, ext, fixed)
        (tmp / "tuned.toml").write_text(text, encoding="utf-8")
        tuned = load_scenario(tmp / "tuned.toml")
        if not _same_run(tuned, result.best):
            raise RuntimeError("tuned.toml does not load back to the best trial's scenario")
        (tmp / "scenario.toml").write_text(tuned.to_toml(), encoding="utf-8")
        (tmp / "trials.csv").write_text(to_csv(result.header, result.rows), encoding="utf-8")
        if Path(result.journal).is_file():
            shutil.copyfile(result.journal, tmp / "study.journal")
        ev = evaluate(result, tuned, workers, executor)
        info = {
            "request": request or {},
            "study": result.study_name,
            "journal": result.journal,
            "trials_in_study": len(result.rows),
            "new_trials": result.new_trials,
            "wall_time_s": result.wall_time,
            "best_trial": result.best_trial,
            "best_score_m": result.best_value,
            "best_gains": result.best_params,
            "best_failure": next(r for r in result.trials if r["trial"] == result.best_trial)["failure"],
            "objective": result.config.get("weights"),
            "space": result.config.get("space"),
            "robust": result.config.get("robust"),
            "default_nominal": _summary(ev["default"].metrics),
            "tuned_nominal": _summary(ev["tuned"].metrics),
            "tuned_toml_reproduces_best_trial": reproduces(result, ev),
            "cpu": cpu_note(),
        }
        if ev["plants"]:
            info["plants_worst"] = {
                "default_score_m": max(p["default_score"] for p in ev["plants"]),
                "tuned_score_m": max(p["tuned_score"] for p in ev["plants"]),
                "default_rms_2nd_half_m": max(p["default_rms_2nd_half_m"] for p in ev["plants"]),
                "tuned_rms_2nd_half_m": max(p["tuned_rms_2nd_half_m"] for p in ev["plants"]),
            }
            head = ["plant", "items", "default_score", "tuned_score", "default_rms_2nd_half_m",
                    "tuned_rms_2nd_half_m", "default_collision", "tuned_collision"]
            rows = [[p[h] if h != "items" else " ".join(p["items"]) for h in head] for p in ev["plants"]]
            (tmp / "plants.csv").write_text(to_csv(head, rows), encoding="utf-8")
        (tmp / "tune.json").write_text(json.dumps(_json_safe(info), indent=2) + "\n", encoding="utf-8")
        if figures or report:
            from ..views.tune_report import write_figures_and_report

            write_figures_and_report(tmp, result, ev, info, text, figures=figures, report=report)
    return info


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj
