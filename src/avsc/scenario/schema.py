"""Scenarios: TOML files validated into frozen objects.

A scenario file holds the tables ``[robot]``, ``[simulation]``,
``[[obstacles]]``, ``[reference]``, ``[criterion]``, ``[controller]``,
``[estimate]``, ``[faults]`` and ``[plant]``.  Every key has a default, and the
defaults are the ``paper`` scenario (Section 4 of the paper plus our
documented choices for what it leaves open), so a file needs to give only
what differs.  A file may start from another scenario with
``extends = "NAME"`` (a built-in name, or a path relative to the file).

Loading never executes code: TOML only.  Errors are raised as
:class:`ScenarioError` with a one-line message naming the field.
"""
# The schema reads top to bottom in the order of a scenario file, every table and key with its
# type, range and docstring.  The [controller] table (every law's gains) is in law.py, the shared
# base model in base.py; loading, the geometry checks and the resolved output live beside it
# (load.py, geometry.py, resolved.py).
from __future__ import annotations

import math

import re
from typing import Any, Literal, Union

from pydantic import (
    Field,
    field_validator,
    model_validator,
)

from .._glossary import ARM
from .base import _short, _one_line, _Section, _within
from .law import Controller
from .geometry import _check_obstacles_clear, _check_reach
from .resolved import H_SCALE_MAX, resolved_h_scale, to_toml


class ScenarioError(ValueError):
    """A scenario that cannot be loaded; the message is one line naming the field.

    Control characters (a newline in a file name, say) are escaped, so the
    message always prints as a single line.

    Parameters
    ----------
    message : str
        What is wrong, naming the field (``robot.link_masses: ...``).
    """

    def __init__(self, message: str):
        super().__init__(_one_line(message))


class Robot(_Section):
    """The arm. Link lists have one entry per link; their common length is ``n``.

    The controller of the paper sees only ``link_lengths`` (kinematics); masses,
    inertias, friction and payload belong to the simulated plant.  With a spatial
    ``model`` (a built-in arm or an MJCF/URDF file, :mod:`avsc.scenario.spatial`) the
    link lists are unused and ``n`` is the number of ``joints``.
    """

    model: str = Field(default="planar", min_length=1, max_length=4096)
    """``planar`` (the chain of ``link_lengths``), a built-in spatial arm (``panda``, ``iiwa14``) or the
    path of an MJCF (``.xml``) or URDF (``.urdf``) file: in a scenario file, relative to that file's
    folder; on the command line (``--set``), to the working folder; resolved to an absolute path."""
    joints: list[str] = Field(default_factory=list, max_length=20)
    """Spatial arms: the controlled joints in chain order (empty: every hinge joint; resolved to names)."""
    end_effector: str = Field(default="", max_length=200)
    """Spatial arms: the end-effector site or body (empty: the first site carried by the last joint's
    body or a body below it, as the built-in arms' ``flange``, else that body; resolved to a name)."""
    capsules: Literal["geometry", "joints"] = "geometry"
    """Spatial arms: link capsules from the model's capsule/sphere/cylinder geoms, or one per link from
    each joint origin to the next with ``capsule_radius``."""
    capsule_radius: float = Field(default=0.05, gt=0.0, le=10.0)
    """Spatial arms with ``capsules = "joints"``: the capsules' radius [m]."""
    package_paths: list[str] = Field(default_factory=list, max_length=20)
    """Spatial arms from URDF: folders searched for ``package://`` URIs (relative ones as ``model``;
    resolved to absolute paths)."""
    armature: list[float] = Field(default_factory=list, max_length=20)
    """Spatial arms: each controlled joint's armature, its motor's rotor inertia seen through the gear
    [kg m^2], >= 0; one number is used for every joint (empty: the model file's, or 0.1 where the file
    gives none of the controlled joints one, as a URDF never does; resolved to one per joint).  Plant
    only: the paper's law never sees it; the baselines' estimated model is built with it."""
    damping: list[float] = Field(default_factory=list, max_length=20)
    """Spatial arms: each controlled joint's viscous damping [N m s/rad], >= 0; one number is used for
    every joint (empty: the model file's; resolved to one per joint).  Plant only, as ``armature``."""
    frictionloss: list[float] = Field(default_factory=list, max_length=20)
    """Spatial arms: each controlled joint's dry friction, MuJoCo's ``frictionloss`` [N m], >= 0; one
    number is used for every joint (empty: the model file's; resolved to one per joint).  Plant only."""
    task: Literal["pose", "position"] = "pose"
    """Spatial arms: the end effector's ``pose`` (m = 6: position and orientation) or ``position``
    only (m = 3); ``k = n - m >= 1`` null-space coordinates h.  Planar arms: ``pose`` (their planar
    position task, m = 2)."""

    link_lengths: list[float] = Field(default=[0.5, 0.5, 0.5], min_length=2, max_length=20)
    """Link lengths [m], each > 0."""
    link_masses: list[float] = Field(default=[1.0, 1.0, 1.0], min_length=2, max_length=20)
    """Link masses [kg], each > 0; one number is used for every link (absent: 1 kg each)."""
    link_com: list[float] = Field(default=[0.25, 0.25, 0.25], min_length=2, max_length=20)
    """Distance from each joint to its link's centre of mass [m], in [0, length]; one number is
    used for every link (absent: the middle of each link, as for a uniform rod)."""
    link_inertias: list[float] = Field(default=[1.0 / 48.0] * 3, min_length=2, max_length=20)
    """Inertia of each link about its centre of mass [kg m^2], >= 0; one number is used for every
    link (absent: the uniform rod's m L^2 / 12 from link_masses and link_lengths)."""
    gravity: float = Field(default=9.81, ge=0.0, le=100.0)
    """Gravity [m/s^2], acting along -y."""
    viscous_friction: list[float] = Field(default_factory=list)
    """Viscous friction per joint [N m s/rad], >= 0 (empty: none)."""
    coulomb_friction: list[float] = Field(default_factory=list)
    """Coulomb friction per joint [N m], >= 0 (empty: none), smoothed as f tanh(dq / coulomb_velocity)."""
    coulomb_velocity: float = Field(default=0.01, gt=0.0, le=10.0)
    """Velocity scale of the smooth Coulomb model [rad/s]."""
    torque_limits: list[float] = Field(default_factory=list)
    """Actuator torque limits per joint [N m], > 0 (empty: unlimited); one number is used for every
    joint.  Spatial arms: at most the motors' own limits of the model file, which apply anyway."""
    payload_mass: float = Field(default=0.0, ge=0.0, le=1000.0)
    """A point mass at the end effector [kg]: plant only, never in any controller's model."""
    q0: list[float] = Field(default_factory=list)
    """Initial joint angles [rad] (empty: zeros, the stretched singular pose of Fig. 5, for planar arms;
    for spatial arms the model's ``home`` keyframe, or its first, or without keyframes the middle of
    each joint's range).  Spatial arms: within the joint limits and not singular for the task."""
    dq0: list[float] = Field(default_factory=list)
    """Initial joint rates [rad/s] (empty: zeros)."""

    @property
    def spatial(self) -> bool:
        """Whether the arm is a spatial one (``model`` other than ``planar``)."""
        return self.model != "planar"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints) if self.spatial else len(self.link_lengths)

    @model_validator(mode="before")
    @classmethod
    def _broadcast(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        for key in ("armature", "damping", "frictionloss"):  # one number: every joint (scenario.spatial)
            v = data.get(key)
            if isinstance(v, float) or (isinstance(v, int) and not isinstance(v, bool) and abs(v) <= 2**53):
                data = {**data, key: [float(v)]}
        if data.get("model", "planar") != "planar":
            v = data.get("torque_limits")  # one number: every joint (broadcast by scenario.spatial)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                data = {**data, "torque_limits": [float(v)]}
            return data  # a spatial arm's lists are checked against its model (scenario.spatial)
        data = dict(data)
        lengths = data.get("link_lengths", [0.5, 0.5, 0.5])
        if not isinstance(lengths, list):
            return data
        n = len(lengths)
        for key in ("link_masses", "link_com", "link_inertias", "viscous_friction", "coulomb_friction", "q0", "dq0",
                    "torque_limits"):
            v = data.get(key, [])
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                if isinstance(v, float) or abs(v) <= 2**53:  # a huge integer is left for the field to refuse
                    data[key] = [float(v)] * n
            elif isinstance(v, list) and not v and key in ("viscous_friction", "coulomb_friction", "q0", "dq0"):
                data[key] = [0.0] * n
        # the dynamics a user need not write out: 1 kg uniform rods of the given lengths
        # (only from usable lengths: bad ones are reported on their own, not through their rods)
        numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) and 1e-6 <= x <= 1e6 for x in lengths)
        if "link_masses" not in data:
            data["link_masses"] = [1.0] * n
        masses = data["link_masses"]
        if numbers and "link_com" not in data:
            data["link_com"] = [0.5 * float(L) for L in lengths]
        if numbers and "link_inertias" not in data:
            ok = isinstance(masses, list) and len(masses) == n and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in masses
            )
            # with unusable masses (reported on their own) the rods are 1 kg ones, of the right count
            data["link_inertias"] = [
                (float(m) if ok else 1.0) * float(L) ** 2 / 12.0 for m, L in zip(masses if ok else [1.0] * n, lengths)
            ]
        return data

    @model_validator(mode="after")
    def _check(self) -> "Robot":
        if self.spatial:
            return self
        problems = []  # every problem at once, in one line
        n = self.n
        for key in ("link_masses", "link_com", "link_inertias", "viscous_friction", "coulomb_friction", "q0", "dq0"):
            v = getattr(self, key)
            if len(v) != n:
                problems.append(f"{key}: needs {n} entries, one per link (link_lengths has {n}), or one number; "
                                f"got {len(v)}")
        if self.torque_limits and len(self.torque_limits) != n:
            problems.append(f"torque_limits: needs {n} entries, one number or none; got {len(self.torque_limits)}")
        def entries(key: str, bad: list[int], rule: str) -> None:
            # the first bad entry of a list, and how many more: one line stays short
            if bad:
                i = bad[0]
                more = f" (and {len(bad) - 1} more entries)" if len(bad) > 1 else ""
                problems.append(f"{key}[{i}]: must be {rule}; got {getattr(self, key)[i]}{more}")

        entries("link_lengths", [i for i, x in enumerate(self.link_lengths) if not 1e-6 <= x <= 1e6],
                "> 0 (at least 1e-6) and <= 1e6")
        for key, lo, strict in (
            ("link_masses", 0.0, True),
            ("link_inertias", 0.0, False),
            ("viscous_friction", 0.0, False),
            ("coulomb_friction", 0.0, False),
            ("torque_limits", 0.0, True),
        ):
            bad = [i for i, x in enumerate(getattr(self, key)) if (strict and x <= lo) or (not strict and x < lo) or x > 1e6]
            entries(key, bad, f"{'>' if strict else '>='} {lo} and <= 1e6")
        bad = [i for i, (c, L) in enumerate(zip(self.link_com, self.link_lengths)) if not 0.0 <= c <= L]
        if bad:
            i = bad[0]
            more = f" (and {len(bad) - 1} more entries)" if len(bad) > 1 else ""
            problems.append(f"link_com[{i}]: must be in [0, link_lengths[{i}]] = [0, {self.link_lengths[i]}]; "
                            f"got {self.link_com[i]}{more}")
        for key in ("q0", "dq0"):
            entries(key, [i for i, x in enumerate(getattr(self, key)) if abs(x) > 1e3], "within [-1000, 1000]")
        if problems:
            raise ValueError("; ".join(problems))
        return self


class Simulation(_Section):
    """The digital loop: a controller sampled every ``control_period``, torques held between samples."""

    duration: float = Field(default=20.0, gt=0.0, le=1e5)
    """Simulated time [s]."""
    control_period: float = Field(default=1e-4, gt=0.0, le=0.1)
    """Controller sampling period [s] (0.1 ms: 10 kHz)."""
    plant_substeps: int = Field(default=1, ge=1, le=1000)
    """RK4 steps of the plant per control period."""
    log_every: int = Field(default=10, ge=1, le=10_000_000)
    """Log one sample every this many control periods (default: 1 kHz at 10 kHz)."""
    max_joint_speed: float = Field(default=100.0, gt=0.0, le=1e6)
    """A joint rate above this [rad/s] counts as divergence and stops the run."""
    max_torque: float = Field(default=1e4, gt=0.0, le=1e12)
    """A commanded joint torque above this [N m] counts as divergence and stops the run before
    it is applied: an unstable sampled loop makes the torques grow by orders of magnitude from one
    control period to the next, before the joint rates do."""

    @model_validator(mode="after")
    def _check(self) -> "Simulation":
        steps = self.duration / self.control_period
        if steps > 2e9:
            raise ValueError(f"duration/control_period: at most 2e9 control steps; got {steps:.3g}")
        if round(steps) < 1:
            raise ValueError(
                f"duration: must be at least one control_period ({self.control_period:g} s); got {self.duration:g}"
            )
        return self

    @property
    def n_steps(self) -> int:
        """Number of control periods in the run."""
        return int(round(self.duration / self.control_period))


class Obstacle(_Section):
    """A moving circle (a sphere for spatial arms).  ``motion`` selects how ``position`` etc. are used.

    Planar arms take 2 entries in ``position`` and ``velocity`` (z = 0), spatial arms 3.  The
    bounce moves along ``direction`` and the circle lies in the plane normal to ``axis``
    (:mod:`avsc.control.obstacles`, one motion for every arm); on a planar arm ``direction``
    lies in the x-y plane and ``axis`` is z.

    * ``paper`` (eq. 49): ``position + amplitude (1 - |sin(pi frequency t)|) direction``
      (the paper's: ``x = position[0]``, ``y = position[1] + ...``, the default ``direction`` +y);
    * ``static``: at ``position``;
    * ``linear``: ``position + velocity t``;
    * ``circular``: centre ``position``, orbit radius ``amplitude``, ``frequency`` [Hz], ``phase`` [rad].
    """

    radius: float = Field(default=0.05, gt=0.0, le=100.0)
    """Radius [m]; the paper wraps the obstacle in a circle of 0.05 m."""
    motion: Literal["paper", "static", "linear", "circular"] = "paper"
    """How the obstacle moves: ``paper`` (eq. 49), ``static``, ``linear`` or ``circular`` (see above)."""
    position: list[float] = Field(default=[0.1, 0.0], min_length=2, max_length=3)
    """Position [m]: the fixed point (``static``), the start (``linear``), the centre of the orbit
    (``circular``) or ``x`` and the lowest ``y`` of the bounce (``paper``); 3 entries for spatial arms."""
    velocity: list[float] = Field(default=[0.0, 0.0], min_length=2, max_length=3)
    """Velocity [m/s], ``linear`` only; 3 entries for spatial arms (absent: zero)."""
    direction: list[float] = Field(default=[0.0, 1.0, 0.0], min_length=3, max_length=3)
    """``paper``: the direction of the bounce (normalised; planar arms: in the x-y plane, a z entry of 0)."""
    axis: list[float] = Field(default=[0.0, 0.0, 1.0], min_length=3, max_length=3)
    """``circular``: the axis of the orbit (normalised; planar arms: z, ``[0, 0, 1]`` or ``[0, 0, -1]``)."""
    amplitude: float = Field(default=0.2, ge=0.0, le=100.0)
    """Amplitude [m]: the height of the bounce (``paper``) or the orbit radius (``circular``)."""
    frequency: float = Field(default=0.5, ge=0.0, le=1000.0)
    """Frequency [Hz], ``paper`` and ``circular``."""
    phase: float = Field(default=0.0, ge=-1e3, le=1e3)
    """Phase [rad], ``circular`` only."""
    links: list[int] = Field(default=[1], max_length=20)
    """Links (1-based) kept clear of this obstacle by the criterion; the paper constrains link 1."""

    @field_validator("position", "velocity")
    @classmethod
    def _bounded(cls, v: list[float]) -> list[float]:
        return _within(v, 1e6)

    @field_validator("direction", "axis")
    @classmethod
    def _unit(cls, v: list[float]) -> list[float]:
        _within(v, 1e6)
        if sum(x * x for x in v) < 1e-12:
            raise ValueError(f"must be a non-zero vector; got {v}")
        return v


class Reference(_Section):
    """The desired path and the reference model (eq. 8)."""

    path: Literal["eight", "circle"] = "eight"
    """The desired path: ``eight`` (the paper's Fig. 4, ``x = cx + ax sin 4 pi f t``,
    ``y = cy + ay cos 2 pi f t``) or ``circle`` (radius ``amplitude``)."""
    center: list[float] = Field(default=[1.0, 0.0], min_length=2, max_length=3)
    """Centre of the desired path [m]; 3 entries for spatial arms."""
    amplitude: list[float] = Field(default=[0.1, 0.1], min_length=2, max_length=3)
    """Half-widths along x and y [m]; spatial arms: along x, y, z, the z entry following the x
    formula (:mod:`avsc.control.reference`), at the start orientation of the end effector."""
    frequency: float = Field(default=0.5, gt=0.0, le=100.0)
    """``fo`` [Hz]."""
    phase: float = Field(default=0.0, ge=-1e3, le=1e3)
    """Phase of the desired path [rad]."""
    model: list[float] = Field(default=[-1.0, -1.0, 1.0], min_length=3, max_length=3)
    """``[a1, a2, b]``: ``Xm'' = a1 Xm + a2 Xm' + b r``; the corrected paper values are [-1, -1, 1]."""
    start: Literal["robot", "desired"] = "robot"
    """Initial ``xm``: the robot's initial extended state, or the desired trajectory at t = 0."""

    @field_validator("center", "amplitude", "model")
    @classmethod
    def _bounded(cls, v: list[float]) -> list[float]:
        return _within(v, 1e6)

    @model_validator(mode="after")
    def _check(self) -> "Reference":
        a1, a2, b = self.model
        if b == 0.0:
            raise ValueError("model[2] (b): must be non-zero")
        if not (a1 < 0.0 and a2 < 0.0):
            raise ValueError(f"model: a1 and a2 must be < 0 for a stable reference model; got {self.model}")
        return self


@ARM
def auto_h_normalize(control_period: float = 1e-4) -> float:
    """The number ``criterion.h_normalize = "auto"`` stands for: ``0.1 sqrt(T / 0.1 ms)``.

    Returns
    -------
    float
        ``nu`` (0.1 at 10 kHz, 0.316 at 1 kHz).
    """
    return 0.1 * math.sqrt(control_period / 1e-4)


class Criterion(_Section):
    """The null-space criterion Omega behind h = N^T dOmega/dq (our choice; see :mod:`avsc.control.criterion`)."""

    k_q: float = Field(default=1.0, ge=0.0, le=1e6)
    """Joint-energy weight [N m/rad]: Omega contains ``1/2 k_q |q|^2``."""
    k_obstacle: float = Field(default=20.0, ge=0.0, le=1e6)
    """Barrier height at contact (d = 0) [J].  The default 20 goes with ``d0 = 0.2`` (docs, "Avoidance
    where it matters"); the ``paper`` scenes and spatial arms that leave it unset use 2."""
    d0: float = Field(default=0.2, gt=0.0, le=100.0)
    """Range of the barrier [m]: it acts where the clearance is below d0.  The default 0.2 lets the
    barrier act before an obstacle reaches the links, with the state-dependent scale of h
    (``h_normalize``) keeping the h-axis stable as it grows; the ``paper`` scenes and spatial arms that
    leave it unset use 0.1."""
    h_scale: Union[float, Literal["auto"]] = "auto"
    """``c`` in ``X = [x; c h]`` (> 0, <= 1e6): the same as using ``c Omega`` as the criterion, so the
    zero set of h is unchanged; 1 is the paper's law (the ``paper`` scenes set it).  ``"auto"`` is resolved when the scenario is
    validated, from the kinematics and the criterion only (planar arms: :mod:`avsc.control.hscale`; spatial
    arms: :func:`avsc.scenario.spatial.spatial_auto_h_scale`), and the resolved scenario holds the number."""

    @field_validator("h_scale", mode="before")
    @classmethod
    def _h_scale(cls, v: Any) -> Any:
        if v == "auto":
            return v
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 < v <= H_SCALE_MAX
        if not ok:
            raise ValueError(f'must be a number > 0 and <= 1e6, or "auto"; got {_short(v)}')
        return float(v)

    barrier_power: float = Field(default=4.0, ge=3.0, le=12.0)
    """``p`` in the barrier ``B(d) = k_obstacle ((d0 - d)_+ / d0)^p``; 3 is the paper scenes' cubic.
    The exact form of ``h_normalize`` (``h_normalize_exact = true``) needs ``p >= 4`` (the barrier's
    third derivative continuous, so ``Je`` is); the gain form, the default, takes ``p = 3`` too (spatial arms)."""
    h_normalize: Union[float, Literal["auto"]] = "auto"
    """``nu`` in the state-dependent scale ``c(q, xo) = 1 / (1 + nu S / k_q)`` of h, ``S`` a bound
    of the stiffness the constrained pairs within ``d0`` add to the Hessian of Omega
    (:mod:`avsc.control.hnorm`): it keeps the h-axis from speeding up when the barrier turns on; the
    h-row can grow about ``1/nu`` times.  0 is the paper's law; >= 0, <= 1e6.  ``"auto"`` is
    ``0.1 sqrt(T / 0.1 ms)`` with ``T = simulation.control_period`` (0.1 at 10 kHz, 0.316 at 1 kHz:
    the sampled h-loop's gain grows with the square of the row times ``T``), resolved when the
    scenario is validated.  A value > 0 needs ``k_q > 0``, and ``barrier_power >= 4`` with
    ``h_normalize_exact``.  On a spatial arm (cubic barrier, gain form) ``"auto"`` is
    ``h_scale k_q / 5 J x sqrt(T / 1 ms)`` (:func:`avsc.scenario.spatial.spatial_auto_h_normalize`)."""

    @field_validator("h_normalize", mode="before")
    @classmethod
    def _h_normalize(cls, v: Any) -> Any:
        if v == "auto":
            return v
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= v <= 1e6
        if not ok:
            raise ValueError(f'must be a number >= 0 and <= 1e6, or "auto"; got {_short(v)}')
        return float(v)

    h_normalize_exact: bool = False
    """With ``h_normalize > 0``: regulate the coordinate ``c h`` exactly (its row ``c dh/dq + h dc/dq``
    and rate), instead of using ``c`` as a gain of the h-axis (row ``c dh/dq``, rate ``c hdot``,
    the default).  The exact form's ``h dc/dq`` is large where ``c`` changes fast, within a few mm
    of the barrier's range (:mod:`avsc.control.hnorm`)."""
    h_feed_limit: float = Field(default=0.5, ge=0.0, le=1e6)
    """``omega_f`` [rad/s]: the obstacle's part of the h-rate, ``d(c h)/dxo . dxo``, is clipped to
    ``omega_f |Je_h|``, the h-rate the arm makes at a joint speed ``omega_f`` along the h-row
    (:func:`avsc.control.hnorm.limit_feed_ws`; beyond the paper).  It keeps an obstacle faster
    than the links, or one whose velocity jumps, from jumping ``s``.  0 is the paper's law."""

    safety_range: float = Field(default=0.0, ge=0.0, le=100.0)
    """``d_s`` [m]: within this clearance of a constrained obstacle the law's task yields ("safety
    first", :mod:`avsc.control.safety`; beyond the paper): the task rows of ``Je`` in ``u = Je^T u*``
    are weighted down to ``safety_task`` at contact and the h rows up to ``safety_h``, with a smooth
    step in the clearance.  The regulated state ``X, Xdot`` is unchanged.  0 is the paper's law (off).
    Read by the laws whose torques are ``Je^T u*`` (avs, pd-sign, pd-sliding), on planar and spatial arms."""
    safety_task: float = Field(default=1.0, gt=0.0, le=1.0)
    """``sigma_min``: weight of the task rows of ``Je`` in the torques at contact (``safety_range > 0``);
    > 0, <= 1 (1: the task does not yield)."""
    safety_h: float = Field(default=1.0, ge=1.0, le=1e3)
    """``beta_max``: weight of the h rows of ``Je`` in the torques at contact (``safety_range > 0``);
    >= 1, <= 1e3 (1: the h-axis is not strengthened)."""

    damper_force: float = Field(default=50.0, ge=0.0, le=1e6)
    """``F_c`` [N]: the clearance dampers' spring force at contact on each constrained pair within
    ``damper_range``, applied as ``F dd/dq`` beside ``u = Je^T u*`` (:mod:`avsc.control.dampers`;
    beyond the paper).  0 with ``damper_damping = 0`` is the paper's law (off; the ``paper`` scenes
    pin it); ``k_obstacle = 0`` turns the dampers off too.  Read by the laws whose torques are
    ``Je^T u*``, on planar and spatial arms."""
    damper_damping: float = Field(default=150.0, ge=0.0, le=1e6)
    """``b`` [N s/m]: the clearance dampers' coefficient at contact on the approach rate
    (the obstacle's velocity included); 0 with ``damper_force = 0`` is off."""
    damper_range: float = Field(default=0.15, gt=0.0, le=100.0)
    """``d_r`` [m]: the clearance below which a damper acts; its force grows as
    ``((d_r - d) / d_r)^2`` (spring) and ``(d_r - d) / d_r`` (damper) to contact."""

    @model_validator(mode="after")
    def _normalize_needs(self) -> "Criterion":
        if self.h_normalize == "auto" or self.h_normalize > 0.0:
            if not self.k_q > 0.0:
                raise ValueError(f"h_normalize > 0 needs k_q > 0 (c = 1 / (1 + nu S / k_q)); got k_q = {self.k_q}")
            if self.barrier_power < 4.0 and self.h_normalize_exact:
                raise ValueError(
                    "h_normalize_exact needs barrier_power >= 4 (a continuous Je); "
                    f"got barrier_power = {self.barrier_power}"
                )
        return self


class Estimate(_Section):
    """The model given to model-based baselines: the nominal robot, deliberately imperfect.

    It never contains the payload, and friction only if asked.
    """

    mass_scale: float = Field(default=1.0, gt=0.0, le=100.0)
    """Every link mass and inertia of the estimate is the nominal one times this."""
    include_friction: bool = False
    """Whether the estimate models the robot's viscous friction."""


class Faults(_Section):
    """Faults injected on the loop (all off by default)."""

    q_noise_std: float = Field(default=0.0, ge=0.0, le=10.0)
    """Std. dev. of Gaussian noise on measured q [rad]."""
    dq_noise_std: float = Field(default=0.0, ge=0.0, le=100.0)
    """Std. dev. of Gaussian noise on measured dq [rad/s]."""
    drop_probability: float = Field(default=0.0, ge=0.0, le=1.0)
    """Probability that a sample is lost; the controller then holds its last output."""
    delay_samples: int = Field(default=0, ge=0, le=1)
    """1: the torque computed at sample k is applied at sample k+1."""
    failed_joint: int = Field(default=0, ge=0, le=20)
    """1-based joint whose actuator fails (torque stuck at zero); 0 for none."""
    failure_time: float = Field(default=0.0, ge=0.0, le=1e5)
    """When the actuator fails [s]."""
    seed: int = Field(default=0, ge=0, le=2**53)
    """Seed of the noise and drop-outs (counter-based: independent of chunking and processes).

    At most 2**53, so that it is exact in the loop's float parameter array."""


class Plant(_Section):
    """Which engine integrates the arm (the controller is the same compiled code for both).

    * ``builtin``: :mod:`avsc.robot.plant` (articulated-body algorithm, RK4);
    * ``mujoco``: MuJoCo's RK4 on an MJCF model generated from the scenario
      (:mod:`avsc.robot.mjcf`, :mod:`avsc.sim.engines.mujoco_plant`); needs the
      optional extra ``pip install 'avsc[mujoco]'``.
    """

    engine: Literal["builtin", "mujoco"] = "builtin"
    """``builtin`` or ``mujoco``."""
    obstacle_contact: bool = False
    """``mujoco`` only: the obstacles collide with the links (default: they pass through)."""
    link_radius: float = Field(default=0.02, gt=0.0, le=10.0)
    """``mujoco`` only: radius of the links' capsules [m], for contact and the 3-D view."""
    gravity_compensation: Union[bool, Literal["auto"]] = "auto"
    """The arm's firmware adds its own links' gravity torque to the commanded one (never a payload's);
    ``"auto"``: on for spatial arms, off for planar ones (which refuse ``true``)."""

    @model_validator(mode="after")
    def _check(self) -> "Plant":
        if self.obstacle_contact and self.engine != "mujoco":
            raise ValueError(
                f'obstacle_contact: needs engine = "mujoco" (the built-in plant has no contact); got engine = "{self.engine}"'
            )
        return self


class Scenario(_Section):
    """A fully resolved scenario."""

    name: str = "paper"
    """Also the default run folder ``runs/NAME``: 1-100 letters, digits and ``_ . + -``, starting with a letter or digit."""
    description: str = Field(default="", max_length=2000)
    """One line of printable text."""
    robot: Robot = Robot()
    simulation: Simulation = Simulation()
    obstacles: list[Obstacle] = Field(default_factory=lambda: [Obstacle()], max_length=100)
    reference: Reference = Reference()
    criterion: Criterion = Criterion()
    controller: Controller = Controller()
    estimate: Estimate = Estimate()
    faults: Faults = Faults()
    plant: Plant = Plant()

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v: str) -> str:
        # the name becomes a folder name: no path separators, no "..", no hidden files
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}", v):
            raise ValueError(
                "must be 1-100 letters, digits or _ . + - (a folder name), starting with a letter or digit"
            )
        return v

    @field_validator("description")
    @classmethod
    def _printable(cls, v: str) -> str:
        if not v.isprintable():
            raise ValueError("must be one line of printable text")
        return v

    @model_validator(mode="after")
    def _cross(self) -> "Scenario":
        from .spatial import check_planar, resolve_spatial

        if self.controller.kappa_max == "auto":
            ct = self.controller.with_kappa_max(self.simulation.control_period)
            object.__setattr__(self, "controller", ct)  # frozen: swap in the resolved table once
        if self.robot.spatial:
            resolve_spatial(self)  # loads the arm: joints, end effector, q0, gains, plant resolved
        else:
            check_planar(self)
        n = self.robot.n
        for j, ob in enumerate(self.obstacles):
            for li in ob.links:
                if not 1 <= li <= n:
                    raise ValueError(f"obstacles.{j}.links: link numbers run from 1 to {n}; got {li}")
        lam = self.controller.Lambda1
        if isinstance(lam, list) and len(lam) != n:
            raise ValueError(f"controller.Lambda1: needs 1 or {n} diagonal values; got {len(lam)}")
        if self.faults.failed_joint > n:
            raise ValueError(f"faults.failed_joint: must be 0 (none) or 1..{n}; got {self.faults.failed_joint}")
        from ..control.controllers import CONTROLLERS

        if self.controller.name not in CONTROLLERS:
            raise ValueError(
                f"controller.name: must be one of {', '.join(sorted(CONTROLLERS))}; got {_short(self.controller.name)}"
            )
        if self.controller.name == "qp-damper":
            self._check_qp()
        if self.robot.spatial:
            return self
        _check_reach(self.robot, self.reference)
        _check_obstacles_clear(self.robot, self.obstacles)
        if self.criterion.h_scale == "auto":
            self._resolve_auto_h_scale()
        if self.criterion.h_normalize == "auto":
            nu = auto_h_normalize(self.simulation.control_period)
            object.__setattr__(self, "criterion", self.criterion.model_copy(update={"h_normalize": nu}))
        return self

    def _check_qp(self) -> None:
        """The QP baseline's keys that depend on each other or on the arm."""
        ct, n = self.controller, self.robot.n
        if not ct.qp_d_safe < ct.qp_d_influence:
            raise ValueError(f"controller.qp_d_safe: must be below controller.qp_d_influence = "
                             f"{ct.qp_d_influence:g} m; got {ct.qp_d_safe:g}")
        target = ct.qp_posture_target
        if target and len(target) != n:
            raise ValueError(f"controller.qp_posture_target: needs {n} joint angles [rad] (or none); got {len(target)}")
        if not all(math.isfinite(v) and abs(v) <= 100.0 for v in target):
            raise ValueError("controller.qp_posture_target: angles must be finite, within +-100 rad")

    def _resolve_auto_h_scale(self) -> None:
        """Replace ``criterion.h_scale = "auto"`` by its number (kinematics and criterion only)."""
        c = resolved_h_scale(self)
        # the model is frozen: swap in the resolved (equally frozen) criterion table once, here
        object.__setattr__(self, "criterion", self.criterion.model_copy(update={"h_scale": c}))

    def to_toml(self) -> str:
        """The resolved scenario as TOML text; loading it gives back an equal object."""
        return to_toml(self)

