"""One compiled entry point for every registered law (see :mod:`avsc.controllers`)."""
from __future__ import annotations

from numba import njit

from .avs import avs_law, torques_from_ustar


@njit(cache=True, inline="always")
def control(code, cp, est_dyn, est_aux, t, xs, xm, r, Je, q, dq, kappa, u, ustar, dkappa, s):
    """Compute joint torques ``u`` (n,) [N m] and adaptive rates ``dkappa`` (8,).

    Parameters
    ----------
    code : int
        Dispatch code of the law (:data:`avsc.controllers.CONTROLLERS`).
    cp : float array
        The law's packed parameters.
    est_dyn, est_aux : float arrays
        The *estimated* model for model-based laws ((n, 4) links, ``[g, visc...]``);
        the paper's law ignores them.
    t : float
        Time [s].
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state.
    r : (n,) float array
        Reference input.
    Je : (n, n) float array
        Extended Jacobian.
    q, dq : (n,) float arrays
        Measured joint state.
    kappa : (8,) float array
        Adaptive gains.
    u, ustar, dkappa, s : out arrays
        Torques (n,), extended control (n,), gain rates (8,), switching vector (n,).
    """
    if code == 0:
        avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s)
    else:
        for i in range(ustar.shape[0]):
            ustar[i] = 0.0
            s[i] = 0.0
        for g in range(dkappa.shape[0]):
            dkappa[g] = 0.0
    torques_from_ustar(Je, ustar, u)
