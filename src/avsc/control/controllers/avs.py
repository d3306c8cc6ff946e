"""The paper's adaptive variable-structure law (eqs. 10, 13-16).

Notation (Madani, Daachi & Benallegue 2013, Section 3):

* ``xs = [X; Xdot]`` (2n,), the measured extended state (eq. 4);
* ``xm = [Xm; Xm']`` (2n,), the reference-model state (eq. 7);
* ``e = xm - xs`` (eq. 9), ``s = Lambda e = Lambda1 eps + eps'`` (eq. 10);
* ``u* = K1 + K2.xs + K3.e + K4.r`` (eq. 13) with (eq. 14)::

      K2.xs = K2bar xs + dK2 |xs|_1,   K3.e = K3bar e + dK3 |e|_1,
      K4.r  = K4bar r  + dK4 |r|_1,    K1 = K1bar + dK1

  (``sgn(v)^T v = |v|_1``, reading note 6), and (eq. 15, labels swapped in
  print, reading note 3)::

      dKi = k_i0 (a_i0 s + sgn s) + sum_{j=1,2} k_ij (a_ij s + sgn s) |e|_2^j,  i = 1, 2
      dKi = k_i (a_i s + sgn s),                                              i = 3, 4

* the eight adaptive gains ``kappa_hat = [k10, k11, k12, k20, k21, k22, k3, k4]``
  follow eq. (16) (sigma-modification)::

      k10' = w10 (|s|_1 - b10 k10 |s|_2^2)
      k1j' = w1j (|s|_1 - b1j k1j |s|_2^2) |e|_2^j
      k20' = w20 (|s|_1 - b20 k20 |s|_2^2) |xs|_1
      k2j' = w2j (|s|_1 - b2j k2j |s|_2^2) |e|_2^j |xs|_1
      k3'  = w3  (|s|_1 - b3  k3  |s|_2^2) |e|_1
      k4'  = w4  (|s|_1 - b4  k4  |s|_2^2) |r|_1

* torques ``u = Je^T u*`` (eq. 2).

The law receives only measured states, the reference and ``Je`` (kinematics):
nothing of the robot's dynamics.

Packed parameters (``cp``, a flat float array; see :func:`avsc.control.controllers.pack_avs`)::

    [Lambda1 (n*n) | alpha (8) | w (8) | beta (8) | K1bar (n) | K2bar (n*2n) |
     K3bar (n*2n) | K4bar (n*n) | phi | use_K4 | adapt | dead_zone | kappa_max | leak]

``phi > 0`` replaces every ``sgn(.)`` by the boundary layer ``sat(./phi)``;
``use_K4 = 0`` gives law (53); ``adapt`` is the adaptation mode of
:mod:`avsc.control.adaptation` (0 freezes ``kappa_hat``, 1 is eq. 16 as printed, 2 its
bounded form with the dead zone ``dead_zone`` on ``s``, the bound ``kappa_max`` and the
leakage ``leak``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..adaptation import adaptive_rates

N_GAINS = 8
GAIN_NAMES = ("k10", "k11", "k12", "k20", "k21", "k22", "k3", "k4")


def avs_param_size(n: int) -> int:
    """Length of the packed parameter vector for ``n`` joints.

    Parameters
    ----------
    n : int
        Number of joints.
    """
    return n * n + 3 * N_GAINS + n + 2 * (2 * n * n) + n * n + 6


@njit(cache=True)
def switch(v, phi):
    """``sgn(v)`` for ``phi = 0``, else the boundary layer ``sat(v / phi)``.

    Parameters
    ----------
    v : float
        The argument.
    phi : float
        Boundary-layer width; 0 gives ``sgn``.
    """
    if phi > 0.0:
        z = v / phi
        if z > 1.0:
            return 1.0
        if z < -1.0:
            return -1.0
        return z
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s):
    """The law (13)-(15) and the adaptive rates (16).

    Parameters
    ----------
    cp : float array
        Packed parameters (module docstring).
    xs : (2n,) float array
        Measured extended state ``[X; Xdot]``.
    xm : (2n,) float array
        Reference-model state ``[Xm; Xm']``.
    r : (n,) float array
        Reference input.
    kappa : (8,) float array
        Adaptive gains ``kappa_hat``.
    ustar : (n,) float array, out
        Extended-space control ``u*``.
    dkappa : (8,) float array, out
        ``d kappa_hat / dt``.
    s : (n,) float array, out
        Switching vector ``s = Lambda e``.
    """
    n = r.shape[0]
    n2 = 2 * n
    o = 0
    L1 = cp[o : o + n * n]
    o += n * n
    alpha = cp[o : o + 8]
    o += 8
    w = cp[o : o + 8]
    o += 8
    beta = cp[o : o + 8]
    o += 8
    K1b = cp[o : o + n]
    o += n
    K2b = cp[o : o + n * n2]
    o += n * n2
    K3b = cp[o : o + n * n2]
    o += n * n2
    K4b = cp[o : o + n * n]
    o += n * n
    phi = cp[o]
    use_k4 = cp[o + 1] != 0.0
    mode = int(cp[o + 2])

    # e = xm - xs (eq. 9) is recomputed where it is used, so the law allocates nothing
    ne1 = 0.0
    ne2sq = 0.0
    nx1 = 0.0
    for i in range(n2):
        ei = xm[i] - xs[i]
        ne1 += abs(ei)
        ne2sq += ei * ei
        nx1 += abs(xs[i])
    ne2 = np.sqrt(ne2sq)
    nr1 = 0.0
    for i in range(n):
        nr1 += abs(r[i])
    for i in range(n):
        acc = xm[n + i] - xs[n + i]
        for j in range(n):
            acc += L1[i * n + j] * (xm[j] - xs[j])
        s[i] = acc

    # scalar weights of each gain's (alpha s + sgn s) term in u*, eq. (13)-(15)
    c10 = kappa[0]
    c11 = kappa[1] * ne2
    c12 = kappa[2] * ne2sq
    c20 = kappa[3] * nx1
    c21 = kappa[4] * ne2 * nx1
    c22 = kappa[5] * ne2sq * nx1
    c3 = kappa[6] * ne1
    c4 = kappa[7] * nr1 if use_k4 else 0.0
    for i in range(n):
        sg = switch(s[i], phi)
        si = s[i]
        acc = K1b[i]
        acc += c10 * (alpha[0] * si + sg) + c11 * (alpha[1] * si + sg) + c12 * (alpha[2] * si + sg)
        acc += c20 * (alpha[3] * si + sg) + c21 * (alpha[4] * si + sg) + c22 * (alpha[5] * si + sg)
        acc += c3 * (alpha[6] * si + sg) + c4 * (alpha[7] * si + sg)
        for j in range(n2):
            acc += K2b[i * n2 + j] * xs[j] + K3b[i * n2 + j] * (xm[j] - xs[j])
        if use_k4:
            for j in range(n):
                acc += K4b[i * n + j] * r[j]
        ustar[i] = acc

    # eq. (16), or its bounded form (controller.adaptation)
    reg = (1.0, ne2, ne2sq, nx1, ne2 * nx1, ne2sq * nx1, ne1, nr1)
    adaptive_rates(mode, cp[o + 3], cp[o + 4], cp[o + 5], w, beta, use_k4, reg, s, kappa, dkappa)


@njit(cache=True)
def torques_from_ustar(Je, ustar, u):
    """Joint torques ``u = Je^T u*`` (eq. 2), into ``u`` (n,).

    Parameters
    ----------
    Je : (n, n) float array
        Extended Jacobian ``[J; dh/dq]``.
    ustar : (n,) float array
        The extended-space command ``u*``.
    u : (n,) float array
        Output: joint torques [N m], written in place.
    """
    n = ustar.shape[0]
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += Je[i, j] * ustar[i]
        u[j] = acc
