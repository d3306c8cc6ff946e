"""A Panda that no one here wrote: example-robot-data's panda.urdf through avsc's loader and pinocchio.

1. The URDF (fingers locked) through :func:`avsc.robot.load.load_arm` (MuJoCo) and through
   pinocchio: mass matrix, bias forces, the flange Jacobian and its q-derivative agree.
2. The built-in ``panda`` against the same URDF without the hand (the built-in model has none):
   its kinematic and inertial numbers come from the same published set, so M(q) (minus the
   built-in armature, which the URDF does not model), the bias forces and the flange Jacobian
   agree as well.
"""
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pin = pytest.importorskip("pinocchio")

from avsc.robot import spatial as S  # noqa: E402
from avsc.robot.load import load_arm  # noqa: E402
from helpers import panda_urdf  # noqa: E402

JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
HAND = {"panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"}
TOL = 1e-9
POSES = 6


def _share(urdf: Path) -> Path:
    return urdf.parents[3]          # .../share, holding example-robot-data/robots/...


def _pin_model(urdf: Path, lock_fingers: bool):
    model = pin.buildModelFromUrdf(str(urdf))
    if lock_fingers:
        lock = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    assert [model.names[i] for i in range(1, model.njoints)] == JOINTS
    return model


def _without_hand(urdf: Path, tmp: Path) -> Path:
    tree = ET.parse(urdf)
    root = tree.getroot()
    for el in list(root):
        if (el.tag == "link" and el.get("name") in HAND) or (
                el.tag == "joint" and el.find("child").get("link") in HAND):
            root.remove(el)
    out = tmp / "panda_nohand.urdf"
    tree.write(out)
    return out


def _compare(arm, pmodel, armature, tmp_rng):
    """Worst |dM|, |dbias|, |dJ|, |d dJ/dq| between the avsc arm and pinocchio."""
    m = arm.model
    d = mujoco.MjData(m)
    pdata = pmodel.createData()
    fid = pmodel.getFrameId("panda_link8")
    worst = np.zeros(4)
    for _ in range(POSES):
        q = tmp_rng.uniform(arm.q_min, arm.q_max)
        v = tmp_rng.normal(size=7)
        d.qpos[arm.qpos_adr], d.qvel[arm.dof_adr] = q, v
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        M = M[np.ix_(arm.dof_adr, arm.dof_adr)] - np.diag(armature)
        bias = d.qfrc_bias[arm.dof_adr]
        Mp = pin.crba(pmodel, pdata, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        bp = pin.rnea(pmodel, pdata, q, v, np.zeros(7))
        pin.computeJointJacobians(pmodel, pdata, q)
        pin.updateFramePlacements(pmodel, pdata)
        Jp = pin.getFrameJacobian(pmodel, pdata, fid, pin.LOCAL_WORLD_ALIGNED)
        # joint 7's frame: kinematic Hessian.  pinocchio returns an array flagged
        # C-contiguous whose memory is column-major: read the flat memory in Fortran order.
        pin.computeJointKinematicHessians(pmodel, pdata, q)
        H = np.asarray(pin.getJointKinematicHessian(pmodel, pdata, 7, pin.LOCAL_WORLD_ALIGNED))
        H = H.reshape(-1).reshape(6, 7, 7, order="F")       # H[:, j, k] = d J[:, j] / d q_k
        R, p, w, o = S.frames(arm.kin, q)
        Jg, dJg = np.empty((6, 7)), np.empty((7, 6, 7))
        S.geometric_jacobian_into(p[7], w, o, Jg)
        S.geometric_jacobian_dq_into(p[6], w, o, dJg)      # point: joint 7's frame origin
        dH = np.abs(np.transpose(H, (2, 0, 1)) - dJg).max()
        worst = np.maximum(worst, [np.abs(M - Mp).max(), np.abs(bias - bp).max(),
                                   np.abs(Jg - Jp).max(), dH])
    return worst


def test_urdf_through_avsc_loader_matches_pinocchio():
    urdf = panda_urdf()
    arm = load_arm(str(urdf), joints=JOINTS, end_effector="panda_link8",
                   capsules="joints", capsule_radius=0.06, package_paths=[_share(urdf)])
    assert arm.model.nv == 7                       # the fingers are locked
    np.testing.assert_array_equal(arm.tau_max, [87, 87, 87, 87, 12, 12, 12])   # URDF effort
    worst = _compare(arm, _pin_model(urdf, True), np.zeros(7), np.random.default_rng(11))
    print("URDF avsc vs pinocchio: |M|, |bias|, |J|, |dJ/dq|:", worst)
    assert np.all(worst < TOL)


def test_builtin_panda_matches_the_urdf_without_hand(tmp_path):
    urdf = _without_hand(panda_urdf(), tmp_path)
    builtin = load_arm("panda")
    worst = _compare(builtin, _pin_model(urdf, False), builtin.model.dof_armature.copy(),
                     np.random.default_rng(12))
    print("built-in panda vs URDF (no hand) in pinocchio: |M|, |bias|, |J|, |dJ/dq|:", worst)
    assert np.all(worst < TOL)
    # and the same hand-less URDF through the avsc loader
    arm = load_arm(str(urdf), joints=JOINTS, end_effector="panda_link8", capsules="joints",
                   capsule_radius=0.06, package_paths=[_share(panda_urdf())])
    rng = np.random.default_rng(13)
    for _ in range(POSES):
        q = rng.uniform(builtin.q_min, builtin.q_max)
        a, b = S.pose_task(builtin.kin, q, np.eye(3)), S.pose_task(arm.kin, q, np.eye(3))
        for u, v in zip(a, b):
            np.testing.assert_allclose(u, v, atol=1e-12)
