"""The MuJoCo plant: the generated MJCF against the built-in dynamics, and both engines in closed loop."""
from __future__ import annotations

import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import avsc  # noqa: E402
from avsc import cli  # noqa: E402
from avsc.sim.engines.mujoco_plant import INSTALL_HINT, MujocoPlant  # noqa: E402
from avsc.sim.models import link_table  # noqa: E402
from avsc.robot import plant  # noqa: E402
from avsc.robot.kinematics import link_points  # noqa: E402
from avsc.robot.mjcf import arm_mjcf  # noqa: E402
from avsc.scenario import ScenarioError, load_scenario  # noqa: E402


def _rel(actual, expected) -> float:
    """``max|actual - expected| / max|expected|``."""
    a = np.asarray(actual, float)
    b = np.asarray(expected, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _random_robot(rng, n: int, payload: float) -> list[str]:
    L = rng.uniform(0.2, 0.8, n)
    m = rng.uniform(0.3, 3.0, n)
    c = L * rng.uniform(0.0, 1.0, n)
    inertia = rng.uniform(0.002, 0.2, n)
    fmt = lambda a: "[" + ",".join(repr(float(x)) for x in a) + "]"  # noqa: E731
    return [
        f"robot.link_lengths={fmt(L)}",
        f"robot.link_masses={fmt(m)}",
        f"robot.link_com={fmt(c)}",
        f"robot.link_inertias={fmt(inertia)}",
        f"robot.viscous_friction={fmt(rng.uniform(0.0, 2.0, n))}",
        f"robot.coulomb_friction={fmt(rng.uniform(0.0, 1.0, n))}",
        "robot.coulomb_velocity=0.05",
        f"robot.payload_mass={payload!r}",
        f"robot.q0={fmt(np.zeros(n))}",
        f"robot.dq0={fmt(np.zeros(n))}",
        "obstacles.0.links=[1]",
    ]


@pytest.mark.parametrize("n, payload", [(3, 0.0), (3, 1.0), (4, 0.7)])
def test_mjcf_dynamics_equal_builtin_plant(n, payload):
    """M(q), C dq + G and qacc (friction included) of the MJCF equal avsc.robot.plant to 1e-9 relative."""
    rng = np.random.default_rng(10 + n + int(10 * payload))
    for _ in range(3):
        sc = load_scenario("paper", _random_robot(rng, n, payload) + ["plant.engine=mujoco"])
        rb = sc.robot
        dyn = link_table(rb, payload=rb.payload_mass)
        visc = np.asarray(rb.viscous_friction)
        coul = np.asarray(rb.coulomb_friction)
        mp = MujocoPlant(sc)
        for _ in range(5):
            q = rng.uniform(-np.pi, np.pi, n)
            dq = rng.uniform(-3.0, 3.0, n)
            # small rates too, where tanh(dq / v_c) is far from saturated
            dq[0] = rng.uniform(-0.05, 0.05)
            tau = rng.uniform(-20.0, 20.0, n)
            M, bias, qacc = mp.forward(q, dq, tau)
            assert _rel(M, plant.mass_matrix(dyn, q)) < 1e-9
            assert _rel(bias, plant.bias_forces(dyn, rb.gravity, q, dq)) < 1e-9
            ddq = np.empty(n)
            plant.plant_rhs(dyn, rb.gravity, visc, coul, rb.coulomb_velocity, q, dq, tau, ddq)
            assert _rel(qacc, ddq) < 1e-9


def test_payload_body_is_the_merged_last_link():
    """MuJoCo's subtree of the last link (link + payload body) is link_table's merged link."""
    sc = load_scenario("paper", ["robot.payload_mass=1.0", "plant.engine=mujoco"])
    mp = MujocoPlant(sc)
    q = np.array([0.3, -0.8, 1.1])
    mp.forward(q, np.zeros(3), np.zeros(3))
    L, m_t, c_t, _ = link_table(sc.robot, payload=1.0)[-1]
    last = mp.model.body("link3").id
    assert mp.model.body_subtreemass[last] == pytest.approx(m_t, rel=1e-14)
    P = link_points(np.asarray(sc.robot.link_lengths), q)
    th = q.sum()
    com = P[2] + c_t * np.array([np.cos(th), np.sin(th)])
    np.testing.assert_allclose(mp.data.subtree_com[last][:2], com, rtol=0, atol=1e-14)
    assert mp.data.subtree_com[last][2] == 0.0


def _q_pair(*overrides: str):
    out = []
    for engine in ("builtin", "mujoco"):
        sc = load_scenario("paper", ["simulation.duration=2", f"plant.engine={engine}", *overrides])
        res = avsc.simulate(sc)
        assert res.status == "ok", res.message
        out.append(res)
    return out


def test_paper_trajectories_agree_over_2s():
    """Acceptance: both plants (RK4, same step, torque held) under the same controller, within 1e-6 rad."""
    b, m = _q_pair()
    assert len(b.t) == len(m.t) == 2000
    assert np.max(np.abs(b.q - m.q)) <= 1e-6
    assert np.max(np.abs(b.dq - m.dq)) <= 1e-5
    # the run does move: the comparison is not between two resting arms
    assert np.ptp(b.q[:, 0]) > 0.3


def test_trajectories_agree_with_friction_payload_substeps():
    """Viscous (MuJoCo damping) and Coulomb friction (callback at every RK4 stage), payload, 2 substeps."""
    b, m = _q_pair(
        "robot.payload_mass=1.0",
        "robot.viscous_friction=0.5",
        "robot.coulomb_friction=[0.3, 0.2, 0.1]",
        "simulation.plant_substeps=2",
    )
    assert np.max(np.abs(b.q - m.q)) <= 1e-6
    # the Coulomb term matters at this scale: without it the built-in trajectory differs by far more
    (c,) = [
        avsc.simulate(
            load_scenario(
                "paper",
                [
                    "simulation.duration=2",
                    "robot.payload_mass=1.0",
                    "robot.viscous_friction=0.5",
                    "simulation.plant_substeps=2",
                ],
            )
        )
    ]
    assert np.max(np.abs(c.q - b.q)) > 1e-3
    # the callback is removed after the run
    assert mujoco.get_mjcb_passive() is None


def test_divergence_is_reported_as_on_the_builtin_plant():
    """MuJoCo's automatic reset is off, so a diverging run stops at the same step with the same message."""
    out = []
    for engine in ("builtin", "mujoco"):
        sc = load_scenario(
            "paper", ["simulation.duration=1.5", "simulation.control_period=1e-3", "simulation.log_every=1", f"plant.engine={engine}"]
        )
        out.append(avsc.simulate(sc))
    b, m = out
    assert b.status == m.status == "diverged"
    assert b.message == m.message
    assert b.t_end == m.t_end


def test_obstacles_are_mocap_bodies_without_contact_unless_asked():
    """An obstacle lying across link 1: no contact by default; contacts and a changed qacc when asked."""
    # q0 keeps the scenario's start clear (a start in collision is refused); forward() below uses q = 0
    over = ["obstacles.0.motion=static", "obstacles.0.position=[0.3, 0.01]", "plant.engine=mujoco", "robot.q0=[1, 0, 0]"]
    q = np.zeros(3)
    sc = load_scenario("paper", over)
    free = MujocoPlant(sc)
    obstacle = free.model.body("obstacle1").id
    assert free.model.nmocap == 1 and free.model.body_mocapid[obstacle] == 0
    _, _, qacc_free = free.forward(q, np.zeros(3), np.zeros(3))
    assert free.data.ncon == 0
    ddq = np.empty(3)
    rb = sc.robot
    plant.plant_rhs(link_table(rb), rb.gravity, np.zeros(3), np.zeros(3), 0.01, q, np.zeros(3), np.zeros(3), ddq)
    assert _rel(qacc_free, ddq) < 1e-12
    touch = MujocoPlant(load_scenario("paper", over + ["plant.obstacle_contact=true"]))
    _, _, qacc_touch = touch.forward(q, np.zeros(3), np.zeros(3))
    assert touch.data.ncon >= 1
    pair = {int(touch.data.contact.geom1[0]), int(touch.data.contact.geom2[0])}
    assert pair == {touch.model.geom("link1").id, int(touch.model.body_geomadr[obstacle])}
    assert _rel(qacc_touch, qacc_free) > 1e-3


def test_mjcf_mirrors_the_scenario():
    """Gravity, RK4 step, damping and torque limits are the scenario's (read back from the compiled model)."""
    sc = load_scenario(
        "paper",
        [
            "robot.gravity=3.7",
            "robot.viscous_friction=[0.1, 0.2, 0.3]",
            "robot.torque_limits=[50, 40, 30]",
            "simulation.plant_substeps=4",
            "plant.engine=mujoco",
        ],
    )
    m = mujoco.MjModel.from_xml_string(arm_mjcf(sc))
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == 1e-4 / 4
    np.testing.assert_array_equal(m.opt.gravity, [0.0, -3.7, 0.0])
    np.testing.assert_array_equal(m.dof_damping, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(m.actuator_forcerange, [[-50, 50], [-40, 40], [-30, 30]])
    assert m.actuator_forcelimited.all()
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET


def test_unrepresentable_scenario_is_refused_in_one_line(tmp_path, capsys):
    """A point-mass link (inertia 0) is fine for the built-in plant; MuJoCo rejects it."""
    over = ["robot.link_inertias=[0.02, 0.0, 0.02]", "plant.engine=mujoco"]
    with pytest.raises(ScenarioError) as exc:
        avsc.simulate(load_scenario("paper", over))
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("robot.link_inertias[1]:") and "MuJoCo" in msg
    out = tmp_path / "run"
    code = cli.main(["run", "paper", "--out", str(out), "-q", *sum((["--set", o] for o in over), [])])
    err = capsys.readouterr().err
    assert code == cli.EXIT_USAGE
    assert err.count("\n") == 1 and "robot.link_inertias[1]" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_missing_mujoco_says_how_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` raise ImportError
    code = cli.main(["run", "paper", "--out", str(tmp_path / "run"), "-q", "--set", "plant.engine=mujoco"])
    err = capsys.readouterr().err
    assert code == cli.EXIT_USAGE
    assert err.count("\n") == 1 and INSTALL_HINT in err
    assert list(tmp_path.iterdir()) == []


def test_contact_needs_the_mujoco_engine():
    with pytest.raises(ScenarioError) as exc:
        load_scenario("paper", ["plant.obstacle_contact=true"])
    assert str(exc.value) == (
        'paper: plant.obstacle_contact: needs engine = "mujoco" (the built-in plant has no contact); got engine = "builtin"'
    )


def test_moving_obstacle_pushes_the_arm_only_with_contact():
    """A mocap obstacle driven through link 1 (not avoided: links = []) passes through it, or pushes it."""
    over = [
        "simulation.duration=1.0",
        "obstacles.0.motion=linear",
        "obstacles.0.position=[0.25, -0.7]",
        "obstacles.0.velocity=[0, 0.8]",
        "obstacles.0.links=[]",
        "plant.engine=mujoco",
    ]
    ghost, solid = (
        avsc.simulate(load_scenario("paper", over + [f"plant.obstacle_contact={c}"])) for c in ("false", "true")
    )
    d_ghost = ghost.clearance(0)[:, 0].min()
    d_solid = solid.clearance(0)[:, 0].min()
    # without contact the centre passes within a few mm of link 1's axis (clearance near -radius)
    assert d_ghost < -0.04
    # with contact the capsule (radius 0.02 m) holds it off; MuJoCo's soft contact lets it sink in somewhat
    assert d_solid > d_ghost + 0.02
