"""Scenario defaults (the paper's values), validation errors, --set overrides and the TOML round trip."""
from __future__ import annotations

import sys

import numpy as np
import pytest

import avsc
from avsc import ScenarioError, load_scenario
from avsc.sim.models import build_models
from avsc.scenario import builtin_names, validate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper")


def test_paper_is_builtin():
    assert "paper" in builtin_names()


def test_controller_defaults_are_the_paper_values(paper):
    c = paper.controller
    assert c.name == "avs"
    assert c.alpha == 20.0 and c.w == 5.0 and c.beta == 5.0  # reading note 4: all alpha, w, beta
    assert c.Lambda1 == 10.0
    assert (c.K1_bar, c.K2_bar, c.K3_bar, c.K4_bar) == (2.0, 2.0, 2.0, 2.0)  # reading note 2
    assert c.kappa_hat0 == 0.0
    assert c.boundary_layer == 0.0  # the paper's sgn()


def test_task_defaults_are_the_paper_values(paper):
    rb = paper.robot
    assert rb.n == 3
    assert rb.link_lengths == [0.5, 0.5, 0.5]
    assert sum(rb.link_lengths) > 1.1  # the end effector must reach x = 1.1 m
    assert rb.q0 == [0.0, 0.0, 0.0] and rb.dq0 == [0.0, 0.0, 0.0]  # stretched, singular (Fig. 5)
    assert rb.gravity == 9.81
    assert len(paper.obstacles) == 1
    ob = paper.obstacles[0]
    # eq. (49): x1o = 0.1, x2o = 0.2 (1 - |sin(pi fo t)|), fo = 0.5 Hz, radius 0.05 m, on link 1
    assert ob.motion == "paper"
    assert ob.position == [0.1, 0.0]
    assert ob.amplitude == 0.2 and ob.frequency == 0.5 and ob.radius == 0.05
    assert ob.links == [1]
    ref = paper.reference
    # x_d = 1 + 0.1 sin(4 pi fo t), y_d = 0.1 cos(2 pi fo t)
    assert ref.path == "eight"
    assert ref.center == [1.0, 0.0] and ref.amplitude == [0.1, 0.1] and ref.frequency == 0.5
    assert ref.model == [-1.0, -1.0, 1.0]  # reading note 1: Am1 = Am2 = -I, Bm1 = I


def test_packed_models_of_the_paper(paper):
    md = build_models(paper)
    np.testing.assert_array_equal(md.L, [0.5, 0.5, 0.5])
    # [kind, p (3), v (3), amp, f, phase, d (3), e1 (3), e2 (3)]: z = 0, the bounce along +y, orbits about z
    np.testing.assert_array_equal(md.obs_rows[0], [0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.5, 0.0,
                                                   0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    np.testing.assert_array_equal(md.obs_mask, [[1.0, 0.0, 0.0]])
    np.testing.assert_array_equal(md.path, [0, 1.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.5, 0.0, 2])  # z = 0, dim 2
    np.testing.assert_array_equal(md.ref_model, [-1.0, -1.0, 1.0])
    np.testing.assert_array_equal(md.kappa0, np.zeros(8))
    assert md.T == 1e-4 and md.n_steps == 200_000
    # uniform rods: I = m L^2 / 12
    np.testing.assert_allclose(md.plant_dyn, [[0.5, 1.0, 0.25, 0.5**2 / 12]] * 3, rtol=1e-15)


def _error(overrides, spec="paper"):
    with pytest.raises(ScenarioError) as info:
        load_scenario(spec, overrides)
    msg = str(info.value)
    assert "\n" not in msg, msg
    return msg


@pytest.mark.parametrize(
    "override, field",
    [
        ("robot.foo=1", "robot.foo"),
        ("foo.bar=1", "foo"),
        ("simulation.duration='abc'", "simulation.duration"),
        ("robot.link_lengths=0.5", "robot.link_lengths"),
        ("simulation.plant_substeps=1.5", "simulation.plant_substeps"),
        ("robot.link_lengths=[0.5, -0.5, 0.5]", "link_lengths[1]"),
        ("robot.link_lengths=[0.5, 0.0, 0.5]", "link_lengths[1]"),
        ("robot.link_masses=[1, 0, 1]", "link_masses[1]"),
        ("simulation.control_period=0", "simulation.control_period"),
        ("simulation.control_period=-1e-4", "simulation.control_period"),
        ("reference.frequency=0", "reference.frequency"),
        ("obstacles.0.radius=-1", "obstacles.0.radius"),
        ("simulation.duration=nan", "simulation.duration"),
        ("robot.gravity=inf", "robot.gravity"),
        ("robot.link_lengths=[0.5, nan, 0.5]", "robot.link_lengths"),
        ("controller.w=-inf", "controller.w"),
        ("obstacles.0.position=[nan, 0]", "obstacles.0.position"),
        ("controller.alpha=[1, 2]", "controller.alpha"),
        ("controller.Lambda1=-1", "controller.Lambda1"),
        ("controller.name='nope'", "controller.name"),
        ("obstacles.0.links=[5]", "links"),
        ("robot.q0=[0, 0]", "robot.q0"),
        ("reference.model=[1, -1, 1]", "reference.model"),
    ],
)
def test_invalid_values_name_the_field(override, field):
    msg = _error([override])
    assert field in msg, msg


@pytest.mark.parametrize("override, field", [("robot.gravity=true", "robot.gravity"), ("simulation.duration=true", "simulation.duration")])
def test_boolean_for_a_number_is_rejected(override, field):
    msg = _error([override])
    assert field in msg


def test_unknown_builtin_name():
    msg = _error(None, spec="no_such_scenario")
    assert "no_such_scenario" in msg


def test_missing_file_and_bad_toml(tmp_path):
    assert "nope.toml" in _error(None, spec=str(tmp_path / "nope.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot\nlink_lengths = [0.5]\n")
    assert "invalid TOML" in _error(None, spec=str(bad))


def test_file_extending_the_paper(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('extends = "paper"\nname = "mine"\n[simulation]\nduration = 2.0\n[controller]\nLambda1 = [10, 12, 14]\n')
    sc = load_scenario(f)
    assert sc.name == "mine"
    assert sc.simulation.duration == 2.0
    assert sc.controller.Lambda1 == [10.0, 12.0, 14.0]
    assert sc.controller.alpha == 20.0
    f.write_text('extends = "paper"\n[simulation]\nduraton = 2.0\n')
    assert "simulation.duraton" in _error(None, spec=str(f))


def test_set_overrides():
    sc = load_scenario("paper", ["simulation.duration=1", "obstacles.0.radius=0.06"])
    assert sc.simulation.duration == 1.0
    assert sc.obstacles[0].radius == 0.06
    # everything else stays at the defaults
    ref = load_scenario("paper")
    assert sc.obstacles[0].position == ref.obstacles[0].position
    assert sc.controller == ref.controller and sc.robot == ref.robot
    assert sc.simulation.control_period == ref.simulation.control_period
    sc = load_scenario("paper", ["controller.alpha=[1, 2, 3, 4, 5, 6, 7, 8]", "reference.path=circle"])
    assert sc.controller.alpha == [1, 2, 3, 4, 5, 6, 7, 8]
    assert sc.reference.path == "circle"
    assert "index" in _error(["obstacles.3.radius=0.1"])


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        [
            "controller.Lambda1=[10, 20, 30]",
            "controller.alpha=[1, 2, 3, 4, 5, 6, 7, 8]",
            "robot.torque_limits=50",
            "robot.q0=[0.1, -0.2, 0.3]",
            "obstacles.0.motion='linear'",
            "obstacles.0.position=[0.1, 0.3]",  # clear of link 1 at t = 0 (a start in collision is refused)
            "obstacles.0.velocity=[0.01, -0.02]",
            "reference.path='circle'",
            "reference.start='desired'",
            "faults.seed=12345",
        ],
    ],
)
def test_to_toml_round_trip(overrides):
    sc = load_scenario("paper", overrides)
    back = validate(tomllib.loads(sc.to_toml()))
    assert back == sc
    assert back.to_toml() == sc.to_toml()


def test_scenario_is_frozen(paper):
    with pytest.raises(Exception):
        paper.simulation.duration = 3.0  # type: ignore[misc]
    assert isinstance(paper, avsc.Scenario)


@pytest.mark.parametrize("k_q", [1e-7, 1e-233])
def test_auto_h_scale_beyond_the_accepted_range_is_refused_in_one_line(k_q):
    """c k_q is fixed, so a tiny k_q needs a c the schema would refuse on re-loading the resolved file."""
    with pytest.raises(ScenarioError) as exc:
        load_scenario("paper", [f"criterion.k_q={k_q}", 'criterion.h_scale="auto"'])
    msg = str(exc.value)
    assert "criterion.h_scale" in msg and "raise k_q" in msg and "\n" not in msg


def test_a_resolved_auto_h_scale_loads_again(tmp_path):
    sc = load_scenario("paper", ["criterion.k_q=1e-6", 'criterion.h_scale="auto"'])
    assert 1e5 < sc.criterion.h_scale <= 1e6  # c k_q = 0.363 for the paper's arm
    path = tmp_path / "scenario.toml"
    path.write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(str(path)) == sc


@pytest.mark.parametrize("sets, key", [
    (["obstacles.0.direction=[0.0, 1.0, 0.5]"], "obstacles.0.direction"),
    (["obstacles.0.axis=[1.0, 0.0, 0.0]"], "obstacles.0.axis"),
])
def test_planar_obstacle_out_of_the_plane_is_refused_in_one_line(sets, key):
    with pytest.raises(avsc.ScenarioError) as e:
        avsc.load_scenario("paper", sets)
    msg = str(e.value)
    assert "\n" not in msg and key in msg and ("x-y plane" in msg or "about z" in msg)
