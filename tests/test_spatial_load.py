"""The spatial-arm loader: servos become torque motors, bad models give one-line errors."""
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from avsc.robot import spatial as S  # noqa: E402
from avsc.robot.load import RobotModelError, load_arm  # noqa: E402

AXES = ["0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1"]


def chain_xml(base="", kinds=("hinge",) * 7, servo=True, skip_actuator=None, extra_joint=False):
    """A 7-joint arm with position servos (as the Menagerie writes them)."""
    body = ""
    for i, (axis, kind) in enumerate(zip(AXES, kinds)):
        joint = f'<joint name="j{i}" type="{kind}" axis="{axis}" range="-2 2" actuatorfrcrange="-50 50"/>' \
            if kind == "hinge" else f'<joint name="j{i}" type="{kind}"/>'
        body += (f'<body name="b{i}" pos="0 0 {0.2 if i else 0.1}">{joint}'
                 f'<geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.04" mass="1"/>')
        if extra_joint and i == 6:
            body += ('<body name="finger" pos="0 0 0.2"><joint name="finger" type="slide" axis="1 0 0"/>'
                     '<geom type="sphere" size="0.02" mass="0.1"/></body>')
    body += '<site name="tip" pos="0 0 0.2"/>' + "</body>" * 7
    acts = ""
    for i in range(7):
        if i == skip_actuator:
            continue
        if servo:
            acts += (f'<general joint="j{i}" gainprm="100" biastype="affine" biasprm="0 -100 -10" '
                     f'ctrlrange="-2 2" forcerange="-{10 + i} {10 + i}"/>')
        else:
            acts += f'<motor joint="j{i}" gear="2" ctrlrange="-3 3"/>'
    return (f'<mujoco><compiler angle="radian"/><worldbody><body name="base">{base}'
            f'<geom type="sphere" size="0.1" mass="5"/>{body}</body></worldbody>'
            f'<actuator>{acts}</actuator></mujoco>')


def write(tmp_path, text, name="arm.xml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_position_servos_become_torque_motors_with_the_force_limits(tmp_path):
    arm = load_arm(write(tmp_path, chain_xml(skip_actuator=3)), end_effector="tip")
    m = arm.model
    assert m.nu == 7 and arm.joints == tuple(f"j{i}" for i in range(7))
    assert np.all(m.actuator_biastype == mujoco.mjtBias.mjBIAS_NONE)
    np.testing.assert_array_equal(m.actuator_gainprm[:, 0], 1.0)
    np.testing.assert_array_equal(m.actuator_trnid[:, 0], [m.joint(f"j{i}").id for i in range(7)])
    # servo force ranges, and the joint's actuatorfrcrange where the actuator was missing
    np.testing.assert_array_equal(arm.tau_max, [10, 11, 12, 50, 14, 15, 16])
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], arm.tau_max)
    np.testing.assert_array_equal(arm.q_min, -2.0)
    # ctrl = qfrc_bias holds a pose exactly: the servos are gone
    d = mujoco.MjData(m)
    d.qpos[:] = np.linspace(-0.5, 0.5, 7)
    q0 = d.qpos.copy()
    for _ in range(200):
        mujoco.mj_forward(m, d)
        d.ctrl[:] = d.qfrc_bias
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos - q0).max() < 1e-9


def test_motor_gear_limits_and_locked_extra_joints(tmp_path):
    arm = load_arm(write(tmp_path, chain_xml(servo=False, extra_joint=True)),
                   joints=[f"j{i}" for i in range(7)], end_effector="tip")
    # min(actuatorfrcrange 50, gear 2 x ctrlrange 3) = 6
    np.testing.assert_array_equal(arm.tau_max, 6.0)
    assert arm.model.nv == 7 and arm.model.njnt == 7     # the slide joint is locked


def test_capsules_from_joint_origins_follow_the_links(tmp_path):
    arm = load_arm(write(tmp_path, chain_xml()), end_effector="tip", capsules="joints",
                   capsule_radius=0.05)
    assert np.all(arm.kin.cap_r == 0.05)
    q = np.linspace(-1, 1, 7)
    A, B = S.capsule_points(arm.kin, q)
    R, p, w, o = S.frames(arm.kin, q)
    # each capsule runs from a joint anchor to the next one, the last to the end effector
    ends = np.vstack([o, p[7]])
    np.testing.assert_allclose(A, ends[:-1], atol=1e-14)
    np.testing.assert_allclose(B, ends[1:], atol=1e-14)


@pytest.mark.parametrize("text, kwargs, field, words", [
    (chain_xml(base='<freejoint name="float"/>'), {"end_effector": "tip"}, "robot.model", "free"),
    (chain_xml(kinds=("hinge",) * 6 + ("ball",)), {"end_effector": "tip",
                                                 "joints": [f"j{i}" for i in range(7)]},
     "robot.joints", "ball"),
    (chain_xml(), {"end_effector": "nowhere"}, "robot.end_effector", "nowhere"),
    (chain_xml(), {"joints": ["j0", "j1", "jx"]}, "robot.joints", "jx"),
    # 6 joints load (the position task has k = 3; the scenario refuses the pose task's k = 0:
    # tests/test_spatial_tasks.py); 3 joints leave no null space for any task
    (chain_xml(), {"joints": [f"j{i}" for i in range(3)], "end_effector": "tip"}, "robot.joints", "at least 4 joints"),
    (chain_xml(), {"joints": ["j1", "j0", "j2", "j3", "j4", "j5", "j6"], "end_effector": "tip"},
     "robot.joints", "chain"),
    (chain_xml(), {"capsules": "joints"}, "robot.capsule_radius", "> 0"),
    ("<mujoco><worldbody><body><joint/></body></worldbody", {}, "robot.model", "cannot compile"),
    ('<mujoco><worldbody><geom type="sphere" size="-1"/></worldbody></mujoco>', {}, "robot.model",
     "cannot compile"),
])
def test_bad_models_give_one_line_errors(tmp_path, text, kwargs, field, words):
    with pytest.raises(RobotModelError) as err:
        load_arm(write(tmp_path, text), **kwargs)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(field) and words in msg, msg


def test_bad_paths_and_urdf_packages(tmp_path):
    for model, words in [("nope.xml", "does not exist"), ("arm.stl", "neither a built-in"),
                         ("pandas", "neither a built-in")]:
        with pytest.raises(RobotModelError, match=words):
            load_arm(str(tmp_path / model) if model != "pandas" else model)
    urdf = write(tmp_path, '<robot name="r"><link name="a"><visual><geometry>'
                 '<mesh filename="package://ghost/m.stl"/></geometry></visual></link></robot>', "r.urdf")
    with pytest.raises(RobotModelError, match=r"robot.package_paths: package://ghost/m.stl not found"):
        load_arm(urdf, package_paths=[tmp_path])
