"""What ``avsc tune`` searches and how it scores a run: the search space, the objective, the robust plants.

Search space
------------
A *parameter* is a scalar scenario key of the law (``controller.*`` or
``criterion.*``), searched in ``[lo, hi]``, on a log scale where ``log``.
:data:`DEFAULT_SPACE` holds the gains of the ``avs`` family (eqs. (10), (15),
(16) and the boundary layer); ``--range KEY=LO:HI[:log]`` (the syntax of
``avsc sweep``) replaces a default range or adds a key.  A key given to
``--set`` is fixed and leaves the space.  Plant keys (``robot.*``,
``plant.*``, ...) are refused: the plant is not the tuner's to choose.

Objective
---------
For one run (:func:`run_score`), with ``e2`` the RMS error over the second half
[m], ``TV`` the chattering measure ``torque_variation_per_s`` [N m/s] and
``P`` the peak torque [N m]::

    J = e2 + chatter_weight * TV + peak_weight * P          [m]

with the defaults ``chatter_weight = 1e-9`` m s/(N m) (the paper's chattering
of about 8e5 N m/s costs 0.8 mm) and ``peak_weight = 1e-6`` m/(N m) (100 N m
costs 0.1 mm): they break ties between gains that track equally well,
without outweighing the error.  A run that collides, diverges (or has any
non-finite value) or, when ``robot.torque_limits`` is set, reaches a torque
limit is *failed*: ``J = penalty + min(e, 1 m)`` where ``e`` is its RMS error
over the whole run (1 m if none), so a failed trial always scores worse than
every sound one but failures still rank among themselves.

Robust plants
-------------
``robust = K`` runs every candidate on K plants drawn from ``robust_seed``
(:func:`draw_plants`).  Each plant changes only keys the controller never
sees (:data:`PLANT_KEYS`): every link mass times a factor drawn in
``mass_scale``, every link inertia times a factor drawn in ``inertia_scale``
(per link, independently), an end-effector ``payload`` [kg] and per-joint
``viscous`` [N m s/rad] and ``coulomb`` [N m] friction drawn in their ranges
(absolute values that replace the scenario's).  The score is the worst
plant's ``J`` (``robust_mode = "worst"``) or ``mean(J) + c std(J)``
(``"mean-std"``); one failed plant fails the trial.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np

from ..results.outcomes import FINISHED
from .sweep import SweepError, _value_at, parse_range
from .._glossary import ARM


class TuneError(ValueError):
    """A malformed tuning request; the message is one line naming the key."""


DEFAULT_SPACE: dict[str, tuple[float, float, bool]] = {
    "controller.Lambda1": (0.5, 100.0, True),
    "controller.alpha": (0.1, 500.0, True),
    "controller.w": (0.01, 100.0, True),
    "controller.beta": (1e-3, 50.0, True),
    "controller.K1_bar": (0.01, 100.0, True),
    "controller.K2_bar": (0.01, 100.0, True),
    "controller.K3_bar": (0.01, 100.0, True),
    "controller.K4_bar": (0.01, 100.0, True),
    "controller.boundary_layer": (1e-5, 0.1, True),
}
"""Default search space ``key: (lo, hi, log)`` for the laws ``avs``, ``avs-53`` and ``avs-frozen``."""

AVS_LAWS = ("avs", "avs-53", "avs-frozen")
TUNABLE_SECTIONS = ("controller", "criterion")

DEFAULT_PERTURB: dict[str, tuple[float, float]] = {
    "mass_scale": (0.5, 2.0),
    "inertia_scale": (0.5, 2.0),
    "payload": (0.0, 2.0),
    "viscous": (0.0, 1.0),
    "coulomb": (0.0, 0.5),
}
"""Default ranges of the robust plants (see the module docstring)."""

PLANT_KEYS = ("robot.link_masses", "robot.link_inertias", "robot.payload_mass",
              "robot.viscous_friction", "robot.coulomb_friction")
"""The only keys a robust plant changes: none of them reaches the avs laws (they see the kinematics only)."""


@dataclass(frozen=True)
class Param:
    """One searched key: ``lo <= value <= hi``, log-uniform if ``log``, integers if ``integer``.

    Attributes
    ----------
    key : str
        Dotted scenario key (``controller.*`` or ``criterion.*``), e.g. ``"controller.alpha"``.
    lo, hi : float
        Bounds of the search, in the key's own units, ``lo <= hi``.
    log : bool
        Search ``log(value)`` uniformly (``lo > 0``).
    integer : bool
        The key is an integer: values are rounded.
    """

    key: str
    lo: float
    hi: float
    log: bool = False
    integer: bool = False


@dataclass(frozen=True)
class Weights:
    """Weights of the objective (module docstring).

    Attributes
    ----------
    chatter : float
        Weight on ``torque_variation_per_s`` [m s/(N m)].
    peak : float
        Weight on ``peak_torque`` [m/(N m)].
    penalty : float
        Added to a failed run's score [m].
    """

    chatter: float = 1e-9
    peak: float = 1e-6
    penalty: float = 1.0


@dataclass(frozen=True)
class Robust:
    """The robust plants: ``k`` plants drawn from ``seed`` in ``ranges``; the score mode and ``c``.

    Attributes
    ----------
    k : int
        Number of robust plants (0: the base plant only).
    seed : int
        Seed of the plants' draw (:func:`draw_plants`).
    mode : str
        ``"worst"`` (the worst plant's ``J``) or ``"mean-std"`` (``mean(J) + c std(J)``).
    c : float
        Weight of ``std(J)`` in the ``"mean-std"`` mode.
    ranges : dict
        ``name: (lo, hi)`` of each perturbation (:data:`DEFAULT_PERTURB`; see the module docstring).
    """

    k: int = 0
    seed: int = 0
    mode: str = "worst"
    c: float = 1.0
    ranges: dict = field(default_factory=lambda: dict(DEFAULT_PERTURB))


def _base_number(v: Any) -> Optional[float]:
    """The scalar a base value stands for (a list of equal numbers counts), or None."""
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        return float(np.mean(v))
    return None


@ARM
def build_space(base: dict, ranges: Sequence[str] = (), fixed: Sequence[str] = ()) -> list[Param]:
    """The search space: the defaults (for the avs laws) updated by ``ranges``, minus the ``fixed`` keys.

    Parameters
    ----------
    ranges : sequence of str
        ``KEY=LO:HI`` or ``KEY=LO:HI:log`` items.
    fixed : sequence of str
        The ``--set`` items (``KEY=VALUE``); their keys are not searched.

    Raises
    ------
    TuneError
        One line naming the key: a malformed range, a key that is not a scalar of
        ``[controller]`` or ``[criterion]``, or an empty space.
    """
    space: dict[str, Param] = {}
    law = base.get("controller", {}).get("name", "avs")
    if law in AVS_LAWS:
        space = {k: Param(k, lo, hi, log) for k, (lo, hi, log) in DEFAULT_SPACE.items()}
    for item in ranges:
        try:
            a = parse_range(item)
        except SweepError as exc:
            raise TuneError(str(exc)) from None
        section = a.key.split(".")[0]
        if section not in TUNABLE_SECTIONS:
            raise TuneError(
                f"--range {a.key}: only the law's keys ({', '.join(s + '.*' for s in TUNABLE_SECTIONS)}) are tuned; "
                "the plant and the scene are given"
            )
        v = _value_at(base, a.key)
        if _base_number(v) is None:
            raise TuneError(f"--range {a.key}: not a numeric key of the scenario (every key: `avsc show SCENARIO`, or the docs page 'Scenario reference')")
        integer = isinstance(v, int) and not isinstance(v, bool)
        if integer and a.log:
            raise TuneError(f"--range {a.key}: an integer key takes LO:HI, not a log range")
        space[a.key] = Param(a.key, a.lo, a.hi, a.log, integer)
    for item in fixed:
        key = item.partition("=")[0].strip()
        space.pop(key, None)
    if not space:
        raise TuneError(
            f"nothing to tune: controller.name = {law!r} has no default space; give --range KEY=LO:HI[:log]"
        )
    return list(space.values())


@ARM
def start_point(base: dict, space: Sequence[Param]) -> dict[str, float]:
    """The base scenario's values clipped into the space: the first trial and CMA-ES's mean.

    Parameters
    ----------
    space : sequence of Param
        The search space (:func:`build_space`).

    Returns
    -------
    dict
        ``key: value`` of every searched key (an int for an integer key).
    """
    out = {}
    for p in space:
        v = _base_number(_value_at(base, p.key))
        v = p.lo if v is None else min(max(v, p.lo), p.hi)
        out[p.key] = int(round(v)) if p.integer else float(v)
    return out


def gain_items(params: dict[str, Any]) -> list[str]:
    """The ``--set`` items of one candidate.

    Parameters
    ----------
    params : dict
        ``key: value`` of the candidate's searched keys.

    Returns
    -------
    list of str
        ``KEY=VALUE`` items, the values as Python literals.
    """
    return [f"{k}={v!r}" for k, v in params.items()]


# --- the objective ------------------------------------------------------------------------


@ARM
def run_failure(met: dict, torque_limited: bool) -> str:
    """Why a run fails the objective ("" if it does not).

    Parameters
    ----------
    torque_limited : bool
        Whether ``robot.torque_limits`` is set, so that reaching a limit fails the run.

    Returns
    -------
    str
        ``""``, the run's status (``"diverged"``, ...), ``"non-finite"``, ``"collision"`` or
        ``"torque limit"``.
    """
    if met["status"] not in FINISHED:  # "collided" is the collision below
        return met["status"]
    if not met["all_finite"]:
        return "non-finite"
    if met["collision"]:
        return "collision"
    if torque_limited and met["faults"]["saturated_fraction"] > 0.0:
        return "torque limit"
    return ""


@ARM
def run_score(met: dict, weights: Weights, torque_limited: bool = False) -> tuple[float, str]:
    """``(J, failure)`` of one run's metrics (:func:`avsc.results.metrics.compute_metrics`); see the module docstring.

    Parameters
    ----------
    weights : Weights
        The objective's weights and the failure penalty.
    torque_limited : bool
        Whether ``robot.torque_limits`` is set (see :func:`run_failure`).

    Returns
    -------
    J : float
        The score [m]; ``weights.penalty + min(e, 1 m)`` for a failed run.
    failure : str
        Why the run failed (``""`` if it did not).
    """
    failure = run_failure(met, torque_limited)
    if failure:
        e = met.get("rms_error_m", math.nan)
        e = 1.0 if not (isinstance(e, float) and math.isfinite(e)) else min(e, 1.0)
        return weights.penalty + e, failure
    j = met["rms_error_second_half_m"] + weights.chatter * met["torque_variation_per_s"] + weights.peak * met["peak_torque"]
    return float(j), ""


def aggregate(scores: Sequence[float], failures: Sequence[str], robust: Robust) -> tuple[float, str]:
    """One trial's score from its plants' scores (a single run: its own score).

    Parameters
    ----------
    scores : sequence of float
        ``J`` of each plant [m] (:func:`run_score`).
    failures : sequence of str
        The failure of each plant (``""`` for a sound one), in the order of ``scores``.
    robust : Robust
        The score mode and ``c``.

    Returns
    -------
    J : float
        The trial's score [m]: the worst plant's if any failed.
    failure : str
        ``""``, or ``"F/K plants: <first failure>"``.
    """
    s = np.asarray(scores, float)
    fails = [f for f in failures if f]
    if len(s) == 1:
        return float(s[0]), failures[0]
    if fails:
        return float(np.max(s)), f"{len(fails)}/{len(s)} plants: {fails[0]}"
    if robust.mode == "worst":
        return float(np.max(s)), ""
    return float(np.mean(s) + robust.c * np.std(s)), ""


# --- robust plants ------------------------------------------------------------------------


def parse_perturb(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """:data:`DEFAULT_PERTURB` updated by ``NAME=LO:HI`` items (``mass_scale=0.8:1.2``).

    Parameters
    ----------
    items : sequence of str
        The ``--perturb`` items; ``NAME`` is a key of :data:`DEFAULT_PERTURB`.

    Returns
    -------
    dict
        ``name: (lo, hi)`` of every perturbation.

    Raises
    ------
    TuneError
        One line naming the item: an unknown name, not ``LO:HI``, or out of range.
    """
    ranges = dict(DEFAULT_PERTURB)
    for item in items:
        name, _, rest = item.partition("=")
        name = name.strip()
        if name not in DEFAULT_PERTURB:
            raise TuneError(f"--perturb {name!r}: must be one of {', '.join(DEFAULT_PERTURB)}")
        parts = rest.split(":")
        try:
            lo, hi = (float(x) for x in parts)
        except ValueError:
            raise TuneError(f"--perturb {name}: expected LO:HI; got {rest!r}") from None
        low = 0.0 if name in ("payload", "viscous", "coulomb") else 1e-3
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi or lo < low:
            raise TuneError(f"--perturb {name}: needs finite {low:g} <= LO <= HI; got {rest!r}")
        ranges[name] = (lo, hi)
    return ranges


def draw_plants(base: dict, robust: Robust) -> list[list[str]]:
    """The ``--set`` items of each of the ``robust.k`` plants (keys of :data:`PLANT_KEYS` only).

    A pure function of ``robust.seed``, the ranges and the base robot (numpy's PCG64).

    Parameters
    ----------
    base : dict
        The base scenario as a dictionary (``Scenario.model_dump()``); its ``robot`` table
        gives the nominal masses [kg] and inertias [kg m^2].
    robust : Robust
        How many plants, the seed and the ranges.

    Returns
    -------
    list of list of str
        ``robust.k`` lists of ``--set`` items.
    """
    rb = base["robot"]
    n = len(rb["link_lengths"])
    rng = np.random.default_rng(robust.seed)
    r = robust.ranges
    plants = []
    for _ in range(robust.k):
        ms = rng.uniform(*r["mass_scale"], size=n)
        js = rng.uniform(*r["inertia_scale"], size=n)
        payload = rng.uniform(*r["payload"])
        visc = rng.uniform(*r["viscous"], size=n)
        coul = rng.uniform(*r["coulomb"], size=n)
        masses = [float(m * s) for m, s in zip(rb["link_masses"], ms)]
        inert = [float(j * s) for j, s in zip(rb["link_inertias"], js)]
        plants.append([
            f"robot.link_masses={masses!r}",
            f"robot.link_inertias={inert!r}",
            f"robot.payload_mass={float(payload)!r}",
            f"robot.viscous_friction={[float(v) for v in visc]!r}",
            f"robot.coulomb_friction={[float(c) for c in coul]!r}",
        ])
    return plants
