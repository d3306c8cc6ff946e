"""Metrics: pure functions of the logged samples of a run.

=========================================  ===============================================================
key                                        meaning
=========================================  ===============================================================
``status``, ``message``                    ``"ok"``, ``"collided"`` (finished, some clearance negative),
                                           ``"saturated"`` (finished, a motor at its limit too often),
                                           ``"diverged"`` or ``"interrupted"``, and why
                                           (:data:`avsc.results.outcomes.STATUSES`)
``t_end``                                  simulated time reached [s]
``samples``                                logged samples (rows of ``trajectory.csv``)
``rms_error_m``                            RMS of ``|x - x_d|`` over all logged samples [m]
``max_error_m``                            max of ``|x - x_d|`` [m]
``rms_error_second_half_m``                the same over ``t >= duration / 2`` [m]
``max_error_second_half_m``                [m]
``rms_model_error_second_half_m``          RMS of ``|x - x_m|`` (against the reference model) over ``t >= duration / 2`` [m]
``rms_orientation_error_second_half_rad``  spatial arms only: RMS of the orientation error ``|log(R_e R_ref^T)|``
                                           over ``t >= duration / 2`` [rad]
``max_orientation_error_second_half_rad``  its max over ``t >= duration / 2`` [rad]
``min_clearance_m``                        smallest clearance of any obstacle from any link [m]
``min_clearance_per_link_m``               per link, over all obstacles [m]
``collision``                              whether any clearance was negative
``first_collision_time_s``                 first logged time with a negative clearance [s] (null: none logged)
``collision_time_s``                       logged samples in collision times the log period [s]
``collided_links``                         links (1-based) that had a negative clearance
``first_contact_time_s``                   first control period with a negative clearance of the true state,
                                           seen at every period, not only at the logged rows [s] (null: none)
``first_contact_depth_m``                  deepest penetration of that first contact [m] (null: none)
``first_contact_link``                     its link (1-based; null: none)
``max_penetration_m``                      deepest penetration of the run, at every period [m] (0: none)
``contact_periods_s``                      control periods in contact times the period [s]
``control_energy``                         ``int tau^T tau dt`` [N^2 m^2 s], summed at the control rate
``torque_variation_per_s``                 total variation of tau at the control rate, per second [N m/s]:
                                           the chattering measure
``peak_torque``                            max ``|tau_i|`` [N m]
``final_kappa_hat``                        kappa_hat at the last logged sample (8 values)
``max_kappa_hat``                          the largest value of each kappa_hat over the run (8 values)
``settle_time_s``                           when saturation starts to count: ``min(20 s, duration / 2)`` [s]
``saturated_fraction_after_settle``        fraction of the control periods after ``settle_time_s`` with some motor
                                           at its torque limit, counted per period in the loop
                                           (:mod:`avsc.sim.saturation`); above 1 % a finished run is ``"saturated"``
``max_torque_step_after_settle_Nm``        the largest change of a joint torque from one control period to the
                                           next after ``settle_time_s`` [N m]: chattering between the limits shows
                                           as twice the limit
``periods_after_settle``                   the control periods counted after ``settle_time_s``
``all_finite``                             whether every logged value is finite
``faults``                                 what the faults of the run did (see :func:`fault_summary`)
=========================================  ===============================================================

The errors are against the desired path ``x_d``, except ``rms_model_error_second_half_m``,
which is against the reference model ``x_m`` that the laws actually track: with
``reference.start = "robot"`` the difference between the two is the reference model's own
transient from the robot's initial position.
Clearances are taken at the logged samples (every ``simulation.log_every`` periods); the ``*contact*`` keys and
``max_penetration_m`` at every control period (:mod:`avsc.sim.contact`), and ``collision``,
``min_clearance_m`` and ``collided_links`` take them in (``first_collision_time_s`` and
``collision_time_s`` stay those of the logged rows), so a contact
shorter than the log interval is not missed (a run read back from its folder has only the
logged rows: its ``metrics.json`` keeps what the run saw).  The energy and
torque variation are accumulated at every control period inside the loop and
read from the last logged sample.

:class:`MetricsAccumulator` computes all of them chunk by chunk, in memory that
does not grow with the run, so that a long run can be streamed to disk
without keeping its samples; :func:`compute_metrics` feeds it a whole
:class:`~avsc.results.result.Result` at once.  With a ``window`` it also gives the
metrics of consecutive time windows (:meth:`MetricsAccumulator.windows`).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..sim.faults import active_faults, count_dropped
from .outcomes import collision_message, run_status
from .result import Result
from .._glossary import VIEWS

WINDOW_COLUMNS = (
    ["t_start", "t_end", "rms_error_m", "max_error_m", "min_clearance_m", "torque_variation_per_s"]
    + [f"kappa_hat{g + 1}" for g in range(8)]
)
"""Columns of :meth:`MetricsAccumulator.windows` (``windows.csv``); kappa_hat at the window's last sample."""


@VIEWS
def tracking_error(res: Result) -> np.ndarray:
    """``|x - x_d|`` at every logged sample (rows,) [m]."""
    return np.linalg.norm(res.x - res.x_d, axis=1)


class MetricsAccumulator:
    """All metrics of a run, fed with its logged rows chunk by chunk.

    Parameters
    ----------
    scenario : Scenario
        The scenario that produced the rows.
    columns : list of str
        Column names of the rows (:func:`avsc.sim.models.column_names`).
    window : float, optional
        Length [s] of the windows of :meth:`windows` (none by default).

    Memory is constant in the number of rows (plus one small record per window).
    """

    def __init__(self, scenario, columns: list[str], *, window: Optional[float] = None):
        self.sc = scenario
        n = scenario.robot.n
        m = len(scenario.obstacles)
        self.n, self.m = n, m
        ix = {c: i for i, c in enumerate(columns)}
        self._t = ix["t"]
        xyz = ["x", "y", "z"] if "z" in ix else ["x", "y"]  # a spatial arm's position is 3-D
        self._xy = [ix[a] for a in xyz]
        self._xyd = [ix[f"{a}_d"] for a in xyz]
        self._xym = [ix[f"{a}_m"] for a in xyz]
        self._ori = ix.get("orientation_error")
        self.ori_sq2, self.ori_max2 = 0.0, -math.inf
        self._tau = [ix[f"tau{i + 1}"] for i in range(n)]
        self._kap = [ix[f"kappa_hat{g + 1}"] for g in range(8)]
        self._clear = [[ix[f"clearance{j + 1}_{i + 1}"] for i in range(n)] for j in range(m)]
        self._energy = ix["energy"]
        self._tv = ix["torque_variation"]
        self.half = scenario.simulation.duration / 2.0
        self.log_period = scenario.simulation.control_period * scenario.simulation.log_every
        lim = scenario.robot.torque_limits
        self.limits = np.asarray(lim, float) if lim else None
        self.failed = scenario.faults.failed_joint - 1  # -1: none
        self.t_fail = scenario.faults.failure_time
        self.window = window
        self.rows = 0
        self.all_finite = True
        self.sq = self.sq2 = self.sq_fail = self.sq_model2 = 0.0
        self.count2 = self.count_fail = 0
        self.max_err = self.max_err2 = -math.inf
        self.min_clear = np.full(n, math.inf)
        self.first_collision: Optional[float] = None
        self.collision_rows = 0
        self.collided = np.zeros(n, bool)
        self.peak = 0.0
        self.peak_failed = 0.0
        self.sat_any = 0
        self.sat_joint = np.zeros(n, np.int64)
        self.kappa_max = np.full(8, -math.inf)
        self.last: Optional[np.ndarray] = None
        self._win: dict[int, list] = {}

    def update(self, rows: np.ndarray) -> None:
        """Add a chunk of logged rows ``(r, ncol)`` (in time order)."""
        if rows.shape[0] == 0:
            return
        self.rows += rows.shape[0]
        self.all_finite = self.all_finite and bool(np.all(np.isfinite(rows)))
        t = rows[:, self._t]
        err = _distance(rows, self._xy, self._xyd)
        e2 = err * err
        self.sq += float(np.sum(e2))
        self.max_err = max(self.max_err, float(np.max(err)))
        second = t >= self.half
        if np.any(second):
            self.sq2 += float(np.sum(e2[second]))
            self.count2 += int(np.count_nonzero(second))
            self.max_err2 = max(self.max_err2, float(np.max(err[second])))
            em = _distance(rows[second], self._xy, self._xym)
            self.sq_model2 += float(np.sum(em * em))
            if self._ori is not None:
                eo = rows[second, self._ori]
                self.ori_sq2 += float(np.sum(eo * eo))
                self.ori_max2 = max(self.ori_max2, float(np.max(eo)))
        clear = None
        if self.m:
            clear = np.min(np.stack([rows[:, c] for c in self._clear]), axis=0)  # (r, n) over obstacles
            self.min_clear = np.minimum(self.min_clear, np.min(clear, axis=0))
            hit = clear < 0.0
            hit_row = np.any(hit, axis=1)
            if np.any(hit_row):
                if self.first_collision is None:
                    self.first_collision = float(t[np.argmax(hit_row)])
                self.collision_rows += int(np.count_nonzero(hit_row))
                self.collided |= np.any(hit, axis=0)
        tau = rows[:, self._tau]
        atau = np.abs(tau)
        self.peak = max(self.peak, float(np.max(atau)))
        if self.limits is not None:
            sat = atau >= self.limits
            self.sat_joint += np.count_nonzero(sat, axis=0)
            self.sat_any += int(np.count_nonzero(np.any(sat, axis=1)))
        if self.failed >= 0:
            after = t >= self.t_fail
            if np.any(after):
                self.sq_fail += float(np.sum(e2[after]))
                self.count_fail += int(np.count_nonzero(after))
                self.peak_failed = max(self.peak_failed, float(np.max(atau[after, self.failed])))
        kap = rows[:, self._kap]
        self.kappa_max = np.maximum(self.kappa_max, np.max(kap, axis=0))
        self.last = rows[-1].copy()
        if self.window is not None:
            self._update_windows(rows, t, err, clear)

    def _update_windows(self, rows, t, err, clear) -> None:
        w = np.floor(t / self.window).astype(np.int64)
        for wi in np.unique(w):
            sel = w == wi
            rec = self._win.get(int(wi))
            if rec is None:
                # [sum e^2, count, max e, min clearance, last row]
                rec = self._win[int(wi)] = [0.0, 0, -math.inf, math.inf, None]
            e = err[sel]
            rec[0] += float(np.sum(e * e))
            rec[1] += int(e.size)
            rec[2] = max(rec[2], float(np.max(e)))
            if clear is not None:
                rec[3] = min(rec[3], float(np.min(clear[sel])))
            rec[4] = rows[np.flatnonzero(sel)[-1]].copy()

    def windows(self) -> list[dict]:
        """Metrics of each window ``[w W, (w+1) W)`` that has samples (keys: :data:`WINDOW_COLUMNS`).

        ``torque_variation_per_s`` is the increase of the loop's ``torque_variation``
        accumulator between the last samples of this window and of the previous one,
        divided by the time between them.
        """
        out = []
        prev_tv, prev_t = 0.0, None
        for wi in sorted(self._win):
            sq, count, mx, mn, last = self._win[wi]
            t_last = float(last[self._t])
            if prev_t is None:
                dt = t_last  # the accumulator starts at t = 0
            else:
                dt = t_last - prev_t
            tv = float(last[self._tv])
            rec = {
                "t_start": wi * self.window,
                "t_end": min((wi + 1) * self.window, self.sc.simulation.duration),
                "rms_error_m": math.sqrt(sq / count),
                "max_error_m": mx,
                "min_clearance_m": mn,
                "torque_variation_per_s": (tv - prev_tv) / dt if dt > 0 else 0.0,
            }
            for g in range(8):
                rec[f"kappa_hat{g + 1}"] = float(last[self._kap[g]])
            out.append(rec)
            prev_tv, prev_t = tv, t_last
        return out

    def metrics(self, status: str = "ok", message: str = "", t_end: float = 0.0, saturation=None,
                contact=None) -> dict:
        """The metrics of the rows seen so far as a JSON-ready dict (module docstring).

        Parameters
        ----------
        status, message : str
            How the run ended.
        t_end : float
            Simulated time reached [s].
        saturation : array_like, optional
            The loop's saturation accumulators at the end of the run
            (``Result.final_state["saturation"]``, :mod:`avsc.sim.saturation`); None leaves their
            metrics NaN (a run not counted per period).
        contact : array_like, optional
            The loop's contact record at every control period (:mod:`avsc.sim.contact`;
            ``Result.final_state["contact"]``); None: only the logged rows are known.
        """
        from .outcomes import contact_summary

        have = self.rows > 0
        last = self.last
        t_last = float(last[self._t]) if have else 0.0
        tv = float(last[self._tv]) if have else 0.0
        min_clear = float(np.min(self.min_clear)) if self.m and have else math.inf
        per_link = self.min_clear.copy() if self.m and have else np.full(self.n, math.inf)
        collided_links = self.collided.copy()
        first = self.first_collision
        touch = contact_summary(contact, self.sc.simulation.control_period)
        if touch.get("first_contact_time_s") is not None:  # seen between the logged rows too
            min_clear = min(min_clear, -touch["max_penetration_m"])
            li = touch["first_contact_link"] - 1
            per_link[li] = min(per_link[li], -touch["first_contact_depth_m"])
            collided_links[li] = True
            first = touch["first_contact_time_s"]  # for the message; first_collision_time_s stays the logged one
        collided = bool(min_clear < 0.0)
        if run_status(status, collided) != status:  # finished, but a link entered an obstacle
            links = [i + 1 for i in range(self.n) if collided_links[i]]
            status, message = "collided", message or collision_message(
                first if first is not None else math.nan, links, touch.get("first_contact_depth_m"))
        out = {
            "status": status,
            "message": message,
            "t_end": float(t_end),
            "samples": self.rows,
            "rms_error_m": math.sqrt(self.sq / self.rows) if have else math.nan,
            "max_error_m": self.max_err if have else math.nan,
            "rms_error_second_half_m": math.sqrt(self.sq2 / self.count2) if self.count2 else math.nan,
            "max_error_second_half_m": self.max_err2 if self.count2 else math.nan,
            "rms_model_error_second_half_m": math.sqrt(self.sq_model2 / self.count2) if self.count2 else math.nan,
            "min_clearance_m": min_clear,
            "min_clearance_per_link_m": [float(v) for v in per_link],
            "collision": collided,
            "first_collision_time_s": self.first_collision,
            "collision_time_s": self.collision_rows * self.log_period,
            "collided_links": [i + 1 for i in range(self.n) if collided_links[i]],
            **touch,
            "control_energy": float(last[self._energy]) if have else 0.0,
            "torque_variation_per_s": tv / t_last if t_last > 0 else 0.0,
            "peak_torque": self.peak,
            "final_kappa_hat": [float(last[c]) for c in self._kap] if have else [math.nan] * 8,
            "max_kappa_hat": [float(v) for v in self.kappa_max] if have else [math.nan] * 8,
            **saturation_summary(saturation),
            "all_finite": self.all_finite,
            "faults": self._faults(t_end),
        }
        if self._ori is not None:  # spatial arms: the orientation error |log(R_e R_ref^T)| [rad]
            out["rms_orientation_error_second_half_rad"] = (
                math.sqrt(self.ori_sq2 / self.count2) if self.count2 else math.nan)
            out["max_orientation_error_second_half_rad"] = self.ori_max2 if self.count2 else math.nan
        return out

    def _faults(self, t_end: float) -> dict:
        sc = self.sc
        f = sc.faults
        T = sc.simulation.control_period
        k_end = int(round(t_end / T))
        dropped = int(count_dropped(f.seed, self.n, f.drop_probability, k_end))
        rows = max(self.rows, 1)
        failed = f.failed_joint > 0
        return {
            "active": active_faults(sc),
            "q_noise_std": f.q_noise_std,
            "dq_noise_std": f.dq_noise_std,
            "seed": f.seed,
            "drop_probability": f.drop_probability,
            "control_samples": k_end,
            "dropped_samples": dropped,
            "dropped_fraction": dropped / k_end if k_end else 0.0,
            "delay_samples": f.delay_samples,
            "torque_limits": list(sc.robot.torque_limits) or None,
            "saturated_fraction": self.sat_any / rows if self.limits is not None else 0.0,
            "saturated_fraction_per_joint": [float(c) / rows for c in self.sat_joint]
            if self.limits is not None
            else [0.0] * self.n,
            "failed_joint": f.failed_joint if failed else None,
            "failure_time_s": f.failure_time if failed else None,
            "failed_joint_peak_torque_after_failure": self.peak_failed if failed else None,
            "rms_error_after_failure_m": math.sqrt(self.sq_fail / self.count_fail)
            if failed and self.count_fail
            else None,
        }


def saturation_summary(sat: np.ndarray | None) -> dict:
    """The saturation metrics from the accumulators ``acc[o : o + 4]`` at the end of a run.

    Parameters
    ----------
    sat : (4,) float array or None
        The final accumulators (``Result.final_state["saturation"]``, :mod:`avsc.sim.saturation`); None: not counted.

    Returns
    -------
    dict
        ``settle_time_s``, ``periods_after_settle``, ``saturated_fraction_after_settle``
        (fraction of those periods with some motor at its limit) and
        ``max_torque_step_after_settle_Nm``; NaN where nothing was counted.
    """
    if sat is None or len(sat) < 4:
        return {"settle_time_s": float("nan"), "periods_after_settle": 0,
                "saturated_fraction_after_settle": float("nan"), "max_torque_step_after_settle_Nm": float("nan")}
    periods = int(sat[1])
    return {
        "settle_time_s": float(sat[0]),
        "periods_after_settle": periods,
        "saturated_fraction_after_settle": float(sat[2]) / periods if periods else float("nan"),
        "max_torque_step_after_settle_Nm": float(sat[3]) if periods else float("nan"),
    }


def _distance(rows: np.ndarray, a: list[int], b: list[int]) -> np.ndarray:
    """Euclidean distance between the column groups ``a`` and ``b`` (2 or 3 columns each), (rows,)."""
    if len(a) == 2:  # the planar arms' exact historical formula (bit-identical metrics)
        return np.hypot(rows[:, a[0]] - rows[:, b[0]], rows[:, a[1]] - rows[:, b[1]])
    return np.sqrt(np.sum((rows[:, a] - rows[:, b]) ** 2, axis=1))


@VIEWS
def compute_metrics(res: Result) -> dict:
    """All metrics of a run as a JSON-ready dict (see the module docstring)."""
    acc = MetricsAccumulator(res.scenario, res.columns)
    acc.update(res.data)
    return acc.metrics(res.status, res.message, res.t_end, res.final_state.get("saturation"),
                       contact=res.final_state.get("contact"))


@VIEWS
def window_metrics(res: Result, window: float) -> list[dict]:
    """Metrics of consecutive windows of ``window`` seconds (see :meth:`MetricsAccumulator.windows`).

    Parameters
    ----------
    window : float
        Window length [s], > 0.
    """
    acc = MetricsAccumulator(res.scenario, res.columns, window=window)
    acc.update(res.data)
    return acc.windows()


def json_safe(obj):
    """Replace non-finite floats by None so that the JSON is standard.

    Parameters
    ----------
    obj : object
        A JSON-ready structure (dicts, lists, numbers, strings), nested.
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, list):
        return [json_safe(v) for v in obj]
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    return obj
