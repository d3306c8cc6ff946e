"""Faults injected on the loop: the counter-based random numbers and what a run's faults were.

The scenario's ``[faults]`` table (:class:`avsc.scenario.Faults`) and
``robot.torque_limits`` describe the faults; :func:`avsc.sim.loop.controller_sample`
applies them at every control period ``k``:

* measurement noise: ``q_meas = q + q_noise_std z(seed, k, i)`` and
  ``dq_meas = dq + dq_noise_std z(seed, k, n + i)`` with ``z`` standard normal;
* a dropped sample (``u(seed, k, 4n + 7) < drop_probability``): the controller
  is not run, the last torque it computed is held and ``kappa_hat`` is frozen
  for that period;
* a one-sample delay: the torque computed at ``k`` is applied at ``k + 1``
  (zero at ``k = 0``);
* saturation: ``tau_i`` clipped to ``[-torque_limits[i], torque_limits[i]]``;
* actuator failure: ``tau`` of ``failed_joint`` is zero from ``failure_time`` on.

The random numbers are a hash of ``(seed, k, i)`` (splitmix64), not a stream:
they do not depend on how the run is cut into compiled chunks, on the process
or on the machine, and a run can count its dropped samples afterwards
(:func:`count_dropped`) without having logged them.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .._glossary import ARM


_HASH = ARM.but("""
i : int
    Channel index within the sample.
""")


@njit(cache=True)
@_HASH
def hash_uniform(seed, k, i):
    """A uniform number in (0, 1) that depends only on ``(seed, k, i)`` (splitmix64)."""
    z = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
    z = z + np.uint64(k) * np.uint64(0xBF58476D1CE4E5B9) + np.uint64(i + 1) * np.uint64(0x94D049BB133111EB)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (float(z >> np.uint64(11)) + 0.5) / 9007199254740992.0


@njit(cache=True)
@_HASH
def hash_normal(seed, k, i):
    """A standard normal number that depends only on ``(seed, k, i)`` (Box-Muller on uniforms ``2i, 2i+1``)."""
    u1 = hash_uniform(seed, k, 2 * i)
    u2 = hash_uniform(seed, k, 2 * i + 1)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@njit(cache=True)
@ARM
def sample_dropped(seed, k, n, p):
    """Whether control sample ``k`` of an ``n``-joint loop is lost (probability ``p``).

    Uses uniform index ``4n + 7``, above the ``4n`` uniforms of the noise.

    Parameters
    ----------
    p : float
        Drop probability.
    """
    return p > 0.0 and hash_uniform(seed, k, 4 * n + 7) < p


@njit(cache=True)
@ARM
def count_dropped(seed, n, p, k_end):
    """Number of dropped samples among control periods ``0 <= k < k_end``.

    Parameters
    ----------
    p : float
        Drop probability.
    k_end : int
        End of the range of control periods.
    """
    c = 0
    if p <= 0.0:
        return 0
    for k in range(k_end):
        if sample_dropped(seed, k, n, p):
            c += 1
    return c


def active_faults(scenario) -> list[str]:
    """Names of the faults a scenario switches on, in a fixed order.

    ``measurement_noise``, ``dropped_samples``, ``delay``, ``torque_saturation``,
    ``actuator_failure``.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    f = scenario.faults
    out = []
    if f.q_noise_std > 0.0 or f.dq_noise_std > 0.0:
        out.append("measurement_noise")
    if f.drop_probability > 0.0:
        out.append("dropped_samples")
    if f.delay_samples:
        out.append("delay")
    if scenario.robot.torque_limits:
        out.append("torque_saturation")
    if f.failed_joint:
        out.append("actuator_failure")
    return out
