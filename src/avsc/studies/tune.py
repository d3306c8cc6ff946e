"""Gain tuning: an Optuna study of the law's gains, its candidates run through :func:`avsc.simulate_many`.

:func:`tune` asks the sampler (CMA-ES through ``cmaes`` by default, or TPE)
for a *batch* of candidates, builds their scenarios (the base scenario with
the candidate's gains; with ``robust``, one scenario per perturbed plant), runs
them all through :func:`~avsc.studies.batch.simulate_many` and tells the scores back
in the order asked.  The space, the objective and the plants are in
:mod:`avsc.studies.tune_space`.

* **Reproducible.** With a ``seed``, a study is a pure function of the seed
  and the batch size (default: the number of workers), because every run is a
  pure function of its scenario and the scores are told in order: one worker
  (batch 1) always gives the same study.
* **Resumable.** Every trial is written to an Optuna journal
  (``JournalStorage`` on a ``JournalFileBackend``) as it is told.  ``trials``
  is the study's budget of finished trials: running again with the same
  journal and study name carries on until the study holds that many, and
  several processes may share one study.  On Ctrl-C the trials of the
  unfinished batch are marked failed (they are not counted) and the finished
  ones stay.
* **First trial.** A new study starts with the base scenario's gains (clipped
  into the space); CMA-ES then starts from the centre of the space (in log
  scale for log keys) with a step of a sixth of its width.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 280 lines, which read as one piece.
from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

from ..scenario import Scenario, ScenarioError, apply_overrides, load_scenario, validate
from .tune_space import (
    Param,
    Robust,
    TuneError,
    Weights,
    aggregate,
    build_space,
    draw_plants,
    gain_items,
    run_score,
    start_point,
)

SAMPLERS = ("cmaes", "tpe")
SUMMARY_KEYS = ("rms_error_second_half_m", "max_error_second_half_m", "rms_error_m", "min_clearance_m",
                "collision", "torque_variation_per_s", "peak_torque", "status")
"""Metrics kept with every trial (for a robust trial: those of its worst plant)."""

TuneProgress = Callable[[float, int, float], None]


def _optuna():
    try:
        import optuna  # noqa: F401
        import cmaes  # noqa: F401
    except ImportError:
        raise TuneError("tuning needs optuna and cmaes: pip install 'avsc[tune]'") from None
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


@dataclass
class TuneResult:
    """What :func:`tune` returns.

    Attributes
    ----------
    best : Scenario
        The base scenario with the best trial's gains.
    best_params : dict
        The best trial's gains, by key.
    best_value : float
        Its score [m] (:mod:`avsc.studies.tune_space`).
    best_trial : int
        Its number in the study.
    header, rows : list
        The trials table: one row per trial of the study (``trials.csv``).
    base : Scenario
        The scenario tuned (input plus the fixed keys).
    space : list of Param
    robust : Robust
    weights : Weights
    plants : list of list of str
        The ``--set`` items of each robust plant (empty without ``robust``).
    study_name, journal : str
    wall_time : float
        Wall time of this call [s].
    new_trials : int
        Trials finished by this call.
    best_plant_scores : list of float
        The best trial's score on each plant (one entry without ``robust``).
    config : dict
        What the study was made for (space, objective, plants, sampler), as stored in the journal.
    fixed : list of str
        The ``KEY=VALUE`` items the study kept fixed (``fixed`` of :func:`tune`, ``--set``).
    source : str or None
        The scenario as given to :func:`tune` when it was a built-in name or a path (what
        :func:`~avsc.studies.tune_output.tuned_toml` extends by default); None for a Scenario.
    """

    best: Scenario
    best_params: dict
    best_value: float
    best_trial: int
    header: list
    rows: list
    base: Scenario
    space: list
    robust: Robust
    weights: Weights
    plants: list
    study_name: str
    journal: str
    wall_time: float = 0.0
    new_trials: int = 0
    best_plant_scores: list = field(default_factory=list)
    config: dict = field(default_factory=dict)
    fixed: list = field(default_factory=list)
    source: Optional[str] = None

    @property
    def trials(self) -> list[dict]:
        """The trials table as one dictionary per trial (keys: :attr:`header`)."""
        return [dict(zip(self.header, r)) for r in self.rows]

    def tuned_toml(self, extends: Optional[str] = None) -> str:
        """The text of ``tuned.toml``: :func:`avsc.studies.tune_output.tuned_toml` of this study.

        Parameters
        ----------
        extends : str, optional
            What it extends (default: the scenario name or path given to :func:`tune`).

        Returns
        -------
        str
            A scenario TOML that extends the input and sets the best gains and the fixed keys.
        """
        from .tune_output import tuned_toml

        return tuned_toml(self, extends)


def _resolve_base(scenario: Any, fixed: Sequence[str]) -> Scenario:
    if isinstance(scenario, Scenario):
        return validate(apply_overrides(scenario.model_dump(mode="python"), list(fixed)), scenario.name)
    return load_scenario(scenario, list(fixed))


def _candidate(raw: dict, items: list[str], label: str) -> Scenario:
    return validate(apply_overrides(raw, items), label)


def check_space(base: Scenario, space: Sequence[Param]) -> None:
    """Refuse, in one line, a range whose ends do not give a valid scenario (``Lambda1 = -1``).

    Parameters
    ----------
    base : Scenario
        The base scenario.
    space : sequence of Param
        The search space; both ends of every range are tried.

    Raises
    ------
    TuneError
        ``--range KEY=LO:HI: <why>`` for the first end that fails the scenario's validation.
    """
    raw = base.model_dump(mode="python")
    for p in space:
        for v in (p.lo, p.hi):
            val = int(v) if p.integer else float(v)
            try:
                _candidate(raw, [f"{p.key}={val!r}"], "range")
            except ScenarioError as exc:
                raise TuneError(f"--range {p.key}={p.lo:g}:{p.hi:g}: {exc}") from None


def _config(base: Scenario, space, robust: Robust, weights: Weights, sampler: str) -> dict:
    return {
        "scenario_sha256": hashlib.sha256(base.to_toml().encode()).hexdigest(),
        "space": [[p.key, p.lo, p.hi, p.log, p.integer] for p in space],
        "robust": {"k": robust.k, "seed": robust.seed, "mode": robust.mode, "c": robust.c,
                   "ranges": {k: list(v) for k, v in robust.ranges.items()}},
        "weights": {"chatter": weights.chatter, "peak": weights.peak, "penalty": weights.penalty},
        "sampler": sampler,
    }


def _sampler(optuna, name: str, seed: Optional[int]):
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)


def _distributions(optuna, space: Sequence[Param]) -> dict:
    d = {}
    for p in space:
        if p.integer:
            d[p.key] = optuna.distributions.IntDistribution(int(p.lo), int(p.hi))
        else:
            d[p.key] = optuna.distributions.FloatDistribution(p.lo, p.hi, log=p.log)
    return d


def open_study(journal: str | Path, name: str, config: dict, sampler_name: str, seed: Optional[int]):
    """Create or load study ``name`` in the journal file; refuse a study made for another problem.

    Parameters
    ----------
    journal : str or Path
        The Optuna journal file (created with its folder if missing).
    name : str
        The study's name in the journal.
    config : dict
        The problem the study is made for (scenario hash, space, robust plants, weights,
        sampler); stored on creation and compared on reuse.
    sampler_name : str
        ``"cmaes"`` or ``"tpe"`` (multivariate TPE with a constant liar).
    seed : int or None
        The sampler's seed.

    Returns
    -------
    optuna.Study
        A minimising study.

    Raises
    ------
    TuneError
        The journal cannot be opened, or the stored study was made for another ``config``
        (the message names the differing entries).
    """
    optuna = _optuna()
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    journal = Path(journal)
    try:
        journal.parent.mkdir(parents=True, exist_ok=True)
        storage = JournalStorage(JournalFileBackend(str(journal)))
    except OSError as exc:
        raise TuneError(f"--journal {journal}: cannot open ({exc.strerror or exc})") from None
    study = optuna.create_study(storage=storage, study_name=name, direction="minimize",
                                sampler=_sampler(optuna, sampler_name, seed), load_if_exists=True)
    old = study.user_attrs.get("config")
    if old is None:
        study.set_user_attr("config", config)
    elif old != json.loads(json.dumps(config)):
        diff = sorted(k for k in config if json.loads(json.dumps(config[k])) != old.get(k))
        raise TuneError(
            f"--study {name}: exists in {journal} for a different {', '.join(diff)}; "
            "give another --study or the same scenario and options"
        )
    return study


def _complete(study) -> int:
    from optuna.trial import TrialState

    return sum(t.state == TrialState.COMPLETE for t in study.get_trials(deepcopy=False))


def tune(
    scenario: Any,
    *,
    trials: int = 200,
    space: Optional[Sequence[str]] = None,
    fixed: Sequence[str] = (),
    robust: int | Robust = 0,
    weights: Optional[Weights] = None,
    sampler: str = "cmaes",
    seed: Optional[int] = 0,
    workers: Optional[int] = None,
    batch: Optional[int] = None,
    timeout: Optional[float] = None,
    journal: Optional[str | Path] = None,
    study: Optional[str] = None,
    progress: Optional[TuneProgress] = None,
    executor: Any = None,
) -> TuneResult:
    """Tune the law's gains of ``scenario``.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A built-in name, a TOML file or a scenario.
    trials : int
        Finished trials the study should hold (resuming counts the earlier ones).
    space : sequence of str, optional
        ``KEY=LO:HI[:log]`` items over the defaults (:func:`avsc.studies.tune_space.build_space`).
    fixed : sequence of str
        ``KEY=VALUE`` items applied to every candidate (and not searched).
    robust : int or Robust
        Number of perturbed plants (0: the nominal plant only), or a full :class:`Robust`.
    weights : Weights, optional
        Objective weights (defaults: :class:`avsc.studies.tune_space.Weights`).
    sampler : {"cmaes", "tpe"}
    seed : int or None
        Seed of the sampler.
    workers : int, optional
        Processes of :func:`~avsc.studies.batch.simulate_many` (default: all cores).
    batch : int, optional
        Candidates asked together (default: ``workers``).
    timeout : float, optional
        No new batch starts after this many seconds (the first batch always runs).
    journal : str or Path, optional
        The journal file (default: a temporary file, removed at the end, so the study is not kept).
    study : str, optional
        Study name in the journal (default: ``tune-NAME``).
    progress : callable, optional
        ``progress(trials_done, trials_total, best_score)``, after every finished run.
    executor : dask.distributed.Client, optional
        Run the trials' simulations on this Dask cluster (:mod:`avsc.studies.executors`);
        the study itself, and its journal, stay in this process.  ``None``: the process pool.

    Returns
    -------
    TuneResult

    Raises
    ------
    TuneError, ScenarioError
        One line naming the key, before anything runs.
    """
    from .batch import default_workers, simulate_many

    optuna = _optuna()
    from optuna.trial import TrialState

    if sampler not in SAMPLERS:
        raise TuneError(f"--sampler: must be one of {', '.join(SAMPLERS)}; got {sampler!r}")
    if int(trials) < 1:
        raise TuneError(f"--trials: must be >= 1; got {trials}")
    if timeout is not None and not timeout > 0:
        raise TuneError(f"--timeout: must be > 0 s; got {timeout}")
    if workers is None and executor is not None:
        workers = max(1, sum(executor.nthreads().values()))  # one candidate per cluster thread
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise TuneError(f"--workers: must be >= 1; got {workers}")
    batch = workers if batch is None else int(batch)
    if batch < 1:
        raise TuneError(f"--batch: must be >= 1; got {batch}")
    rob = robust if isinstance(robust, Robust) else Robust(k=int(robust))
    if rob.k < 0 or rob.mode not in ("worst", "mean-std"):
        raise TuneError(f"--robust: needs K >= 0 and a mode worst or mean-std; got {rob.k}, {rob.mode!r}")
    weights = weights or Weights()
    base = _resolve_base(scenario, fixed)
    from ..control.controllers import CONTROLLERS

    if rob.k and CONTROLLERS[base.controller.name].model_based:
        raise TuneError(
            f"--robust: controller.name = {base.controller.name!r} builds its model from [robot], so it would "
            "see the perturbed plant; robust tuning needs a model-free law"
        )
    raw = base.model_dump(mode="python")
    params = build_space(raw, list(space or []), list(fixed))
    check_space(base, params)
    plants = draw_plants(raw, rob) if rob.k else [[]]
    torque_limited = bool(base.robot.torque_limits)
    x0 = start_point(raw, params)
    config = _config(base, params, rob, weights, sampler)
    name = study or f"tune-{base.name}"
    tmp_journal = None
    if journal is None:
        fd, tmp_journal = tempfile.mkstemp(prefix="avsc-tune-", suffix=".journal")
        os.close(fd)
        journal = tmp_journal
    try:
        st = open_study(journal, name, config, sampler, seed)
        if not st.trials:
            st.enqueue_trial(x0)
        dists = _distributions(optuna, params)
        t0 = time.perf_counter()
        new = 0
        done = _complete(st)
        best = _best_value(st)
        if progress is not None:
            progress(done, trials, best)
        while done < trials and (timeout is None or new == 0 or time.perf_counter() - t0 < timeout):
            asked = [st.ask(dists) for _ in range(min(batch, trials - done))]
            runs = []
            for tr in asked:
                items = gain_items(tr.params)
                runs.append([_candidate_or_error(raw, p + items, base.name) for p in plants])
            flat = [sc for cands in runs for sc in cands if isinstance(sc, Scenario)]
            finished = [0]

            def on_run(i, out, _done=done):
                finished[0] += 1
                if progress is not None:
                    progress(_done + finished[0] / len(plants), trials, best)

            try:
                outs = simulate_many(flat, workers=workers, on_outcome=on_run, executor=executor) if flat else []
                # a run in this process turns the first Ctrl-C into an "interrupted" result
                if any(o.status == "interrupted" for o in outs):
                    raise KeyboardInterrupt
            except KeyboardInterrupt:
                for tr in asked:
                    st.tell(tr, state=TrialState.FAIL)
                raise KeyboardInterrupt(
                    f"{_complete(st)} finished trials kept in study {name!r} of {journal}; "
                    "run the same command again to resume"
                ) from None
            outcomes = iter(outs)
            for tr, cands in zip(asked, runs):
                scores, fails, mets = [], [], []
                for sc in cands:
                    if isinstance(sc, str):
                        scores.append(weights.penalty + 1.0)
                        fails.append(sc)
                        mets.append(None)
                        continue
                    met = next(outcomes).metrics
                    s, f = run_score(met, weights, torque_limited)
                    scores.append(s)
                    fails.append(f)
                    mets.append(met)
                value, failure = aggregate(scores, fails, rob)
                worst = max(range(len(scores)), key=lambda i: scores[i])
                tr.set_user_attr("failure", failure)
                tr.set_user_attr("plant_scores", scores)
                m = mets[worst]
                tr.set_user_attr("metrics", {k: (m[k] if m is not None else None) for k in SUMMARY_KEYS})
                st.tell(tr, value)
                new += 1
            done = _complete(st)
            best = _best_value(st)
            if progress is not None:
                progress(done, trials, best)
        wall = time.perf_counter() - t0
        if done == 0:
            raise TuneError(f"--study {name}: no finished trial")
        header, rows = trials_table(st, params)
        bt = st.best_trial
        best_params = {p.key: bt.params[p.key] for p in params}
        best_sc = _candidate(raw, gain_items(best_params), base.name)
        return TuneResult(best_sc, best_params, float(bt.value), bt.number, header, rows, base, params, rob,
                          weights, plants if rob.k else [], name, str(journal), wall, new,
                          list(bt.user_attrs.get("plant_scores", [])), config, list(fixed),
                          None if isinstance(scenario, Scenario) else str(scenario))
    finally:
        if tmp_journal is not None:
            Path(tmp_journal).unlink(missing_ok=True)


def _candidate_or_error(raw: dict, items: list[str], label: str):
    """A candidate's scenario, or the one-line reason it is not valid (a failed trial, not a crash)."""
    try:
        return _candidate(raw, items, label)
    except ScenarioError as exc:
        return f"invalid: {exc}"


def _best_value(study) -> float:
    try:
        return float(study.best_value)
    except ValueError:
        return math.nan


def trials_table(study, space: Sequence[Param]) -> tuple[list[str], list[list[Any]]]:
    """``trials.csv``: one row per trial (number, state, score, failure, gains, worst plant's metrics).

    Parameters
    ----------
    study : optuna.Study
        The study (every trial, in the journal's order).
    space : sequence of Param
        The search space (one column per key).

    Returns
    -------
    header : list of str
        ``trial, state, score, failure``, the searched keys, :data:`SUMMARY_KEYS` and
        ``duration_s``.
    rows : list of list
        One row per trial; NaN where a value is missing (score [m], duration [s]).
    """
    header = ["trial", "state", "score", "failure", *[p.key for p in space], *SUMMARY_KEYS, "duration_s"]
    rows = []
    for t in study.get_trials(deepcopy=False):
        m = t.user_attrs.get("metrics") or {}
        dur = (t.datetime_complete - t.datetime_start).total_seconds() if t.datetime_complete and t.datetime_start else math.nan
        rows.append([
            t.number,
            t.state.name.lower(),
            t.value if t.value is not None else math.nan,
            t.user_attrs.get("failure", ""),
            *[t.params.get(p.key, math.nan) for p in space],
            *[m.get(k) if m.get(k) is not None else math.nan for k in SUMMARY_KEYS],
            dur,
        ])
    return header, rows
