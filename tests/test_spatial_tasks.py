"""The spatial arms' tasks (``robot.task = "pose"`` or ``"position"``) and their null-space bases.

* The block basis ``N = [-A^{-1} B; I_k]`` (:mod:`avsc.robot.spatial_null_block`) for
  k = 1..4: ``J N = 0``, full column rank, ``dN/dq`` against central differences of ``N``.
* ``h = N^T dOmega/dq`` and ``dh/dq`` of the position task against central differences.
* The position task's Jacobian (the first three rows of the work's ``J``) against MuJoCo's
  ``mj_jacSite``.
* The pose task on 7 joints keeps the generalized cross product (the k = 1 path), and a
  position-task run on a hand-written 6-joint URDF (k = 3) tracks its reference.
"""
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from avsc.control.spatial_criterion import criterion_into, new_criterion_work, posture_from_limits  # noqa: E402
from avsc.robot import spatial_null as SN  # noqa: E402
from avsc.robot.load import load_arm  # noqa: E402
from avsc.robot.spatial_null_block import choose_columns  # noqa: E402
from avsc.robot.spatial_step import new_work, pose_kinematics_into, task_columns  # noqa: E402

# A UR5-like arm (the published UR5 kinematics and link masses), written here by hand.
UR5_JOINTS = [  # name, parent, child, origin xyz, origin rpy, axis, effort [N m]
    ("shoulder_pan", "base", "shoulder", "0 0 0.089159", "0 0 0", "0 0 1", 150),
    ("shoulder_lift", "shoulder", "upper_arm", "0 0.13585 0", "0 1.570796 0", "0 1 0", 150),
    ("elbow", "upper_arm", "forearm", "0 -0.1197 0.425", "0 0 0", "0 1 0", 150),
    ("wrist_1", "forearm", "wrist_1_link", "0 0 0.39225", "0 1.570796 0", "0 1 0", 28),
    ("wrist_2", "wrist_1_link", "wrist_2_link", "0 0.093 0", "0 0 0", "0 0 1", 28),
    ("wrist_3", "wrist_2_link", "wrist_3_link", "0 0 0.09465", "0 0 0", "0 1 0", 28),
]
UR5_MASS = {"base": 4.0, "shoulder": 3.7, "upper_arm": 8.393, "forearm": 2.275, "wrist_1_link": 1.219,
            "wrist_2_link": 1.219, "wrist_3_link": 0.1879, "tool": 0.01}
UR5_Q0 = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]


def ur5_urdf(folder: Path) -> str:
    """Write the UR5-like URDF into ``folder``; returns its path."""
    links = ""
    for name, mass in UR5_MASS.items():
        i = max(1e-3, 0.02 * mass)
        links += (f'<link name="{name}"><inertial><origin xyz="0 0 0.02"/><mass value="{mass}"/>'
                  f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
                  f'<collision><geometry><cylinder radius="0.05" length="0.08"/></geometry></collision></link>')
    joints = ""
    for name, parent, child, xyz, rpy, axis, effort in UR5_JOINTS:
        joints += (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                   f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                   f'<limit lower="-6.2832" upper="6.2832" effort="{effort}" velocity="3.15"/>'
                   '<dynamics damping="0.5"/></joint>')
    joints += ('<joint name="tool_joint" type="fixed"><parent link="wrist_3_link"/><child link="tool"/>'
               '<origin xyz="0 0.0823 0" rpy="0 0 0"/></joint>')
    path = folder / "ur5_like.urdf"
    path.write_text(f'<robot name="ur5_like">{links}{joints}</robot>')
    return str(path)


@pytest.fixture(scope="module")
def panda():
    return load_arm("panda")


def _work(arm, q, m, cols):
    ws = new_work(arm.kin, m, cols)
    pose_kinematics_into(arm.kin, q, np.zeros(arm.n), np.eye(3), ws)
    return ws


def _fd(f, q, eps=1e-6):
    cols = []
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = eps
        cols.append((f(q + e) - f(q - e)) / (2 * eps))
    return np.stack(cols)


def _chains(panda):
    """``(arm, m, joints)`` giving k = 1..4: the Panda's position task on 4..7 of its joints."""
    names = list(panda.joints)
    return [(load_arm("panda", joints=names[:4 + i]), 3, 4 + i) for i in range(4)]


def test_block_basis_spans_the_null_space_for_k_1_to_4(panda):
    rng = np.random.default_rng(3)
    for arm, m, n in [*_chains(panda), (panda, 6, 7)]:
        k = n - m
        for _ in range(4):
            q = arm.q_home + 0.3 * rng.standard_normal(n)
            cols = task_columns(arm.kin, q, m)
            ws = _work(arm, q, m, cols)
            N = ws.N
            assert N.shape == (n, k)
            if (m, n) == (6, 7):           # the k = 1 pose path: the generalized cross product
                np.testing.assert_allclose(N, SN.null_space(ws.Jg), rtol=1e-12, atol=1e-15)
            else:
                np.testing.assert_array_equal(N[cols[m:]], np.eye(k))
            assert np.abs(ws.Jg[:m] @ N).max() < 1e-12 * max(1.0, np.abs(N).max())
            assert np.abs(ws.J[:m] @ N).max() < 1e-10 * max(1.0, np.abs(N).max())
            assert np.linalg.matrix_rank(N) == k


def test_block_basis_derivative_against_central_differences(panda):
    rng = np.random.default_rng(4)
    for arm, m, n in _chains(panda):
        q = arm.q_home + 0.3 * rng.standard_normal(n)
        dq = rng.standard_normal(n)
        cols = task_columns(arm.kin, q, m)
        ws = new_work(arm.kin, m, cols)
        pose_kinematics_into(arm.kin, q, dq, np.eye(3), ws)
        fd = _fd(lambda z: _work(arm, z, m, cols).N.copy(), q)
        np.testing.assert_allclose(ws.dN, fd, atol=1e-7 * max(1.0, np.abs(fd).max()))
        np.testing.assert_allclose(ws.Nd, np.einsum("i,ijk->jk", dq, fd), atol=1e-6 * max(1.0, np.abs(fd).max()))
        assert np.abs(ws.dN).max() > 1e-3          # the basis does move with q


def test_h_and_its_derivative_for_the_position_task(panda):
    rng = np.random.default_rng(5)
    arm, n, m = panda, 7, 3
    q_c, q_w = posture_from_limits(arm.q_min, arm.q_max)
    crit = np.array([0.05, 2.0, 0.12])
    c = arm.kin.cap_link.shape[0]
    q = arm.q_home + 0.2 * rng.standard_normal(n)
    cols = task_columns(arm.kin, q, m)
    ws = _work(arm, q, m, cols)
    A, B = ws.cap_A[3], ws.cap_B[3]                 # a sphere 5 cm from capsule 3: the barrier acts
    nrm = np.cross(B - A, [0.3, 0.5, 0.8])
    opos = ((A + B) / 2 + (arm.kin.cap_r[3] + 0.05 + 0.05) * nrm / np.linalg.norm(nrm))[None]
    orad, omask = np.array([0.05]), np.ones((1, c))

    def crit_at(z, op=opos):
        w = _work(arm, z, m, cols)
        cw = new_criterion_work(n, 1, c, n - m)
        criterion_into(arm.kin, w, z, op, orad, omask, crit, q_c, q_w, cw)
        return w, cw

    w0, cw = crit_at(q)
    assert cw.h0.shape == (4,) and cw.dh0.shape == (4, n) and cw.dh0_dxo.shape == (4, 1, 3)
    assert cw.clear[0, 3] < crit[2]
    np.testing.assert_allclose(cw.h0, w0.N.T @ cw.grad, rtol=1e-12)
    fd = _fd(lambda z: crit_at(z)[1].h0.copy(), q)           # (n, k): d h_c / d q_i
    np.testing.assert_allclose(cw.dh0, fd.T, atol=1e-7 * np.abs(fd).max())
    fdo = _fd(lambda z: crit_at(q, z.reshape(1, 3))[1].h0.copy(), opos.ravel())
    np.testing.assert_allclose(cw.dh0_dxo[:, 0, :], fdo.T, atol=1e-7 * np.abs(fdo).max())


def test_position_jacobian_against_mujoco(panda, tmp_path):
    rng = np.random.default_rng(6)
    for arm in (panda, load_arm(ur5_urdf(tmp_path), end_effector="tool")):
        mm, d = arm.model, mujoco.MjData(arm.model)
        n = arm.n
        sid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_SITE, arm.end_effector)
        bid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_BODY, arm.end_effector)
        for _ in range(3):
            q = arm.q_home + 0.4 * rng.standard_normal(n)
            d.qpos[:] = q
            mujoco.mj_forward(mm, d)
            jp, jr = np.zeros((3, mm.nv)), np.zeros((3, mm.nv))
            if sid >= 0:
                mujoco.mj_jacSite(mm, d, jp, jr, sid)
                pos = d.site_xpos[sid]
            else:
                mujoco.mj_jacBody(mm, d, jp, jr, bid)
                pos = d.xpos[bid]
            ws = _work(arm, q, 3, task_columns(arm.kin, q, 3))
            np.testing.assert_allclose(ws.x[:3], pos, atol=1e-12)
            np.testing.assert_allclose(ws.J[:3], jp, atol=1e-12)
            np.testing.assert_allclose(ws.Jg[3:], jr, atol=1e-12)


def test_choose_columns_refuses_a_singular_start():
    J = np.array([[1.0, 2.0, 0.0, 1.0], [2.0, 4.0, 0.0, 2.0], [0.0, 0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="rank 2 < 3"):
        choose_columns(J)
    cols = choose_columns(np.eye(3, 4))
    assert sorted(cols) == [0, 1, 2, 3] and cols[3] == 3


def test_the_k1_pose_path_is_the_generalized_cross_product(panda):
    """The pose task on 7 joints keeps today's basis bit for bit (its runs stay byte-identical)."""
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = panda.q_home + 0.3 * rng.standard_normal(7)
        ws = _work(panda, q, 6, None)
        np.testing.assert_array_equal(ws.N, SN.null_space(ws.Jg))


def _ur5_sets(urdf, *more):
    arm = load_arm(urdf, end_effector="tool")
    ws = _work(arm, np.array(UR5_Q0), 3, task_columns(arm.kin, np.array(UR5_Q0), 3))
    centre = ws.x[:3] - [0.0, 0.05, 0.0]
    return [f'robot.model="{urdf}"', 'robot.end_effector="tool"', f"robot.q0={UR5_Q0}",
            f"reference.center={list(map(float, centre))}", "obstacles.0.position=[2.0, 2.0, 2.0]",
            "obstacles.0.links=[1, 2, 3, 4, 5, 6]", *more]


@pytest.mark.parametrize("sets, field", [
    (['robot.task="position"'], "robot.task"),
])
def test_planar_arms_refuse_the_position_task(sets, field):
    from avsc.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario("paper", sets)
    assert field in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_task_keys_are_checked_in_one_line(tmp_path):
    from avsc.scenario import ScenarioError, load_scenario

    urdf = ur5_urdf(tmp_path)
    cases = [(_ur5_sets(urdf), "robot.joints", "k = n - 6 = 0"),          # 6 joints, pose task
             (['robot.task="orientation"'], "robot.task", ""),
             (['robot.task="position"', 'controller.name="osc"'], "controller.name", "osc"),
             (['robot.task="position"', "controller.K3_diagonal=[1.0, 2.0]"], "controller.K3_diagonal", ""),
             (['robot.task="position"', 'robot.joints=["joint1", "joint2", "joint3"]'], "robot.joints", "")]
    for sets, field, words in cases:
        with pytest.raises(ScenarioError) as err:
            load_scenario("panda", sets)
        msg = str(err.value)
        assert "\n" not in msg and field in msg and words in msg, msg


def test_the_resolved_scenario_holds_the_task():
    import tomllib

    import avsc
    from avsc.scenario import load_scenario

    sc = load_scenario("panda", ['robot.task="position"'])
    assert sc.robot.task == "position"
    assert tomllib.loads(sc.to_toml())["robot"]["task"] == "position"
    assert avsc.scenario.validate(tomllib.loads(sc.to_toml()), "resolved") == sc
    assert load_scenario("panda").robot.task == "pose"


@pytest.mark.slow
def test_a_six_joint_urdf_runs_the_position_task(tmp_path):
    """k = 3 on a UR5-like arm: the flange follows the eight, the columns are h1..h3."""
    import avsc
    from avsc.scenario import load_scenario

    sc = load_scenario("panda", _ur5_sets(ur5_urdf(tmp_path), 'robot.task="position"', "simulation.duration=4"))
    res = avsc.simulate(sc)
    m = avsc.compute_metrics(res)
    assert res.status == "ok", res.message
    assert {"h1", "h2", "h3"} <= set(res.columns) and "h4" not in res.columns and "h" not in res.columns
    assert np.ptp(res["y"]) > 0.05                    # it moves along the eight (0.1 m wide)
    assert m["rms_model_error_second_half_m"] < 1e-3, m["rms_model_error_second_half_m"]


@pytest.mark.slow
def test_panda_position_task_tracks_to_a_millimetre():
    """The issue's bar: ``avsc run panda --set robot.task=position``, 20 s, k = 4, <= 1 mm RMS."""
    import avsc
    from avsc.scenario import load_scenario

    res = avsc.simulate(load_scenario("panda", ['robot.task="position"']))
    m = avsc.compute_metrics(res)
    assert res.status == "ok" and not m["collision"]
    assert m["rms_error_second_half_m"] <= 1e-3, m["rms_error_second_half_m"]


def test_the_deployed_controller_refuses_the_position_task_in_one_line():
    import avsc
    from avsc.scenario import load_scenario

    with pytest.raises(ValueError) as err:
        avsc.Controller.from_scenario(load_scenario("panda", ['robot.task="position"']))
    msg = str(err.value)
    assert msg.startswith("robot.task") and "\n" not in msg, msg


def test_block_basis_of_the_pose_rows(panda):
    """The block kernels for m = 6 too (a pose task on more than 7 joints takes them), on the
    Panda's 6 x 7 geometric Jacobian: J N = 0, N parallel to the cross product, dN/dq by differences."""
    from avsc.robot import spatial as S
    from avsc.robot import spatial_null_block as SB

    def block(q, cols):
        R, p, w, o = S.frames(panda.kin, q)
        Jg = np.zeros((6, 7))
        S.geometric_jacobian_into(p[7], w, o, Jg)
        N, G, dN = np.zeros((7, 1)), np.zeros((7, 6)), np.zeros((7, 7, 1))
        SB.null_space_block_ws(Jg, 6, cols, N, G, np.zeros((6, 6)), np.zeros(6, np.int64))
        SB.null_space_block_dq_ws(Jg, 6, N, G, dN)
        return Jg, N, G, dN

    rng = np.random.default_rng(8)
    q = panda.q_home + 0.3 * rng.standard_normal(7)
    cols = task_columns(panda.kin, q, 6)
    Jg, N, G, dN = block(q, cols)
    assert np.abs(Jg @ N).max() < 1e-12 and N[cols[6], 0] == 1.0
    np.testing.assert_allclose(Jg @ G, np.eye(6), atol=1e-12)
    c = SN.null_space(Jg)[:, 0]
    np.testing.assert_allclose(N[:, 0] * c[cols[6]], c, atol=1e-12)
    fd = _fd(lambda z: block(z, cols)[1].copy(), q)
    np.testing.assert_allclose(dN, fd, atol=1e-7 * np.abs(fd).max())


def test_compare_runs_the_laws_of_the_position_task(tmp_path):
    """``avsc compare`` on the position task runs the paper's law, computed torque and the QP baseline,
    not OSC (pose only), instead of stopping at OSC's refusal."""
    from avsc.cli import main

    out = tmp_path / "c"
    assert main(["compare", "panda", "--set", 'robot.task="position"', "--set", "simulation.duration=0.05",
                 "--out", str(out), "--no-report", "--no-figures", "-q"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["avs", "computed-torque", "qp-damper"]
    head = (out / "avs" / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert [c for c in head if c.startswith("h")] == ["h1", "h2", "h3", "h4"]
