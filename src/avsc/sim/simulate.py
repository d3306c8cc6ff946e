"""``simulate()``: run one scenario through the compiled loop and return a :class:`Result`."""
from __future__ import annotations

import dataclasses
import signal
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterator, Optional, Sequence

import numpy as np

from ..control.bundles import Geometry
from ..control.controllers import CONTROLLERS
from ..control.controllers.dispatch import fixed_law, fixed_law_class
from .bundles import ControllerModel, LoopSettings, LoopState, PlantModel
from .loop import STATUS_NONFINITE, STATUS_OK, STATUS_TORQUE, initial_extended_state, loop_workspace, run_chunk_ws
from .contact import new_contact
from .models import Models, build_models, column_names, scenario_columns
from .saturation import SAT_FIELDS, settle_time
from ..control.reference import desired
from ..results.metrics import saturation_summary
from ..results.outcomes import collision_message, contact_summary, is_saturated, run_status, saturation_message
from ..results.result import Result
from ..scenario import Scenario
from .._glossary import ARM

ChunkCallback = Callable[[np.ndarray], None]
ProgressCallback = Callable[[float, float], None]

MAX_CHUNK_STEPS = 10_000
"""Control periods per compiled call at most (about 0.1 s of wall time), so that a
Ctrl-C and the progress bar are served promptly whatever ``log_every`` is."""


@contextmanager
def stop_on_sigint() -> Iterator[Callable[[], bool]]:
    """Turn the first Ctrl-C into a request to stop; yields ``requested() -> bool``.

    The loop checks the request between compiled chunks, after a chunk's rows
    have been handed to ``on_chunk`` in full, so a streamed log is never cut in
    the middle of a chunk.  A second Ctrl-C raises :class:`KeyboardInterrupt`
    at once.  Outside the main thread, or when SIGINT is not at its default
    handler (ignored, or owned by the caller), nothing is changed.
    """
    hit = [False]
    if threading.current_thread() is not threading.main_thread() or (
        signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield lambda: hit[0]
        return

    def handler(signum, frame):
        if hit[0]:
            raise KeyboardInterrupt
        hit[0] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield lambda: hit[0]
    finally:
        signal.signal(signal.SIGINT, previous)


def _initial_state(md: Models, measure: bool = True) -> dict[str, np.ndarray]:
    """The loop state at t = 0; with ``measure`` False, ``xm`` of ``reference.start = "measured"``
    is left at zero for the loop kernel to set (:func:`plant_chunks`)."""
    q = md.q0.copy()
    dq = md.dq0.copy()
    if md.ref_start_desired:
        Xd, dXd, _ = desired(md.path, 0.0, md.n)
        xm = np.concatenate([Xd[0], dXd[0]])
    elif measure:
        xm = initial_extended_state(md.L, q, dq, md.obs_rows, md.obs_rad, md.obs_mask, md.crit, 0.0)
    else:
        xm = np.zeros(2 * md.n)
    return {
        "q": q,
        "dq": dq,
        "xm": np.ascontiguousarray(xm, dtype=float),
        "kappa": md.kappa0.copy(),
        "u_hold": np.zeros(md.n),
        "u_pending": np.zeros(md.n),
        "acc": _initial_acc(md.n, md.T * md.n_steps),
        "dkappa": np.zeros(8),
        "s": np.zeros(md.n),
    }


def _initial_acc(n: int, duration: float) -> np.ndarray:
    """The planar loop's accumulators: energy, variation, previous torque (n), saturation
    (:mod:`.saturation`), then the contact record (:mod:`.contact`)."""
    acc = np.concatenate([np.zeros(2 + n + SAT_FIELDS), new_contact()])
    acc[2 + n] = settle_time(duration)
    return acc


def loop_tuples(md: Models, st: dict[str, np.ndarray]):
    """The bundles handed to the compiled loop (:mod:`avsc.sim.bundles`).

    ``ctrl`` (:class:`ControllerModel`) holds only what a controller may know;
    ``plant`` (:class:`PlantModel`) holds the true dynamics; ``state``
    (:class:`LoopState`) holds the arrays of ``st`` themselves, updated in place.

    Parameters
    ----------
    md : Models
        The packed scenario (:func:`avsc.sim.models.build_models`).
    st : dict of str to array
        The initial loop state (``q``, ``dq``, ``xm``, ``kappa``, ...).
    """
    law = fixed_law(md.ctrl_code, md.ctrl_params, md.est_dyn, md.est_aux, md.ref_model)
    ctrl = ControllerModel(law, Geometry(md.L, md.crit), md.obs_rows, md.obs_rad, md.obs_mask, md.path, md.ref_model)
    plant = PlantModel(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, md.substeps)
    loopset = LoopSettings(md.T, md.log_every, md.max_speed, md.faults, md.torque_limit, md.max_torque)
    state = LoopState(**st)
    return ctrl, plant, loopset, state


@contextmanager
def plant_chunks(scenario: Scenario, ctrl, plant, loopset, state, start: bool = False) -> Iterator[Callable]:
    """The chunk runner of the scenario's ``plant.engine``: ``advance(k0, k1, log)``.

    It returns ``(status, k_end, n_logged, bad)`` as :func:`avsc.sim.loop.run_chunk`
    does; every engine runs the same compiled controller code.  The built-in engine calls
    :func:`avsc.sim.loop.run_chunk_ws`, with one workspace for the run.

    Parameters
    ----------
    scenario : Scenario
        The scenario; ``plant.engine`` selects the engine.
    ctrl : tuple
        The controller's arrays (:func:`loop_tuples`).
    plant : tuple
        The true plant's arrays (:func:`loop_tuples`), for the built-in engine.
    loopset : tuple
        The loop settings (:func:`loop_tuples`).
    state : tuple
        The loop state arrays, advanced in place.
    start : bool
        Built-in engine only: first set ``state.xm`` to the extended state measured at
        t = 0 (``reference.start = "measured"``, :func:`avsc.sim.loop.run_chunk_ws`).
    """
    if scenario.plant.engine == "mujoco":
        from .engines.mujoco_plant import mujoco_chunks

        with mujoco_chunks(scenario, ctrl, loopset, state) as advance:
            yield advance
    else:
        ws = loop_workspace(state.q.shape[0], ctrl.obs_rows.shape[0])

        def advance(k0: int, k1: int, log: np.ndarray):
            return run_chunk_ws(k0, k1, ctrl, plant, loopset, state, log, ws, False)

        if start:
            run_chunk_ws(0, 0, ctrl, plant, loopset, state, np.zeros((0, 1)), ws, True)
        yield advance


def loop_kernel(scenario: Scenario):
    """The compiled entry kernel that simulates ``scenario``: built-in, MuJoCo or spatial loop.

    Parameters
    ----------
    scenario : Scenario
        The scenario; ``robot.spatial`` and ``plant.engine`` pick the loop.

    Returns
    -------
    CPUDispatcher
        The compiled kernel :func:`avsc.sim.loop.run_chunk_ws`, ``run_chunk_mujoco`` or
        ``run_spatial_chunk``.
    """
    if scenario.robot.spatial:
        from .spatial_loop import run_spatial_chunk

        return run_spatial_chunk
    if scenario.plant.engine == "mujoco":
        from .engines.mujoco_plant import run_chunk_mujoco

        return run_chunk_mujoco
    return run_chunk_ws


COMPILE_CPU_S = {"builtin": "25-55", "mujoco": "100-210", "spatial": "90"}
"""User + system CPU seconds of a cold first ``avsc run`` [s], by loop: what the notice announces.

Measured with ``/usr/bin/time`` on the 2-core x86-64 development machine, a fresh copy of the
sources with an empty cache: ``avsc run paper --no-report --no-figures`` took 27 s (26 s of it
compiling, by the compile events) at a load average of about 2.7, where the code before the
linear-time inliner copy (:mod:`avsc.sim.inline_copy`), the one-law compile and the single
compile of the criterion took 109 s right after (35.5 s against 124 s in a second pair at
load 1); CPU time varies with what else runs on the machine (the older code took 105 s
at load 2 and 209 s at load 8), hence the range.  ``avsc run panda`` took 88 s (80 s
compiling) at load 8, and the MuJoCo loop (``plant.engine = "mujoco"``), which compiles nearly
the planar loop's kernels, was given the planar figure of 100-210 s: both were measured before
those changes and not since, so they are upper bounds.  Update these when the compile changes.
"""

COMPILE_CONDITIONS = "CPU time measured on a 2-core machine; the wall time grows with its load"
"""How :data:`COMPILE_CPU_S` was measured, in the words of the notice."""


def loop_kind(scenario) -> str:
    """The loop that simulates ``scenario``: ``"spatial"``, ``"mujoco"`` or ``"builtin"``.

    Parameters
    ----------
    scenario : Scenario
        Its ``robot.spatial`` and ``plant.engine`` decide.

    Returns
    -------
    str
    """
    if scenario.robot.spatial:
        return "spatial"
    return "mujoco" if scenario.plant.engine == "mujoco" else "builtin"


def compile_notice_text(kind: str) -> str:
    """The line said before a cold compile of a loop, with its figure from :data:`COMPILE_CPU_S`.

    Parameters
    ----------
    kind : str
        The loop, ``"builtin"``, ``"mujoco"`` or ``"spatial"`` (:func:`loop_kind`).

    Returns
    -------
    str
    """
    what = {"builtin": "the loop", "mujoco": "the MuJoCo loop", "spatial": "the spatial loop"}[kind]
    return (f"compiling {what} once (empty cache): about {COMPILE_CPU_S[kind]} s of CPU "
            f"({COMPILE_CONDITIONS}); later runs load it from the cache")


def compile_pending(scenario: Scenario) -> bool:
    """Whether simulating ``scenario`` here first compiles its loop (minutes of CPU, once).

    The compiled loop is cached on disk (:mod:`avsc.sim.jitcache`), so this is True on a
    fresh install or after the package changed, and False afterwards.

    Parameters
    ----------
    scenario : Scenario
        The scenario; its ``plant.engine`` picks the loop (built-in or MuJoCo).

    Returns
    -------
    bool
    """
    from .jitcache import will_compile

    if loop_kind(scenario) == "spatial":
        return will_compile(loop_kernel(scenario))
    law = fixed_law_class(CONTROLLERS[scenario.controller.name].code)
    # the planar loops are compiled once per law (the bundle's type, avsc.control.controllers.dispatch)
    return will_compile(loop_kernel(scenario), lambda sig: law in _classes(sig))


def _classes(types_) -> set:
    """The named-tuple classes in the numba types ``types_``, nested ones included."""
    out = set()
    for t in types_:
        cls = getattr(t, "instance_class", None)
        if cls is not None:
            out.add(cls)
        if hasattr(t, "types"):
            out |= _classes(t.types)
    return out


def drive_chunks(advance, n_steps: int, T: float, chunk_steps: int, buf: np.ndarray, *, on_chunk, keep: bool,
                 progress, diverged: Callable[[int, int, float], str]):
    """Run a loop chunk by chunk, streaming its rows; shared by the planar and the spatial loops.

    Parameters
    ----------
    advance : callable
        ``advance(k0, k1, buf) -> (status, k_end, n_logged, bad)``, one compiled chunk.
    n_steps : int
        Control periods of the run.
    T : float
        Control period [s].
    chunk_steps : int
        Control periods per chunk at most.
    buf : (rows, ncol) float array
        The chunk's logged rows.
    on_chunk, keep, progress
        As in :func:`simulate`.
    diverged : callable
        ``diverged(code, bad, t) -> message`` of a chunk that stopped with ``code != 0``.

    Returns
    -------
    (kept, status, message, k, wall)
        The kept row blocks, ``"ok"``, ``"diverged"`` or ``"interrupted"``, why, the control
        period reached and the wall time [s].
    """
    kept: list[np.ndarray] = []
    status, message = "ok", ""
    k = 0
    total = n_steps * T
    with stop_on_sigint() as stop_requested:
        t0 = time.perf_counter()
        while k < n_steps:
            k1 = min(n_steps, k + chunk_steps)
            code, k_end, n_log, bad = advance(k, k1, buf)
            rows = buf[:n_log].copy()
            if on_chunk is not None and n_log:
                on_chunk(rows)
            if keep and n_log:
                kept.append(rows)
            k = k_end
            if progress is not None:
                progress(k * T, total)
            if code != STATUS_OK:
                status = "diverged"
                message = diverged(code, bad, k_end * T)
                break
            if stop_requested() and k < n_steps:
                status = "interrupted"
                message = f"interrupted at t = {k * T:.4f} s (Ctrl-C)"
                break
        wall = time.perf_counter() - t0
    return kept, status, message, k, wall


class _CollisionWatch:
    """Watches the logged rows for a negative clearance: the first time [s] and the links.

    Parameters
    ----------
    columns : sequence of str
        The logged columns; the ``clearance{j}_{i}`` ones [m] are watched.
    on_chunk : callable or None
        Passed every chunk after the watch has seen it (:func:`simulate`'s ``on_chunk``).
    """

    def __init__(self, columns: Sequence[str], on_chunk: Optional[ChunkCallback]):
        self.cols = [i for i, c in enumerate(columns) if c.startswith("clearance")]
        self.link = np.array([int(columns[i].rsplit("_", 1)[1]) for i in self.cols], int)
        self.hit = np.zeros(len(self.cols), bool)
        self.first: Optional[float] = None
        self.then = on_chunk

    def __call__(self, rows: np.ndarray) -> None:
        if self.cols and len(rows):
            neg = rows[:, self.cols] < 0.0
            if neg.any():
                self.hit |= neg.any(axis=0)
                if self.first is None:
                    self.first = float(rows[np.argmax(neg.any(axis=1)), 0])
        if self.then is not None:
            self.then(rows)

    def result(self, res: Result) -> Result:
        """``res`` with the status ``"collided"`` if it finished ``"ok"`` with a negative clearance.

        The clearance is the logged one or that of any control period (the contact record
        ``res.final_state["contact"]`` of :mod:`avsc.sim.contact`), which sees a contact shorter
        than the log interval.
        """
        summary = contact_summary(res.final_state.get("contact"), res.scenario.simulation.control_period)
        t_first = summary.get("first_contact_time_s")
        first = self.first if t_first is None or (self.first is not None and self.first <= t_first) else t_first
        if run_status(res.status, first is not None) == res.status:
            return res
        links = set(self.link[self.hit].tolist())
        if summary.get("first_contact_link"):
            links.add(summary["first_contact_link"])
        message = collision_message(first, sorted(links), summary.get("first_contact_depth_m"))
        return dataclasses.replace(res, status="collided", message=message)


@ARM
def simulate(
    scenario: Scenario,
    *,
    progress: Optional[ProgressCallback] = None,
    on_chunk: Optional[ChunkCallback] = None,
    keep: bool = True,
    chunk_rows: int = 1000,
) -> Result:
    """Simulate a scenario.

    The plant is ``scenario.plant.engine``: the built-in one
    (:func:`avsc.sim.loop.run_chunk`) or MuJoCo
    (:mod:`avsc.sim.engines.mujoco_plant`); the controller code is the same.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (:func:`avsc.load_scenario`).
    on_chunk : callable, optional
        ``on_chunk(rows)`` receives each chunk of logged rows ``(r, ncol)``
        as it is produced (used to stream the log to disk).
    keep : bool
        Keep the logged rows in the returned result (set False for very long
        runs that are streamed with ``on_chunk``).
    chunk_rows : int
        Logged rows per compiled call at most (and at most
        :data:`MAX_CHUNK_STEPS` control periods).

    Returns
    -------
    Result
        Logged trajectory, status (``"ok"``, ``"collided"``: finished with a negative
        clearance, ``"diverged"`` or ``"interrupted"``), message and final loop state.  The first Ctrl-C
        stops the run at the end of the current chunk and returns what was
        simulated so far with status ``"interrupted"`` (see
        :func:`stop_on_sigint`); a second one raises ``KeyboardInterrupt``.
    """
    watch = _CollisionWatch(scenario_columns(scenario), on_chunk)
    if scenario.robot.spatial:  # a spatial arm: its own loop (MuJoCo plant, pose task)
        from .spatial_loop import simulate_spatial

        return _saturated(watch.result(simulate_spatial(scenario, progress=progress, on_chunk=watch, keep=keep,
                                                        chunk_rows=chunk_rows)))
    md = build_models(scenario)
    builtin = scenario.plant.engine != "mujoco"
    st = _initial_state(md, measure=not builtin)  # the built-in loop measures its own start
    cols = column_names(md.n, md.m)
    buf = np.zeros((chunk_rows, len(cols)))
    chunk_steps = min(chunk_rows * md.log_every, MAX_CHUNK_STEPS)
    ctrl, plant, loopset, state = loop_tuples(md, st)
    start = builtin and not md.ref_start_desired
    with plant_chunks(scenario, ctrl, plant, loopset, state, start) as advance:
        kept, status, message, k, wall = drive_chunks(
            advance, md.n_steps, md.T, chunk_steps, buf, on_chunk=watch, keep=keep, progress=progress,
            diverged=lambda code, bad, t: _divergence_message(code, bad, t, md, st),
        )
    data = np.concatenate(kept) if kept else np.zeros((0, len(cols)))
    return _saturated(watch.result(Result(
        scenario=scenario,
        columns=cols,
        data=data,
        status=status,
        message=message,
        t_end=k * md.T,
        wall_time=wall,
        final_state={**{key: v.copy() for key, v in st.items()},
                     "saturation": st["acc"][2 + md.n:2 + md.n + SAT_FIELDS].copy(),
                     "contact": st["acc"][2 + md.n + SAT_FIELDS:].copy()},
    )))


def _saturated(res: Result) -> Result:
    """``res`` with the status ``"saturated"`` if it finished ``"ok"`` with a motor at its limit too often.

    More than :data:`~avsc.results.outcomes.SATURATED_FRACTION` of the control periods after the
    settle time (:mod:`avsc.sim.saturation`); a collided, diverged or interrupted run keeps its status.
    A collided run that also sat at its limits that often says so after its collision message, so
    that neither is hidden behind the other.
    """
    summary = saturation_summary(res.final_state.get("saturation"))
    also = res.status == "collided" and is_saturated("ok", summary)
    if not (also or is_saturated(res.status, summary)):
        return res
    message = saturation_message(summary)
    light = res.final_state.get("light_joints")
    if light is not None and len(light):
        from .spatial_loop import armature_hint

        message += "; " + armature_hint([int(i) for i in light])
    if also:
        return dataclasses.replace(res, message=f"{res.message}; {message}")
    return dataclasses.replace(res, status="saturated", message=message)


def _divergence_message(code: int, bad: int, t: float, md: Models, st: dict) -> str:
    n = md.n
    if code == STATUS_NONFINITE:
        if bad < n:
            what = f"joint {bad + 1} state is not finite (q = {st['q'][bad]:.4g}, dq = {st['dq'][bad]:.4g})"
        else:
            what = f"kappa_hat{bad - n + 1} is not finite"
    elif code == STATUS_TORQUE:
        what = (
            f"the torque of joint {bad + 1} (commanded {abs(st['u_hold'][bad]):.4g} N m) exceeds "
            f"simulation.max_torque = {md.max_torque:g} N m; it was not applied"
        )
    else:
        what = (
            f"joint {bad + 1} rate |dq{bad + 1}| = {abs(st['dq'][bad]):.4g} rad/s exceeds "
            f"simulation.max_joint_speed = {md.max_speed:g}"
        )
    return f"diverged at t = {t:.4f} s: {what}; {DIVERGENCE_HINT}"


DIVERGENCE_HINT = (
    "the sampled loop is unstable at these gains and this rate: try a shorter simulation.control_period, "
    "controller.boundary_layer > 0 (e.g. 0.01), criterion.h_scale = \"auto\", or gains found by `avsc tune`"
)
"""What a divergence message suggests (see the stability map, ``avsc stability``)."""
