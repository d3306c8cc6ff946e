"""Control laws, all in the extended task space, with torques ``u = Je^T u*``.

Every law is registered in :data:`CONTROLLERS` under the name used by
``controller.name`` and ``avsc controllers``.  A law is a compiled function
that receives measurements (the extended state built from measured q, dq and
the obstacle states), the reference, the kinematics (``Je``) and, for
model-based laws only, an *estimated* model; never the plant.

To add a law: write its compiled kernel in a module of this package, give it
a code in :data:`CONTROLLERS` with a ``pack`` function that turns the
scenario's ``[controller]`` table into a flat float array, and add its branch
to :func:`avsc.controllers.dispatch.control`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .avs import N_GAINS, avs_param_size


@dataclass(frozen=True)
class ControllerInfo:
    """A registered law: its dispatch code, a one-line summary and its packer."""

    code: int
    summary: str
    pack: Callable[["object", int], np.ndarray]
    adaptive: bool = False


def _eight(v) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    return np.full(N_GAINS, a[0]) if a.size == 1 else a.copy()


def _lambda1(v, n: int) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    diag = np.full(n, a[0]) if a.size == 1 else a
    return np.diag(diag)


def pack_avs(c, n: int, *, use_k4: bool = True, adapt: bool = True) -> np.ndarray:
    """Pack the ``[controller]`` table for the law (13)-(16); see :mod:`avsc.controllers.avs`."""
    parts = [
        _lambda1(c.Lambda1, n).ravel(),
        _eight(c.alpha),
        _eight(c.w),
        _eight(c.beta),
        np.full(n, c.K1_bar),
        np.full(n * 2 * n, c.K2_bar),
        np.full(n * 2 * n, c.K3_bar),
        np.full(n * n, c.K4_bar),
        np.array([c.boundary_layer, 1.0 if use_k4 else 0.0, 1.0 if adapt else 0.0]),
    ]
    cp = np.concatenate(parts)
    assert cp.size == avs_param_size(n)
    return cp


CONTROLLERS: dict[str, ControllerInfo] = {
    "avs": ControllerInfo(
        0, "the paper's adaptive variable-structure law (13)-(16), i.e. (54)", pack_avs, adaptive=True
    ),
    "avs-53": ControllerInfo(
        0,
        "law (53): the adaptive law without the anticipation term K4.r",
        lambda c, n: pack_avs(c, n, use_k4=False),
        adaptive=True,
    ),
    "avs-frozen": ControllerInfo(
        0,
        "the law (13) with kappa_hat frozen at kappa_hat0 (isolates what adaptation contributes)",
        lambda c, n: pack_avs(c, n, adapt=False),
    ),
}


def initial_kappa(c) -> np.ndarray:
    """kappa_hat(0) (8,) from the ``[controller]`` table."""
    return _eight(c.kappa_hat0)
