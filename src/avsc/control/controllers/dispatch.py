"""One compiled entry point for every registered law (see :mod:`avsc.control.controllers`).

:func:`control` dispatches on ``law.code`` at run time.  The model-based laws (computed
torque, OSC, the QP with dampers) are large, and numba compiles every function a caller
can reach: so their branches go through :func:`model_based_law`, which compiles the law
only where the type of the bundle allows it.  A plain :class:`~avsc.control.bundles.Law`
(the deployed :class:`avsc.Controller`, whose code is a run-time value) allows every law;
a fixed-law bundle of :func:`fixed_law` (the simulator's loop) allows its own law only, so
that ``avsc run paper`` compiles the AVS law and no other.  A loop compiled for another law
is another specialisation, compiled (and cached) on its first use.
"""
from __future__ import annotations

from numba import njit
from numba.extending import overload

from ..bundles import Law
from ..._paramdoc import Glossary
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

_LAW = Glossary("""
geom : Geometry
    Link lengths [m] and criterion ``[k_q, k_obs, d0]``.
law : Law
    Dispatch code, packed parameters, the *estimated* model for model-based
    laws (the model-free laws ignore it) and the reference model (eq. 8).
obs : Obstacles
    Measured obstacle centres and velocities, radii and link masks.
out : ControlOut
    Written: torques ``u``, extended control ``ustar``, gain rates ``dkappa``,
    switching vector ``s``.
st : ControlState
    Time, measured ``q, dq``, extended state ``xs`` and Jacobian ``Je``,
    reference-model state ``xm``, reference input ``r``, gains ``kappa``.
""")
"""The bundles a law takes (defined in :mod:`avsc.control.bundles`)."""


@njit(cache=True, inline="always")
@_LAW
def control(law, geom, obs, st, out):
    """Compute joint torques ``out.u`` (n,) [N m] and adaptive rates ``out.dkappa`` (8,).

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
        model_based_law(code, law, geom, obs, st, out)


@njit(cache=True, inline="always")
@_LAW
def computed_torque_control(law, geom, obs, st, out):
    """Computed torque in the extended task space (code 3): writes ``out.u``."""
    computed_torque_law(
        law.params, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.vel, obs.rad, obs.mask, geom.crit, law.ref_model,
        st.xs, st.xm, st.r, st.Je, st.q, st.dq, out.u,
    )


@njit(cache=True, inline="always")
@_LAW
def qp_damper_control(law, geom, obs, st, out):
    """The reactive QP with velocity dampers (code 5): writes ``out.u``."""
    qp_damper_law(
        law.params, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.vel, obs.rad, obs.mask, law.ref_model, st.xs,
        st.xm, st.r, st.q, st.dq, out.u,
    )


@njit(cache=True, inline="always")
@_LAW
def osc_control(law, geom, obs, st, out):
    """Operational-space control (code 4): writes ``out.u``."""
    osc_law(
        law.params, law.est_dyn, law.est_aux, geom.L, obs.pos, obs.rad, obs.mask, law.ref_model, st.xs, st.xm, st.r,
        st.q, st.dq, out.u,
    )


_FIXED: dict[int, type] = {}
"""The fixed-law bundle class of each dispatch code, filled by :func:`_fixed_law_class`."""


def _fixed_law_class(name: str, code: int, law: str) -> type:
    """Define the fixed-law bundle class ``name`` of ``code`` and register it in ``_FIXED``.

    The class is bound by the caller to the module-level name ``name``: numba's typing keys
    on the class, and its on-disk cache pickles the class by that qualified name.

    Parameters
    ----------
    name : str
        The class's name, that of the module-level name it is bound to.
    code : int
        Its dispatch code (:data:`avsc.control.controllers.CONTROLLERS`).
    law : str
        The law, as its docstring names it.

    Returns
    -------
    type
        A subclass of :class:`~avsc.control.bundles.Law` without fields or slots of its own.
    """
    doc = f"""A :class:`~avsc.control.bundles.Law` of {law} (code {code}): its type compiles no other law.

    Attributes
    ----------
    code, params, est_dyn, est_aux, ref_model
        As in :class:`~avsc.control.bundles.Law`.
    """
    cls = type(name, (Law,), {"__module__": __name__, "__qualname__": name, "__doc__": doc, "__slots__": ()})
    if code in _FIXED:
        raise ValueError(f"code {code} has a fixed-law class already: {_FIXED[code].__name__}")
    _FIXED[code] = cls
    return cls


AvsLaw = _fixed_law_class("AvsLaw", CODE_AVS, "the AVS law")
PdSignLaw = _fixed_law_class("PdSignLaw", CODE_PD_SIGN, "law (51)")
PdSlidingLaw = _fixed_law_class("PdSlidingLaw", CODE_PD_SLIDING, "law (52)")
ComputedTorqueLaw = _fixed_law_class("ComputedTorqueLaw", CODE_COMPUTED_TORQUE, "computed torque")
OscLaw = _fixed_law_class("OscLaw", CODE_OSC, "operational-space control")
QpDamperLaw = _fixed_law_class("QpDamperLaw", CODE_QP_DAMPER, "the QP with dampers")

_CODE_OF = {cls: code for code, cls in _FIXED.items()}
_MODEL_BASED = {CODE_COMPUTED_TORQUE: computed_torque_control, CODE_OSC: osc_control, CODE_QP_DAMPER: qp_damper_control}


def fixed_law_class(code: int) -> type:
    """The class of :func:`fixed_law` bundles for ``code`` (:class:`AvsLaw`, :class:`PdSignLaw`, ...).

    Parameters
    ----------
    code : int
        Dispatch code (:data:`avsc.control.controllers.CONTROLLERS`).

    Returns
    -------
    type
        A subclass of :class:`~avsc.control.bundles.Law`.
    """
    return _FIXED[int(code)]


def fixed_law(code: int, *fields) -> Law:
    """The law bundle of ``code`` whose type lets :func:`control` compile that law only.

    Parameters
    ----------
    code : int
        Dispatch code (:data:`avsc.control.controllers.CONTROLLERS`).
    *fields
        ``params, est_dyn, est_aux, ref_model`` as in :class:`~avsc.control.bundles.Law`.

    Returns
    -------
    Law
        An instance of :class:`AvsLaw`, :class:`PdSignLaw`, ... (a subclass of ``Law``).
    """
    return fixed_law_class(code)(int(code), *fields)


def model_based_law(code, law, geom, obs, st, out):
    """The model-based law of ``code`` (3, 4 or 5): writes ``out.u``; compiled code only.

    numba resolves it while typing the caller, from the type of ``law``: a plain ``Law``
    compiles computed torque, OSC and the QP with dampers behind a run-time test of ``code``;
    a fixed-law bundle (:func:`fixed_law`) compiles its own law if it is one of them, and
    nothing otherwise (its ``code`` never selects another).

    Parameters
    ----------
    code : int
        Dispatch code (``law.code``).
    law, geom, obs, st, out
        As for :func:`control`.
    """
    raise TypeError("model_based_law runs in compiled code only")


@overload(model_based_law)
def _model_based_law(code, law, geom, obs, st, out):
    cls = getattr(law, "instance_class", None)
    if cls in _CODE_OF:
        own = _MODEL_BASED.get(_CODE_OF[cls])
        if own is None:
            def impl(code, law, geom, obs, st, out):
                pass
        else:
            def impl(code, law, geom, obs, st, out):
                own(law, geom, obs, st, out)
        return impl

    def impl(code, law, geom, obs, st, out):
        if code == CODE_COMPUTED_TORQUE:
            computed_torque_control(law, geom, obs, st, out)
        elif code == CODE_QP_DAMPER:
            qp_damper_control(law, geom, obs, st, out)
        else:
            osc_control(law, geom, obs, st, out)

    return impl
