"""Metrics: pure functions of a logged :class:`~avsc.result.Result`.

=================================  =================================================================================
key                                meaning
=================================  =================================================================================
``rms_error_m``                    RMS of ``|x - x_d|`` over all logged samples [m]
``max_error_m``                    max of ``|x - x_d|`` [m]
``rms_error_second_half_m``        the same over ``t >= duration / 2`` [m]
``max_error_second_half_m``        [m]
``rms_model_error_second_half_m``  RMS of ``|x - x_m|`` (against the reference model) over ``t >= duration / 2`` [m]
``min_clearance_m``                smallest clearance of any obstacle from any link [m]
``min_clearance_per_link_m``       per link, over all obstacles [m]
``collision``                      whether any clearance was negative
``control_energy``                 ``int tau^T tau dt`` [N^2 m^2 s], summed at the control rate
``torque_variation_per_s``         total variation of tau at the control rate, per second [N m/s]
``peak_torque``                    max ``|tau_i|`` [N m]
``final_kappa_hat``                kappa_hat at the last logged sample (8 values)
``status``                         ``"ok"``, ``"diverged"`` or ``"interrupted"``
=================================  =================================================================================

The errors are against the desired path ``x_d``, except ``rms_model_error_second_half_m``,
which is against the reference model ``x_m`` that the laws actually track: with
``reference.start = "robot"`` the difference between the two is the reference model's own
transient from the robot's initial position.
Clearances are taken at the logged samples (1 kHz by default).  The energy and
torque variation are accumulated at every control period inside the loop and
read from the last logged sample.
"""
from __future__ import annotations

import math

import numpy as np

from .result import Result


def tracking_error(res: Result) -> np.ndarray:
    """``|x - x_d|`` at every logged sample (rows,) [m]."""
    return np.linalg.norm(res.x - res.x_d, axis=1)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v * v))) if v.size else math.nan


def _max(v: np.ndarray) -> float:
    return float(np.max(v)) if v.size else math.nan


def compute_metrics(res: Result) -> dict:
    """All metrics of a run as a JSON-ready dict (see the module docstring)."""
    err = tracking_error(res)
    t = res.t
    half = res.scenario.simulation.duration / 2.0
    second = err[t >= half]
    n = res.n
    m = len(res.scenario.obstacles)
    if m and len(t):
        clear = np.stack([res.clearance(j) for j in range(m)])  # (m, rows, n)
        per_link = np.min(clear, axis=(0, 1))
        min_clear = float(np.min(per_link))
    else:
        per_link = np.full(n, math.inf)
        min_clear = math.inf
    tau = res.tau
    t_last = float(t[-1]) if len(t) else 0.0
    energy = float(res["energy"][-1]) if len(t) else 0.0
    tv = float(res["torque_variation"][-1]) if len(t) else 0.0
    kap = res.kappa_hat[-1] if len(t) else np.full(8, math.nan)
    finite = bool(np.all(np.isfinite(res.data))) if res.data.size else True
    return {
        "status": res.status,
        "message": res.message,
        "rms_error_m": _rms(err),
        "max_error_m": _max(err),
        "rms_error_second_half_m": _rms(second),
        "max_error_second_half_m": _max(second),
        "rms_model_error_second_half_m": _rms(np.linalg.norm(res.x - res.x_m, axis=1)[t >= half]),
        "min_clearance_m": min_clear,
        "min_clearance_per_link_m": [float(v) for v in per_link],
        "collision": bool(min_clear < 0.0),
        "control_energy": energy,
        "torque_variation_per_s": tv / t_last if t_last > 0 else 0.0,
        "peak_torque": float(np.max(np.abs(tau))) if tau.size else 0.0,
        "final_kappa_hat": [float(v) for v in kap],
        "all_finite": finite,
        "t_end": float(res.t_end),
    }


def json_safe(obj):
    """Replace non-finite floats by None so that the JSON is standard."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, list):
        return [json_safe(v) for v in obj]
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    return obj
