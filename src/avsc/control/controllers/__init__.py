"""Control laws, all driven by the same extended-task-space error ``Xm - X``.

===================  ======================================================  ===========================
name                 law                                                      module
===================  ======================================================  ===========================
``avs``              the paper's adaptive law (13)-(16), i.e. (54)            :mod:`.avs`
``avs-53``           (53): the same without the anticipation term K4.r        :mod:`.avs`
``avs-frozen``       (13) with kappa_hat frozen at kappa_hat(0)               :mod:`.avs`
``pd-sign``          (51): PD + sign                                          :mod:`.pd_sign`
``pd-sliding``       (52): PD + sliding sign                                  :mod:`.pd_sign`
``computed-torque``  inverse dynamics in the extended task space              :mod:`.computed_torque`
``osc``              Khatib's operational-space control, null-space FIRAS     :mod:`.osc`
``qp-damper``        reactive QP with velocity dampers, computed torque       :mod:`.qp_damper`
===================  ======================================================  ===========================

Every law is registered in :data:`CONTROLLERS` under the name used by
``controller.name`` and ``avsc controllers``.  A law is a compiled function
that receives measurements (the extended state built from measured q, dq and
the obstacle states), the reference, the kinematics (``Je``) and, for
model-based laws only, an *estimated* model (``est_dyn``, ``est_aux``, built
from ``[estimate]``); never the plant.  The model-free laws give torques
``u = Je^T u*``; the model-based ones form their torques in joint space.

To add a law: write its compiled kernel in a module of this package, give it
a code in :data:`CONTROLLERS` with a ``pack`` function that turns the
scenario's ``[controller]`` table into a flat float array, and add its branch
to :func:`avsc.control.controllers.dispatch.control` and its fixed-law bundle class
(one ``_fixed_law_class`` line in that module) for
:func:`~avsc.control.controllers.dispatch.fixed_law`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..adaptation import ADAPT_BOUNDED, ADAPT_FROZEN, ADAPT_MODES
from .avs import N_GAINS, avs_param_size
from ..qp_damper import pack_qp
from .dispatch import CODE_AVS, CODE_COMPUTED_TORQUE, CODE_OSC, CODE_PD_SIGN, CODE_PD_SLIDING, CODE_QP_DAMPER
from ..._glossary import ARM


@dataclass(frozen=True)
class ControllerInfo:
    """A registered law: its dispatch code, a one-line summary and its packer.

    Attributes
    ----------
    code : int
        The law's code in the compiled dispatch
        (:mod:`avsc.control.controllers.dispatch`).
    summary : str
        One line, shown by ``avsc controllers``.
    pack : callable
        ``pack(controller_table, n) -> float array``: the law's packed parameters.
    adaptive : bool
        Whether the law has adaptive gains kappa_hat.
    model_based : bool
        Whether the law uses the estimated model (``[estimate]``).
    """

    code: int
    summary: str
    pack: Callable[["object", int], np.ndarray]
    adaptive: bool = False
    model_based: bool = False
    """Whether the law uses the estimated model (``[estimate]``)."""


def _eight(v) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    return np.full(N_GAINS, a[0]) if a.size == 1 else a.copy()


def _lambda1(v, n: int) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    diag = np.full(n, a[0]) if a.size == 1 else a
    return np.diag(diag)


def adaptation_tail(c, adapt: bool = True, use_k4: bool = True) -> np.ndarray:
    """The packed tail ``[phi, use_K4, mode, dead_zone, kappa_max, leak]`` of the law (13)-(16).

    Parameters
    ----------
    c : Controller
        The validated ``[controller]`` table (``boundary_layer``, ``adaptation``,
        ``adaptation_dead_zone``, ``kappa_max``, ``adaptation_leak``).
    adapt : bool
        False freezes kappa_hat (mode 0, :mod:`avsc.control.adaptation`).
    use_k4 : bool
        Include the anticipation term K4.r (False: law 53).
    """
    mode = ADAPT_MODES[c.adaptation] if adapt else ADAPT_FROZEN
    kappa_max = c.kappa_max
    if kappa_max == "auto":
        if mode == ADAPT_BOUNDED:
            raise ValueError('controller.kappa_max: "auto" is resolved with the control period when a Scenario is '
                             "validated; pack the scenario's table, or give a number")
        kappa_max = math.inf  # unused by eq. (16) and by frozen gains
    return np.array([c.boundary_layer, 1.0 if use_k4 else 0.0, float(mode), c.dead_zone_width, kappa_max,
                     c.adaptation_leak])


@ARM
def pack_avs(c, n: int, *, use_k4: bool = True, adapt: bool = True) -> np.ndarray:
    """Pack the ``[controller]`` table for the law (13)-(16); see :mod:`avsc.control.controllers.avs`.

    Parameters
    ----------
    use_k4 : bool
        Include the anticipation term K4.r (False: law 53).
    adapt : bool
        Adapt kappa_hat (False: frozen at kappa_hat(0)), as ``controller.adaptation`` says.
    """
    parts = [
        _lambda1(c.Lambda1, n).ravel(),
        _eight(c.alpha),
        _eight(c.w),
        _eight(c.beta),
        np.full(n, c.K1_bar),
        np.full(n * 2 * n, c.K2_bar),
        np.full(n * 2 * n, c.K3_bar),
        np.full(n * n, c.K4_bar),
        adaptation_tail(c, adapt, use_k4),
    ]
    cp = np.concatenate(parts)
    assert cp.size == avs_param_size(n)
    return cp


_PACK = ARM.but("""
n : int
    Number of joints (unused: the gains are scalars).
""")


@_PACK
def pack_pd_sign(c, n: int) -> np.ndarray:
    """``[Kp, Kv, rho, phi]`` for law (51); see :mod:`avsc.control.controllers.pd_sign`."""
    return np.array([c.Kp, c.Kv, c.rho, c.boundary_layer])


@_PACK
def pack_pd_sliding(c, n: int) -> np.ndarray:
    """``[Kp, Kv, upsilon, zeta, phi]`` for law (52)."""
    return np.array([c.Kp, c.Kv, c.upsilon, c.zeta, c.boundary_layer])


@_PACK
def pack_computed_torque(c, n: int) -> np.ndarray:
    """``[ct_Kp, ct_Kv, dls_sigma, dls_damping]``; see :mod:`avsc.control.controllers.computed_torque`."""
    return np.array([c.ct_Kp, c.ct_Kv, c.dls_sigma, c.dls_damping])


@_PACK
def pack_osc(c, n: int) -> np.ndarray:
    """``[osc_Kp, osc_Kv, dls_sigma, dls_damping, osc_eta, osc_d0, osc_posture, osc_null_damping]``."""
    return np.array(
        [c.osc_Kp, c.osc_Kv, c.dls_sigma, c.dls_damping, c.osc_eta, c.osc_d0, c.osc_posture, c.osc_null_damping]
    )


CONTROLLERS: dict[str, ControllerInfo] = {
    "avs": ControllerInfo(
        CODE_AVS, "the paper's adaptive variable-structure law (13)-(16), i.e. (54)", pack_avs, adaptive=True
    ),
    "avs-53": ControllerInfo(
        CODE_AVS,
        "law (53): the adaptive law without the anticipation term K4.r",
        lambda c, n: pack_avs(c, n, use_k4=False),
        adaptive=True,
    ),
    "avs-frozen": ControllerInfo(
        CODE_AVS,
        "the law (13) with kappa_hat frozen at kappa_hat0 (isolates what adaptation contributes)",
        lambda c, n: pack_avs(c, n, adapt=False),
    ),
    "pd-sign": ControllerInfo(CODE_PD_SIGN, "law (51): PD + sign, u* = Kp e + Kv e' + rho sgn(e)", pack_pd_sign),
    "pd-sliding": ControllerInfo(
        CODE_PD_SLIDING, "law (52): PD + sliding sign, u* = Kp e + Kv e' + upsilon sgn(e' + zeta e)", pack_pd_sliding
    ),
    "computed-torque": ControllerInfo(
        CODE_COMPUTED_TORQUE,
        "computed torque in the extended task space, with its own estimated model ([estimate])",
        pack_computed_torque,
        model_based=True,
    ),
    "osc": ControllerInfo(
        CODE_OSC,
        "Khatib operational-space control, FIRAS obstacle avoidance in the null space, estimated model",
        pack_osc,
        model_based=True,
    ),
    "qp-damper": ControllerInfo(
        CODE_QP_DAMPER,
        "reactive joint-acceleration QP with velocity dampers (a CBF safety filter), computed torque on "
        "its estimated model",
        lambda c, n: pack_qp(c, c.qp_posture_target or np.zeros(n)),  # build_models gives the default target
        model_based=True,
    ),
}


@ARM
def initial_kappa(c) -> np.ndarray:
    """kappa_hat(0) (8,) from the ``[controller]`` table."""
    return _eight(c.kappa_hat0)
