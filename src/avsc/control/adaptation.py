"""The adaptation of ``kappa_hat``: its rates (eq. 16 or the bounded form) and its update.

One place for both, shared by every loop and controller that adapts:

* :func:`adaptive_rates`, called by the paper's law
  (:func:`avsc.control.controllers.avs.avs_law`, planar and spatial), gives
  ``d kappa_hat / dt`` (8,);
* :func:`advance_kappa`, called by :func:`avsc.control.step.advance_ws` (planar loop and
  :class:`avsc.Controller`) and :func:`avsc.control.spatial_step.spatial_advance` (spatial
  loop and its deployed controller), integrates them over one control period (forward
  Euler, clamped at 0).

Two modes (``controller.adaptation``):

``"eq16"``, the paper's update as printed, with ``kappa = [k10, k11, k12, k20, k21, k22,
k3, k4]`` and its regressors ``rho_g = (1, |e|, |e|^2, |xs|_1, |e| |xs|_1, |e|^2 |xs|_1,
|e|_1, |r|_1)``::

    k_g' = w_g (|s|_1 - beta_g k_g |s|_2^2) rho_g

Its leakage ``beta_g k_g |s|_2^2`` vanishes with ``s`` faster than the growth term
``|s|_1``: the equilibrium ``k_g = |s|_1 / (beta_g |s|_2^2)`` grows as ``1 / |s|``, so any
residual ``s`` that never reaches zero (sampling, chattering, an unmodelled payload) keeps
``kappa_hat`` growing, without bound, until the motors saturate.

``"bounded"`` (the default of every arm but the pinned paper scenes), three standard remedies
of robust adaptive control combined:

* a **dead zone matched to the boundary layer** (Slotine & Coetsee 1986; Slotine & Li,
  *Applied Nonlinear Control*, 1991, Sec. 8.3): the rates use the distance of ``s`` outside
  the layer, ``s_D,i = s_i - d sat(s_i / d)`` with ``d = controller.adaptation_dead_zone``
  times ``controller.boundary_layer`` (by default 1: the layer itself).  Inside the layer the law is a linear
  feedback that is not meant to drive ``s`` to zero, so adaptation has nothing to learn
  there: it stops;
* a **projection onto** ``[0, kappa_max]`` (Ioannou & Sun, *Robust Adaptive Control*, 1996,
  Sec. 8.5; Pomet & Praly 1992): a rate that would push ``k_g`` above ``kappa_max`` is set
  to zero, so that no residual error (an unmodelled payload the law cannot cancel) drives
  the gains to where the sampled loop chatters between the motors' limits;
* a **sigma-modification** leak (Ioannou & Kokotovic 1983; Ioannou & Sun 1996, Sec. 8.5):
  ``- sigma k_g`` in every rate (``controller.adaptation_leak``, 1/s), so that a residual
  ``s`` that leaves the dead zone now and then (a slow drift of the null-space row) gives
  gains that settle at an equilibrium instead of creeping up to the bound.

The default values (dead zone = boundary layer, ``kappa_max = 2`` at 1 kHz, ``sigma = 0.03 /s``)
were chosen from 600 s runs on several arms and payloads (the soak page of the documentation).
At slower control periods ``T`` the bound falls as ``1 / T`` (``controller.kappa_max = "auto"``,
:func:`avsc.scenario.law.auto_kappa_max`): the sampled loop tolerates a bound on ``T kappa_hat``.

With ``d = 0``, ``sigma = 0`` and ``kappa_hat`` below ``kappa_max`` the bounded rates are
eq. (16)'s, bit for bit.  The projection acts on the rate, as the continuous-time operator
does: after the Euler step a gain can exceed ``kappa_max`` by at most one period's step
``T k_g'``, and then no longer grows.
"""
from __future__ import annotations

from numba import njit

ADAPT_FROZEN, ADAPT_EQ16, ADAPT_BOUNDED = 0, 1, 2
"""Codes of the adaptation modes in the packed law parameters (frozen: ``avs-frozen``)."""
ADAPT_MODES = {"eq16": ADAPT_EQ16, "bounded": ADAPT_BOUNDED}
"""The modes of ``controller.adaptation``, by name."""


@njit(cache=True, inline="always")
def dead_zone(v, d):
    """``v - d sat(v / d)``: the distance of ``v`` outside ``[-d, d]`` (``v`` itself for ``d = 0``).

    Parameters
    ----------
    v : float
        The argument (a component of ``s``).
    d : float
        Half-width of the dead zone (>= 0), in the units of ``v``.
    """
    if d <= 0.0:
        return v
    if v > d:
        return v - d
    if v < -d:
        return v + d
    return 0.0


@njit(cache=True, inline="always")
def adaptive_rates(mode, d, kappa_max, leak, w, beta, use_k4, reg, s, kappa, dkappa):
    """The rates ``d kappa_hat / dt`` (8,) of eq. (16) or of its bounded form, into ``dkappa``.

    Parameters
    ----------
    mode : int
        :data:`ADAPT_FROZEN` (all rates 0), :data:`ADAPT_EQ16` or :data:`ADAPT_BOUNDED`.
    d : float
        Dead-zone half-width on each component of ``s`` (bounded mode), in the units of ``s``.
    kappa_max : float
        Upper bound of every gain (bounded mode).
    leak : float
        sigma-modification leakage ``sigma`` [1/s] (bounded mode): ``- sigma k_g`` in every rate.
    w, beta : (8,) float arrays
        Adaptation rates and leakage weights of eq. (16).
    use_k4 : bool
        Whether ``k4`` adapts (False: law 53, its rate is 0).
    reg : tuple of 8 floats
        The regressors ``rho_g`` (module docstring).
    s : (n,) float array
        The switching vector ``s = Lambda e``.
    kappa : (8,) float array
        The gains ``kappa_hat``.
    dkappa : (8,) float array, out
        Their rates [1/s times the gains' units].
    """
    n = s.shape[0]
    bounded = mode == ADAPT_BOUNDED
    ns1 = 0.0
    ns2sq = 0.0
    for i in range(n):
        si = dead_zone(s[i], d) if bounded else s[i]
        ns1 += abs(si)
        ns2sq += si * si
    for g in range(8):
        if mode != ADAPT_FROZEN and (g != 7 or use_k4):
            rate = w[g] * (ns1 - beta[g] * kappa[g] * ns2sq) * reg[g]
            if bounded:
                rate -= leak * kappa[g]
                if rate > 0.0 and kappa[g] >= kappa_max:
                    rate = 0.0
            dkappa[g] = rate
        else:
            dkappa[g] = 0.0


@njit(cache=True, inline="always")
def advance_kappa(kappa, dkappa, dt):
    """``kappa_hat`` over one step: forward Euler, clamped at 0 (which the continuous law preserves).

    Parameters
    ----------
    kappa : (8,) float array, in/out
        The gains ``kappa_hat``.
    dkappa : (8,) float array
        Their rates (:func:`adaptive_rates`), held over the step.
    dt : float
        The step [s].
    """
    for g in range(8):
        kappa[g] += dt * dkappa[g]
        if kappa[g] < 0.0:
            kappa[g] = 0.0

