"""One compiled entry point for every registered law (see :mod:`avsc.control.controllers`)."""
from __future__ import annotations

from numba import njit

from .avs import avs_law, torques_from_ustar
from .computed_torque import computed_torque_law
from .osc import osc_law
from .pd_sign import pd_sign_law, pd_sliding_law
from .qp_damper import qp_damper_law

CODE_AVS = 0
CODE_PD_SIGN = 1
CODE_PD_SLIDING = 2
CODE_COMPUTED_TORQUE = 3
CODE_OSC = 4
CODE_QP_DAMPER = 5


@njit(cache=True, inline="always")
def control(law, geom, obs, st, out):
    """Compute joint torques ``out.u`` (n,) [N m] and adaptive rates ``out.dkappa`` (8,).

    Parameters
    ----------
    law : Law
        Dispatch code, packed parameters, the *estimated* model for model-based
        laws (the model-free laws ignore it) and the reference model (eq. 8).
    geom : Geometry
        Link lengths [m] and criterion ``[k_q, k_obs, d0]``.
    obs : Obstacles
        Measured obstacle centres and velocities, radii and link masks.
    st : ControlState
        Time, measured ``q, dq``, extended state ``xs`` and Jacobian ``Je``,
        reference-model state ``xm``, reference input ``r``, gains ``kappa``.
    out : ControlOut
        Written: torques ``u``, extended control ``ustar``, gain rates ``dkappa``,
        switching vector ``s``.

    The bundles are defined in :mod:`avsc.control.bundles`.
    """
    code = law.code
    cp = law.params
    xs, xm, r, Je, kappa = st.xs, st.xm, st.r, st.Je, st.kappa
    u, ustar, dkappa, s = out.u, out.ustar, out.dkappa, out.s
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
            computed_torque_law(
                cp, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.vel, obs.rad, obs.mask, geom.crit, law.ref_model,
                xs, xm, r, Je, st.q, st.dq, u,
            )
        elif code == CODE_QP_DAMPER:
            qp_damper_law(
                cp, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.vel, obs.rad, obs.mask, law.ref_model, xs, xm, r,
                st.q, st.dq, u,
            )
        else:
            osc_law(
                cp, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.rad, obs.mask, law.ref_model, xs, xm, r, st.q, st.dq, u
            )
