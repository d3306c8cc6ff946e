"""A first closed loop on the built-in Panda (MuJoCo plant, 1 kHz) and what the controller may see."""
import ast
import importlib
import re
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from avsc.robot.load import builtin_path, load_arm  # noqa: E402
from avsc.robot.spatial import SpatialKin  # noqa: E402
from avsc.sim.spatial_loop import LOG_COLUMNS, SpatialRun, simulate_spatial  # noqa: E402

CONTROLLER_SIDE = ("avsc.robot.spatial", "avsc.robot.spatial_null", "avsc.robot.spatial_step",
                   "avsc.control.spatial_criterion", "avsc.control.controllers.avs")


def test_panda_tracks_the_eight_for_two_seconds():
    log, status, arm = simulate_spatial(SpatialRun(model="panda", duration=2.0))
    assert status == "ok" and log.shape == (2000, len(LOG_COLUMNS))
    half = log[1000:]
    pos = np.sqrt(np.mean(np.sum((half[:, 1:4] - half[:, 7:10]) ** 2, axis=1)))
    ori = np.sqrt(np.mean(np.sum(half[:, 4:7] ** 2, axis=1)))
    print(f"panda 2 s: RMS position {1e3 * pos:.2f} mm, orientation {ori:.4f} rad, "
          f"min clearance {1e3 * log[:, 11].min():.0f} mm")
    # the desired path really moves (half a period of a 10 cm eight: 5 cm in y), so a frozen
    # arm cannot pass
    assert np.ptp(log[:, 8]) > 0.049
    assert pos <= 3e-3 and ori <= 0.01


@pytest.mark.parametrize("model", ["panda", "iiwa14"])
def test_the_obstacle_matters(model):
    """A 5 cm sphere sweeps past the elbow (closest at t = 3.75 s and 8.75 s): without the barrier
    it hits.  Errors over the second half of 10 s, as the run metrics define them."""
    out = {}
    for k_obs in (0.0, 2.0):
        log, status, _ = simulate_spatial(SpatialRun(model=model, duration=10.0,
                                                     criterion=(0.05, k_obs, 0.12)))
        assert status == "ok"
        half = log[5000:]
        out[k_obs] = (log[:, 11].min(),
                      np.sqrt(np.mean(np.sum((half[:, 1:4] - half[:, 7:10]) ** 2, axis=1))),
                      np.sqrt(np.mean(np.sum(half[:, 4:7] ** 2, axis=1))))
    print(model, {k: tuple(np.round(v, 5)) for k, v in out.items()})
    assert out[0.0][0] < 0.0                        # collides
    clearance, pos, ori = out[2.0]
    assert clearance > 0.010 and pos <= 3e-3 and ori <= 0.01


def test_controller_side_imports_no_simulator_or_dynamics():
    for name in CONTROLLER_SIDE:
        tree = ast.parse(Path(importlib.import_module(name).__file__).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""]
            else:
                continue
            for mod in mods:
                assert not re.search(r"mujoco|pinocchio|plant|rigid_body|engines", mod), (name, mod)


def test_geometry_arrays_do_not_change_with_the_dynamics(tmp_path):
    """Heavier links, other armature and damping: the controller's arrays are bit-identical."""
    text = builtin_path("panda").read_text()
    text = re.sub(r'mass="([0-9.e-]+)"', lambda m_: f'mass="{3 * float(m_.group(1))}"', text)
    text = text.replace('armature="0.1" damping="1"', 'armature="0.3" damping="5"')
    heavy = tmp_path / "heavy_panda.xml"
    heavy.write_text(text)
    a, b = load_arm("panda"), load_arm(str(heavy), end_effector="flange")
    assert b.model.body_mass.sum() == pytest.approx(3 * a.model.body_mass.sum())
    assert SpatialKin._fields == ("T_pos", "T_rot", "j_pos", "j_axis", "q_ref",
                                  "cap_link", "cap_a", "cap_b", "cap_r")
    for fa, fb in zip(a.kin, b.kin):
        np.testing.assert_array_equal(fa, fb)
