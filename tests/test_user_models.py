"""Arms as users bring them: URDF and MJCF files with their gaps, through the scenario and the CLI.

* ``robot.armature``, ``robot.damping`` and ``robot.frictionloss`` reach the plant (and the
  baselines' estimate, the nominal robot), never the paper's law; one-line errors.
* A model without armature (every URDF) gets the documented default, said once on stderr and
  written into the resolved scenario, which re-runs without the note and bit-identically.
* ``robot.q0`` within the joint limits and not singular; the default start of a model without
  keyframes is the middle of its ranges.
* A copied built-in file keeps its end effector; a missing one fails in one line.
* A URDF with its own ``<mujoco>`` block loads; a scenario file's relative paths are its own.
* example-robot-data's Panda URDF, given as a new user gives it, runs the panda scene cleanly.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import avsc  # noqa: E402
from avsc.cli.main import main  # noqa: E402
from avsc.robot.load import DEFAULT_ARMATURE, arm_of, builtin_path, load_arm  # noqa: E402
from avsc.scenario import ScenarioError, load_scenario  # noqa: E402
from avsc.sim.spatial_loop import build_plant  # noqa: E402
from avsc.sim.spatial_models import controller_side, estimated_model  # noqa: E402
from helpers import panda_urdf  # noqa: E402




def _urdf_sets(urdf: Path) -> list:
    """What a new user gives: the file, its package folder and capsules from the joint origins."""
    return [f"robot.model={str(urdf)!r}", f"robot.package_paths=[{str(urdf.parents[3])!r}]",
            'robot.capsules="joints"', "robot.capsule_radius=0.06"]


def _limits(urdf: Path) -> dict:
    """Joint limits read from the URDF text itself: ``{name: (lower, upper)}`` of the revolute joints."""
    out = {}
    for j in ET.parse(urdf).getroot().iter("joint"):
        lim = j.find("limit")
        if j.get("type") == "revolute" and lim is not None:
            out[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")))
    return out


def _chain_urdf(folder: Path, lower=-2.0, upper=2.0, extra: str = "", visual: bool = False) -> Path:
    """A 4-joint arm standing straight up at q = 0 (axes z, y, y, y): stretched, so singular there."""
    inertia = '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
    vis = '<visual><geometry><cylinder radius="0.04" length="0.3"/></geometry></visual>' if visual else ""
    links = "".join(f'<link name="l{i}"><inertial><origin xyz="0 0 0.15"/><mass value="1"/>{inertia}</inertial>'
                    f'{vis}<collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/>'
                    f'</geometry></collision></link>' for i in range(5))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 {0.1 if i == 0 else 0.3}"/><axis xyz="{"0 0 1" if i == 0 else "0 1 0"}"/>'
                     f'<limit lower="{lower}" upper="{upper}" effort="50" velocity="2"/></joint>' for i in range(4))
    path = folder / "chain4.urdf"
    path.write_text(f'<robot name="chain4">{extra}{links}{joints}</robot>')
    return path


def _cli_error(capsys, args) -> str:
    """Run the CLI expecting a usage error: exit 2, one line on stderr, no traceback."""
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


# --- joint properties -------------------------------------------------------------------------


def test_joint_properties_reach_the_plant_and_not_the_paper_law():
    base = load_scenario("panda", ["simulation.duration=0.01"])
    sc = load_scenario("panda", ["simulation.duration=0.01", "robot.armature=0.3",
                                 "robot.damping=[0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]", "robot.frictionloss=0.2"])
    assert sc.robot.armature == [0.3] * 7 and sc.robot.frictionloss == [0.2] * 7
    assert sc.robot.damping == [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]
    m, d = build_plant(sc, arm_of(sc.robot))
    m0, d0 = build_plant(base, arm_of(base.robot))
    np.testing.assert_array_equal(m.dof_armature, 0.3)
    np.testing.assert_array_equal(m.dof_damping, sc.robot.damping)
    np.testing.assert_array_equal(m.dof_frictionloss, 0.2)
    # the armature adds to the joint-space inertia's diagonal and nowhere else (0.3 - the file's 0.1)
    q = np.asarray(base.robot.q0)
    M, M0 = np.zeros((7, 7)), np.zeros((7, 7))
    for mm, dd, out in ((m, d, M), (m0, d0, M0)):
        dd.qpos[:] = q
        mujoco.mj_forward(mm, dd)
        mujoco.mj_fullM(mm, dd, out)
    np.testing.assert_allclose(M - M0, 0.2 * np.eye(7), atol=1e-12)
    # the paper's law sees none of it: its arrays are those of the file's own values
    a, b = controller_side(sc, arm_of(sc.robot)), controller_side(base, arm_of(base.robot))
    for key, v in b.items():
        if isinstance(v, np.ndarray):
            np.testing.assert_array_equal(a[key], v, err_msg=key)
    for field in ("T_pos", "T_rot", "j_pos", "j_axis", "cap_a", "cap_b", "cap_r"):
        np.testing.assert_array_equal(getattr(a["kin"], field), getattr(b["kin"], field))


def test_the_estimate_is_the_nominal_robot_with_its_joint_properties():
    sc = load_scenario("panda", ["controller.name=\"computed-torque\"", "robot.armature=0.25",
                                 "robot.damping=2.0", "robot.payload_mass=1.0"])
    _, (em, _ed) = estimated_model(sc, 7)
    np.testing.assert_array_equal(em.dof_armature, 0.25)
    np.testing.assert_array_equal(em.dof_damping, 2.0)
    assert em.nbody == arm_of(sc.robot).model.nbody            # no payload body in the estimate


@pytest.mark.parametrize("sets, words", [
    (["robot.armature=[0.1, 0.2]"], "robot.armature: needs 7 entries"),
    (["robot.damping=-1.0"], "robot.damping[0]: must be >= 0 and <= 1e+06; got -1"),
    (["robot.frictionloss=[0, 0, 0, 2e6, 0, 0, 0]"], "robot.frictionloss[3]: must be >= 0"),
    (["robot.armature=\"lots\""], "robot.armature: Input should be a valid list"),
])
def test_joint_property_errors_are_one_line(capsys, tmp_path, sets, words):
    err = _cli_error(capsys, ["run", "panda", "--out", str(tmp_path / "o"), *[a for s in sets for a in ("--set", s)]])
    assert words in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("kwargs, words", [
    ({"armature": "x"}, "robot.armature: must be a number or a list of numbers"),
    ({"damping": [1.0, 2.0]}, "robot.damping: needs 7 entries"),
    ({"frictionloss": float("nan")}, "robot.frictionloss[0]: must be >= 0"),
])
def test_load_arm_refuses_bad_joint_properties_in_one_line(kwargs, words):
    from avsc.robot.load import RobotModelError

    with pytest.raises(RobotModelError) as err:
        load_arm("panda", **kwargs)
    assert "\n" not in str(err.value) and str(err.value).startswith(words), err.value


def test_planar_arms_refuse_the_spatial_joint_keys(capsys, tmp_path):
    err = _cli_error(capsys, ["run", "paper", "--out", str(tmp_path / "o"), "--set", "robot.armature=0.1"])
    assert "robot.armature: only for spatial arms" in err
    err = _cli_error(capsys, ["run", "panda", "--out", str(tmp_path / "o"), "--set", "robot.viscous_friction=[1.0]"])
    assert "robot.viscous_friction" in err and "robot.damping" in err


# --- the default armature -------------------------------------------------------------------


def test_a_urdf_gets_the_default_armature_noted_once_and_written(capsys, tmp_path, monkeypatch):
    urdf = panda_urdf()
    arm = load_arm(str(urdf), package_paths=[urdf.parents[3]], capsules="joints", capsule_radius=0.06)
    np.testing.assert_array_equal(arm.armature, 0.0)             # URDF has no rotor inertia
    sets = [a for s in [*_urdf_sets(urdf), "simulation.duration=0.05"] for a in ("--set", s)]
    assert main(["run", "panda", "--out", str(tmp_path / "a"), "--no-figures", "--no-report", *sets]) == 0
    err = capsys.readouterr().err
    notes = [ln for ln in err.splitlines() if "note:" in ln]
    assert len(notes) == 1 and "robot.armature" in notes[0] and f"{DEFAULT_ARMATURE:g} kg m^2" in notes[0], err
    written = load_scenario(str(tmp_path / "a" / "scenario.toml"))
    assert written.robot.armature == [DEFAULT_ARMATURE] * 7
    # the written file re-runs from another folder: no note (the value is given), the same rows
    monkeypatch.chdir(tmp_path)
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert main(["run", str(tmp_path / "a" / "scenario.toml"), "--out", "b", "--no-figures", "--no-report"]) == 0
    assert "note:" not in capsys.readouterr().err
    assert (tmp_path / "a" / "trajectory.csv").read_bytes() == (tmp_path / "elsewhere" / "b" / "trajectory.csv").read_bytes()
    # an explicit armature, even 0, is the user's: no default, no note
    sc = load_scenario("panda", [*_urdf_sets(urdf), "robot.armature=0.0"])
    assert sc.robot.armature == [0.0] * 7


def test_a_file_with_its_own_armature_keeps_it(tmp_path):
    text = builtin_path("panda").read_text().replace('armature="0.1"', 'armature="0.02"')
    (tmp_path / "mine.xml").write_text(text)
    sc = load_scenario("panda", [f"robot.model={str(tmp_path / 'mine.xml')!r}"])
    assert sc.robot.armature == [0.02] * 7


# --- the start posture ------------------------------------------------------------------------


def test_q0_outside_the_joint_range_is_refused(capsys, tmp_path):
    # the Panda's joint 4 runs from -3.0718 to -0.0698 rad: 0 is outside
    err = _cli_error(capsys, ["run", "panda", "--out", str(tmp_path / "o"), "--set", "robot.q0=[0, 0, 0, 0, 0, 1.5, 0]"])
    assert "robot.q0[3]: joint joint4 at 0 rad is outside its range [-3.0718, -0.0698] rad" in err, err


def test_a_singular_q0_is_refused(capsys, tmp_path):
    # the iiwa 14 at q = 0 stands straight up: within its limits, stretched, singular for the pose task
    err = _cli_error(capsys, ["run", "iiwa14", "--out", str(tmp_path / "o"), "--set", "robot.q0=[0, 0, 0, 0, 0, 0, 0]"])
    assert "robot.q0: the start posture is singular for the pose task" in err, err


def test_the_default_start_without_keyframes_is_the_middle_of_the_ranges():
    urdf = panda_urdf()
    sc = load_scenario("panda", _urdf_sets(urdf))
    lim = _limits(urdf)
    expected = [0.5 * (lim[j][0] + lim[j][1]) for j in sc.robot.joints]
    np.testing.assert_allclose(sc.robot.q0, expected, rtol=0, atol=1e-12)


def test_a_singular_default_start_is_refused_in_one_line(tmp_path):
    # symmetric limits: the middle is q = 0, the arm stretched straight up
    urdf = _chain_urdf(tmp_path)
    sets = [f"robot.model={str(urdf)!r}", 'robot.task="position"', "robot.end_effector=\"l4\"", "obstacles=[]"]
    with pytest.raises(ScenarioError) as err:
        load_scenario("panda", sets)
    msg = str(err.value)
    assert "\n" not in msg and "robot.q0: the start posture is singular for the position task" in msg
    assert "not given" in msg and "set robot.q0" in msg
    sc = load_scenario("panda", [*sets, "robot.q0=[0, 0.5, 0.5, 0.5]"])
    assert sc.robot.q0 == [0, 0.5, 0.5, 0.5]


# --- end effector, <mujoco> blocks, paths -----------------------------------------------------


def test_a_copied_builtin_file_keeps_its_end_effector(tmp_path):
    (tmp_path / "copy.xml").write_text(builtin_path("panda").read_text())
    sc = load_scenario("panda", [f"robot.model={str(tmp_path / 'copy.xml')!r}"])
    assert sc.robot.end_effector == "flange"
    (tmp_path / "renamed.xml").write_text(builtin_path("panda").read_text().replace('name="flange"', 'name="tool"'))
    with pytest.raises(ScenarioError) as err:
        load_scenario("panda", [f"robot.model={str(tmp_path / 'renamed.xml')!r}", 'robot.end_effector="flange"'])
    msg = str(err.value)
    assert "\n" not in msg and "robot.end_effector: the scenario expects a site or body named 'flange'" in msg
    assert "tool" in msg                         # the sites it has


def test_a_urdf_with_its_own_mujoco_block_loads(tmp_path):
    plain = load_arm(str(_chain_urdf(tmp_path, visual=True)), end_effector="l4")
    own = load_arm(str(_chain_urdf(tmp_path, visual=True,
                                   extra='<mujoco><compiler discardvisual="false" fusestatic="true"/></mujoco>')),
                   end_effector="l4")
    # the file's discardvisual = false is kept: one more geom per visual element (5 links)
    assert own.model.ngeom == plain.model.ngeom + 5
    # fusestatic is the loader's (off): the same bodies, the same geometry for the controller
    assert own.model.nbody == plain.model.nbody
    np.testing.assert_array_equal(own.kin.T_pos, plain.kin.T_pos)


def test_paths_in_a_scenario_file_are_beside_it(tmp_path, monkeypatch):
    urdf = panda_urdf()
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "arm.urdf").write_text(urdf.read_text())
    (tmp_path / "robots" / "pkgs").symlink_to(urdf.parents[3])
    (tmp_path / "robots" / "arm.toml").write_text(
        'extends = "panda"\n[robot]\nmodel = "arm.urdf"\npackage_paths = ["pkgs"]\ncapsules = "joints"\n'
        'capsule_radius = 0.06\n[simulation]\nduration = 0.05\n')
    monkeypatch.chdir(tmp_path)
    sc = load_scenario("robots/arm.toml")
    assert sc.robot.model == str((tmp_path / "robots" / "arm.urdf").resolve())
    assert sc.robot.package_paths == [str((tmp_path / "robots" / "pkgs").resolve())]
    # and a file that extends it from another folder finds them too
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "mine.toml").write_text('extends = "../robots/arm.toml"\n')
    assert load_scenario("other/mine.toml").robot.model == sc.robot.model


# --- example-robot-data's Panda, as a new user runs it -----------------------------------------


def test_the_panda_urdf_as_given_runs_the_panda_scene_cleanly():
    """20 s of the panda scene on panda.urdf given with its package folder and capsules only, at the
    default torque guard: no divergence, millimetre tracking, no drift, no motor held at its limit."""
    urdf = panda_urdf()
    sc = load_scenario("panda", [*_urdf_sets(urdf), "simulation.duration=20"])
    assert sc.simulation.max_torque == 1e4                       # the default guard
    res = avsc.simulate(sc)
    assert res.status == "ok", res.message
    t = res.t
    e = np.sqrt(sum((res[a] - res[a + "_d"]) ** 2 for a in ("x", "y", "z")))

    def rms(lo, hi):
        return float(np.sqrt(np.mean(e[(t > lo) & (t <= hi)] ** 2)))

    print("panda.urdf 20 s: rms 10-15 s, 15-20 s [mm]:", 1e3 * rms(10, 15), 1e3 * rms(15, 20))
    assert rms(10, 20) <= 1e-3
    assert rms(15, 20) <= 1.5 * rms(10, 15) or rms(15, 20) <= 1e-3
    tau = np.abs(np.column_stack([res[f"tau{i + 1}"] for i in range(7)]))
    at_limit = np.any(tau >= np.array([87, 87, 87, 87, 12, 12, 12]) * (1 - 1e-9), axis=1)
    assert at_limit[t > 10].mean() <= 0.01


def _soak_module():
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "soak_spatial.py"
    sys.path.insert(0, str(path.parent))  # its `common` helper
    try:
        spec = importlib.util.spec_from_file_location("soak_spatial", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(path.parent))
    return mod


def test_the_soak_script_judges_its_bars():
    soak = _soak_module()
    good = {"status": "ok", "t_end_s": 600.0, "duration_s": 600.0, "rms_10_20_m": 4e-4, "rms_last_60_m": 5e-4,
            "saturated_fraction_after_settle": 0.0, "kappa_growth_last_100s": [0.0, 0.019] + [0.0] * 6}

    def met(m):
        return {k: v[0] for k, v in soak.judge(m).items()}

    assert all(met(good).values())
    # 2 x the early RMS and above 1 mm: drift; 2 % of the periods at a limit: saturation; 2 % growth
    bad = {**good, "rms_10_20_m": 1e-3, "rms_last_60_m": 2e-3, "saturated_fraction_after_settle": 0.02,
           "kappa_growth_last_100s": [0.02] + [0.0] * 7}
    assert met(bad) == {"finished": True, "rms": False, "saturation": False, "kappa_growth": False}
    # 3 x a tiny early RMS but under 1 mm: no drift by the floor
    assert met({**good, "rms_10_20_m": 1e-4, "rms_last_60_m": 3e-4})["rms"]
    assert not met({**good, "status": "diverged", "t_end_s": 12.0})["finished"]
    assert not met({**good, "t_end_s": 599.0})["finished"]


@pytest.mark.slow
def test_the_soak_script_runs_the_urdf_case(tmp_path):
    panda_urdf()
    out = tmp_path / "soak.json"
    bench = Path(__file__).resolve().parents[1] / "benchmarks" / "soak_spatial.py"
    import json
    import subprocess

    r = subprocess.run([sys.executable, str(bench), "--urdf", "--only", "panda.urdf", "--scale", "0.15",
                        "--json", str(out)], capture_output=True, text=True, timeout=900, check=True)
    (res,) = json.loads(out.read_text())
    assert res["case"] == "panda.urdf" and res["duration_s"] == 90.0 and res["t_end_s"] == 90.0
    assert set(res["bars"]) == {"finished", "rms", "saturation", "kappa_growth"} and "required" in r.stdout
    assert 0.0 <= res["saturated_fraction_after_settle"] <= 1.0 and res["rms_10_20_m"] > 0.0


def test_a_divergence_without_armature_names_the_armature(capsys, tmp_path):
    """The URDF's light wrist without rotor inertia rings at 1 kHz whatever the gains: the message says so."""
    urdf = panda_urdf()
    sets = [*_urdf_sets(urdf), "robot.armature=0", "simulation.duration=4"]
    code = main(["run", "panda", "--out", str(tmp_path / "o"), "--no-figures", "--no-report", "-q",
                 *[a for s in sets for a in ("--set", s)]])
    err = capsys.readouterr().err
    # it diverges (eq. (16)) or, with the bounded gains, sits at its torque limits (and may hit the sphere
    # meanwhile): either way the message names the armature
    assert (code == 1 and "diverged" in err) or (code == 4 and "saturated" in err) or \
        (code == 3 and "collided" in err and "torque limit" in err), err
    assert "have almost no armature" in err and "set robot.armature" in err, err
