"""The Python API a user's own loop needs, without avsc's internal modules.

``avsc.Controller.from_scenario`` takes a name or a path; ``avsc.mujoco_plant``,
``avsc.obstacle_states`` / ``avsc.ObstacleMotion`` and ``avsc.model_file`` give the scene's
plant, obstacle motion and model file as the simulator builds them (checked against
:func:`avsc.simulate`'s own log and against MuJoCo); the controller's end-effector position and
orientation are checked against plain trigonometry and MuJoCo's site frame; ``tuned_toml`` takes
the study's own fixed keys.
"""
from __future__ import annotations

import numpy as np
import pytest

import avsc
from avsc import Controller, ScenarioError, load_scenario, simulate

mujoco = pytest.importorskip("mujoco")


def _planar_fk(L, q):
    a = np.cumsum(q)
    return np.array([np.cos(a) @ L, np.sin(a) @ L])


# --------------------------------------------------------------------------- from_scenario
def test_controller_from_a_builtin_name_is_the_one_from_the_scenario():
    by_name = Controller.from_scenario("paper")
    by_scenario = Controller.from_scenario(load_scenario("paper"))
    sc = load_scenario("paper")
    q, dq = np.array(sc.robot.q0), np.array(sc.robot.dq0)
    pos, vel = avsc.obstacle_states(sc, 0.0)
    taus = []
    for ctl in (by_name, by_scenario):
        ctl.reset(q, dq, 0.0)
        taus.append([ctl.step(k * ctl.T, q, dq, pos, vel).copy() for k in range(3)])
    assert (by_name.n, by_name.m, by_name.T) == (3, 1, sc.simulation.control_period)
    assert np.array_equal(taus[0], taus[1]) and np.abs(taus[0]).max() > 0.0


def test_controller_from_a_spatial_name_and_from_a_toml_path(tmp_path):
    panda = Controller.from_scenario("panda")
    assert type(panda).__name__ == "SpatialController" and (panda.n, panda.dim) == (7, 3)
    path = tmp_path / "mine.toml"
    path.write_text('extends = "paper"\n[simulation]\ncontrol_period = 5e-4\n', encoding="utf-8")
    ctl = Controller.from_scenario(path)
    assert ctl.T == 5e-4 and ctl.dim == 2
    assert Controller.from_scenario(str(path), ["simulation.control_period=2e-4"]).T == 2e-4


def test_controller_from_an_unknown_name_is_one_line():
    with pytest.raises(ScenarioError) as e:
        Controller.from_scenario("pandaa")
    assert "\n" not in str(e.value) and "pandaa" in str(e.value)
    with pytest.raises(ScenarioError, match="scenario: expected a Scenario"):
        Controller.from_scenario(42)
    from avsc.deploy.spatial_controller import SpatialController

    with pytest.raises(ScenarioError, match="robot.model: 'planar' is a planar arm"):
        SpatialController.from_scenario("paper")


# --------------------------------------------------------------------------- obstacles
@pytest.mark.parametrize("name, axes", [("paper", "xy"), ("panda", "xyz")])
def test_obstacle_states_are_the_ones_the_simulator_logs(name, axes):
    sc = load_scenario(name, ["simulation.duration=0.3"])
    res = simulate(sc)
    t = res.block("t")[:, 0]
    motion = avsc.ObstacleMotion(sc)
    assert (motion.m, motion.dim) == (len(sc.obstacles), len(axes))
    pos, vel = np.empty((motion.m, motion.dim)), np.empty((motion.m, motion.dim))
    logged = res.block(*[f"obs1_{a}" for a in axes])
    got = np.array([motion(tk, pos, vel)[0][0].copy() for tk in t])
    assert np.array_equal(got, logged)
    # the velocity is the derivative of the position (away from the bounce's kinks)
    p1, _ = avsc.obstacle_states(sc, 0.1 + 1e-6)
    p0, v0 = avsc.obstacle_states(sc, 0.1)
    assert np.allclose((p1 - p0) / 1e-6, v0, atol=1e-4)


def test_obstacle_motion_refuses_a_wrong_buffer():
    motion = avsc.ObstacleMotion("paper")
    with pytest.raises(ValueError, match=r"pos: expected a float64 array of shape \(1, 2\)"):
        motion(0.0, np.zeros((1, 3)), np.zeros((1, 2)))


# --------------------------------------------------------------------------- the MuJoCo plant
def test_mujoco_plant_compensates_gravity_on_the_arm_only():
    m, d = avsc.mujoco_plant("panda-payload")
    assert (m.nq, m.nu, m.nmocap) == (7, 7, 1)
    assert m.opt.timestep == pytest.approx(1e-3)     # control_period / plant_substeps
    payload = m.body("avsc_payload").id
    assert m.body_gravcomp[payload] == 0.0 and m.ngravcomp == np.count_nonzero(m.body_gravcomp) > 0
    sc = load_scenario("panda")
    m, d = avsc.mujoco_plant(sc)
    assert np.array_equal(d.qpos, sc.robot.q0)
    # at rest, the passive gravity compensation is the whole bias force (gravity: no velocity)
    assert np.abs(d.qfrc_bias).max() > 1.0
    assert np.allclose(d.qfrc_gravcomp, d.qfrc_bias, atol=1e-9)
    m_off, d_off = avsc.mujoco_plant(load_scenario("panda", ["plant.gravity_compensation=false"]))
    assert m_off.ngravcomp == 0 and not d_off.qfrc_gravcomp.any()


def test_gravcomp_set_on_a_compiled_model_is_ignored_by_mujoco():
    """What the docs warn about: only the spec's gravcomp counts (MuJoCo's ngravcomp is fixed at compile)."""
    m, d = avsc.mujoco_plant(load_scenario("panda", ["plant.gravity_compensation=false"]))
    m.body_gravcomp[:] = 1.0
    mujoco.mj_forward(m, d)
    assert np.abs(d.qfrc_bias).max() > 1.0 and not d.qfrc_gravcomp.any()


def test_public_loop_reproduces_simulate_on_the_panda():
    sc = load_scenario("panda", ["simulation.duration=0.2"])
    ctl = Controller.from_scenario(sc)
    m, d = avsc.mujoco_plant(sc)
    motion = avsc.ObstacleMotion(sc)
    pos, vel = np.empty((ctl.m, 3)), np.empty((ctl.m, 3))
    q, dq = d.qpos.copy(), d.qvel.copy()
    ctl.reset(q, dq, 0.0)
    qs = []
    for k in range(sc.simulation.n_steps):
        motion(k * ctl.T, pos, vel)
        q[:], dq[:] = d.qpos, d.qvel
        qs.append(q.copy())
        d.ctrl[:] = ctl.step(k * ctl.T, q, dq, pos, vel)
        d.mocap_pos[:] = pos
        for _ in range(sc.simulation.plant_substeps):
            mujoco.mj_step(m, d)
    res = simulate(sc)
    every = sc.simulation.log_every
    assert np.array_equal(np.array(qs)[::every], res.block(*[f"q{i + 1}" for i in range(7)]))


def test_planar_plant_object_reproduces_simulate():
    sc = load_scenario("paper", ["simulation.duration=0.1"])
    ctl, plant, motion = Controller.from_scenario(sc), avsc.scene.plant(sc), avsc.ObstacleMotion(sc)
    pos, vel = np.empty((ctl.m, 2)), np.empty((ctl.m, 2))
    ctl.reset(plant.q, plant.dq, 0.0)
    qs = []
    for k in range(plant.n_steps):
        motion(k * ctl.T, pos, vel)
        qs.append(plant.q.copy())
        plant.advance(ctl.step(k * ctl.T, plant.q, plant.dq, pos, vel), pos)
    res = simulate(sc)
    assert np.array_equal(np.array(qs)[::sc.simulation.log_every], res.block("q1", "q2", "q3"))


def test_model_file_is_the_file_the_arm_is_loaded_from(tmp_path):
    path = avsc.model_file("panda")
    assert path.is_absolute() and path.name == "panda.xml" and path.is_file()
    assert mujoco.MjModel.from_xml_path(str(path)).njnt >= 7
    copy = tmp_path / "arm.xml"
    copy.write_text(path.read_text(encoding="utf-8"), encoding="utf-8")     # the built-in has no asset files
    sc = load_scenario("panda", [f'robot.model="{copy}"'])
    assert avsc.model_file(sc) == copy.resolve()
    with pytest.raises(ScenarioError, match="robot.model: 'planar' is a planar arm, which has no model file"):
        avsc.model_file("paper")


# --------------------------------------------------------------------------- end effector
def test_planar_end_effector_is_the_forward_kinematics():
    sc = load_scenario("paper")
    ctl = Controller.from_scenario(sc)
    L, q, dq = np.array(sc.robot.link_lengths), np.array(sc.robot.q0), np.array(sc.robot.dq0)
    ctl.reset(q, dq, 0.0)
    assert np.allclose(ctl.end_effector(), _planar_fk(L, q), atol=1e-14)
    q2 = q + np.array([0.3, -0.2, 0.5])
    pos, vel = avsc.obstacle_states(sc, 0.0)
    ctl.step(0.0, q2, dq, pos, vel)
    assert ctl.end_effector().shape == (2,)
    assert np.allclose(ctl.end_effector(), _planar_fk(L, q2), atol=1e-14)
    assert np.allclose(ctl.end_effector([0.1, 0.2, 0.3]), _planar_fk(L, [0.1, 0.2, 0.3]), atol=1e-14)
    with pytest.raises(ValueError, match=r"q: expected shape \(3,\)"):
        ctl.end_effector([0.0, 0.0])


def test_spatial_end_effector_is_mujocos_flange_site():
    sc = load_scenario("panda")
    ctl = Controller.from_scenario(sc)
    m, d = avsc.mujoco_plant(sc)
    site = m.site(sc.robot.end_effector).id
    q0 = d.qpos.copy()
    ctl.reset(q0, d.qvel.copy(), 0.0)
    assert np.allclose(ctl.end_effector(), d.site_xpos[site], atol=1e-12)
    q = q0 + np.array([0.2, -0.3, 0.1, 0.25, -0.15, 0.3, -0.2])
    pos, vel = avsc.obstacle_states(sc, 0.0)
    ctl.step(0.0, q, np.zeros(7), pos, vel)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    R = d.site_xmat[site].reshape(3, 3)
    for p_got, R_got in ((ctl.end_effector(), ctl.end_effector_rotation()),
                         (ctl.end_effector(q), ctl.end_effector_rotation(q))):
        assert p_got.shape == (3,) and R_got.shape == (3, 3)
        assert np.allclose(p_got, d.site_xpos[site], atol=1e-12)
        assert np.allclose(R_got, R, atol=1e-12)
    assert not np.allclose(ctl.end_effector(q0), ctl.end_effector())


# --------------------------------------------------------------------------- tuned_toml
def test_tuned_toml_takes_the_fixed_keys_the_study_knows(tmp_path):
    from avsc.studies.tune_output import tuned_toml

    fixed = ["simulation.duration=0.3", "criterion.d0=0.25"]
    study = avsc.tune("paper", trials=2, fixed=fixed, space=["controller.Lambda1=2:40:log"], workers=1, seed=0)
    text = tuned_toml(study)
    assert text == tuned_toml(study, "paper", fixed=fixed) == study.tuned_toml()
    path = tmp_path / "tuned.toml"
    path.write_text(text, encoding="utf-8")
    tuned = load_scenario(path)
    assert tuned.simulation.duration == 0.3 and tuned.criterion.d0 == 0.25
    assert tuned.controller.Lambda1 == study.best.controller.Lambda1
