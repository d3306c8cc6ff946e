"""Spatial arms from scenarios: the closed loop on the built-in arms, the 3-D reference and
obstacle motions, the scenario keys, the run folder, and what the controller may see."""
import ast
import importlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import avsc  # noqa: E402
from avsc.control.obstacles import obstacle_state as sphere_state, pack_obstacle  # noqa: E402
from avsc.control.reference import desired_into, reference_input_ws, reference_step_rows  # noqa: E402
from avsc.robot.load import builtin_path, load_arm  # noqa: E402
from avsc.robot.spatial import SpatialKin  # noqa: E402
from avsc.scenario import ScenarioError, load_scenario  # noqa: E402

CONTROLLER_SIDE = ("avsc.robot.spatial", "avsc.robot.spatial_null", "avsc.robot.spatial_step",
                   "avsc.control.spatial_criterion", "avsc.control.controllers.avs",
                   "avsc.control.spatial_osc",
                   "avsc.control.spatial_ct")


def _metrics(name, *sets):
    res = avsc.simulate(load_scenario(name, list(sets)))
    return res, avsc.compute_metrics(res)


def test_panda_two_seconds_tracks_the_reference_model():
    res, m = _metrics("panda", "simulation.duration=2")
    assert res.status == "ok" and res.data.shape[0] == 2000
    # the desired path really moves (a quarter period of the eight: 5 cm in y), so a frozen arm cannot pass
    assert np.ptp(res["y_d"]) > 0.049 and np.ptp(res["y"]) > 0.03
    assert m["rms_model_error_second_half_m"] <= 3e-3
    assert m["rms_orientation_error_second_half_rad"] <= 0.01


@pytest.mark.parametrize("name", ["panda", "iiwa14"])
def test_the_obstacle_matters(name):
    """The scene's bars (issue acceptance), and without the barrier the same scene collides."""
    _, m = _metrics(name)
    print(name, {k: m[k] for k in ("rms_error_second_half_m", "rms_orientation_error_second_half_rad",
                                   "min_clearance_m")})
    assert m["status"] == "ok" and not m["collision"] and m["min_clearance_m"] > 0.010
    assert m["rms_error_second_half_m"] <= 3e-3 and m["rms_orientation_error_second_half_rad"] <= 0.01
    _, m0 = _metrics(name, "criterion.k_obstacle=0")
    assert m0["collision"]


def test_payload_and_a_faster_control_rate():
    """The issue's bars on panda-payload (<= 5 mm, no collision) and panda at 0.1 ms (<= 2 mm)."""
    _, m = _metrics("panda-payload")
    assert m["status"] == "ok" and not m["collision"] and m["rms_error_second_half_m"] <= 5e-3
    _, m = _metrics("panda", "simulation.control_period=1e-4", "simulation.log_every=10")
    assert m["status"] == "ok" and m["rms_error_second_half_m"] <= 2e-3


def test_desired_pose_derivatives_and_the_reference_input():
    sc = load_scenario("panda")
    from avsc.control.reference import pack_path

    for path_kind in ("eight", "circle"):
        path = pack_path(sc.reference.model_copy(update={"path": path_kind, "amplitude": [0.02, 0.05, 0.03]}))
        path[0] = 0.0 if path_kind == "eight" else 1.0
        n, h, t = 7, 1e-6, 0.37
        X = [np.zeros(n) for _ in range(9)]
        desired_into(path, t, X[0], X[1], X[2])
        desired_into(path, t + h, X[3], X[4], X[5])
        desired_into(path, t - h, X[6], X[7], X[8])
        np.testing.assert_allclose((X[3] - X[6]) / (2 * h), X[1], atol=1e-8)
        np.testing.assert_allclose((X[4] - X[7]) / (2 * h), X[2], atol=1e-7)
        model = np.array([-4.0, -3.0, 2.0])
        r = np.zeros(n)
        reference_input_ws(path, model, t, r, *[np.zeros(n) for _ in range(3)])
        np.testing.assert_allclose(model[0] * X[0] + model[1] * X[1] + model[2] * r, X[2], atol=1e-12)
        # started on the desired path, the reference model stays on it (Xm = Xd solves eq. 8)
        xm = np.concatenate([X[0], X[1]])
        r0 = r.copy()
        reference_step_rows(path, model, t, 1e-3, xm, r0, np.zeros((10, 2 * n)))
        nxt = [np.zeros(n) for _ in range(3)]
        desired_into(path, t + 1e-3, *nxt)
        np.testing.assert_allclose(xm[:n], nxt[0], atol=1e-11)


def test_sphere_motions_have_their_velocities_and_planar_arms_get_their_xy():
    sc = load_scenario("panda")
    base = sc.obstacles[0]
    for motion in ("paper", "static", "linear", "circular"):
        ob = base.model_copy(update={"motion": motion, "velocity": [0.1, -0.2, 0.3], "phase": 0.4,
                                     "amplitude": 0.15, "frequency": 0.3})
        row = pack_obstacle(ob)
        p, v, p1, v1, p2, v2 = (np.zeros(3) for _ in range(6))
        t, h = 1.234, 1e-6
        sphere_state(row, t, p, v)
        sphere_state(row, t + h, p1, v1)
        sphere_state(row, t - h, p2, v2)
        np.testing.assert_allclose((p1 - p2) / (2 * h), v, atol=1e-7)
        pp, vv = np.zeros(2), np.zeros(2)
        sphere_state(row, t, pp, vv)                         # a planar arm's call: the x-y coordinates
        np.testing.assert_array_equal(p[:2], pp)
        np.testing.assert_array_equal(v[:2], vv)
    # a circle about x stays in the plane x = const, at the orbit radius
    ob = base.model_copy(update={"motion": "circular", "axis": [2.0, 0.0, 0.0], "amplitude": 0.1})
    row = pack_obstacle(ob)
    p, v = np.zeros(3), np.zeros(3)
    for t in (0.0, 0.7, 1.9):
        sphere_state(row, t, p, v)
        assert p[0] == pytest.approx(ob.position[0]) and np.linalg.norm(p - ob.position) == pytest.approx(0.1)


@pytest.mark.parametrize("sets, field", [
    (["robot.joints=[\"joint1\", \"nope\"]"], "robot.joints"),
    (["robot.end_effector=\"nowhere\""], "robot.end_effector"),
    (["obstacles.0.position=[0.1, 0.2]"], "obstacles.0.position"),
    (["reference.center=[0.3, 0.0]"], "reference.center"),
    (["robot.q0=[0.0, 0.1]"], "robot.q0"),
    (["controller.name=\"pd-sign\""], "controller.name"),
    (["robot.torque_limits=[10.0, 10.0]"], "robot.torque_limits"),
    (["robot.torque_limits=100.0"], "robot.torque_limits[0]"),
    (["faults.failed_joint=8"], "faults.failed_joint"),
    (["robot.model=\"/no/such/arm.xml\""], "robot.model"),
])
def test_spatial_keys_refused_in_one_line(sets, field):
    with pytest.raises(ScenarioError) as err:
        load_scenario("panda", sets)
    msg = str(err.value)
    assert "\n" not in msg and field in msg, msg


@pytest.mark.parametrize("sets, field", [
    (["plant.gravity_compensation=true"], "plant.gravity_compensation"),
    (["obstacles.0.position=[0.1, 0.0, 0.2]"], "obstacles.0.position"),
    (["robot.joints=[\"a\"]"], "robot.joints"),
    (["controller.K3_diagonal=[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"], "controller.K3_diagonal"),
])
def test_planar_arms_refuse_the_spatial_keys(sets, field):
    with pytest.raises(ScenarioError) as err:
        load_scenario("paper", sets)
    assert field in str(err.value) and "\n" not in str(err.value)


def test_resolved_spatial_scenario_names_everything():
    sc = load_scenario("panda")
    assert sc.robot.joints == [f"joint{i}" for i in range(1, 8)] and sc.robot.end_effector == "flange"
    assert sc.robot.n == 7 and len(sc.robot.q0) == 7 and sc.plant.gravity_compensation is True
    assert sc.plant.engine == "mujoco" and len(sc.controller.K3_diagonal) == 6
    assert load_scenario("paper").plant.gravity_compensation is False
    again = avsc.scenario.validate(__import__("tomllib").loads(sc.to_toml()), "resolved")
    assert again == sc


def test_run_folder_of_a_spatial_arm(tmp_path):
    from avsc.cli import main

    out = tmp_path / "p"
    assert main(["run", "panda", "--set", "simulation.duration=1", "--out", str(out), "--no-report", "-q"]) == 0
    header = (out / "trajectory.csv").read_text().split("\n", 1)[0].split(",")
    for col in ("x", "y", "z", "x_d", "y_d", "z_d", "rx", "ry", "rz", "orientation_error", "obs1_x", "obs1_y",
                "obs1_z", "clearance1_4", "q7", "dq7", "tau7", "s7", "kappa_hat8"):
        assert col in header
    met = json.loads((out / "metrics.json").read_text())
    for key in ("rms_error_second_half_m", "rms_orientation_error_second_half_rad",
                "max_orientation_error_second_half_rad", "min_clearance_m", "collision"):
        assert key in met
    assert (out / "spatial_path.png").is_file() and (out / "spatial_clearance.png").is_file()
    (out / "spatial_path.png").unlink()
    assert main(["report", str(out)]) == 0          # the report draws what the folder lacks
    assert (out / "spatial_path.png").is_file() and "spatial path" in (out / "report.html").read_text()
    again = tmp_path / "q"
    assert main(["run", str(out / "scenario.toml"), "--out", str(again), "--no-report", "--no-figures", "-q"]) == 0
    assert (out / "trajectory.csv").read_bytes() == (again / "trajectory.csv").read_bytes()


def test_an_arm_from_a_urdf_no_one_here_wrote(tmp_path, monkeypatch):
    """example-robot-data's panda.urdf (hand and fingers removed), capsules from the joint origins,
    named by a relative path: the resolved scenario holds the absolute path and runs the scene."""
    import xml.etree.ElementTree as ET

    from helpers import panda_urdf

    hand = {"panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"}
    urdf = panda_urdf()
    tree = ET.parse(urdf)
    root = tree.getroot()
    for el in list(root):
        if (el.tag == "link" and el.get("name") in hand) or (el.tag == "joint" and el.find("child").get("link") in hand):
            root.remove(el)
    tree.write(tmp_path / "arm.urdf")
    monkeypatch.chdir(tmp_path)
    home = load_scenario("panda").robot.q0
    sc = load_scenario("panda", ['robot.model="arm.urdf"', 'robot.end_effector="panda_link8"',
                                 'robot.capsules="joints"', "robot.capsule_radius=0.06",
                                 f"robot.package_paths=[{str(urdf.parents[3])!r}]", f"robot.q0={home}",
                                 "simulation.duration=2"])
    assert sc.robot.model == str(tmp_path / "arm.urdf") and len(sc.robot.joints) == 7
    assert sc.simulation.max_torque == 1e4 and sc.robot.armature == [0.1] * 7   # the default guard and armature
    res = avsc.simulate(sc)
    m = avsc.compute_metrics(res)
    print("urdf panda 2 s:", m["rms_model_error_second_half_m"], m["min_clearance_m"])
    # it follows the eight (a frozen arm moves 0 in y) as the built-in panda does (<= 3 mm): the URDF has
    # no armature, and gets the documented default (its light wrist rings at 1 kHz without)
    assert res.status == "ok" and np.ptp(res["y"]) > 0.03 and m["rms_model_error_second_half_m"] <= 3e-3


def test_payload_is_in_the_plant_only():
    a, _ = _metrics("panda", "simulation.duration=0.5")
    b, _ = _metrics("panda", "simulation.duration=0.5", "robot.payload_mass=2.0")
    assert not np.array_equal(a["q2"], b["q2"])       # the plant feels it ...
    assert a["x_d"][0] == b["x_d"][0]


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


def test_the_compiled_loop_gets_no_dynamic_parameter():
    """The kernel's controller inputs are geometry, gains, criterion, reference and obstacle rows:
    none of them changes when the masses, armature and damping of the model do."""
    from avsc.sim import spatial_loop

    src = Path(spatial_loop.__file__).read_text()
    kernel = src[src.index("def run_spatial_chunk"):src.index("def build_plant")]
    assert "body_mass" not in kernel and "qfrc_bias" not in kernel and "mj_fullM" not in kernel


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


@pytest.mark.slow
def test_the_3d_view_of_a_spatial_run(tmp_path):
    """``avsc animate --engine mujoco`` renders the arm, its capsules and the sphere (a fresh process:
    MuJoCo must be imported with EGL)."""
    import os
    import subprocess
    import sys

    from avsc.cli import main

    out = tmp_path / "p"
    assert main(["run", "panda", "--set", "simulation.duration=0.4", "--out", str(out), "--no-report",
                 "--no-figures", "-q"]) == 0
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    proc = subprocess.run([sys.executable, "-m", "avsc.cli", "animate", "--engine", "mujoco", str(out), "--fps", "5",
                           "--out", str(tmp_path / "a.gif"), "-q"], env=env, capture_output=True, text=True,
                          timeout=600)
    if "no 3-D view" in proc.stderr:
        pytest.skip(f"no EGL here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames >= 2


def test_osc_baseline_runs_on_its_own_estimated_model():
    """OSC tracks with its own model: scaling the estimate changes OSC's run and not the paper's law's."""
    a, ma = _metrics("panda", 'controller.name="osc"', "simulation.duration=2")
    b, _ = _metrics("panda", 'controller.name="osc"', "simulation.duration=2", "estimate.mass_scale=1.3")
    assert a.status == "ok" and ma["rms_model_error_second_half_m"] <= 3e-3
    assert not np.array_equal(a["q2"], b["q2"])
    c, _ = _metrics("panda", "simulation.duration=0.5")
    d, _ = _metrics("panda", "simulation.duration=0.5", "estimate.mass_scale=1.3")
    np.testing.assert_array_equal(c.data, d.data)


@pytest.mark.slow
def test_compare_on_a_spatial_scene(tmp_path):
    from avsc.cli import main

    out = tmp_path / "c"
    assert main(["compare", "panda", "--set", "simulation.duration=0.5", "--out", str(out), "--no-report",
                 "--no-figures", "-q"]) == 0
    text = (out / "comparison.csv").read_text()
    assert "avs" in text and "osc" in text and (out / "osc" / "trajectory.csv").is_file()
    assert "computed-torque" in text and (out / "computed-torque" / "trajectory.csv").is_file()
    assert "rms_orientation_error_second_half_rad" in text.splitlines()[0]


def _mujoco_null_norm(name):
    """``sqrt(det(J J^T))`` of the arm's 6 x 7 body Jacobian at its start, from MuJoCo (any body point: the
    shift of the linear rows has determinant 1)."""
    import mujoco

    from avsc.robot.load import arm_of

    sc = load_scenario(name)
    arm = arm_of(sc.robot)
    d = mujoco.MjData(arm.model)
    d.qpos[np.array(arm.qpos_adr)] = sc.robot.q0
    mujoco.mj_forward(arm.model, d)
    jp, jr = np.zeros((3, arm.model.nv)), np.zeros((3, arm.model.nv))
    mujoco.mj_jacBody(arm.model, d, jp, jr, arm.model.body("link7").id)
    J = np.vstack([jp, jr])[:, np.array(arm.dof_adr)]
    return math.sqrt(np.linalg.det(J @ J.T))


@pytest.mark.parametrize("name", ["panda", "iiwa14"])
def test_the_spatial_h_scale_is_that_of_a_unit_null_vector_at_the_start(name):
    """``h_scale = "auto"``: ``1 / |N(q0)|`` for the 7-joint pose task (``|N|^2 = det(J J^T)``, MuJoCo's Jacobian),
    1 for the block basis of the position task; ``h_normalize = "auto"`` is ``h_scale k_q / 5 sqrt(T / 1 ms)``."""
    from avsc.scenario import ScenarioError

    cr = load_scenario(name).criterion
    c = 1.0 / _mujoco_null_norm(name)
    assert 5.0 < c < 20.0 and cr.h_scale == pytest.approx(c, rel=1e-9)
    assert (cr.barrier_power, cr.h_feed_limit) == (3.0, 0.5)
    assert cr.h_normalize == pytest.approx(c * cr.k_q / 5.0, rel=1e-12)
    at2 = load_scenario(name, ["simulation.control_period=0.002"]).criterion
    assert at2.h_normalize == pytest.approx(c * cr.k_q / 5.0 * math.sqrt(2.0), rel=1e-12)
    pos = load_scenario(name, ['robot.task="position"']).criterion
    assert pos.h_scale == 1.0 and pos.h_normalize == 0.01  # 0.05 / 5: the values the position task had
    cr = load_scenario(name, ["criterion.h_scale=3", "criterion.h_normalize=0.1", "criterion.h_feed_limit=2"]).criterion
    assert (cr.h_scale, cr.h_normalize, cr.h_feed_limit) == (3.0, 0.1, 2.0)
    with pytest.raises(ScenarioError, match="cubic barrier"):
        load_scenario(name, ["criterion.barrier_power=4"])
    with pytest.raises(ScenarioError, match="h_normalize_exact"):
        load_scenario(name, ["criterion.h_normalize_exact=true"])


# --- computed torque, the torque guard ------------------------------------------------------------


def test_computed_torque_gives_the_commanded_extended_acceleration_on_an_exact_model():
    """With the estimate equal to the plant (no payload, mass_scale 1, gravity in both), MuJoCo's
    forward dynamics under the computed torque gives ``X'' = a`` on every row of ``X = [p; r; h]``
    (eq. 8's ``a``), ``X''`` by a central difference of the measured ``X'`` along the motion, with
    the barrier of a sphere active on a capsule and the sphere moving."""
    from avsc.control.spatial_criterion import criterion_into, new_criterion_work
    from avsc.control.spatial_step import LAW_CT, new_ctl_work, spatial_control_step
    from avsc.robot.spatial_step import new_work, pose_kinematics_into
    from avsc.sim.spatial_loop import build_plant, controller_side, estimated_model

    sc = load_scenario("panda", ['controller.name="computed-torque"', "plant.gravity_compensation=false"])
    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector)
    cs = controller_side(sc, arm)
    est, _alive = estimated_model(sc, 7)
    pm, pd = build_plant(sc, arm)
    kin, n = cs["kin"], 7
    sw, cw, ctw = new_work(kin), new_criterion_work(n, 1, kin.cap_link.shape[0]), new_ctl_work(n, 1)

    def xdot(q, dq, op, ov):
        pose_kinematics_into(kin, q, dq, cs["R_ref"], sw)
        criterion_into(kin, sw, q, op, cs["obs_rad"], cs["omask"], cs["crit"], cs["q_c"], cs["q_w"], cw)
        return np.concatenate([sw.J @ dq, [cw.dh0[0] @ dq + np.sum(cw.dh0_dxo[0] * ov)]])

    rng = np.random.default_rng(1)
    a1, a2, b = cs["ref_model"]
    Kp, Kv = sc.controller.ct_Kp, sc.controller.ct_Kv
    for _ in range(4):
        q = np.asarray(rb.q0) + 0.1 * rng.standard_normal(n)
        dq = 0.3 * rng.standard_normal(n)
        pose_kinematics_into(kin, q, dq, cs["R_ref"], sw)
        A, B = sw.cap_A[3], sw.cap_B[3]           # a sphere 6 cm from capsule 3, inside d0 = 12 cm
        nrm = np.cross(B - A, [0.3, 0.5, 0.8])
        op = ((A + B) / 2 + (kin.cap_r[3] + cs["obs_rad"][0] + 0.06) * nrm / np.linalg.norm(nrm))[None]
        ov = np.array([[0.05, -0.1, 0.02]])
        X1 = xdot(q, dq, op, ov)
        X0 = np.concatenate([sw.x, cw.h0])
        assert cw.clear[0, 3] == pytest.approx(0.06) and np.any(cw.dh0_dxo != 0.0)
        scale = np.r_[np.ones(6), 1e-3]           # h is about 1e-3 in its units
        xm = np.concatenate([X0 + 1e-3 * scale * rng.standard_normal(n), X1 + 1e-2 * scale * rng.standard_normal(n)])
        spatial_control_step(LAW_CT, kin, cs["cp"], cs["crit"], cs["q_c"], cs["q_w"], cs["obs_rad"], cs["omask"],
                             cs["path"], cs["ref_model"], cs["R_ref"], np.full(n, np.inf), est, 0.3, q, dq, op, ov,
                             xm, cs["kappa0"].copy(), sw, cw, ctw)
        u, Je = ctw.ucmd.copy(), ctw.Je.copy()
        rows = np.linalg.norm(Je, axis=1)
        assert np.linalg.svd(Je / rows[:, None], compute_uv=False)[-1] > sc.controller.dls_sigma  # no damping
        assert np.all(np.abs(u) < pm.actuator_ctrlrange[:, 1])                                   # no clip
        pd.qpos[:], pd.qvel[:], pd.ctrl[:] = q, dq, u
        mujoco.mj_forward(pm, pd)
        qa, dl = pd.qacc.copy(), 1e-6
        Xdd = (xdot(q + dl * dq + 0.5 * dl ** 2 * qa, dq + dl * qa, op + dl * ov, ov)
               - xdot(q - dl * dq + 0.5 * dl ** 2 * qa, dq - dl * qa, op - dl * ov, ov)) / (2 * dl)
        a = a1 * xm[:n] + a2 * xm[n:] + b * ctw.r + Kv * (xm[n:] - ctw.xs[n:]) + Kp * (xm[:n] - ctw.xs[:n])
        assert np.abs(a / rows).max() > 0.1                                   # a real demand ...
        np.testing.assert_allclose((Xdd - a) / rows, 0.0, atol=5e-9)          # ... met on every row


def test_computed_torque_runs_on_its_own_estimated_model():
    a, ma = _metrics("panda", 'controller.name="computed-torque"', "simulation.duration=2")
    assert a.status == "ok" and ma["rms_model_error_second_half_m"] <= 1e-4
    assert ma["rms_orientation_error_second_half_rad"] <= 1e-3 and not ma["collision"]
    b, mb = _metrics("panda", 'controller.name="computed-torque"', "simulation.duration=2", "estimate.mass_scale=1.3")
    assert not np.array_equal(a["q2"], b["q2"]) and mb["rms_model_error_second_half_m"] > ma["rms_model_error_second_half_m"]


def test_the_torque_guard_stops_before_the_torque_is_applied():
    """``simulation.max_torque`` below the run's torques: the guarded run is the free one up to the
    first period whose commanded torque exceeds it, logged, and the plant never receives it."""
    free = avsc.simulate(load_scenario("panda", ["simulation.duration=1.5"]))
    lim = 0.5                                 # below the motors' limits: |tau| > lim iff commanded > lim
    k = int(np.argmax(np.abs(free.tau).max(axis=1) > lim))
    assert k > 0 and np.abs(free.tau[k]).max() > lim
    res = avsc.simulate(load_scenario("panda", ["simulation.duration=1.5", f"simulation.max_torque={lim}"]))
    assert res.status == "diverged" and res.t_end == pytest.approx(k * 1e-3)
    joint = int(np.argmax(np.abs(free.tau[k]) > lim))
    assert f"the torque of joint {joint + 1} (commanded {abs(free.tau[k, joint]):.4g} N m) exceeds " \
           f"simulation.max_torque = {lim:g} N m; it was not applied" in res.message
    assert "\n" not in res.message and "control_period" in res.message      # one line, with a hint
    np.testing.assert_array_equal(res.data, free.data[:k + 1])
    q_at_k = np.array([free[f"q{i + 1}"][k] for i in range(7)])
    np.testing.assert_array_equal(res.final_state["q"], q_at_k)           # the plant was not stepped


def test_result_accessors_of_a_spatial_arm_are_3d():
    """x, x_d, x_m and the obstacles keep z; h has one column per null-space coordinate."""
    res = avsc.simulate(load_scenario("panda", ["simulation.duration=0.2"]))
    for acc, sfx in ((res.x, ""), (res.x_d, "_d"), (res.x_m, "_m")):
        np.testing.assert_array_equal(acc, np.column_stack([res[a + sfx] for a in ("x", "y", "z")]))
    np.testing.assert_array_equal(res.obstacle(0)[:, 2], res["obs1_z"])
    err = np.sqrt(sum((res[a] - res[a + "_d"]) ** 2 for a in ("x", "y", "z")))
    from avsc.results.metrics import tracking_error
    np.testing.assert_allclose(tracking_error(res), err, rtol=0, atol=1e-15)
    assert res.h.shape == (res.data.shape[0], 1)
    pos = avsc.simulate(load_scenario("panda", ["simulation.duration=0.05", "robot.task=position"]))
    assert pos.h.shape == (pos.data.shape[0], 4) and pos.x.shape[1] == 3


def test_the_unit_null_scale_holds_the_self_motion_where_the_unit_scale_let_it_drift():
    """panda at 2 ms for 120 s (the sphere passes every 5 s, the eight repeats every 4 s): one period of 20 s
    apart, the posture comes back with ``h_scale = "auto"``; with ``h_scale = 1`` the elbow creeps along the
    self-motion (q1 0.64 -> 0.78 rad between 30 and 120 s), which is what kept kappa_hat growing."""
    def q1_at(*sets):
        res = avsc.simulate(load_scenario("panda", ["simulation.control_period=0.002", "simulation.duration=120",
                                                    *sets]))
        assert res.status == "ok"
        return [float(res.q[np.searchsorted(res.t, T), 0]) for T in (39.9, 119.9)]

    a40, a120 = q1_at()
    u40, u120 = q1_at("criterion.h_scale=1")
    print(f"q1 at 39.9 s and 119.9 s: auto {a40:.4f} {a120:.4f}, unit {u40:.4f} {u120:.4f}")
    assert abs(a120 - a40) < 0.01
    assert u120 - u40 > 0.05
