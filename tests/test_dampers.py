"""Clearance dampers (criterion.damper_*): a spring-damper force along each close pair's clearance gradient."""
from __future__ import annotations

import numpy as np
import pytest

from avsc import Controller, load_scenario
from avsc.control.dampers import damper_force
from avsc.robot.kinematics import link_points
from avsc.scenario import Criterion
from avsc.sim.models import build_models, criterion_row
from avsc.studies.envelope import NO_TERM


def _force(d, ddot, fc, b, r):
    """The force written out from the module's formula."""
    if d >= r:
        return 0.0
    z = min((r - d) / r, 1.0)
    return fc * z * z + b * z * max(0.0, -ddot)


def test_force_is_zero_beyond_the_range_grows_to_contact_and_damps_only_the_approach():
    assert damper_force(0.2, -1.0, 100.0, 50.0, 0.15) == 0.0
    assert damper_force(0.15, -1.0, 100.0, 50.0, 0.15) == 0.0
    assert damper_force(0.0, 0.0, 100.0, 50.0, 0.15) == pytest.approx(100.0)        # the spring at contact
    assert damper_force(0.0, -2.0, 100.0, 50.0, 0.15) == pytest.approx(200.0)       # + b |ddot| at contact
    assert damper_force(0.075, 0.5, 100.0, 50.0, 0.15) == pytest.approx(25.0)       # receding: spring only
    assert damper_force(-0.04, -1.0, 100.0, 50.0, 0.15) == pytest.approx(150.0)     # inside: contact values
    rng = np.random.default_rng(3)
    for d, dd in zip(rng.uniform(-0.05, 0.3, 200), rng.uniform(-3, 3, 200)):
        assert damper_force(d, dd, 80.0, 30.0, 0.2) == pytest.approx(_force(d, dd, 80.0, 30.0, 0.2), abs=1e-12)
    # continuous at the range (C1 for the spring): no torque jump when a link enters it
    h = 1e-7
    assert damper_force(0.2 - h, -1.0, 80.0, 30.0, 0.2) < 1e-4


def _seg_clear(P, link, c, r):
    a, b = P[link], P[link + 1]
    t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t * (b - a) - c) - r)


def _planar_torque(sc, q, dq, op, ov):
    ctl = Controller.from_scenario(sc)
    ctl.reset(q, dq, 0.0, op, ov)
    return ctl.step(0.0, q, dq, op, ov).copy()


@pytest.mark.parametrize("n", [3, 5])
def test_planar_torque_adds_the_force_along_finite_difference_gradients_of_the_clearances(n):
    rng = np.random.default_rng(11 + n)
    L = [0.5] * 3 if n == 3 else [0.3] * 5
    extra = [] if n == 3 else [f"robot.link_lengths={L}", "robot.link_masses=[1,1,1,1,1]", "robot.dq0=[0,0,0,0,0]"]
    fc, b, r = 70.0, 40.0, 0.2
    for trial in range(6):
        q = rng.uniform(-1.0, 1.0, n)
        dq = rng.uniform(-1.0, 1.0, n)
        P = link_points(np.array(L), q)
        # two obstacles near links 1 and 2, inside the dampers' range
        op, ov = [], []
        for link in (0, 1):
            a, c = P[link], P[link + 1]
            nrm = np.array([-(c - a)[1], (c - a)[0]]) / np.linalg.norm(c - a)
            op.append(a + rng.uniform(0.3, 0.7) * (c - a) + nrm * rng.choice([-1, 1]) * rng.uniform(0.07, 0.2))
            ov.append(rng.uniform(-0.5, 0.5, 2))
        op, ov = np.array(op), np.array(ov)
        obs = (f"obstacles=[{{motion='static', position=[{float(op[0,0])!r},{float(op[0,1])!r}], radius=0.05, links=[1,2]}},"
               f"{{motion='static', position=[{float(op[1,0])!r},{float(op[1,1])!r}], radius=0.05, links=[2]}}]")
        base = ["robot.torque_limits=[]", obs, *extra, f"robot.q0={[float(v) for v in q]}"]
        on = load_scenario("paper-intrude", base + [f"criterion.damper_force={fc}", f"criterion.damper_damping={b}",
                                                    f"criterion.damper_range={r}"])
        off = load_scenario("paper-intrude", base + ["criterion.damper_force=0", "criterion.damper_damping=0"])
        extra_tau = _planar_torque(on, q, dq, op, ov) - _planar_torque(off, q, dq, op, ov)
        want = np.zeros(n)
        eps = 1e-7
        for j, links in enumerate(([0, 1], [1])):
            for link in links:
                d = _seg_clear(P, link, op[j], 0.05)
                if d >= r:
                    continue
                grad = np.array([(_seg_clear(link_points(np.array(L), q + eps * e), link, op[j], 0.05)
                                  - _seg_clear(link_points(np.array(L), q - eps * e), link, op[j], 0.05)) / (2 * eps)
                                 for e in np.eye(n)])
                ddot = (_seg_clear(link_points(np.array(L), q + eps * dq), link, op[j] + eps * ov[j], 0.05)
                        - _seg_clear(link_points(np.array(L), q - eps * dq), link, op[j] - eps * ov[j], 0.05)) / (2 * eps)
                want += _force(d, ddot, fc, b, r) * grad
        assert np.abs(want).max() > 0.1  # the dampers act in every trial
        np.testing.assert_allclose(extra_tau, want, rtol=1e-5, atol=1e-5)


def test_defaults_the_paper_pins_them_off_and_model_based_laws_k_obstacle_0_and_the_no_term_run_never_get_them():
    assert tuple(criterion_row(Criterion(h_scale=1.0))[10:13]) == (50.0, 150.0, 0.15)
    paper = build_models(load_scenario("paper")).crit
    assert paper[10] == paper[11] == 0.0                       # the law as printed
    assert tuple(build_models(load_scenario("paper-intrude")).crit[10:13]) == (50.0, 150.0, 0.15)
    sets = ["criterion.damper_force=70", "criterion.damper_damping=20"]
    assert tuple(build_models(load_scenario("paper-intrude", sets)).crit[10:13]) == (70.0, 20.0, 0.15)
    ct = build_models(load_scenario("paper-intrude", sets + ['controller.name="computed-torque"']))
    assert ct.crit[10] == ct.crit[11] == 0.0
    k0 = build_models(load_scenario("paper-intrude", sets + ["criterion.k_obstacle=0"]))
    assert k0.crit[1] == k0.crit[10] == k0.crit[11] == 0.0     # k_obstacle = 0: no obstacle term at all
    nt = build_models(load_scenario("paper-intrude", sets + list(NO_TERM)))
    assert nt.crit[1] == nt.crit[10] == nt.crit[11] == 0.0


def test_spatial_torque_adds_the_force_along_finite_difference_gradients_of_the_capsule_clearance():
    fc, b, r = 60.0, 30.0, 0.25
    sets = [f"criterion.damper_force={fc}", f"criterion.damper_damping={b}", f"criterion.damper_range={r}"]
    sc_on = load_scenario("panda", ["simulation.duration=0.2", *sets])
    sc_off = load_scenario("panda", ["simulation.duration=0.2", "criterion.damper_force=0", "criterion.damper_damping=0"])
    q = np.array(sc_on.robot.q0, float) + np.array([0.1, -0.2, 0.15, 0.1, -0.1, 0.2, 0.05])
    dq = np.array([0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5])
    op, ov = np.array([[-0.1651, 0.2, 0.6148]]), np.array([[0.1, -0.3, 0.2]])
    tau = {}
    for name, sc in (("on", sc_on), ("off", sc_off)):
        ctl = Controller.from_scenario(sc)
        ctl.reset(q, dq, 0.0, op, ov)
        ctl.step(0.0, q, dq, op, ov)
        tau[name] = np.array(ctl._v["cs.ucmd"])
    clear = _spatial_clearances(sc_on, q, op)
    mask = np.array(Controller.from_scenario(sc_on)._v["omask"]) != 0.0
    eps = 1e-6
    want = np.zeros(7)
    close = np.argwhere(mask & (clear < r))
    assert len(close) >= 1
    for jo, l in close:
        g = np.array([(_spatial_clearances(sc_on, q + eps * e, op)[jo, l] - _spatial_clearances(sc_on, q - eps * e, op)[jo, l])
                      / (2 * eps) for e in np.eye(7)])
        ddot = (_spatial_clearances(sc_on, q + eps * dq, op + eps * ov)[jo, l]
                - _spatial_clearances(sc_on, q - eps * dq, op - eps * ov)[jo, l]) / (2 * eps)
        want += _force(clear[jo, l], ddot, fc, b, r) * g
    assert np.abs(want).max() > 1.0
    np.testing.assert_allclose(tau["on"] - tau["off"], want, rtol=1e-4, atol=1e-4)


def _spatial_clearances(sc, q, op, orad=0.05):
    """Every sphere-capsule clearance at ``q``: the capsules at ``q`` as MuJoCo geoms, ``mj_geomDistance``."""
    mujoco = pytest.importorskip("mujoco")
    from avsc.robot.load import load_arm
    from avsc.robot.spatial_step import new_work, pose_kinematics_into

    arm = load_arm("panda")
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q, np.zeros(arm.n), np.eye(3), sw)
    spec = mujoco.MjSpec()
    c = arm.kin.cap_link.shape[0]
    for l in range(c):
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[arm.kin.cap_r[l], 0, 0],
                                fromto=np.concatenate([sw.cap_A[l], sw.cap_B[l]]))
    for j in range(op.shape[0]):
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[orad, 0, 0], pos=op[j])
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return np.array([[mujoco.mj_geomDistance(m, d, l, c + j, 10.0, None) for l in range(c)]
                     for j in range(op.shape[0])])
