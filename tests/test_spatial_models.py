"""The built-in spatial arms compile, hold their pose and carry the published numbers."""
from importlib import resources

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

# Total link masses of the sources the files cite (sum of the <inertial> masses).
PANDA_MASS = 0.629769 + 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522
IIWA_MASS = 5 + 5.76 + 6.35 + 3.5 + 3.5 + 3.5 + 1.8 + 1.2


@pytest.mark.parametrize(
    "name, mass, tau_max",
    [("panda", PANDA_MASS, [87, 87, 87, 87, 12, 12, 12]),
     ("iiwa14", IIWA_MASS, [320, 320, 176, 176, 110, 40, 40])],
)
def test_builtin_model_compiles_with_motors(name, mass, tau_max):
    path = resources.files("avsc.robot") / "models" / f"{name}.xml"
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert m.nq == m.nv == m.nu == 7
    assert m.body_mass.sum() == pytest.approx(mass, rel=1e-12)
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], tau_max)
    assert np.all(m.actuator_biastype == mujoco.mjtBias.mjBIAS_NONE)
    assert np.all(m.actuator_gainprm[:, 0] == 1.0)
    assert np.all(m.dof_armature > 0.0)
    assert np.all(m.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE)
    assert m.nmesh == 0
    # ctrl = qfrc_bias holds the home pose (torque motors, no servo).
    mujoco.mj_resetDataKeyframe(m, d, 0)
    q0 = d.qpos.copy()
    for _ in range(500):
        mujoco.mj_forward(m, d)
        d.ctrl[:] = d.qfrc_bias
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qpos - q0)) < 1e-9
