"""Compiled spatial kinematics against MuJoCo, finite differences and the identities of N."""
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from avsc.robot import spatial as S  # noqa: E402
from avsc.robot import spatial_null as SN  # noqa: E402
from avsc.robot.load import load_arm  # noqa: E402
from avsc.robot.spatial_step import new_work, pose_kinematics_into  # noqa: E402

ARMS = ("panda", "iiwa14")
POSES = 8


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    return load_arm(request.param)


def _random_q(arm, rng):
    lo = np.where(np.isfinite(arm.q_min), arm.q_min, -np.pi)
    hi = np.where(np.isfinite(arm.q_max), arm.q_max, np.pi)
    return rng.uniform(lo, hi)


def _rot_from_vec(r):
    quat = np.empty(4)
    th = np.linalg.norm(r)
    mujoco.mju_axisAngle2Quat(quat, r / th if th > 0 else np.array([1.0, 0, 0]), th)
    E = np.empty(9)
    mujoco.mju_quat2Mat(E, quat)
    return E.reshape(3, 3)


def test_frames_jacobian_and_jdot_match_mujoco(arm):
    m = arm.model
    d = mujoco.MjData(m)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, arm.end_effector)
    geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in arm.capsule_names]
    rng = np.random.default_rng(1)
    n = arm.n
    worst = np.zeros(5)
    for _ in range(POSES):
        q, dq = _random_q(arm, rng), rng.normal(size=n)
        d.qpos[arm.qpos_adr], d.qvel[arm.dof_adr] = q, dq
        mujoco.mj_forward(m, d)
        R, p, w, o = S.frames(arm.kin, q)
        Jg, dJg, Jd = np.empty((6, n)), np.empty((n, 6, n)), np.empty((6, n))
        S.geometric_jacobian_into(p[n], w, o, Jg)
        S.geometric_jacobian_dq_into(p[n], w, o, dJg)
        S.jacobian_dot_into(dJg, dq, Jd)
        Jgd = np.empty((6, n))           # the same from the joint rates alone, without dJg
        S.geometric_jacobian_dot_into(Jg, dq, Jgd)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, sid)
        jdp, jdr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacDot(m, d, jdp, jdr, d.site_xpos[sid], m.site_bodyid[sid])
        A, B = S.capsule_points(arm.kin, q)
        half = m.geom_size[geoms, 1][:, None] * d.geom_xmat[geoms].reshape(-1, 3, 3)[:, :, 2]
        worst = np.maximum(worst, [
            np.abs(p[n] - d.site_xpos[sid]).max(),
            np.abs(R[n] - d.site_xmat[sid].reshape(3, 3)).max(),
            np.abs(Jg - np.vstack([jp, jr])[:, arm.dof_adr]).max(),
            max(np.abs(Jd - np.vstack([jdp, jdr])[:, arm.dof_adr]).max(),
                np.abs(Jgd - np.vstack([jdp, jdr])[:, arm.dof_adr]).max()),
            max(np.abs(A - (d.geom_xpos[geoms] - half)).max(), np.abs(B - (d.geom_xpos[geoms] + half)).max()),
        ])
        for i in range(n):   # body frames and joint axes too
            b = m.jnt_bodyid[i]
            assert np.abs(p[i] - d.xpos[b]).max() < 1e-10
            assert np.abs(w[i] - d.xaxis[i]).max() < 1e-10
            assert np.abs(o[i] - d.xanchor[i]).max() < 1e-10
    print(arm.name, "worst |FK pos|, |FK rot|, |J|, |Jdot|, |capsules|:", worst)
    assert np.all(worst < 1e-10)


def test_pose_task_orientation_is_the_rotation_vector(arm):
    rng = np.random.default_rng(2)
    for _ in range(POSES):
        q = _random_q(arm, rng)
        R, p, _, _ = S.frames(arm.kin, q)
        R_ref = _rot_from_vec(rng.normal(size=3) * 0.8)
        x, _, _ = S.pose_task(arm.kin, q, R_ref)
        E = R[arm.n] @ R_ref.T
        quat, r = np.empty(4), np.empty(3)
        mujoco.mju_mat2Quat(quat, E.ravel())
        mujoco.mju_quat2Vel(r, quat, 1.0)
        np.testing.assert_allclose(x[:3], p[arm.n], atol=1e-14)
        np.testing.assert_allclose(x[3:], r, atol=1e-10)


def _fd(fun, q, h=1e-6):
    cols = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((fun(q + e) - fun(q - e)) / (2 * h))
    return np.stack(cols)


def test_task_jacobian_and_its_derivatives_against_finite_differences(arm):
    rng = np.random.default_rng(3)
    R_ref = _rot_from_vec(np.array([0.3, -0.5, 0.4]))
    for _ in range(4):
        q = _random_q(arm, rng)
        x, J, dJ = S.pose_task(arm.kin, q, R_ref)
        Jfd = _fd(lambda z: S.pose_task(arm.kin, z, R_ref)[0], q).T
        np.testing.assert_allclose(J, Jfd, atol=1e-8)
        dJfd = _fd(lambda z: S.pose_task(arm.kin, z, R_ref)[1], q)
        np.testing.assert_allclose(dJ, dJfd, atol=1e-7)
        N, dN = SN.null_space(J, dJ)
        dNfd = _fd(lambda z: SN.null_space(S.pose_task(arm.kin, z, R_ref)[1]), q)
        scale = max(1.0, np.abs(dN).max())
        np.testing.assert_allclose(dN, dNfd, atol=1e-7 * scale)


def test_null_space_identities(arm):
    rng = np.random.default_rng(4)
    for _ in range(POSES):
        q = _random_q(arm, rng)
        _, J, _ = S.pose_task(arm.kin, q, np.eye(3))
        N = SN.null_space(J)
        assert np.abs(J @ N).max() < 1e-12 * max(1.0, np.abs(N).max())
        assert (N ** 2).sum() == pytest.approx(np.linalg.det(J @ J.T), rel=1e-10)
        # it is the (unnormalised) null direction of J: an independent SVD agrees
        v = np.linalg.svd(J)[2][-1]
        assert abs(abs(v @ N[:, 0]) / np.linalg.norm(N) - 1.0) < 1e-9


def test_chain_null_space_derivative_against_the_general_one_and_finite_differences(arm):
    rng = np.random.default_rng(6)
    n = arm.n

    def jg_of(z):
        R, p, w, o = S.frames(arm.kin, z)
        Jg = np.empty((6, n))
        S.geometric_jacobian_into(p[n], w, o, Jg)
        return Jg

    for _ in range(POSES):
        q = _random_q(arm, rng)
        R, p, w, o = S.frames(arm.kin, q)
        Jg, dJg = jg_of(q), np.empty((n, 6, n))
        S.geometric_jacobian_dq_into(p[n], w, o, dJg)
        N0, dN0 = SN.null_space(Jg, dJg)
        N, G, dN = np.empty((n, 1)), np.empty((n, 6)), np.empty((n, n, 1))
        SN.null_space_rinv_ws(Jg, N, G, np.empty((6, n)), np.empty((6, 6)), np.empty(n),
                              np.empty(n, dtype=np.int64))
        SN.null_space_dq_chain_ws(Jg, N, G, dN, np.empty((n, 3)))
        np.testing.assert_array_equal(N, N0)                     # the same elimination
        np.testing.assert_allclose(Jg @ G, np.eye(6), atol=1e-12)
        scale = np.abs(dN0).max()
        np.testing.assert_allclose(dN, dN0, rtol=0, atol=1e-10 * scale)
        dNfd = _fd(lambda z: SN.null_space(jg_of(z)), q)
        np.testing.assert_allclose(dN, dNfd, rtol=0, atol=1e-7 * max(1.0, scale))
        # the first joint turns the whole arm rigidly: Jg -> diag(R, R) Jg keeps N (det = 1)
        assert np.abs(dN[0]).max() < 1e-10 * scale


def test_null_space_is_a_polynomial_cofactor_vector():
    rng = np.random.default_rng(5)
    for trial in range(60):   # random pivot orders, badly scaled and zero columns
        J = rng.normal(size=(6, 7)) * rng.uniform(0.01, 10.0, size=7)
        if trial % 5 == 0:
            J[:, trial % 7] = 0.0
        N = SN.null_space(J)
        ref = [(-1) ** i * np.linalg.det(np.delete(J, i, axis=1)) for i in range(7)]
        np.testing.assert_allclose(N[:, 0], ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    J[:, 3] = J[:, 1] + J[:, 2]          # a known null vector (0, 1, 1, -1, 0, 0, 0)
    N = SN.null_space(J)[:, 0]
    np.testing.assert_allclose(N / N[1], [0, 1, 1, -1, 0, 0, 0], atol=1e-12)
    J[:, 5] = J[:, 0]                    # rank 5: N vanishes (to rounding of its Hadamard bound)
    hadamard = np.prod(np.sort(np.linalg.norm(J, axis=0))[1:])
    assert np.abs(SN.null_space(J)).max() < 1e-14 * hadamard


@pytest.mark.parametrize("theta", [0.0, 1e-9, 0.05, 0.0999999, 0.1000001, 1.0, 2.5, 3.1])
def test_inverse_left_jacobian_and_its_derivative(theta):
    rng = np.random.default_rng(int(theta * 1e3))
    axis = rng.normal(size=3)
    r = theta * axis / np.linalg.norm(axis)
    A, dA = np.empty((3, 3)), np.empty((3, 3, 3))
    S.jl_inv_into(r, A)
    S.jl_inv_dr_into(r, dA)
    K = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    if theta > 1e-3:   # the left Jacobian J_l(r), written independently (series near 0)
        a, b = (1 - np.cos(theta)) / theta ** 2, (theta - np.sin(theta)) / theta ** 3
    else:
        a, b = 0.5 - theta ** 2 / 24, 1 / 6 - theta ** 2 / 120
    Jl = np.eye(3) + a * K + b * K @ K
    np.testing.assert_allclose(A @ Jl, np.eye(3), atol=1e-13)

    def a_of(z):
        out = np.empty((3, 3))
        S.jl_inv_into(z, out)
        return out

    np.testing.assert_allclose(dA, _fd(a_of, r, 1e-6), atol=1e-9)
    rd, Ad = rng.normal(size=3), np.empty((3, 3))      # dA/dt along dr/dt = rd
    S.jl_inv_dot_into(r, rd, Ad)
    np.testing.assert_allclose(Ad, (a_of(r + 1e-6 * rd) - a_of(r - 1e-6 * rd)) / 2e-6, atol=1e-9)


@pytest.mark.parametrize("theta", [1e-12, 0.3, 3.0, 3.13, np.pi - 1e-7, np.pi])
def test_rotation_log_inverts_exp(theta):
    rng = np.random.default_rng(7)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    E = _rot_from_vec(theta * axis)
    r = np.empty(3)
    S.rotation_log(E, r)
    assert np.linalg.norm(r) == pytest.approx(theta, abs=1e-9)
    np.testing.assert_allclose(_rot_from_vec(r), E, atol=1e-12)


def test_one_call_step_kernel_matches_the_pieces_and_time_derivatives(arm):
    rng = np.random.default_rng(8)
    R_ref = _rot_from_vec(np.array([0.2, 0.1, -0.3]))
    ws = new_work(arm.kin)
    for _ in range(4):
        q, dq = _random_q(arm, rng), rng.normal(size=arm.n)
        pose_kinematics_into(arm.kin, q, dq, R_ref, ws)
        x, J, dJ = S.pose_task(arm.kin, q, R_ref)
        R, p, w, o = S.frames(arm.kin, q)
        Jg, dJg = np.empty((6, arm.n)), np.empty((arm.n, 6, arm.n))
        S.geometric_jacobian_into(p[arm.n], w, o, Jg)
        S.geometric_jacobian_dq_into(p[arm.n], w, o, dJg)
        N, dN = SN.null_space(Jg, dJg)
        # the task Jacobian has the same null space: its cross product is det(A(r)) N
        NJ = SN.null_space(J)
        th = np.linalg.norm(x[3:])
        np.testing.assert_allclose(NJ, th ** 2 / (2 * (1 - np.cos(th))) * N, rtol=1e-9, atol=1e-14)
        A, B = S.capsule_points(arm.kin, q)
        for got, want in [(ws.x, x), (ws.J, J), (ws.N, N), (ws.cap_A, A), (ws.cap_B, B)]:
            np.testing.assert_array_equal(got, want)
        # dN/dq from the chain structure, J_dot from the rates: the general kernels to rounding
        np.testing.assert_allclose(ws.dN, dN, rtol=0, atol=1e-10 * np.abs(dN).max())
        np.testing.assert_allclose(ws.Jd, np.einsum("iaj,i->aj", dJ, dq), rtol=0,
                                   atol=1e-12 * max(1.0, np.abs(ws.Jd).max()))
        h = 1e-6      # J_dot and N_dot against a finite difference along dq
        Jp, Jm = S.pose_task(arm.kin, q + h * dq, R_ref)[1], S.pose_task(arm.kin, q - h * dq, R_ref)[1]
        np.testing.assert_allclose(ws.Jd, (Jp - Jm) / (2 * h), atol=1e-7)
        def n_of(z):
            R, p, w, o = S.frames(arm.kin, z)
            S.geometric_jacobian_into(p[arm.n], w, o, Jg)
            return SN.null_space(Jg)

        Np, Nm = n_of(q + h * dq), n_of(q - h * dq)
        np.testing.assert_allclose(ws.Nd, (Np - Nm) / (2 * h), atol=1e-7 * max(1.0, np.abs(ws.Nd).max()))
