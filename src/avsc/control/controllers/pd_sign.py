"""The paper's two fixed-gain comparison laws, eqs. (51) and (52).

Both act in the extended task space of the proposed law (Section 4 of Madani,
Daachi & Benallegue 2013; reading note 7), with the position and velocity
errors against the reference model::

    eps = Xm - X,   eps' = Xm' - X'                       (n,)

    (51)  u* = Kp eps + Kv eps' + rho sgn(eps)
    (52)  u* = Kp eps + Kv eps' + upsilon sgn(eps' + zeta eps)

and torques ``u = Je^T u*`` (eq. 2).  The paper's gains are
``Kp = rho = 200``, ``Kv = upsilon = 20``, ``zeta = 10`` (all times the
identity).  Like the proposed law they use no model of the dynamics: not even
gravity is compensated.

The switching vector logged as ``s`` is the argument of ``sgn``: ``eps`` for
(51), ``eps' + zeta eps`` for (52).  With ``controller.boundary_layer = phi > 0``
``sgn(.)`` is replaced by ``sat(./phi)``, as for the proposed law.

Packed parameters: (51) ``[Kp, Kv, rho, phi]``; (52) ``[Kp, Kv, upsilon, zeta, phi]``.
"""
from __future__ import annotations

from numba import njit

from .avs import switch
from ..._glossary import ARM


@njit(cache=True)
@ARM
def pd_sign_law(cp, xs, xm, ustar, s):
    """Law (51): ``u* = Kp eps + Kv eps' + rho sgn(eps)``.

    Parameters
    ----------
    cp : (4,) float array
        ``[Kp, Kv, rho, phi]``.
    xs, xm : (2n,) float arrays
        Measured extended state ``[X; X']`` and reference-model state ``[Xm; Xm']``.
    s : (n,) float array, out
        ``eps``, the argument of ``sgn``.
    """
    Kp, Kv, rho, phi = cp[0], cp[1], cp[2], cp[3]
    n = ustar.shape[0]
    for i in range(n):
        eps = xm[i] - xs[i]
        deps = xm[n + i] - xs[n + i]
        ustar[i] = Kp * eps + Kv * deps + rho * switch(eps, phi)
        s[i] = eps


@njit(cache=True)
def pd_sliding_law(cp, xs, xm, ustar, s):
    """Law (52): ``u* = Kp eps + Kv eps' + upsilon sgn(eps' + zeta eps)``.

    Parameters
    ----------
    cp : (5,) float array
        ``[Kp, Kv, upsilon, zeta, phi]``.
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state.
    ustar : (n,) float array, out
    s : (n,) float array, out
        The sliding variable ``eps' + zeta eps``.
    """
    Kp, Kv, ups, zeta, phi = cp[0], cp[1], cp[2], cp[3], cp[4]
    n = ustar.shape[0]
    for i in range(n):
        eps = xm[i] - xs[i]
        deps = xm[n + i] - xs[n + i]
        si = deps + zeta * eps
        ustar[i] = Kp * eps + Kv * deps + ups * switch(si, phi)
        s[i] = si
