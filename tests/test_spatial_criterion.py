"""The spatial criterion: clearances against MuJoCo, every derivative against finite differences."""
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from avsc.robot.load import load_arm  # noqa: E402
from avsc.control.spatial_criterion import (  # noqa: E402
    criterion_into, new_criterion_work, posture_from_limits, scale_h)
from avsc.robot.spatial_step import new_work, pose_kinematics_into  # noqa: E402

PARAMS = np.array([0.5, 2.0, 0.12])      # k_q [J], k_obs [J], d0 [m]


@pytest.fixture(scope="module", params=["panda", "iiwa14"])
def arm(request):
    return load_arm(request.param)


def evaluate(arm, q, opos, orad, omask):
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q, np.zeros(arm.n), np.eye(3), sw)
    cw = new_criterion_work(arm.n, opos.shape[0], arm.kin.cap_link.shape[0])
    qc, qw = posture_from_limits(arm.q_min, arm.q_max)
    criterion_into(arm.kin, sw, q, opos, orad, omask, PARAMS, qc, qw, cw)
    return sw, cw


def scene(arm, rng):
    """A pose and two spheres within reach of the barrier: beside a capsule's middle, past an end."""
    q = rng.uniform(arm.q_min, arm.q_max)
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q, np.zeros(arm.n), np.eye(3), sw)
    A, B, r = sw.cap_A, sw.cap_B, arm.kin.cap_r
    l1, l2 = 2, arm.kin.cap_link.shape[0] - 1
    u = B[l1] - A[l1]
    side = np.cross(u, rng.normal(size=3))
    side /= np.linalg.norm(side)
    o1 = A[l1] + 0.4 * u + side * (r[l1] + 0.05 + 0.04)              # interior closest point
    u2 = (B[l2] - A[l2]) / np.linalg.norm(B[l2] - A[l2])
    side2 = np.cross(u2, rng.normal(size=3))
    side2 *= 0.02 / np.linalg.norm(side2)      # off the axis: no exact tie t* = 1 on the next link
    o2 = B[l2] + u2 * (r[l2] + 0.03 + 0.05) + side2                     # closest point: an end
    opos, orad = np.array([o1, o2]), np.array([0.05, 0.03])
    omask = np.ones((2, arm.kin.cap_link.shape[0]))
    return q, opos, orad, omask


def test_clearances_match_mujoco_geom_distance(arm):
    rng = np.random.default_rng(21)
    q, opos, orad, omask = scene(arm, rng)
    sw, cw = evaluate(arm, q, opos, orad, omask)
    # an independent engine: the same capsules and spheres as MuJoCo geoms
    spec = mujoco.MjSpec()
    for l in range(arm.kin.cap_link.shape[0]):
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[arm.kin.cap_r[l], 0, 0],
                                fromto=np.concatenate([sw.cap_A[l], sw.cap_B[l]]))
    for j in range(2):
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[orad[j], 0, 0], pos=opos[j])
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    c = arm.kin.cap_link.shape[0]
    for j in range(2):
        for l in range(c):
            ref = mujoco.mj_geomDistance(m, d, l, c + j, 10.0, None)
            assert cw.clear[j, l] == pytest.approx(ref, abs=1e-9)
    assert 0 < cw.clear[0, 2] < PARAMS[2] and 0 < cw.clear[1, c - 1] < PARAMS[2]


def _fd(fun, z, h=1e-6):
    cols = []
    for i in range(z.size):
        e = np.zeros_like(z)
        e.flat[i] = h
        cols.append((fun(z + e) - fun(z - e)) / (2 * h))
    return np.stack(cols)


def test_every_derivative_against_finite_differences(arm):
    rng = np.random.default_rng(22)
    for _ in range(3):
        q, opos, orad, omask = scene(arm, rng)
        sw, cw = evaluate(arm, q, opos, orad, omask)
        assert np.sum(cw.clear < PARAMS[2]) >= 2       # both spheres within the barrier
        f = lambda z: evaluate(arm, z, opos, orad, omask)[1]   # noqa: E731
        g = lambda z: evaluate(arm, q, z.reshape(-1, 3), orad, omask)[1]   # noqa: E731
        mixed_fd = _fd(lambda z: g(z).grad.copy(), opos.ravel()).reshape(2, 3, -1).transpose(0, 2, 1)
        pairs = [(cw.grad, _fd(lambda z: f(z).omega[0], q)),
                 (cw.hess, _fd(lambda z: f(z).grad.copy(), q)),
                 (cw.dh0[0], _fd(lambda z: f(z).h0[0], q)),
                 (cw.mixed, mixed_fd),
                 (cw.dh0_dxo[0].ravel(), _fd(lambda z: g(z).h0[0], opos.ravel()))]
        for got, want in pairs:
            np.testing.assert_allclose(got, want, atol=1e-7 * max(1.0, np.abs(want).max()))


def test_mask_and_range_switch_the_barrier_off(arm):
    rng = np.random.default_rng(23)
    q, opos, orad, omask = scene(arm, rng)
    _, on = evaluate(arm, q, opos, orad, omask)
    _, off = evaluate(arm, q, opos, orad, np.zeros_like(omask))
    _, far = evaluate(arm, q, opos + 10.0, orad, omask)
    qc, qw = posture_from_limits(arm.q_min, arm.q_max)
    posture = 0.5 * PARAMS[0] * np.sum(qw * (q - qc) ** 2)
    assert off.omega[0] == pytest.approx(posture, rel=1e-14) == far.omega[0]
    assert on.omega[0] > posture
    np.testing.assert_array_equal(off.clear, on.clear)          # clearances are always reported
    np.testing.assert_array_equal(off.mixed, 0.0)


def test_scale_h_is_the_product_rule():
    rng = np.random.default_rng(24)
    h0, dh0, dho = 0.7, rng.normal(size=7), rng.normal(size=(2, 3))
    s, ds, dso = 1.8, rng.normal(size=7), rng.normal(size=(2, 3))
    dh, dh_o = np.empty(7), np.empty((2, 3))
    assert scale_h(h0, dh0, dho, s, ds, dso, dh, dh_o) == pytest.approx(s * h0)
    np.testing.assert_allclose(dh, s * dh0 + h0 * ds)
    np.testing.assert_allclose(dh_o, s * dho + h0 * dso)
    assert scale_h(h0, dh0, dho, 1.0, 0 * ds, 0 * dso, dh, dh_o) == h0
    np.testing.assert_array_equal(dh, dh0)
