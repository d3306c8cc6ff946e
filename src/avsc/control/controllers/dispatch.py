"""One compiled entry point for every registered law (see :mod:`avsc.control.controllers`)."""
from __future__ import annotations

from numba import njit

from .avs import avs_law, torques_from_ustar
from .computed_torque import computed_torque_law
from .osc import osc_law
from .pd_sign import pd_sign_law, pd_sliding_law

CODE_AVS = 0
CODE_PD_SIGN = 1
CODE_PD_SLIDING = 2
CODE_COMPUTED_TORQUE = 3
CODE_OSC = 4


@njit(cache=True, inline="always")
def control(
    code, cp, est_dyn, est_aux, L, opos, ovel, orad, omask, crit, ref_model, t, xs, xm, r, Je, q, dq, kappa, u, ustar,
    dkappa, s,
):
    """Compute joint torques ``u`` (n,) [N m] and adaptive rates ``dkappa`` (8,).

    Parameters
    ----------
    code : int
        Dispatch code of the law (:data:`avsc.control.controllers.CONTROLLERS`).
    cp : float array
        The law's packed parameters.
    est_dyn, est_aux : float arrays
        The *estimated* model for model-based laws ((n, 4) links, ``[g, visc...]``);
        the model-free laws ignore them.
    L : (n,) float array
        Link lengths [m] (kinematics).
    opos, ovel : (m, 2) float arrays
        Measured obstacle centres [m] and velocities [m/s].
    orad, omask : float arrays
        Obstacle radii (m,) [m] and link masks (m, n).
    crit : (3,) float array
        Criterion ``[k_q, k_obs, d0]``.
    ref_model : (3,) float array
        ``[a1, a2, b]`` of the reference model (eq. 8).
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
        Torques (n,); extended control ``u*`` (n,) of the laws ``u = Je^T u*``
        (codes 0-2; left untouched by computed torque and OSC, which form their
        torques in joint space); gain rates (8,); switching vector (n,), zero
        for the laws that have none.
    """
    if code == CODE_AVS:
        avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s)
        torques_from_ustar(Je, ustar, u)
        return
    for g in range(dkappa.shape[0]):
        dkappa[g] = 0.0
    if code == CODE_PD_SIGN:
        pd_sign_law(cp, xs, xm, ustar, s)
        torques_from_ustar(Je, ustar, u)
    elif code == CODE_PD_SLIDING:
        pd_sliding_law(cp, xs, xm, ustar, s)
        torques_from_ustar(Je, ustar, u)
    else:
        for i in range(s.shape[0]):
            s[i] = 0.0
        if code == CODE_COMPUTED_TORQUE:
            computed_torque_law(cp, est_dyn, est_aux, L, opos, ovel, orad, omask, crit, ref_model, xs, xm, r, Je, q, dq, u)
        else:
            osc_law(cp, est_dyn, est_aux, L, opos, orad, omask, ref_model, xs, xm, r, q, dq, u)
