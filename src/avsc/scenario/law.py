"""The ``[controller]`` table of a scenario file: the law's name and every gain of every law.

The paper's gains (eq. 10-16) come first, then the bounded adaptation's keys and the comparison
laws' (PD, sliding mode, computed torque, OSC, the damped pseudo-inverse, the QP baseline).
Cross-table checks (a gain list's length against the arm's joints, the QP baseline's posture)
are in :class:`avsc.scenario.schema.Scenario`.
"""
from __future__ import annotations

from typing import Any, Literal, Union

from pydantic import Field, field_validator, model_validator

from .._glossary import ARM
from .base import _Section, _short


KAPPA_MAX_1KHZ = 2.0
"""The bound of the bounded adaptation at a 1 ms control period (the soak page: 2 settles every
600 s case at 1 kHz, 3-5 chatter on the payload cases)."""


@ARM
def auto_kappa_max(control_period: float = 1e-3) -> float:
    """The number ``controller.kappa_max = "auto"`` stands for: ``2 min(1, 1 ms / T)``.

    Why ``1 / T``: between two samples the law's switching terms ``kappa_hat (alpha s +
    sat(s / phi))`` are held, so the change of ``s`` they cause over one period grows as
    ``T kappa_hat`` (times the arm's mobility, which the law does not know).  The loop stays
    inside its boundary layer, rather than switching between the motors' limits, while
    ``T kappa_hat`` stays below a bound; 2 was measured as that bound at 1 ms (a 600 s run
    of every spatial acceptance case settles, 3-5 chatter with a payload).  Faster rates keep
    2: the bound there was not measured higher, and every scene at 1 kHz or faster keeps the
    value it was verified with.  Measured at 1.5, 2 and 3 ms on the soak page.

    Parameters
    ----------
    control_period : float
        ``T`` [s].

    Returns
    -------
    float
        ``kappa_max`` (2 at 1 ms and below, 1 at 2 ms, 0.667 at 3 ms).
    """
    return KAPPA_MAX_1KHZ * min(1.0, 1e-3 / control_period)


class Controller(_Section):
    """The control law and its gains.  Defaults are the paper's Section 4."""

    name: str = "avs"
    """A name from ``avsc controllers``."""
    Lambda1: Union[float, list[float]] = 10.0
    """Sliding-surface matrix of eq. (10): a scalar (times I) or the n diagonal entries; > 0."""
    alpha: Union[float, list[float]] = 20.0
    """``alpha`` of eq. (15): scalar or 8 values in the order k10, k11, k12, k20, k21, k22, k3, k4."""
    w: Union[float, list[float]] = 5.0
    """Adaptation rates of eq. (16): scalar or 8 values."""
    beta: Union[float, list[float]] = 5.0
    """sigma-modification weights of eq. (16): scalar or 8 values."""
    K1_bar: float = 2.0
    """Fill value of K1bar (n,) (reading note 2: 2 ones(3, 1))."""
    K2_bar: float = 2.0
    """Fill value of K2bar = [C C] (n, 2n), C = 2 ones(3, 3)."""
    K3_bar: float = 2.0
    """Fill value of K3bar = [C C] (n, 2n)."""
    K4_bar: float = 2.0
    """Fill value of K4bar = C (n, n)."""
    K3_diagonal: list[float] = Field(default_factory=list, max_length=6)
    """Spatial arms: ``K3bar = [diag(Kp) | diag(Kd)]`` from the 6 values ``[Kp position [N/m],
    Kp orientation [N m/rad], Kp h, Kd position [N s/m], Kd orientation [N m s/rad], Kd h]``, with
    K1bar = K2bar = K4bar = 0 (K1_bar, K2_bar, K3_bar and K4_bar are the planar arms' fills and
    unused there); empty: resolved to ``[1500, 60, 5, 80, 4, 0.5]``."""
    kappa_hat0: Union[float, list[float]] = 0.0
    """Initial adaptive gains kappa_hat(0): scalar or 8 values, >= 0."""
    boundary_layer: float = Field(default=0.0, ge=0.0, le=1e3)
    """phi: 0 keeps the paper's sgn(.); phi > 0 uses sat(./phi) (laws avs*, pd-sign, pd-sliding)."""
    adaptation: Literal["eq16", "bounded"] = "bounded"
    """How kappa_hat adapts (laws avs, avs-53): ``"eq16"``, the paper's eq. (16) as printed (the
    ``paper`` scenes); ``"bounded"``, eq. (16) with a dead zone on ``s`` matched to the boundary
    layer, a projection onto ``[0, kappa_max]`` and a sigma-modification leak, so that the gains
    settle on long runs (:mod:`avsc.control.adaptation`)."""
    adaptation_dead_zone: float = Field(default=1.0, ge=0.0, le=100.0)
    """Bounded adaptation: half-width of the dead zone on each component of s, as a multiple of
    ``boundary_layer`` (1: the layer itself; 0: none): no adaptation while ``|s_i| <= d``,
    ``d = adaptation_dead_zone * boundary_layer``.  Unused by ``"eq16"``."""
    kappa_max: Union[float, Literal["auto"]] = "auto"
    """Bounded adaptation: the upper bound of every kappa_hat (> 0, <= 1e9, >= every ``kappa_hat0``).
    ``"auto"`` is ``2 min(1, 1 ms / T)`` with ``T = simulation.control_period`` (2 at 1 kHz and
    faster, 1 at 2 ms: the sampled loop's switching gain is bounded in ``kappa T``; see
    :func:`auto_kappa_max`), resolved when the scenario is validated.  Unused by ``"eq16"``."""

    @field_validator("kappa_max", mode="before")
    @classmethod
    def _kappa_max(cls, v: Any) -> Any:
        if v == "auto":
            return v
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 < v <= 1e9
        if not ok:
            raise ValueError(f'must be a number > 0 and <= 1e9, or "auto"; got {_short(v)}')
        return float(v)

    adaptation_leak: float = Field(default=0.03, ge=0.0, le=1e3)
    """Bounded adaptation: sigma-modification leakage sigma [1/s], ``- sigma kappa_hat`` in every rate
    (0: none).  Unused by ``"eq16"``."""
    # --- the paper's fixed-gain comparison laws (51), (52); Section 4 gains
    Kp: float = Field(default=200.0, ge=0.0, le=1e6)
    """Proportional gain of (51) and (52) on the end-effector rows of u* [N/m]."""
    Kv: float = Field(default=20.0, ge=0.0, le=1e6)
    """Derivative gain of (51) and (52) [N s/m]."""
    rho: float = Field(default=200.0, ge=0.0, le=1e6)
    """Switching gain of (51), rho sgn(eps) [N]."""
    upsilon: float = Field(default=20.0, ge=0.0, le=1e6)
    """Switching gain of (52), upsilon sgn(eps' + zeta eps) [N]."""
    zeta: float = Field(default=10.0, ge=0.0, le=1e6)
    """Slope of the sliding surface of (52) [1/s]."""
    # --- model-based baselines (their own estimated model, see [estimate])
    ct_Kp: float = Field(default=200.0, ge=0.0, le=1e8)
    """Computed torque: stiffness of the error dynamics E'' + Kv E' + Kp E = 0 [1/s^2]."""
    ct_Kv: float = Field(default=20.0, ge=0.0, le=1e6)
    """Computed torque: damping of the error dynamics [1/s]."""
    osc_Kp: float = Field(default=200.0, ge=0.0, le=1e8)
    """Operational-space control: task stiffness [1/s^2]."""
    osc_Kv: float = Field(default=20.0, ge=0.0, le=1e6)
    """Operational-space control: task damping [1/s]."""
    osc_eta: float = Field(default=0.01, ge=0.0, le=1e6)
    """Operational-space control: FIRAS gain eta of U = eta/2 (1/d - 1/d0)^2 [J m^2]."""
    osc_d0: float = Field(default=0.1, gt=0.0, le=100.0)
    """Operational-space control: range d0 of the FIRAS potential [m]."""
    osc_posture: float = Field(default=1.0, ge=0.0, le=1e6)
    """Operational-space control: null-space posture stiffness towards q = 0 [N m/rad]."""
    osc_null_damping: float = Field(default=2.0, ge=0.0, le=1e6)
    """Operational-space control: null-space joint damping [N m s/rad]."""
    dls_sigma: float = Field(default=0.05, gt=0.0, le=1e3)
    """Damped least squares: smallest singular value below which damping starts (units of the Jacobian)."""
    dls_damping: float = Field(default=0.1, gt=0.0, le=1e3)
    """Damped least squares: damping lambda_max at a singularity (units of the Jacobian)."""
    # --- the reactive QP baseline "qp-damper" (velocity dampers, its own estimated model)
    qp_Kp: float = Field(default=400.0, ge=0.0, le=1e8)
    """QP baseline: task stiffness of the desired acceleration [1/s^2]."""
    qp_Kv: float = Field(default=40.0, ge=0.0, le=1e6)
    """QP baseline: task damping of the desired acceleration [1/s]."""
    qp_xi: float = Field(default=0.5, gt=0.0, le=100.0)
    """QP baseline: velocity-damper gain xi, the approach speed allowed at d = qp_d_influence [m/s]."""
    qp_d_influence: float = Field(default=0.15, gt=0.0, le=10.0)
    """QP baseline: clearance d_i below which a link's damper is active [m]; > qp_d_safe."""
    qp_d_safe: float = Field(default=0.005, ge=0.0, le=10.0)
    """QP baseline: clearance d_s the dampers keep [m]."""
    qp_max_rate: float = Field(default=3.0, gt=0.0, le=1e3)
    """QP baseline: joint-rate bound ``|q'|`` [rad/s]."""
    qp_max_accel: float = Field(default=50.0, gt=0.0, le=1e6)
    """QP baseline: joint-acceleration bound ``|q''|`` [rad/s^2]."""
    qp_horizon: float = Field(default=0.01, gt=0.0, le=1.0)
    """QP baseline: look-ahead h over which the dampers and rate bounds hold ``q' + h q''`` [s]."""
    qp_weight: float = Field(default=1e-3, gt=0.0, le=1e3)
    """QP baseline: weight w of the joint-space term ``1/2 w |q'' + D q'|^2`` beside the task's (keeps the QP strictly convex)."""
    qp_null_damping: float = Field(default=10.0, ge=0.0, le=1e6)
    """QP baseline: damping D of the self-motion in that term [1/s]."""
    qp_posture: float = Field(default=25.0, ge=0.0, le=1e6)
    """QP baseline: stiffness K of the posture held in that term, q'' = -K (q - qp_posture_target) - D q' [1/s^2]."""
    qp_posture_target: list[float] = Field(default_factory=list, max_length=20)
    """QP baseline: the posture [rad] held by the redundancy; empty: the working posture of the
    paper's criterion (planar arms, the one its law settles in without obstacles) or robot.q0
    (spatial arms)."""

    @field_validator("alpha", "w", "beta", "kappa_hat0")
    @classmethod
    def _eight(cls, v: Any, info: Any) -> Any:
        vals = v if isinstance(v, list) else [v]
        if isinstance(v, list) and len(v) != 8:
            raise ValueError(f"needs 1 or 8 values (k10, k11, k12, k20, k21, k22, k3, k4); got {len(v)}")
        lo_strict = info.field_name in ("w", "beta")
        for x in vals:
            if (lo_strict and x <= 0) or x < 0 or x > 1e9:
                raise ValueError(f"must be {'>' if lo_strict else '>='} 0 and <= 1e9; got {x}")
        return v

    @model_validator(mode="after")
    def _adaptation(self) -> "Controller":
        if self.adaptation == "bounded" and self.kappa_max != "auto" and self._largest_kappa_hat0 > self.kappa_max:
            raise ValueError(f"kappa_hat0 must be <= kappa_max = {self.kappa_max:g} "
                             f"(bounded adaptation); got {self._largest_kappa_hat0:g}")
        return self

    @property
    def _largest_kappa_hat0(self) -> float:
        """The largest of the initial gains ``kappa_hat0``."""
        return max(self.kappa_hat0) if isinstance(self.kappa_hat0, list) else self.kappa_hat0

    def with_kappa_max(self, control_period: float) -> "Controller":
        """This table with ``kappa_max = "auto"`` replaced by its number for ``control_period`` [s]."""
        if self.kappa_max != "auto":
            return self
        bound = auto_kappa_max(control_period)
        if self.adaptation == "bounded" and self._largest_kappa_hat0 > bound:
            raise ValueError(f'controller.kappa_hat0: must be <= kappa_max = {bound:g} ("auto" at '
                             f"simulation.control_period = {control_period:g} s); got {self._largest_kappa_hat0:g}")
        return self.model_copy(update={"kappa_max": bound})

    @property
    def dead_zone_width(self) -> float:
        """The dead zone's half-width ``d = adaptation_dead_zone * boundary_layer`` (units of s)."""
        return float(self.adaptation_dead_zone * self.boundary_layer)

    @field_validator("Lambda1")
    @classmethod
    def _lambda(cls, v: Any) -> Any:
        for x in v if isinstance(v, list) else [v]:
            if not 0.0 < x <= 1e6:
                raise ValueError(f"must be > 0 and <= 1e6 (positive definite); got {x}")
        return v

    @field_validator("K1_bar", "K2_bar", "K3_bar", "K4_bar")
    @classmethod
    def _kbar(cls, v: float) -> float:
        if abs(v) > 1e6:
            raise ValueError(f"must be within [-1e6, 1e6]; got {v}")
        return v
