"""The compiled loop against the plain NumPy implementation (:mod:`avsc.sim.oracle`).

The oracle shares no code with the kernels: its plant is M(q) ddq = tau - b
assembled from centre-of-mass Jacobians and solved densely (the kernels use
the articulated-body algorithm), its null-space derivatives and criterion
Hessians are dense (the kernels skip structural zeros), and it reads the
scenario directly rather than the packed arrays.
"""
from __future__ import annotations

import numpy as np
import pytest

from avsc import simulate
from avsc.sim import oracle
from avsc.control.criterion import extended_state
from avsc.scenario import load_scenario, validate

TOL = 1e-9  # |compiled - oracle| <= TOL (1 + |oracle|), elementwise


def _close(cols, got, ref):
    assert got.shape == ref.shape
    err = np.abs(got - ref) / (1.0 + np.abs(ref))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= TOL, f"column {cols[worst[1]]} row {worst[0]}: {got[worst]!r} vs {ref[worst]!r}"


@pytest.mark.slow
def test_paper_scenario_half_second_matches_numpy_oracle():
    sc = load_scenario("paper", ["simulation.duration=0.5"])
    cols, ref = oracle.simulate(sc)
    res = simulate(sc)
    assert res.status == "ok" and res.columns == cols
    _close(cols, res.data, ref)
    # the run is not trivial: the obstacle comes within the barrier's range and the gains adapt
    clear = res.clearance(0)[:, 0]
    assert clear.min() < sc.criterion.d0
    assert res.kappa_hat[-1].min() > 0.0


def test_four_links_three_obstacles_friction_payload_limits_match_numpy_oracle():
    sc = load_scenario(
        "paper",
        [
            "robot.link_lengths=[0.4, 0.4, 0.3, 0.3]",
            "robot.link_masses=[1.0, 0.8, 0.6, 0.5]",
            "robot.link_com=[0.2, 0.2, 0.15, 0.15]",
            "robot.link_inertias=[0.013, 0.011, 0.005, 0.004]",
            "robot.viscous_friction=0.2",
            "robot.coulomb_friction=[0.1, 0.05, 0.0, 0.02]",
            "robot.payload_mass=0.3",
            "robot.torque_limits=40.0",
            "robot.q0=[-0.5, 0.6, 0.4, 0.3]",
            "controller.name='avs-53'",
            "controller.boundary_layer=0.01",
            "controller.Lambda1=[10, 8, 6, 5]",
            "simulation.plant_substeps=2",
            "simulation.log_every=5",
            "simulation.duration=0.2",
            "reference.path='circle'",
            "reference.start='desired'",
        ],
    )
    d = sc.model_dump()
    d["obstacles"] = [
        dict(d["obstacles"][0], links=[1, 2], direction=[0.6, 0.8, 0.0]),          # a bounce off +y
        dict(motion="circular", position=[0.6, 0.3], amplitude=0.1, frequency=0.4, radius=0.04, links=[2, 3, 4],
             axis=[0.0, 0.0, -1.0]),                                                # clockwise
        dict(motion="static", position=[0.9, -0.3], radius=0.05, links=[4]),
    ]
    sc = validate(d)
    cols, ref = oracle.simulate(sc)
    res = simulate(sc)
    assert res.status in ("ok", "saturated")    # finished; its 40 N m limits may hold a motor at its limit
    _close(cols, res.data, ref)
    clear = np.stack([res.clearance(j) for j in range(3)])
    assert clear.min() < sc.criterion.d0  # barrier terms are exercised


@pytest.mark.parametrize("n", [3, 5, 7])
def test_extended_jacobian_with_sparse_sums_matches_dense_numpy(n):
    """The kernels skip N's structural zeros (O(n^2)); the oracle sums densely (O(n^3))."""
    rng = np.random.default_rng(n)
    sc = load_scenario("paper", [f"robot.link_lengths={[1.5 / n] * n}", f"robot.link_masses={[1.0] * n}",
                                 f"robot.link_com={[0.75 / n] * n}", f"robot.link_inertias={[0.01] * n}"])
    d = sc.model_dump()
    d["obstacles"] = [dict(motion="static", position=[0.0, 0.0], radius=0.03, links=[j + 1]) for j in range(n)]
    orad = np.full(n, 0.03)
    omask = np.eye(n)
    crit = np.array([sc.criterion.k_q, sc.criterion.k_obstacle, sc.criterion.d0])
    L = np.full(n, 1.5 / n)
    checked_in_range = 0
    for _ in range(20):
        q = rng.uniform(-1.2, 1.2, n)
        dq = rng.normal(size=n)
        P = oracle.link_points(L, q)
        # each obstacle near the middle of its link, on either side, within the barrier's range
        mid = 0.5 * (P[:-1] + P[1:])
        opos = mid + rng.uniform(-0.1, 0.1, (n, 2))
        ovel = rng.normal(size=(n, 2))
        # the scenario supplies radii, masks and the criterion; the positions are passed explicitly
        # (a scenario whose obstacle starts inside a link at q0 is refused, so park them far away)
        d["obstacles"] = [dict(motion="static", position=[5.0 + j, 5.0], radius=0.03, links=[j + 1]) for j in range(n)]
        scj = validate(d)
        X, Xdot, Je, clear = extended_state(L, q, dq, opos, ovel, orad, omask, crit)
        Xo, Xdoto, Jeo = oracle.extended_state(scj, q, dq, opos, ovel)
        checked_in_range += int((np.diag(clear) < crit[2]).sum())
        for got, ref in ((X, Xo), (Xdot, Xdoto), (Je, Jeo)):
            np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-11 * (1.0 + np.abs(ref).max()))
    assert checked_in_range > 20
