"""``avsc.Controller`` on a spatial arm: the law as a step, outside the simulator.

The reference is :func:`avsc.simulate` on the spatial scenes: a plain Python loop of
``Controller.step``, the scenario's MuJoCo plant (built as the spatial loop builds it, with
the arm's firmware gravity compensation on the plant's side), the zero-order hold and the
plant sub-steps must give the same trajectory.  The other tests pin the step's contract as
for the planar arm: no allocation, one-line refusals, never a non-finite torque, resumable
state, no plant inside.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pytest
from numba.core.runtime import nrt, rtsys

from avsc import Controller, load_scenario, simulate
from avsc.control.obstacles import obstacle_state as sphere_state, pack_obstacle
from avsc.control.spatial_step import spatial_advance
from avsc.deploy.spatial_controller import SpatialController
from avsc.robot.load import load_arm
from avsc.scenario.spatial import SPATIAL_LAWS
from avsc.sim.spatial_loop import build_plant
from controller_checks import allocations, check_non_finite_output_is_held, check_refused, ready, resumed

_nrt = nrt._nrt


def _arm(sc):
    rb = sc.robot
    return load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                    capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)


def _python_loop(sc):
    """Controller.step + the scenario's MuJoCo plant + zero-order hold, in Python."""
    ctl = Controller.from_scenario(sc)
    m, d = build_plant(sc, _arm(sc))           # the plant side: gravity compensation, payload, spheres
    d.qpos[:], d.qvel[:] = sc.robot.q0, sc.robot.dq0
    mujoco.mj_forward(m, d)
    rows = np.array([pack_obstacle(ob) for ob in sc.obstacles]).reshape(-1, 19)
    op, ov = np.zeros((rows.shape[0], 3)), np.zeros((rows.shape[0], 3))
    q, dq = d.qpos.copy(), d.qvel.copy()
    ctl.reset(q, dq, 0.0)
    T = sc.simulation.control_period
    out = []
    for k in range(sc.simulation.n_steps):
        t = k * T
        for j in range(rows.shape[0]):
            sphere_state(rows[j], t, op[j], ov[j])
        q[:], dq[:] = d.qpos, d.qvel
        tau = ctl.step(t, q, dq, op, ov)
        out.append(np.concatenate([q, dq, tau, ctl.s, ctl.kappa_hat, ctl.xm[:3]]))
        d.ctrl[:] = tau                         # held over the period
        d.mocap_pos[:] = op
        for _ in range(sc.simulation.plant_substeps):
            mujoco.mj_step(m, d)
    return np.array(out), ctl


def _ref_columns(n):
    return ([f"q{i + 1}" for i in range(n)] + [f"dq{i + 1}" for i in range(n)] + [f"tau{i + 1}" for i in range(n)]
            + [f"s{i + 1}" for i in range(n)] + [f"kappa_hat{g + 1}" for g in range(8)]
            + ["x_m", "y_m", "z_m"])


@pytest.mark.parametrize("name, sets", [
    ("panda", ["simulation.duration=1.0"]),
    ("panda", ["simulation.duration=0.5", 'controller.name="osc"']),
    ("panda", ["simulation.duration=0.5", 'controller.name="computed-torque"']),
    ("panda", ["simulation.duration=0.3", 'reference.start="desired"', "simulation.plant_substeps=2"]),
    ("panda-payload", ["simulation.duration=0.5"]),
    ("iiwa14", ["simulation.duration=0.3"]),
])
def test_python_loop_of_controller_step_reproduces_avsc_run(name, sets):
    sc = load_scenario(name, sets)
    res = simulate(sc)
    mine, ctl = _python_loop(sc)
    assert isinstance(ctl, SpatialController) and ctl.dim == 3
    ref = res.block(*_ref_columns(7))
    assert res.status == "ok" and mine.shape == ref.shape == (sc.simulation.n_steps, 4 * 7 + 11)
    assert np.abs(mine - ref).max() <= 1e-12
    tau = ref[:, 14:21]
    assert np.abs(tau).max() > 0.1 and np.abs(np.diff(ref[:, :7], axis=0)).max() > 0.0  # not trivially at rest


@pytest.mark.parametrize("law", SPATIAL_LAWS)
def test_every_law_registered_for_spatial_arms_reproduces_avsc_run(law):
    from avsc.control.spatial_step import LAW_CODES

    assert law in LAW_CODES  # every law a spatial scenario accepts has a code in the compiled step
    sc = load_scenario("panda", ["simulation.duration=0.2", f'controller.name="{law}"'])
    res = simulate(sc)
    mine, _ = _python_loop(sc)
    assert np.abs(mine - res.block(*_ref_columns(7))).max() <= 1e-12


def test_the_spatial_constructor_refuses_an_unknown_law_and_a_missing_estimate():
    ctl, *_ = _ready()
    base = {"kin": ctl._kin, "crit": ctl._v["crit"], "q_c": ctl._v["q_c"], "q_w": ctl._v["q_w"],
            "obs_rad": ctl._v["obs_rad"], "obs_mask": ctl._v["omask"], "path": ctl._v["path"],
            "ref_model": ctl._v["ref_model"], "R_ref": ctl._v["R_ref"], "ctrl_params": ctl._v["cp"],
            "kappa0": np.zeros(8), "T": 1e-3}
    assert SpatialController(law=0, **base).n == 7
    with pytest.raises(ValueError, match=r"law: must be one of 0 \(avs\), 1 \(osc\), 2 \(computed-torque\), 3 \(qp-damper\); got 7"):
        SpatialController(law=7, **base)
    for law in (1, 2, 3):                     # OSC, computed torque and the QP baseline
        with pytest.raises(ValueError, match="estimate: this law needs its estimated model"):
            SpatialController(law=law, **base)
    with pytest.raises(ValueError, match=r"path: expected shape \(10,\)"):
        SpatialController(law=0, **{**base, "path": np.zeros(8)})


def _ready(name="panda", sets=()):
    return ready(name, [[-0.1651, 0.1, 0.6148]], [[0.0, 0.04, 0.0]], sets)


@pytest.mark.parametrize("law", ["avs", "computed-torque"])  # OSC: test_osc_step_allocates_nothing_either
def test_step_allocates_nothing_and_returns_its_own_buffer(law):
    allocs, kept, grown = allocations(*_ready(sets=[f'controller.name="{law}"']), 3000)
    # numba wraps each of the 6 array arguments (two buffers, q, dq, obs_pos, obs_vel) in a MemInfo
    # on every call, freed on return; the compiled step itself allocates nothing
    assert allocs <= 6 * 3000 and kept == 0
    assert grown < 1024


def test_bad_measurements_are_refused_in_one_line_and_change_nothing():
    ctl, q, dq, op, ov = _ready()
    check_refused(ctl, "panda", q, dq, op, ov, [
        ((ctl.T, q[:6], dq, op, ov), "q: expected shape (7,)"),
        ((ctl.T, q, dq, op[:, :2], ov), "obs_pos: expected shape (1, 3)"),
        ((ctl.T, q, dq, op, np.zeros((2, 3))), "obs_vel: expected shape (1, 3)"),
        ((ctl.T, np.where(np.arange(7) == 3, np.nan, q), dq, op, ov), "q: non-finite"),
        ((ctl.T, q, np.full(7, np.inf), op, ov), "dq: non-finite"),
        ((ctl.T, q, dq, np.array([[0.0, np.nan, 0.5]]), ov), "obs_pos: non-finite"),
        ((-ctl.T, q, dq, op, ov), "is before the previous call"),
        ((float("nan"), q, dq, op, ov), "is before the previous call"),
        ((5.0, q, dq, op, ov), "exceeds max_gap"),
    ])
    with pytest.raises(ValueError, match=r"obs_pos: expected shape \(1, 3\)"):
        ctl.reset(q, dq, 0.0, obs_pos=np.zeros((1, 2)), obs_vel=np.zeros((1, 2)))


@pytest.mark.parametrize("law", ["avs", "osc", "computed-torque"])
def test_a_non_finite_law_output_holds_the_last_finite_torque(law):
    check_non_finite_output_is_held(*_ready(sets=[f'controller.name="{law}"']))


def test_state_round_trip_resumes_bit_for_bit():
    ctl, q, dq, op, ov = _ready()
    ctl, other, a, b = resumed("panda", ctl, q, op, ov)
    assert np.array_equal(a, b)
    assert np.abs(np.diff(a, axis=0)).max() > 0.0
    for key in ("xm", "kappa_hat", "dkappa", "u_last", "t"):
        assert np.array_equal(ctl.state()[key], other.state()[key]), key


def test_a_longer_gap_is_integrated_in_periods_with_the_rates_held():
    ctl, q, dq, op, ov = _ready()
    T = ctl.T
    ctl.step(0.0, q, dq, op, ov)
    st = ctl.state()
    r0 = ctl._cs.r.copy()
    ctl.step(3 * T, q, dq, op, ov)
    xm, kappa = st["xm"].copy(), st["kappa_hat"].copy()
    from avsc.control.reference import reference_input_ws

    r, a, b, c = np.zeros(7), np.zeros(7), np.zeros(7), np.zeros(7)
    for i in range(3):  # the reference model (eq. 8) and kappa_hat alone, period by period
        if i == 0:
            r[:] = r0
        else:
            reference_input_ws(ctl._v["path"].copy(), ctl._v["ref_model"].copy(), i * T, r, a, b, c)
        spatial_advance(ctl._v["path"].copy(), ctl._v["ref_model"].copy(), i * T, T, xm, kappa, st["dkappa"], r,
                        np.zeros((10, 14)))
    assert np.array_equal(ctl.state()["xm"], xm) and np.array_equal(ctl.state()["kappa_hat"], kappa)
    assert np.abs(st["dkappa"]).max() > 0.0


def _mujoco_objects(obj, seen=None):
    """Every MjModel / MjData reachable from ``obj``'s attributes, tuples, lists and dicts."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, (mujoco.MjModel, mujoco.MjData)):
        return [obj]
    found = []
    children = []
    if isinstance(obj, dict):
        children = list(obj.values())
    elif isinstance(obj, (tuple, list)):
        children = list(obj)
    elif hasattr(obj, "__dict__") and not isinstance(obj, np.ndarray):
        children = list(vars(obj).values())
    for ch in children:
        found += _mujoco_objects(ch, seen)
    return found


def test_the_controller_never_sees_the_plant():
    """The plant's payload, gravity compensation and armature leave the paper's law's torques unchanged."""
    base = load_scenario("panda")
    other = load_scenario("panda", ["robot.payload_mass=2.5", "plant.gravity_compensation=false"])
    m0, _ = build_plant(base, _arm(base))
    m1, _ = build_plant(other, _arm(other))
    assert m1.nbody == m0.nbody + 1 and m1.body_gravcomp.sum() == 0.0 < m0.body_gravcomp.sum()
    outs = []
    rng = np.random.default_rng(1)
    meas = [(np.array(base.robot.q0) + 0.02 * rng.standard_normal(7), 0.1 * rng.standard_normal(7))
            for _ in range(20)]
    for sc in (base, other):
        ctl = Controller.from_scenario(sc)
        assert _mujoco_objects(ctl) == []     # the paper's law holds no MuJoCo model at all
        ctl.reset(np.array(sc.robot.q0, float), np.zeros(7))
        outs.append([ctl.step(k * ctl.T, *meas[k], np.array([[-0.1651, 0.1, 0.6148]]), np.zeros((1, 3))).copy()
                     for k in range(20)])
    assert np.array_equal(np.array(outs[0]), np.array(outs[1]))
    assert np.abs(np.array(outs[0])).max() > 0.0
    # no array of the controller holds a body mass or inertia of the arm's file
    arm = _arm(base)
    dyn = np.concatenate([arm.model.body_mass[arm.model.body_mass > 0], arm.model.body_inertia.ravel()])
    dyn = dyn[dyn > 1e-6]
    ctl = Controller.from_scenario(base)
    held = np.concatenate([ctl._fb, ctl._ib.astype(float)])
    assert not np.isin(dyn, held).any()


@pytest.mark.parametrize("law", ["osc", "computed-torque"])
def test_osc_holds_only_its_estimated_model(law):
    """The baselines' MuJoCo model is the arm's file with masses times estimate.mass_scale, never the plant's."""
    sc = load_scenario("panda", [f'controller.name="{law}"', "estimate.mass_scale=0.8", "robot.payload_mass=2.0"])
    ctl = Controller.from_scenario(sc)
    found = _mujoco_objects(ctl)
    models = [o for o in found if isinstance(o, mujoco.MjModel)]
    assert len(models) == 1
    em = models[0]
    arm = _arm(sc)
    plant, _ = build_plant(sc, arm)
    assert em.nbody == arm.model.nbody == plant.nbody - 1 - len(sc.obstacles)  # no payload, no spheres
    np.testing.assert_allclose(em.body_mass, 0.8 * arm.model.body_mass, rtol=1e-15, atol=0)
    assert np.all(em.opt.gravity == 0.0)  # the firmware compensates gravity


def test_the_buffer_follows_the_workspace_constructors_and_the_guard_can_fail():
    from avsc.control.buffers import pack
    from avsc.control.spatial_deployed import check_spatial_layout

    ctl, *_ = _ready()
    layout = list(ctl._layout)
    names = [nm for nm, _, _ in layout]
    assert dict((nm, sh) for nm, sh, _ in layout)["sw.dN"] == (7, 7, 1)
    assert dict((nm, k) for nm, _, k in layout)["sw.s_perm"] == "i"
    i = names.index("cw.mixed")
    bad = list(layout)
    bad[i] = ("cw.mixed", (1, 21), "f")  # a workspace array of another rank than the carve's
    fb, ib = pack(bad)
    # the estimated-model addresses must be valid for the carve: take them from the good buffer
    j = names.index("est.ptr")
    o_bad, o_good = int(ib[1 + 4 * j]), int(ctl._ib[1 + 4 * j])
    ib[o_bad:o_bad + 8] = ctl._ib[o_good:o_good + 8]
    with pytest.raises(RuntimeError, match="cw.mixed"):
        check_spatial_layout(fb, ib, bad)


def test_osc_step_allocates_nothing_either():
    ctl, q, dq, op, ov = _ready(sets=['controller.name="osc"'])
    T = ctl.T
    for k in range(50):
        ctl.step(k * T, q, dq, op, ov)
    _nrt.memsys_enable_stats()
    s0 = rtsys.get_allocation_stats()
    for k in range(50, 1050):
        ctl.step(k * T, q, dq, op, ov)
    s1 = rtsys.get_allocation_stats()
    _nrt.memsys_disable_stats()
    assert s1.alloc - s0.alloc <= 6 * 1000 and s1.alloc - s1.free == s0.alloc - s0.free
    assert np.abs(ctl.step(1050 * T, q, dq, op, ov)).max() > 0.0
